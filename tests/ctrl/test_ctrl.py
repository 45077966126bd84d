"""primo-ctrl (the controller firmware on a Linux host) against primo-plant over
the userspace bus: joint and Cartesian moves reach their targets within the
limits, lockstep runs are byte-identical and replay bit for bit, every fault
stops the arm within its limits and is named, bad input is refused precisely.

Over vcan0 (real SocketCAN) the same run is made in the VM suite (40-vm)."""
from __future__ import annotations

import csv
import importlib.util
import math
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("primo_py_fixtures", ROOT / "tests" / "py" / "conftest.py")
fx = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fx)

VMAX = [1.0, 1.0, 1.2, 1.5, 1.5, 2.0]
AMAX = [3.0, 3.0, 3.0, 4.0, 4.0, 4.0]
JMAX = [30.0, 30.0, 30.0, 40.0, 40.0, 40.0]
UNITS_PER_RAD = (1 << 20) * 100 / (2 * math.pi)

MOVES = """\
joint 0 30 60 0 90 0
cart 455 -100 350 180 0 180
cart 455 100 320 180 0 160 after=0.4   # re-targeted mid-motion
joint 10 20 50 0 80 10 after=0.5        # task space -> joint space mid-motion
"""
#: where the program ends (rad), and the Cartesian target that is reached (m)
Q_END = [math.radians(d) for d in (10, 20, 50, 0, 80, 10)]


