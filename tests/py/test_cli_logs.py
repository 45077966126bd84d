"""`primo plot`, `primo dbc` and `primo monitor --input` on a candump log
of a lockstep run (cli_rig.make_motion_log: the six drives enabled, a
(1 - cos) move on every joint, then a set-point jump on drive 3 that ends
in a following-error fault), and the bus-load model against primo-bus's own."""

from __future__ import annotations

import json
import math
import random
import re
from pathlib import Path

import can
import pytest

from cli_rig import assert_one_line_error, cantools_values, fx, make_motion_log, monitor_values, primo

@pytest.fixture(scope="module")
def motion_log(tmp_path_factory):
    return make_motion_log(tmp_path_factory.mktemp("motion"))


def _png(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    return w, h


def test_plot_draws_axes_states_emcy_and_switches(motion_log, tmp_path):
    ev = tmp_path / "switch.csv"
    t0 = next(iter(can.LogReader(str(motion_log)))).timestamp
    ev.write_text(f"# MP switch instants\nt,label\n{t0 + 0.15:.6f},MP1\n{t0 + 0.3:.6f},MP2 contact\n")
    out = tmp_path / "m.png"
    _, _, err = primo("plot", motion_log, "-o", out, "--events", ev, check=0)
    assert "drives 1, 2, 3, 4, 5, 6" in err and "2 MP switches" in err
    assert re.search(r"[1-9]\d* EMCY", err), err  # the following error of drive 3
    w, h = _png(out)
    assert w > 600 and h > 900
    _, _, err = primo("plot", motion_log, "-o", tmp_path / "p.png", "--axes", "2,5", "--per-axis", check=0)
    for n in (2, 5):
        _png(tmp_path / f"p-axis{n}.png")
    assert not (tmp_path / "p-axis1.png").exists()
    jl = tmp_path / "switch.jsonl"
    jl.write_text(json.dumps({"t": t0 + 0.2, "label": "MP3"}) + "\n")
    _, _, err = primo("plot", motion_log, "-o", tmp_path / "j.png", "--events", jl, "--axes", "3", check=0)
    assert "drives 3" in err and "1 MP switches" in err


def test_plot_motion_data(motion_log):
    """What the plot draws: per-axis set-points and actuals, 402 states, EMCY."""
    from primo_tools.cli import plot
    from primo_tools.cli.logfile import read_log
    from primo_tools.cli.monitor import build_layout
    import argparse

    lay = build_layout(argparse.Namespace(eds=[]))
    d = plot.collect(list(read_log(motion_log)), lay)
    assert sorted(d["sp"]) == sorted(d["act"]) == [1, 2, 3, 4, 5, 6]
    ts, xs = d["sp"][1]
    assert len(ts) >= 300 and max(xs) - min(xs) == pytest.approx(0.2 + 0.0, abs=0.01)
    states3 = [s for _, s in d["state"][3]]
    assert "OPERATION ENABLED" in states3 and states3[-1] in ("FAULT", "FAULT REACTION ACTIVE")
    assert any(n == 3 and code == 0x8611 for _, n, code in d["emcy"])
    assert [s for _, s in d["state"][1]][-1] == "OPERATION ENABLED"


def test_plot_set_points_only_while_the_drive_follows(tmp_path):
    """The master's last RPDOs disable the drive and carry its actual
    position (demo: 60 counts from the last commanded target); those moved
    nothing, so they are not differentiated into a jerk spike: the line
    breaks at the first frame that is not "enable operation"."""
    from primo_tools.cli import plot
    from primo_tools.cli.monitor import build_layout
    import argparse

    lay = build_layout(argparse.Namespace(eds=[]))

    def rpdo(t, cw, counts):
        data = cw.to_bytes(2, "little") + counts.to_bytes(4, "little", signed=True)
        return can.Message(timestamp=t, arbitration_id=0x202, data=data, is_extended_id=False)

    msgs = [rpdo(1.0 + 0.001 * i, 0x0F, 545109) for i in range(50)]
    msgs += [rpdo(1.05 + 0.001 * i, 0x06, 545109 + 60) for i in range(5)]
    msgs += [rpdo(1.055 + 0.001 * i, 0x0F, 545109 + 60) for i in range(5)]
    d = plot.collect(msgs, lay)
    ts, xs = d["sp"][2]
    assert len(ts) == 50 + 1 + 5
    assert math.isnan(xs[50]) and ts[50] == pytest.approx(1.05)
    assert all(x == pytest.approx(545109 * 5.992112452678286e-08) for x in xs[:50])
    assert all(x == pytest.approx((545109 + 60) * 5.992112452678286e-08) for x in xs[51:])
    for row in range(3):  # velocity, acceleration, jerk: 0 where finite
        ts, xs = plot._diff(ts, xs)
        assert all(x == 0.0 for x in xs if math.isfinite(x)), row
    out = tmp_path / "s.png"
    plot.draw(d, [2], [], out, 60, "synthetic", span=5)
    _png(out)
    ts = [0.001 * i for i in range(20)]
    xs = [0.5 * 3.0 * t * t for t in ts]  # a = 3: every span gives it back
    for span in (1, 5):
        vt, vx = plot._diff(ts, xs, span)
        at, ax = plot._diff(vt, vx, span)
        assert len(ax) == 20 - 2 * span and all(a == pytest.approx(3.0) for a in ax)
        assert at[0] == pytest.approx(0.001 * span)


def test_plot_span_must_be_positive(motion_log, tmp_path):
    assert_one_line_error(*primo("plot", motion_log, "-o", tmp_path / "x.png", "--span", "0", check=2),
                          "--span 0: expected a number of frames >= 1", status=2)
    assert not (tmp_path / "x.png").exists()


def test_plot_bad_input(motion_log, tmp_path):
    assert_one_line_error(*primo("plot", tmp_path / "none.log"), "no such log file")
    trunc = tmp_path / "cut.log"
    data = motion_log.read_bytes()
    trunc.write_bytes(data[: len(data) // 2 - 7])
    rc, out, err = primo("plot", trunc, "-o", tmp_path / "cut.png")
    assert_one_line_error(rc, out, err, "truncated", "plotted the frames before it")
    _png(tmp_path / "cut.png")  # the complete part is still drawn
    junk = tmp_path / "junk.log"
    junk.write_bytes(bytes(range(256)) * 4)
    assert_one_line_error(*primo("plot", junk), "not a candump -L log")
    only_sync = tmp_path / "sync.log"
    only_sync.write_text("(1.000000) can0 080#\n")
    assert_one_line_error(*primo("plot", only_sync), "no drive set-points")
    bad_ev = tmp_path / "ev.csv"
    bad_ev.write_text("time,what\n1,x\n")
    assert_one_line_error(*primo("plot", motion_log, "--events", bad_ev), "column t")
    assert_one_line_error(*primo("plot", motion_log, "-o", tmp_path / "x.jpg"), ".png", status=2)
    assert_one_line_error(*primo("plot", motion_log, "--axes", "5,9"), "drive(s) 9")


def test_monitor_input_truncated_and_not_a_log(motion_log, tmp_path):
    trunc = tmp_path / "cut.log"
    data = motion_log.read_bytes()
    trunc.write_bytes(data[:5000] + b"(17")
    rc, out, err = primo("monitor", "--input", trunc, "--show", "pdo", "--interval", "0")
    assert_one_line_error(rc, out, err, "truncated", "line")
    assert "TPDO1" in out  # the complete lines were decoded first
    notlog = tmp_path / "readme.log"
    notlog.write_text("# just a note\n")
    assert_one_line_error(*primo("monitor", "--input", notlog), "readme.log:1", "not a candump -L log")


@pytest.mark.parametrize("fmt", ["dbc", "kcd"])
def test_cantools_decodes_the_log_as_the_monitor_shows_it(motion_log, tmp_path, fmt):
    db = tmp_path / f"cell.{fmt}"
    primo("dbc", db, "--from-eds", check=0)
    import cantools
    d = cantools.database.load_file(str(db))
    m = d.get_message_by_frame_id(0x181)
    assert [s.name for s in m.signals] == ["N1_Statusword", "N1_PositionActualValue"]
    assert m.signals[1].unit == "rad" and m.signals[1].scale == pytest.approx(2 * math.pi / 104857600)
    assert d.get_message_by_frame_id(0x190).signals[0].unit == "N"
    assert d.get_message_by_frame_id(0x191).signals[0].unit == "mm"
    if fmt != "dbc":
        return
    mon = monitor_values(motion_log)
    ct = cantools_values(db, motion_log)
    assert len(mon) == len(ct) > 2000
    for (id_m, vm), (id_c, vc) in zip(mon, ct):
        assert id_m == id_c
        assert len(vm) == len(vc), (vm, vc)
        for a, b in zip(vm, list(vc.values())):
            assert a == pytest.approx(b, rel=1e-8, abs=1e-12), (hex(id_m), vm, vc)


def test_monitor_follows_the_pdo_layout_the_bus_shows(tmp_path):
    """The PDO layout follows what SDO transfers on the bus show: a master's
    confirmed downloads to 0x1A00 (node 1's TPDO1 gains the mode of
    operation) and an upload's answer (node 2's TPDO1 holds one object);
    a 25-byte PDO in its 32-byte CAN FD frame is no length mismatch."""
    log = tmp_path / "remap.log"
    log.write_text("\n".join([
        "(0.000100) can0 601#2F001A0000000000", "(0.000200) can0 581#60001A0000000000",
        "(0.000300) can0 601#23001A0308006160", "(0.000400) can0 581#60001A0300000000",
        "(0.000500) can0 601#2F001A0003000000", "(0.000600) can0 581#60001A0000000000",
        "(0.001000) can0 181#50020000000008",
        "(0.002000) can0 602#40001A0000000000", "(0.002100) can0 582#4F001A0001000000",
        "(0.003000) can0 182#5002",
    ]) + "\n")
    _, out, _ = primo("monitor", "--input", log, "--show", "pdo,sdo", "--interval", "0", check=0)
    lines = out.splitlines()
    assert sum("(the PDO layout follows)" in ln for ln in lines) == 4, out
    tp1 = [ln for ln in lines if " TPDO1 181 node 1: " in ln]
    assert tp1 and re.search(r"Position actual value=0 rad; [^;=]+=8 \[", tp1[0]), tp1
    tp2 = [ln for ln in lines if " TPDO1 182 node 2: " in ln]
    assert tp2 and tp2[0].endswith("Statusword=592 [0x0250 SWITCH ON DISABLED]"), tp2
    assert "mapping says" not in out, out
    from primo_tools.cli.decode import fd_frame_length
    assert [fd_frame_length(n) for n in (0, 8, 9, 12, 13, 25, 33, 64)] == [0, 8, 12, 12, 16, 32, 48, 64]


def test_dbc_bad_input(tmp_path):
    assert_one_line_error(*primo("dbc", tmp_path / "x.txt", "--from-eds"), ".dbc or .kcd", status=2)
    assert_one_line_error(*primo("dbc", tmp_path / "x.dbc", "--from-eds", "--eds",
                                 f"16={tmp_path}/gone.eds"), "EDS of node 16 missing")


def test_frame_bits_match_the_hub(hub):
    """The monitor's bus load counts each frame's exact bits, stuff bits
    included, as primo-bus does: per-ID totals equal the hub's statistics."""
    from primo_tools.cli.busload import frame_bits

    rng = random.Random(12)
    msgs = []
    for k in range(300):  # the hub lists up to 512 IDs one by one
        kind = rng.randrange(5)
        ident = rng.randrange(0x7FF) if kind != 1 else rng.randrange(0x1FFFFFFF)
        n = rng.choice([0, 1, 2, 3, 5, 8])
        if kind == 4:
            n = rng.choice([0, 5, 8, 12, 20, 32, 64])
            ext = rng.random() < 0.3
            msgs.append(can.Message(arbitration_id=rng.randrange(0x1FFFFFFF) if ext else ident,
                                    is_extended_id=ext, is_fd=True,
                                    bitrate_switch=rng.random() < 0.5,
                                    error_state_indicator=rng.random() < 0.2,
                                    data=bytes(rng.choice([0, 0xFF, rng.randrange(256)]) for _ in range(n))))
        elif kind == 3:
            msgs.append(can.Message(arbitration_id=ident, is_extended_id=False, is_remote_frame=True, dlc=n))
        else:
            msgs.append(can.Message(arbitration_id=ident, is_extended_id=kind == 1,
                                    data=bytes(rng.choice([0, 0xFF, rng.randrange(256)]) for _ in range(n))))
    expect = {}
    with can.Bus(interface="primo", channel=hub.path) as b, \
            can.Bus(interface="primo", channel=hub.path) as rx:
        for m in msgs:
            b.send(m)
            key = (m.arbitration_id, m.is_extended_id)
            expect[key] = expect.get(key, 0) + frame_bits(m).total
        for _ in msgs:  # every frame has been on the bus
            assert rx.recv(10) is not None
        st = b.stats()
    got = {(e["id"], e["eff"]): e["bits"] for e in st["ids"]}
    assert st["frames"] == len(msgs)
    assert got == expect
