"""primo-ctrl --mp against primo-plant over the userspace bus: the demo's MP net
(tools/mp/three_switches.mp) makes contact, holds its force, and switches
(a DOF's controller inside one MP, a new task frame, task <-> joint space)
without jumps; the naive switcher shows the jumps; a bad MP file is refused
with its file, line and column."""
from __future__ import annotations

import importlib.util
import math
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("primo_ctrl_cell", ROOT / "tests" / "ctrl" / "test_ctrl.py")
tc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tc)

NET = ROOT / "tools" / "mp" / "three_switches.mp"
DT = 0.001


def f(r, k):
    return float(r[k])


def switch_ratios(rows):
    """per switch: its kind and the base-frame TCP velocity / acceleration
    change against the new OTG's one-cycle bound (the Euclidean norm of the
    per-axis bounds amax*Tc, jmax*Tc of the new MP's translational DOFs; a
    joint MP's are its joints' limits times a 0.6 m lever)"""
    out = []
    for i, r in enumerate(rows):
        if not r["switch"] or i < 2 or r["switch"] == "end":
            continue
        p = rows[i - 1]
        lever = 0.6 if r["space"] == "joint" else 1.0
        bv = math.sqrt(sum((lever * f(r, f"amax{k}") * DT) ** 2 for k in (1, 2, 3)))
        ba = math.sqrt(sum((lever * f(r, f"jmax{k}") * DT) ** 2 for k in (1, 2, 3)))
        dv = math.sqrt(sum((f(r, f"bv{k}") - f(p, f"bv{k}")) ** 2 for k in (1, 2, 3)))
        da = math.sqrt(sum((f(r, f"ba{k}") - f(p, f"ba{k}")) ** 2 for k in (1, 2, 3)))
        out.append((r["switch"], p["mp_name"], r["mp_name"], dv / bv, da / ba, float(r["t_s"])))
    return out


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mp")
    cell, rc, out = tc.run_cell(tmp, mp=NET, timeout=300)
    return tmp, rc, out, tc.read_trace(tmp / "trace.csv")


def test_the_net_succeeds(demo_run):
    tmp, rc, out, rows = demo_run
    assert rc == 0, out
    assert "MP net done: success" in out
    assert "TPDOs missing 0" in out
    assert rows[-1]["mp"] == "-2"
    names = [r["mp_name"] for r in rows]
    for mp in ("home", "above", "touch", "slide", "lift", "back", "retreat"):
        assert mp in names, f"MP {mp} never ran"
    # the statistics line counts every switch the trace shows (the end is none)
    n_sw = sum(1 for r in rows if r["switch"] and r["switch"] != "end")
    assert n_sw >= 8, n_sw
    assert f"switches {n_sw}," in out, (n_sw, out[-600:])


def test_the_three_kinds_of_switch_are_continuous(demo_run):
    tmp, rc, out, rows = demo_run
    sw = switch_ratios(rows)
    kinds = {s[0] for s in sw}
    # 1. a DOF changes controller inside one MP; 2. a new task frame; 3. task <-> joint
    assert {"ctrl", "new_frame", "to_joint", "to_task"} <= kinds, sw
    for kind, a, b, rv, ra, t in sw:
        assert rv <= 1.01 and ra <= 1.01, f"{kind} {a}->{b} at {t} s: dv {rv:.3f}, da {ra:.3f} of the bound"
    # pose -> force on contact and force -> pose on losing it, on y
    ctrl = [(rows[i - 1]["sel"][1], r["sel"][1]) for i, r in enumerate(rows) if r["switch"] == "ctrl"]
    assert ("P", "F") in ctrl and ("F", "P") in ctrl, ctrl
    # the OTG's commanded jerk, every cycle of every task-space MP
    worst = max(abs(f(r, f"cj{k}")) / f(r, f"jmax{k}") for r in rows if r["space"] == "task" and r["mp"] not in
                ("-1", "-2", "-3") for k in range(1, 7))
    assert worst <= 1.0 + 1e-5, worst  # the OTG's rounding


