"""`make demo` (tools/demo.sh): the controller firmware runs the MP nets
(tools/mp/*.mp) and the demo moves on the cell, every check of
primo_tools.mpdemo and primo_tools.demo holds; the checks fail when the run is
bad; cell.sh refuses bad arguments."""
import os
import re
import subprocess
import sys
from pathlib import Path

import conftest as fx
from cli_rig import cantools_values, monitor_values, primo

ROOT = Path(__file__).resolve().parents[2]


def test_demo_passes_its_checks(tmp_path):
    fx.binary("primo-ctrl")
    env = dict(os.environ, BUILD=str(tmp_path / "b"))
    (tmp_path / "b").mkdir()
    os.symlink(fx.build_dir() / "bin", tmp_path / "b" / "bin")
    p = subprocess.run(["tools/demo.sh"], capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    out = p.stdout
    assert "demo: every check holds" in out
    assert "mpdemo: every check holds" in out
    # the two moves runs and the two MP nets
    assert out.count("joint set-points within v/a/j limits: yes") == 4
    assert out.count("working counter: TPDOs missing 0") == 4
    assert "(task -> joint )" in out and "(task -> task  )" in out and "(joint -> joint)" in out
    assert "fd profile, cycle 1 ms" in out and "classic profile, cycle 4 ms" in out
    demo = tmp_path / "b" / "demo"
    for f in ("demo-fd.png", "demo-classic.png", "path-fd.png", "path-classic.png"):
        assert (demo / f).stat().st_size > 10000, f
    for net in ("three_switches", "conveyor"):
        for kind in ("task", "joint", "force", "path", "switches"):
            assert (demo / f"{net}-{kind}.png").stat().st_size > 10000, (net, kind)
        assert (demo / net / "trace.csv").stat().st_size > 100000
        # primo plot drew the run's ctrl.log with the switch instants mpdemo wrote
        assert (demo / f"{net}-bus.png").stat().st_size > 10000, net
        n_events = len((demo / f"{net}-events.csv").read_text().splitlines()) - 1
        assert n_events >= 1, net
        assert re.search(rf"primo plot: \d+ frames, drives 1, 2, 3, 4, 5, 6, \d+ EMCY, {n_events} MP switches -> "
                         rf"\S+/{net}-bus\.png", out), out
    summary = (demo / "summary.md").read_text()
    for kind in ("ctrl", "new_frame", "to_joint", "to_task"):
        assert f"| {kind} |" in summary, kind
    assert "FAIL" not in summary
    for prof in ("fd", "classic"):
        log = (demo / prof / "ctrl.log").read_text().splitlines()
        assert any(" tx 080#" in line for line in log) and any(" rx 181" in line for line in log)
    # cantools, with the DBC primo dbc takes from the demo log (the master's PDO
    # configuration on the bus), decodes that log to the values primo monitor shows;
    # the boot and the first second of the three_switches run (every PDO kind)
    head = tmp_path / "demo-head.log"
    lines = (demo / "three_switches" / "ctrl.log").read_text().splitlines(keepends=True)
    head.write_text("".join(lines[:25000]))
    db = tmp_path / "demo.dbc"
    _, _, err = primo("dbc", db, "--from-log", head, check=0)
    assert re.search(r"layout 1:log, 2:log, .*16:log, 17:log, 18:log, 19:log", err), err
    mon, ct = monitor_values(head), cantools_values(db, head)
    assert len(mon) == len(ct) > 10000 and {c for c, _ in mon} >= {0x181, 0x201, 0x190, 0x191}
    for (id_m, vm), (id_c, vc) in zip(mon, ct):
        assert id_m == id_c and len(vm) == len(vc) > 0, (hex(id_m), vm, vc)
        for a, b in zip(vm, vc.values()):
            assert abs(a - b) <= 1e-8 * abs(b) + 1e-12, (hex(id_m), vm, vc)
    # the fd run's log replays bit for bit
    r = subprocess.run([str(fx.binary("primo-ctrl")), "--replay", str(demo / "fd" / "ctrl.log"), "--moves",
                        "tools/moves/demo.moves", "--profile", "fd"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "all equal bit for bit" in r.stdout, r.stdout + r.stderr


def test_demo_checks_fail_on_a_bad_run(tmp_path):
    # a run whose set-points jump: the limit check must say so
    run = tmp_path / "fd"
    run.mkdir()
    cols = ["cycle", "t_s", "state", "move", "switched", "cart", "ik_flags"] + \
        [f"{n}{j}" for n in ("q", "dq", "ddq", "qa") for j in range(1, 7)] + ["x", "y", "z", "rx", "ry", "rz"]
    lines = [",".join(cols)]
    for k in range(50):
        q1 = 0.0 if k < 25 else 0.1
        vals = [str(k), f"{k * 1e-3:.6f}", "run", "0", "1" if k == 0 else "0", "0", "0"] + \
            [str(q1)] + ["0"] * 5 + ["0"] * 12 + [str(q1)] + ["0"] * 5 + ["0"] * 6
        lines.append(",".join(vals))
    (run / "trace.csv").write_text("\n".join(lines) + "\n")
    (run / "ctrl.out").write_text("primo-ctrl: lockstep, fd profile\nprimo-ctrl: 50 cycles, TPDOs missing 2, late 0\n")
    moves = tmp_path / "m.moves"
    moves.write_text("joint 0 0 0 0 0 0\n")
    p = subprocess.run([sys.executable, "-m", "primo_tools.demo", "--moves", str(moves), "--out", str(tmp_path),
                        str(run)], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 1, p.stdout
    assert "commanded velocity" in p.stdout and "beyond its limit" in p.stdout
    assert "TPDOs missing: 2" in p.stdout


def test_cell_bad_arguments():
    for args, msg in ((["--profile", "xl", "--moves", "tools/moves/demo.moves"], "--profile: expected fd or classic"),
                      ([], "--moves FILE or --mp FILE is required"),
                      (["--moves", "/nonexistent"], "cannot read the moves file"),
                      (["--moves", "tools/moves/demo.moves", "--bogus"], "unknown argument '--bogus'")):
        p = subprocess.run(["tools/cell.sh", *args], capture_output=True, text=True, cwd=ROOT, timeout=60)
        assert p.returncode == 2, (args, p.stderr)
        assert msg in p.stderr, (args, p.stderr)