class Cell:
    """primo-bus + primo-plant + primo-ctrl, each a process, on a private socket."""

    def __init__(self, tmp: Path, moves: str = MOVES, profile: str = "fd", cycle_us: int = 1000,
                 hub_args=(), plant_args=(), ctrl_args=(), mode: str = "lockstep", mp: Path | None = None):
        self.tmp = tmp
        self.moves = tmp / "prog.moves"
        self.moves.write_text(moves)
        program = ["--mp", str(mp)] if mp else ["--moves", str(self.moves)]
        self.profile, self.cycle_us, self.mode = profile, cycle_us, mode
        clock = "realtime" if mode == "realtime" else "virtual"
        self.hub, self.hubdir = fx.start_hub(["--clock", clock, "--log", str(tmp / "bus.log"), *hub_args])
        self.plant = subprocess.Popen(
            [str(fx.binary("primo-plant")), "--can", self.hub.spec, "--mode", mode, "--profile", profile,
             "--cycle-us", str(cycle_us), "--physics-hz", "2000", "--quiet", "--stats", *plant_args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        self._wait_bootups()
        self.ctrl = subprocess.Popen(
            [str(fx.binary("primo-ctrl")), "--can", self.hub.spec, *program, "--profile", profile,
             "--cycle-us", str(cycle_us), "--mode", mode, "--log", str(tmp / "ctrl.log"),
             "--trace", str(tmp / "trace.csv"), *ctrl_args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)

    def _wait_bootups(self):
        # the plant is up when its ten nodes' boot-ups are on the bus (a
        # controller started earlier would see some of them, then its own
        # reset's: the logs of two runs would differ)
        r = subprocess.run([str(fx.binary("primo-can")), "dump", "--can", self.hub.spec, "--count", "10",
                            "--timeout-ms", "10000", "--filter", "700:780"], capture_output=True, text=True)
        if r.returncode != 0 and self.plant.poll() is not None:
            pytest.fail(f"primo-plant did not start: {self.plant.stdout.read()}")

    def wait(self, timeout: float = 180) -> tuple[int, str]:
        try:
            out, _ = self.ctrl.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.ctrl.kill()
            out, _ = self.ctrl.communicate()
            self.close()
            pytest.fail(f"primo-ctrl did not finish within {timeout} s:\n{out}")
        self.out = out
        return self.ctrl.returncode, out

    def close(self):
        for p in (self.ctrl, self.plant):
            if p.poll() is None:
                fx.stop_process(p, signal.SIGINT)
        fx.stop_process(self.hub.proc, signal.SIGINT)
        if self.plant.stdout:
            (self.tmp / "plant.out").write_text(self.plant.stdout.read() or "")
        shutil.copy(self.hub.log, self.tmp / "hub.out")
        shutil.rmtree(self.hubdir, ignore_errors=True)

    def trace(self):
        return read_trace(self.tmp / "trace.csv")

    def replay(self):
        return subprocess.run([str(fx.binary("primo-ctrl")), "--replay", str(self.tmp / "ctrl.log"), "--moves",
                               str(self.moves), "--profile", self.profile, "--cycle-us", str(self.cycle_us)],
                              capture_output=True, text=True, timeout=120)


def run_cell(*args, timeout: float = 180, **kw):
    """A whole run: the cell started, the controller waited for, everything stopped."""
    cell = Cell(*args, **kw)
    try:
        rc, out = cell.wait(timeout=timeout)
    finally:
        cell.close()
    return cell, rc, out


def read_trace(path: Path):
    rows = list(csv.DictReader(open(path)))
    assert len(rows) > 3, f"{path}: {len(rows)} rows"
    return rows


def col(rows, name):
    return [float(r[name]) for r in rows]


def assert_within_limits(rows, dt, scale=1.0):
    """finite differences of the commanded set-points against the joint limits"""
    for j in range(6):
        p = col(rows, f"q{j + 1}")
        v = [(p[k + 1] - p[k]) / dt for k in range(len(p) - 1)]
        a = [(v[k + 1] - v[k]) / dt for k in range(len(v) - 1)]
        jk = [(a[k + 1] - a[k]) / dt for k in range(len(a) - 1)]
        for name, xs, lim in (("velocity", v, VMAX[j]), ("acceleration", a, AMAX[j]), ("jerk", jk, JMAX[j])):
            peak = max(abs(x) for x in xs)
            assert peak <= lim * scale * 1.01, f"joint {j + 1}: commanded {name} {peak:.4g} beyond {lim}"
        assert all(math.isfinite(x) for x in p)


def assert_at_rest(rows, n=5):
    for j in range(6):
        p = col(rows, f"q{j + 1}")[-n:]
        assert max(p) - min(p) < 1e-9, f"joint {j + 1} still moving at the end: {p}"


@pytest.fixture
def tmp(tmp_path):
    return tmp_path


def test_moves_reach_their_targets_within_limits_and_replay(tmp):
    cell, rc, out = run_cell(tmp)
    assert rc == 0, out
    assert "boot done" in out and "program done: 4 moves" in out
    assert "TPDOs missing 0" in out
    assert re.search(r"switches 2\b", out), out
    rows = cell.trace()
    assert_within_limits(rows, 1e-3)
    assert_at_rest(rows)
    # the measured joint positions reach the last (joint) target
    for j in range(6):
        assert abs(float(rows[-1][f"qa{j + 1}"]) - Q_END[j]) < 1e-3, (j, rows[-1])
    # the Cartesian target re-targeted mid-motion is ... not reached (the switch
    # comes first); the first one is on the way: the commanded tool passes the
    # line from the start; the task-space moves run in task space
    assert any(r["cart"] == "1" for r in rows)
    # the run's log replays to the same outputs, bit for bit
    r = cell.replay()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "all equal bit for bit" in r.stdout


def test_cartesian_target_reached_by_the_arm(tmp):
    cell, rc, out = run_cell(tmp, moves="joint 0 30 60 0 90 0\ncart 420 80 380 180 10 170\n")
    assert rc == 0, out
    rows = cell.trace()
    assert_within_limits(rows, 1e-3)
    end = [float(rows[-1][k]) for k in ("x", "y", "z")]
    assert math.dist(end, [0.420, 0.080, 0.380]) < 1e-6, end
    # the arm follows: the measured joints equal the commanded ones at rest
    for j in range(6):
        assert abs(float(rows[-1][f"qa{j + 1}"]) - float(rows[-1][f"q{j + 1}"])) < 5e-4


def test_lockstep_is_deterministic(tmp):
    logs = []
    for k in range(2):
        d = tmp / f"run{k}"
        d.mkdir()
        cell, rc, out = run_cell(d, moves="joint 20 30 40 10 60 -20\njoint -10 20 60 0 70 10 after=0.3\n")
        assert rc == 0, out
        logs.append((d / "ctrl.log").read_bytes())
    assert len(logs[0]) > 10000
    assert logs[0] == logs[1], "two lockstep runs gave different controller logs"


def test_classic_profile(tmp):
    cell, rc, out = run_cell(tmp, profile="classic", cycle_us=4000, moves="joint 20 30 40 10 60 -20\n")
    assert rc == 0, out
    assert "classic profile" in out and "TPDOs missing 0" in out
    assert_within_limits(cell.trace(), 4e-3)
    assert cell.replay().returncode == 0


LONG = "joint 60 -40 80 90 -60 120 speed=0.5\njoint 0 0 0 0 0 0 speed=0.5\n"


def fault_run(tmp, *, hub_args=(), ctrl_args=(), inject=None, inject_after_syncs=600, plant_args=()):
    """A long motion with a fault; returns (rc, output, trace rows)."""
    cell = Cell(tmp, moves=LONG, hub_args=hub_args, plant_args=plant_args,
                ctrl_args=["--rx-timeout-ms", "100", *ctrl_args])
    try:
        if inject:
            inject(cell, inject_after_syncs)
        rc, out = cell.wait()
    finally:
        cell.close()
    rows = cell.trace()
    return rc, out, rows


def after_syncs(cell, n):
    """blocks until n SYNCs were on the bus (the arm is moving by then)"""
    r = subprocess.run([str(fx.binary("primo-can")), "dump", "--can", cell.hub.spec, "--count", str(n),
                        "--timeout-ms", "60000", "--filter", "080:7FF"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def send(cell, *frames):
    r = subprocess.run([str(fx.binary("primo-can")), "send", "--can", cell.hub.spec, *frames],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def send_until_exit(cell, *frames, period=0.05, timeout=60.0):
    """sends the frames again and again until primo-ctrl has ended (a frame
    sent on a loaded host may come after the run, or be lost: issue 10)"""
    end = time.monotonic() + timeout
    while cell.ctrl.poll() is None and time.monotonic() < end:
        subprocess.run([str(fx.binary("primo-can")), "send", "--can", cell.hub.spec, *frames],
                       capture_output=True, text=True)
        time.sleep(period)


def assert_stopped_safely(rc, out, rows, cause_re, need_motion=True):
    assert rc == 1, out
    assert re.search(cause_re, out), out
    assert "FAULT at" in out, out
    assert any(r["state"] in ("stopping", "fault") for r in rows)
    moved = max(abs(float(rows[k]["q1"]) - float(rows[0]["q1"])) for k in range(len(rows)))
    assert moved > 0.01 or not need_motion, "the fault came before the arm moved"
    assert_within_limits(rows, 1e-3)
    assert_at_rest(rows)
    assert rows[-1]["state"] == "fault"


def test_fault_emcy(tmp):
    rc, out, rows = fault_run(tmp, inject=lambda c, n: (after_syncs(c, n), send_until_exit(c, "083#1023010000000000")))
    assert_stopped_safely(rc, out, rows, r"EMCY node 3: 0x2310")


def test_fault_following_error(tmp):
    # the following-error window of drive 2 shrunk to 20 units (1.2 urad) over
    # SDO while it moves: its own tracking lag trips the monitor (0x8611)
    rc, out, rows = fault_run(tmp, inject=lambda c, n: (after_syncs(c, n), send_until_exit(c, "602#2365600014000000")))
    assert_stopped_safely(rc, out, rows, r"0x8611")


def test_fault_absurd_tpdo(tmp):
    # a TPDO1 of drive 1 claiming a velocity of 2^31 - 1 units/s (128 rad/s),
    # from a second sender: absurd when it comes after the drive's own TPDO
    # of the cycle, a duplicate COB-ID when it comes first
    bad = "181##1371200000000FFFFFF7F0000"
    rc, out, rows = fault_run(tmp, inject=lambda c, n: (after_syncs(c, n), send_until_exit(c, bad)))
    assert_stopped_safely(rc, out, rows, r"bad input|TPDO twice in one cycle")


def test_fault_tpdos_dropped(tmp):
    # the hub loses frames (seed 5: none in the boot, the first in the
    # motion); with --max-missed 1 one missing TPDO is a fault
    rc, out, rows = fault_run(tmp, hub_args=["--drop", "0.0005", "--seed", "5"], ctrl_args=["--max-missed", "1"])
    assert_stopped_safely(rc, out, rows, r"TPDO 0x[0-9A-F]+ missing 1 cycles in a row|TPDO missing",
                          need_motion=False)


def test_tpdo_lost_once_is_counted(tmp):
    # the same losses with the default (3 in a row): counted, the program runs on
    cell, rc, out = run_cell(tmp, moves=LONG, hub_args=["--drop", "0.0005", "--seed", "5"], ctrl_args=["--rx-timeout-ms", "100"])
    assert rc == 0, out
    m = re.search(r"TPDOs missing (\d+)", out)
    assert m and int(m.group(1)) >= 1, out


def test_fault_plant_killed(tmp):
    def kill(cell, n):
        after_syncs(cell, n)
        cell.plant.kill()
    rc, out, rows = fault_run(tmp, inject=kill)
    assert_stopped_safely(rc, out, rows, r"TPDO.*missing|missing.*TPDO|heartbeat")


def test_fault_bus_off(tmp):
    # the controller's CAN controller goes bus-off at 400 ms of bus time
    rc, out, rows = fault_run(tmp, hub_args=["--bus-off", "primo-ctrl@400"])
    assert rc == 1, out
    assert re.search(r"bus.off", out, re.I), out
    assert_within_limits(rows, 1e-3)


def test_ctrl_c_stops_the_arm(tmp):
    cell = Cell(tmp, moves=LONG)
    try:
        after_syncs(cell, 800)
        cell.ctrl.send_signal(signal.SIGINT)
        rc, out = cell.wait()
    finally:
        cell.close()
    assert rc == 1, out
    assert "stopping the arm" in out and "stopped on request" in out
    rows = cell.trace()
    assert_within_limits(rows, 1e-3)
    assert_at_rest(rows)


def test_boot_names_the_missing_node(tmp):
    # drives at node-IDs 2..7: node 1 never boots
    cell, rc, out = run_cell(tmp, moves="joint 0 0 0 0 0 0\n", plant_args=["--node-base", "2", "--ft-id", "16"], timeout=60)
    assert rc == 1, out
    assert re.search(r"boot.*node 1\b|node 1\b.*boot", out), out


def ctrl(*args, timeout=30):
    return subprocess.run([str(fx.binary("primo-ctrl")), *args], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


@pytest.mark.parametrize("args,msg", [
    ([], "--moves FILE or --mp FILE is required"),
    (["--moves", "x", "--mp", "y", "--can", "loopback:0"], "--moves and --mp exclude each other"),
    (["--mp", "x", "--can", "loopback:0", "--switching", "fast"], "--switching: expected continuous or naive"),
    (["--moves", "x"], "--can SPEC is required"),
    (["--moves", "x", "--can", "foo:1"], 'unknown CAN backend "foo"'),
    (["--moves", "x", "--can", "loopback:0", "--profile", "xl"], "--profile: expected classic or fd, got 'xl'"),
    (["--moves", "x", "--can", "loopback:0", "--cycle-us", "10"], "--cycle-us: expected an integer 250..100000"),
    (["--moves", "x", "--can", "loopback:0", "--mode", "fast"], "--mode: expected lockstep or realtime"),
    (["--moves", "x", "--can", "loopback:0", "--bogus"], "unknown option '--bogus'"),
    (["--moves", "x", "--can", "loopback:0", "--replay", "y"], "--replay and --can exclude each other"),
])
def test_bad_arguments(args, msg):
    r = ctrl(*args)
    assert r.returncode == 2, r.stderr
    assert msg in r.stderr


def test_help():
    r = ctrl("--help")
    assert r.returncode == 0
    for opt in ("--can", "--moves", "--profile", "--cycle-us", "--mode", "--log", "--trace", "--replay",
                "--rx-timeout-ms", "--max-cycles"):
        assert opt in r.stdout


def test_bad_moves_file(tmp):
    f = tmp / "bad.moves"
    f.write_text("joint 0 0 0 0 0 0\ncart 400 0 abc 0 0 0\n")
    r = ctrl("--can", "loopback:0", "--moves", str(f))
    assert r.returncode == 1
    assert f"{f}:2:12: expected a number" in r.stderr
    f.write_text("joint 0 0 0 0 0 300\n")
    r = ctrl("--can", "loopback:0", "--moves", str(f))
    assert r.returncode == 1 and "joint 6 target 300.000 deg outside its limits" in r.stderr
    r = ctrl("--can", "loopback:0", "--moves", str(tmp / "missing.moves"))
    assert r.returncode == 1 and "No such file" in r.stderr


def test_no_bus(tmp):
    f = tmp / "p.moves"
    f.write_text("joint 0 0 0 0 0 0\n")
    r = ctrl("--can", f"simbus:{tmp}/nothing.sock", "--moves", str(f))
    assert r.returncode == 1
    assert "nothing.sock" in r.stderr


def test_replay_detects_a_changed_input(tmp):
    cell, rc, out = run_cell(tmp, moves="joint 20 30 40 10 60 -20\n")
    assert rc == 0, out
    log = (tmp / "ctrl.log").read_text().splitlines()
    # change one measured position in the middle of the run: the replayed
    # firmware sees another input; its outputs stay (open loop) but the log's
    # frame order must still parse; then change one sent frame: a mismatch
    k = next(i for i in range(len(log) // 2, len(log)) if " tx 201##" in log[i])
    bad = log[:]
    bad[k] = bad[k][:-2] + ("00" if not bad[k].endswith("00") else "11")
    (tmp / "bad.log").write_text("\n".join(bad) + "\n")
    r = ctrl("--replay", str(tmp / "bad.log"), "--moves", str(cell.moves), "--profile", "fd")
    assert r.returncode == 1
    assert "replay differs at" in r.stderr and "the log sent 201##" in r.stderr
    (tmp / "junk.log").write_text("not a log\n")
    r = ctrl("--replay", str(tmp / "junk.log"), "--moves", str(cell.moves))
    assert r.returncode == 1 and "junk.log:1: not a candump -L line" in r.stderr


def test_realtime_mode(tmp):
    # behaviour, not timing (the host is shared): the periodic wake-ups run,
    # their latency and the deadline misses are reported; an overloaded host
    # that makes the plant miss its cycles gives a named fault, never a crash
    cell = Cell(tmp, moves="joint 10 20 30 0 40 0\n", profile="classic", cycle_us=10000, mode="realtime",
                ctrl_args=["--max-cycles", "150"])
    try:
        rc, out = cell.wait(timeout=120)
    finally:
        cell.close()
    assert re.search(r"realtime: \d+ wake-ups, latency p50 \d+ us, p99 \d+ us, max \d+ us, mean [0-9.]+ us; "
                     r"\d+ deadline misses", out), out
    assert rc == 0 or (rc == 1 and "FAULT at" in out), out
    if rc == 0:
        rows = cell.trace()
        assert len(rows) >= 10
        assert_within_limits(rows, 10e-3)