def test_contact_is_made_and_the_force_held(demo_run):
    tmp, rc, out, rows = demo_run
    # while y is force-controlled in 'slide', after 0.3 s of settling
    t_f = None
    err = []
    for r in rows:
        if r["mp_name"] == "slide" and r["sel"][1] == "F":
            t = float(r["t_s"])
            t_f = t if t_f is None else t_f
            if t - t_f >= 0.3:
                err.append(abs(f(r, "F2") - f(r, "sp2")))
        else:
            t_f = None
    assert len(err) > 2000, f"only {len(err)} cycles of force control while sliding"
    mean = sum(err) / len(err)
    p99 = sorted(err)[int(0.99 * len(err))]
    # sliding with friction (mu 0.6: 6 N against the motion) on the emulated
    # drives: within 1.5 N on the mean, 3 N in 99 % of the cycles (the rest:
    # the tool running off the table's edge, where the contact ends)
    assert mean < 1.5 and p99 < 3.0, (mean, p99, max(err))


def test_naive_switching_jumps(tmp):
    cell, rc, out = tc.run_cell(tmp, mp=NET, ctrl_args=["--switching", "naive"], timeout=300)
    assert rc == 0, out
    rows = tc.read_trace(tmp / "trace.csv")
    worst = max(s[4] for s in switch_ratios(rows))
    assert worst > 2.0, f"the naive switcher kept the acceleration within {worst:.2f} of the bound"


@pytest.fixture
def tmp(tmp_path):
    return tmp_path


@pytest.mark.parametrize("text,msg", [
    ("mp a\n  x pose 10 v=0\n  when t > 1 -> success\n", ":2:"),
    ("mp a\n  when Fq > 1 -> success\n", "2:8: unknown signal 'Fq'"),
    ("mp a\n  frame rf=XF\n  when t > 1 -> success\n", "unknown frame 'XF'"),
    ("mp a\n  when t > 1 -> b\n", "unknown MP 'b'"),
    ("mp a joint\n  q6 pose 300\n  when reached -> success\n", "q6 target 300.000 deg outside its limits"),
])
def test_bad_mp_file(tmp, text, msg):
    p = tmp / "bad.mp"
    p.write_text(text)
    r = subprocess.run([str(tc.fx.binary("primo-ctrl")), "--can", "loopback:0", "--mp", str(p)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 1, r.stderr
    assert msg in r.stderr, r.stderr
    assert str(p) in r.stderr


def test_conveyor_tracked(tmp):
    """tools/mp/conveyor.mp: the task frame rides on the conveyor's encoder
    frame; the tool touches the moving block with 5 N and follows it"""
    cell, rc, out = tc.run_cell(tmp, mp=ROOT / "tools" / "mp" / "conveyor.mp", timeout=300)
    assert rc == 0, out
    rows = tc.read_trace(tmp / "trace.csv")
    follow = [r for r in rows if r["mp_name"] == "follow"]
    assert len(follow) > 2500, f"followed for {len(follow)} cycles"
    err, ferr = [], []
    for r in follow:
        assert f(r, "ef_v") > 0.015, "the conveyor was not running"
        # TF = EF rotated 180 deg about x: TF x = base x, TF y = -base y
        ex = f(r, "xa") - f(r, "ef_x") - f(r, "c1")
        ey = f(r, "ya") - f(r, "ef_y") + f(r, "c2")
        err.append(math.hypot(ex, ey))
        assert r["sel"][2] == "F", "contact lost while following"
        ferr.append(abs(f(r, "F3") - f(r, "sp3")))
    # the measured tool against the block: the drives' CSP lag (2 cycles at
    # 20 mm/s: 0.05 mm) and the encoder's 100 Hz samples; within 0.5 mm
    assert max(err) < 0.5e-3, max(err)
    assert sum(ferr) / len(ferr) < 1.0 and max(ferr) < 3.0, (sum(ferr) / len(ferr), max(ferr))
    # the belt's end was not reached and the conveyor was stopped at the end
    assert rows[-1]["mp"] == "-2"
    assert int(rows[-1]["dout"]) & 2 == 0
