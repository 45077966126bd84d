"""primo_tools.mpdemo, the checks of `make demo`'s MP nets, on synthetic traces in
the format of `primo-ctrl --mp FILE --trace`: a good run passes every check; a
velocity jump at a switch, a jerk spike, a lost contact force, a tool that falls
behind the conveyor and a net that ends in error each fail theirs; the summary
files and plots are written; bad input gets a clear error."""
import csv
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import sigint_default
from primo_tools import mpdemo, runlog

ROOT = Path(__file__).resolve().parents[2]
DT = 1e-3
#: the OTG's limits in the synthetic MPs (task: m, rad; joint: rad)
VMAX, AMAX, JMAX = 0.5, 2.0, 20.0


def _motion(t, d):
    """A smooth commanded motion, far inside the limits (v 0.03, a 0.1, j 0.3)."""
    w = 2 * math.pi * 0.5
    ph = 0.3 * d
    A = 0.01
    return (A * math.sin(w * t + ph), A * w * math.cos(w * t + ph), -A * w * w * math.sin(w * t + ph),
            -A * w ** 3 * math.cos(w * t + ph))


def _joint(t, j):
    return 0.2 * math.sin(0.8 * t + j) + 0.1 * j


def make_trace(path: Path, kind="switches", n=1800, mutate=None, ctrl_out=True):
    """Writes a cell.sh-like run folder. kind "switches": MP approach (ctrl
    switches: y force-controlled 0.3..0.9 s), new_frame to MP place (task frame
    turned 90 deg about z), to_joint to MP home, end. kind "conveyor": MP reach
    in the world frame, new_frame to MP follow whose frame moves with the
    conveyor (0.05 m/s along x; z force-controlled from 0.6 s), end."""
    path.mkdir(parents=True, exist_ok=True)
    cols = list(runlog.BASE_COLUMNS) + ["mp", "mp_name", "space", "switch", "sel"] + \
        [f"{p}{j}" for p in ("c", "cv", "ca", "cj", "m", "vmax", "amax", "jmax", "sp", "F") for j in range(1, 7)] + \
        ["dist", "din", "dout", "ef_x", "ef_y", "ef_z", "ef_v", "xa", "ya", "za"]
    rows = []
    origin = [0.4, 0.0, 0.3]
    for k in range(n):
        t = k * DT
        r = {c: "0" for c in cols}
        r.update(cycle=str(k), t_s=f"{t:.6f}", state="run", move="-1", switched="0", cart="1", ik_flags="0")
        q = [_joint(t, j) for j in range(6)]
        for j in range(6):
            r[f"q{j + 1}"] = repr(q[j])
            r[f"qa{j + 1}"] = repr(_joint(t - 2 * DT, j))
        mot = [_motion(t, d) for d in range(6)]
        c = [m[0] for m in mot]
        cv = [m[1] for m in mot]
        ca = [m[2] for m in mot]
        cj = [m[3] for m in mot]
        sel = "PPPPPP"
        F = [0.0] * 6
        sp = [0.0] * 6
        ef = [0.0, 0.0, 0.0]
        ef_v = 0.0
        xbase = [origin[i] + c[i] for i in range(3)]
        sw = ""
        if kind == "switches":
            if t < 1.0 - 1e-9:
                mp, name, space = 0, "approach", "task"
                if 0.3 - 1e-9 < t < 0.9 - 1e-9:
                    sel = "PFPPPP"
                    F[1], sp[1] = 10.0 + 0.3 * math.sin(97 * t), 10.0
                if abs(t - 0.3) < 1e-9 or abs(t - 0.9) < 1e-9:
                    sw = "ctrl"
            elif t < 1.3 - 1e-9:
                mp, name, space = 1, "place", "task"
                # the task frame of place: turned 90 deg about z
                c = [c[1], -c[0]] + c[2:]
                cv = [cv[1], -cv[0]] + cv[2:]
                ca = [ca[1], -ca[0]] + ca[2:]
                cj = [cj[1], -cj[0]] + cj[2:]
                if abs(t - 1.0) < 1e-9:
                    sw = "new_frame"
            elif t < 1.6 - 1e-9:
                mp, name, space = 2, "home", "joint"
                c = q
                cv = [0.8 * 0.2 * math.cos(0.8 * t + j) for j in range(6)]
                ca = [-0.64 * 0.2 * math.sin(0.8 * t + j) for j in range(6)]
                cj = [-0.512 * 0.2 * math.cos(0.8 * t + j) for j in range(6)]
                r["cart"] = "0"
                if abs(t - 1.3) < 1e-9:
                    sw = "to_joint"
            else:
                mp, name, space = -2, "", "joint"
                c = q
                cv = [0.8 * 0.2 * math.cos(0.8 * t + j) for j in range(6)]
                ca = [-0.64 * 0.2 * math.sin(0.8 * t + j) for j in range(6)]
                cj = [-0.512 * 0.2 * math.cos(0.8 * t + j) for j in range(6)]
                r["cart"] = "0"
                if abs(t - 1.6) < 1e-9:
                    sw = "end"
        else:  # conveyor
            ef_v = 0.05
            ef = [0.3 + ef_v * t, 0.1, 0.2]
            # reach (world frame) moves along at the conveyor's speed; follow's
            # task frame rides on the conveyor: the same path in the base frame
            xbase = [origin[i] + (ef[i] - [0.3, 0.1, 0.2][i]) + c[i] for i in range(3)]
            if t < 0.4 - 1e-9:
                mp, name, space = 0, "reach", "task"
                c = [c[0] + ef_v * t] + c[1:]
                cv = [cv[0] + ef_v] + cv[1:]
            elif t < 1.6 - 1e-9:
                mp, name, space = 1, "follow", "task"
                if t > 0.6 - 1e-9:
                    sel = "PPFPPP"
                    F[2], sp[2] = 5.0 + 0.2 * math.sin(61 * t), 5.0
                if abs(t - 0.4) < 1e-9:
                    sw = "new_frame"
                if abs(t - 0.6) < 1e-9:
                    sw = "ctrl"
            else:
                mp, name, space = -2, "", "task"
                if abs(t - 1.6) < 1e-9:
                    sw = "end"
        r.update(mp=str(mp), mp_name=name, space=space, switch=sw, sel=sel)
        for d in range(6):
            r[f"c{d + 1}"], r[f"cv{d + 1}"], r[f"ca{d + 1}"], r[f"cj{d + 1}"] = map(repr, (c[d], cv[d], ca[d], cj[d]))
            r[f"m{d + 1}"] = repr(c[d] - 2 * DT * cv[d])
            r[f"vmax{d + 1}"], r[f"amax{d + 1}"], r[f"jmax{d + 1}"] = str(VMAX), str(AMAX), str(JMAX)
            r[f"sp{d + 1}"] = repr(sp[d])
            r[f"F{d + 1}"] = repr(F[d])
        r["dist"] = "nan"
        r.update(ef_x=repr(ef[0]), ef_y=repr(ef[1]), ef_z=repr(ef[2]), ef_v=repr(ef_v))
        r.update(x=repr(xbase[0]), y=repr(xbase[1]), z=repr(xbase[2]))
        r.update(xa=repr(xbase[0] - 5e-5), ya=repr(xbase[1]), za=repr(xbase[2]))
        rows.append(r)
    if mutate:
        mutate(rows)
    with open(path / "trace.csv", "w", newline="") as f:
        w = csv.DictWriter(f, cols, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    if ctrl_out:
        (path / "ctrl.out").write_text(
            "primo-ctrl: lockstep, fd profile, cycle 1000 us, MP net, on simbus:/tmp/x/bus.sock\n"
            f"primo-ctrl: {n} cycles, TPDOs missing 0, late 0, EMCY 0, SDO 195 (aborts 0, timeouts 0), frames rx "
            "73939 tx 64176, send failures 0, switches 4, IK damped 0, Cartesian plans slowed for the joint limits 0\n"
            "cell: bus load 95.3 % (fd profile, 1000 us cycle: 1.7 s of frames in 1.8 s of cycles)\n")
        (path / "bus-stats.txt").write_text("primo-bus stats: bus time 1.7 s, 1000 frames, 1 bits, 0 error frames\n"
                                            "  malformed 0, clients dropped 0, lost 0, queue overflows 0\n")
    return path


def run_mpdemo(*args):
    return subprocess.run([sys.executable, "-m", "primo_tools.mpdemo", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def checks(path, expect=(), naive=False):
    """(violations, items) of one run, in process."""
    return mpdemo.check(mpdemo.MpRun(path, naive=naive), set(expect))


def row_at(rows, t):
    return next(i for i, r in enumerate(rows) if abs(float(r["t_s"]) - t) < 1e-9)


# ---------- good runs ----------

def test_good_runs_pass_and_write_summary_and_plots(tmp_path):
    a = make_trace(tmp_path / "runs" / "three_switches")
    b = make_trace(tmp_path / "runs" / "conveyor", kind="conveyor")
    out = tmp_path / "out"
    p = run_mpdemo("--out", out, "--expect", "three_switches=ctrl,new_frame,to_joint,force",
                   "--expect", "conveyor=new_frame,track,force", a, b)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "mpdemo: every check holds" in p.stdout
    assert "FAILED" not in p.stdout
    for kind in ("ctrl", "new_frame", "to_joint", "end"):
        assert kind in p.stdout
    assert "working counter: TPDOs missing 0" in p.stdout
    assert "net ended: success" in p.stdout
    md = (out / "summary.md").read_text()
    assert "## Switches" in md and "approach -> place" in md and "place -> home" in md
    assert "bus load" in md and "95.3" in md and "tracking error max" in md and "force y mean" in md
    rows = list(csv.DictReader(open(out / "summary.csv")))
    sw = [r for r in rows if r["what"] == "switch"]
    assert [r["kind"] for r in sw if r["run"] == "three_switches"] == ["ctrl", "ctrl", "new_frame", "to_joint", "end"]
    assert all(r["result"] == "pass" for r in rows if r["result"]), rows
    for name in ("three_switches-task", "three_switches-joint", "three_switches-force", "three_switches-path",
                 "conveyor-task", "conveyor-force", "conveyor-path"):
        assert (out / f"{name}.png").stat().st_size > 10000, name


def test_good_run_figures(tmp_path):
    bad, items = checks(make_trace(tmp_path / "r"), expect={"force"})
    assert bad == []
    sw = [it for it in items if it.what == "switch"]
    # the synthetic motion is smooth: a few % of one cycle of the limits at most
    assert all(isinstance(it.value, str) or (it.ratio < 0.1 and it.da / it.da_limit < 0.1) for it in sw)
    nf = next(it for it in sw if it.kind == "new_frame")
    assert "base frame" in nf.note  # measured on the path, not on the turned task-frame components
    force = next(it for it in items if it.what.startswith("force y"))
    assert 0.1 < force.value < 0.3  # mean |0.3 sin| over the settled cycles: 0.19 N


def test_conveyor_run_finds_the_mp_that_rides_on_the_ef(tmp_path):
    run = mpdemo.MpRun(make_trace(tmp_path / "c", kind="conveyor"))
    segs, moving = mpdemo.ef_mps(run)
    assert moving
    assert [(name, with_ef) for _, _, name, with_ef in segs] == [("reach", False), ("follow", True)]
    (mx, rms, n), _, names = mpdemo.track_figures(run)
    assert names == ["follow"] and n == 1200
    assert mx == pytest.approx(0.05, abs=1e-6) and rms == pytest.approx(0.05, abs=1e-6)


# ---------- bad runs ----------

def test_velocity_jump_at_a_switch_fails(tmp_path):
    def jump(rows):
        k = row_at(rows, 0.3)  # the ctrl switch: x stays pose-controlled on both sides
        for r in rows[k:row_at(rows, 0.9)]:
            r["cv1"] = repr(float(r["cv1"]) + 0.01)  # 5 cycles of amax Tc = 0.002
    bad, items = checks(make_trace(tmp_path / "r", mutate=jump))
    assert any("switch ctrl at t = 0.300 s" in b for b in bad), bad
    it = next(it for it in items if it.what == "switch" and it.t == pytest.approx(0.3))
    assert it.ratio == pytest.approx(5.0, rel=0.01) and not it.ok
    assert "worst x" in it.note


def test_acceleration_jump_at_a_switch_fails(tmp_path):
    def jump(rows):
        k = row_at(rows, 1.0 - DT)  # the last cycle of approach: the new_frame switch sees it in the path
        for r in rows[:k + 1]:
            pass
        r = rows[k]
        r["x"] = repr(float(r["x"]) + 2e-6)  # a kink of the path: |da| ~ 2e-6 / Tc^2 = 2 m/s^2 >> jmax Tc
    bad, items = checks(make_trace(tmp_path / "r", mutate=jump))
    assert any("switch new_frame at t = 1.000 s" in b for b in bad), bad


def test_joint_jump_at_to_joint_fails(tmp_path):
    def jump(rows):
        for r in rows[row_at(rows, 1.3):]:
            r["q2"] = repr(float(r["q2"]) + 1e-4)  # a step of the set-point: |dv| 0.1 rad/s >> 3 rad/s^2 Tc
    bad, items = checks(make_trace(tmp_path / "r", mutate=jump))
    assert any("switch to_joint at t = 1.300 s" in b for b in bad), bad
    assert any("joint 2: commanded" in b for b in bad), bad  # and the whole-run finite differences see it


def test_joint_velocity_jump_at_to_joint_is_measured(tmp_path):
    def jump(rows):  # from the switch on, q2 moves 0.05 rad/s faster: the step into 1.3 s is the first new one
        k = row_at(rows, 1.3)
        for i, r in enumerate(rows[k:]):
            r["q2"] = repr(float(r["q2"]) + 0.05 * DT * (i + 1))
    bad, items = checks(make_trace(tmp_path / "r", mutate=jump))
    it = next(it for it in items if it.what == "switch" and it.kind == "to_joint")
    assert it.value == pytest.approx(0.05, rel=0.05) and it.ratio == pytest.approx(0.05 / (3.0 * DT), rel=0.05)
    assert "worst joints 2 / 2" in it.note and not it.ok


def test_jerk_spike_fails(tmp_path):
    def spike(rows):
        rows[500]["cj1"] = "35.0"  # jmax 20
    bad, items = checks(make_trace(tmp_path / "r", mutate=spike))
    assert any("commanded jerk 35 on x beyond its limit 20 at t = 0.500 s" in b for b in bad), bad


def test_jerk_of_a_force_controlled_dof_within_the_otgs_limits(tmp_path):
    def spike(rows):
        rows[500]["cj2"] = "35.0"  # y is force-controlled at 0.5 s, through the OTG (jmax 20 reported)
    bad, _ = checks(make_trace(tmp_path / "r", mutate=spike))
    assert any("commanded jerk 35 on y beyond its limit 20 at t = 0.500 s" in b for b in bad), bad

    def unlimited(rows):
        rows[500]["cj2"] = "35.0"  # a force controller that reports no limits is not the OTG's
        for r in rows[row_at(rows, 0.3):row_at(rows, 0.9)]:
            r["amax2"] = r["jmax2"] = "nan"
    bad, items = checks(make_trace(tmp_path / "u", mutate=unlimited))
    assert bad == []
    ctrl = [it for it in items if it.what == "switch" and it.kind == "ctrl"]
    assert ctrl and all("y F" not in it.note and "y P->F" not in it.note for it in ctrl)


def test_the_dof_that_changes_controller_is_checked(tmp_path):
    bad, items = checks(make_trace(tmp_path / "r"))
    ctrl = [it for it in items if it.what == "switch" and it.kind == "ctrl"]
    assert [it.note.split(", worst")[0] for it in ctrl] == ["OTG-guided DOFs x y z rx ry rz (y P->F)",
                                                             "OTG-guided DOFs x y z rx ry rz (y F->P)"]

    def jump(rows):  # the force controller takes y over with a jump in velocity
        for r in rows[row_at(rows, 0.3):row_at(rows, 0.9)]:
            r["cv2"] = repr(float(r["cv2"]) + 0.01)
    bad, items = checks(make_trace(tmp_path / "j", mutate=jump))
    assert any("switch ctrl at t = 0.300 s" in b for b in bad) and any("switch ctrl at t = 0.900 s" in b
                                                                       for b in bad), bad


def test_lost_force_fails(tmp_path):
    def lose(rows):
        for r in rows[row_at(rows, 0.7):row_at(rows, 0.9)]:
            r["F2"] = "0.0"  # contact lost, still force-controlled
    bad, items = checks(make_trace(tmp_path / "r", mutate=lose))
    assert any(b.startswith("force y not held: mean |F - sp|") for b in bad), bad


def test_force_unavailable_while_force_controlled_fails(tmp_path):
    def silent(rows):
        rows[row_at(rows, 0.8)]["F2"] = "nan"
    bad, _ = checks(make_trace(tmp_path / "r", mutate=silent))
    assert any("F unavailable in 1 cycles" in b for b in bad), bad


def test_expected_force_missing_fails(tmp_path):
    def no_contact(rows):
        for r in rows:
            r["sel"] = r["sel"].replace("F", "P") if r["sel"] else r["sel"]
            if r["switch"] == "ctrl":
                r["switch"] = ""
    bad, _ = checks(make_trace(tmp_path / "r", mutate=no_contact), expect={"force", "ctrl"})
    assert "expected the force held in contact: no DOF held 0.3 s after settling" in bad
    assert "expected a switch of kind ctrl: there is none" in bad

    def brief_contact(rows):  # force control 0.3..0.9 s, cut to 0.3..0.7 s: 0.1 s after settling
        for r in rows[row_at(rows, 0.7):row_at(rows, 0.9)]:
            r["sel"] = "PPPPPP"
    bad, _ = checks(make_trace(tmp_path / "b", mutate=brief_contact), expect={"force"})
    assert "expected the force held in contact: no DOF held 0.3 s after settling" in bad


def test_tracking_error_fails(tmp_path):
    def lag(rows):
        for r in rows[row_at(rows, 1.0):row_at(rows, 1.2)]:
            r["xa"] = repr(float(r["x"]) - 3e-3)  # 3 mm behind the workpiece for 0.2 s
    bad, items = checks(make_trace(tmp_path / "r", kind="conveyor", mutate=lag))
    assert any(b.startswith("conveyor not tracked: max 3.000 mm") for b in bad), bad


def test_net_ending_in_error_fails(tmp_path):
    def error(rows):
        for r in rows[row_at(rows, 1.6):]:
            r["mp"] = "-3"
    bad, _ = checks(make_trace(tmp_path / "r", mutate=error))
    assert "the net ended in error" in bad


def test_net_not_ended_fails(tmp_path):
    bad, _ = checks(make_trace(tmp_path / "r", n=1500))
    assert "the net not ended (MP 2 active at the last cycle)" in bad


def test_missing_tpdos_and_statistics_fail(tmp_path):
    r = make_trace(tmp_path / "r")
    (r / "ctrl.out").write_text((r / "ctrl.out").read_text().replace("TPDOs missing 0", "TPDOs missing 3"))
    bad, _ = checks(r)
    assert "TPDOs missing: 3" in bad
    (r / "ctrl.out").unlink()
    bad, _ = checks(r)
    assert "ctrl.out has no statistics line" in bad


def test_bad_run_fails_the_cli_and_naive_does_not(tmp_path):
    def jump(rows):
        for r in rows[row_at(rows, 0.3):row_at(rows, 0.9)]:
            r["cv1"] = repr(float(r["cv1"]) + 0.01)
    bad = make_trace(tmp_path / "runs" / "three_switches", mutate=jump)
    p = run_mpdemo("--out", tmp_path / "o1", "--no-plots", bad)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "FAILED: switch ctrl at t = 0.300 s" in p.stdout and "mpdemo: 1 run(s) FAILED" in p.stdout
    p = run_mpdemo("--out", tmp_path / "o2", "--no-plots", "--naive", bad)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "naive: violated (expected): switch ctrl at t = 0.300 s" in p.stdout
    rows = list(csv.DictReader(open(tmp_path / "o2" / "summary.csv")))
    assert any(r["result"] == "naive: violated (expected)" and r["kind"] == "ctrl" for r in rows)
    assert "naive: violated (expected)" in (tmp_path / "o2" / "summary.md").read_text()


def test_naive_run_beside_the_normal_one_gives_the_comparison(tmp_path):
    def naive(rows):  # restart from the measured state with zero acceleration
        for k in (row_at(rows, 0.3), row_at(rows, 0.9)):
            for r in rows[k:k + 30]:
                r["ca1"] = "0.0"
    demo = tmp_path / "demo"
    make_trace(demo / "three_switches")
    make_trace(demo / "naive" / "three_switches", mutate=naive)
    p = run_mpdemo("--out", demo / "naive", "--naive", demo / "naive" / "three_switches")
    assert p.returncode == 0, p.stdout + p.stderr
    assert (demo / "naive" / "three_switches-switches.png").stat().st_size > 10000
    assert "naive: violated (expected)" in p.stdout
    p = run_mpdemo("--out", demo, demo / "three_switches")
    assert p.returncode == 0, p.stdout + p.stderr
    assert (demo / "three_switches-switches.png").stat().st_size > 10000


# ---------- bad input ----------

def test_missing_run_dir(tmp_path):
    p = run_mpdemo("--out", tmp_path / "o", tmp_path / "nowhere")
    assert p.returncode == 2
    assert f"mpdemo: {tmp_path / 'nowhere'}: no such folder" in p.stderr


def test_missing_trace(tmp_path):
    (tmp_path / "r").mkdir()
    p = run_mpdemo("--out", tmp_path / "o", tmp_path / "r")
    assert p.returncode == 2
    assert f"{tmp_path / 'r' / 'trace.csv'}: cannot read the trace: No such file or directory" in p.stderr


def test_malformed_number_names_the_line(tmp_path):
    def bad(rows):
        rows[41]["cv3"] = "1.2.3"
    make_trace(tmp_path / "r", mutate=bad)
    p = run_mpdemo("--out", tmp_path / "o", tmp_path / "r")
    assert p.returncode == 2
    assert f"{tmp_path / 'r' / 'trace.csv'}:43: column cv3: expected a number, got '1.2.3'" in p.stderr


def test_short_line_and_bad_fields_name_the_line(tmp_path):
    r = make_trace(tmp_path / "r")
    lines = (r / "trace.csv").read_text().splitlines()
    lines[10] = ",".join(lines[10].split(",")[:-2])
    (r / "trace.csv").write_text("\n".join(lines) + "\n")
    p = run_mpdemo("--out", tmp_path / "o", r)
    assert p.returncode == 2 and "trace.csv:11: " in p.stderr and "fields, the header has" in p.stderr

    def sel(rows):
        rows[7]["sel"] = "PPXPPP"
    make_trace(tmp_path / "s", mutate=sel)
    p = run_mpdemo("--out", tmp_path / "o", tmp_path / "s")
    assert p.returncode == 2 and "trace.csv:9: column sel: expected 6 of the letters P V F D, got 'PPXPPP'" in p.stderr

    def kind(rows):
        rows[3]["switch"] = "sideways"
    make_trace(tmp_path / "k", mutate=kind)
    p = run_mpdemo("--out", tmp_path / "o", tmp_path / "k")
    assert p.returncode == 2 and "trace.csv:5: column switch: expected one of same_frame" in p.stderr


def test_a_moves_trace_is_not_an_mp_trace(tmp_path):
    r = tmp_path / "r"
    r.mkdir()
    (r / "trace.csv").write_text(",".join(runlog.BASE_COLUMNS) + "\n")
    p = run_mpdemo("--out", tmp_path / "o", r)
    assert p.returncode == 2
    assert "trace.csv:1: not an MP trace (primo-ctrl --mp): the header lacks mp, mp_name" in p.stderr


def test_unwritable_out(tmp_path):
    r = make_trace(tmp_path / "r")
    (tmp_path / "o").write_text("a file, not a folder")
    p = run_mpdemo("--out", tmp_path / "o", "--no-plots", r)
    assert p.returncode == 2 and f"mpdemo: cannot create {tmp_path / 'o'}" in p.stderr, p.stderr
    (tmp_path / "o2").mkdir()
    (tmp_path / "o2" / "summary.md").mkdir()  # the summary cannot be written
    p = run_mpdemo("--out", tmp_path / "o2", "--no-plots", r)
    assert p.returncode == 2 and f"mpdemo: cannot write into {tmp_path / 'o2'}: Is a directory" in p.stderr, p.stderr


def test_bad_expect(tmp_path):
    r = make_trace(tmp_path / "r")
    p = run_mpdemo("--out", tmp_path / "o", "--expect", "r=sideways", r)
    assert p.returncode == 2 and "--expect r=sideways: unknown sideways" in p.stderr
    p = run_mpdemo("--out", tmp_path / "o", "--expect", "other=force", r)
    assert p.returncode == 2 and "--expect names no run given: other" in p.stderr


def test_demo_sh_refuses_an_unknown_switching(tmp_path):
    p = subprocess.run(["tools/demo.sh"], capture_output=True, text=True, cwd=ROOT, timeout=60,
                       env={"PATH": "/usr/bin:/bin", "SWITCHING": "fast", "BUILD": str(tmp_path / "b")})
    assert p.returncode == 2 and not (tmp_path / "b").exists()
    assert "demo: SWITCHING: expected naive or continuous (the default), got 'fast'" in p.stderr


def test_ctrl_stats_reads_primo_ctrls_last_line():
    text = ("primo-ctrl: program done: 8 moves, 9123 cycles\n"
            "primo-ctrl: 9124 cycles, TPDOs missing 2, late 1, EMCY 0, SDO 195 (aborts 0, timeouts 3), frames rx "
            "73939 tx 64176, send failures 4, switches 3, IK damped 0, Cartesian plans slowed for the joint limits 0\n"
            "cell: bus load 95.3 % (fd profile, 1000 us cycle: 8.699 s of frames in 9.124 s of cycles)\n")
    st = runlog.ctrl_stats(text)
    assert st == {"cycles": 9124, "TPDOs missing": 2, "late": 1, "EMCY": 0, "SDO": 195, "aborts": 0, "timeouts": 3,
                  "frames rx": 73939, "frames tx": 64176, "send failures": 4, "switches": 3, "IK damped": 0,
                  "Cartesian plans slowed for the joint limits": 0}
    assert runlog.tpdo_missing(text) == 2 and runlog.bus_load(text) == 95.3
    assert runlog.ctrl_stats("nothing here") == {} and runlog.tpdo_missing("") == -1


def test_ctrl_c_ends_with_one_line_not_a_traceback(tmp_path):
    """Ctrl-C while mpdemo draws (its first report line is out, the plots take
    seconds): exit status 130 and 'mpdemo: interrupted', no traceback"""
    a = make_trace(tmp_path / "runs" / "three_switches")
    p = subprocess.Popen([sys.executable, "-u", "-m", "primo_tools.mpdemo", "--out", str(tmp_path / "out"), str(a)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                         preexec_fn=sigint_default)
    first = ""
    while not first.startswith("=="):
        first = p.stdout.readline()
        assert first, "mpdemo ended before its report"
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (p.returncode, out, err)
    assert err.strip() == "mpdemo: interrupted", err
    assert "Traceback" not in out + err and "wrote" not in out
    assert os.path.exists(a)  # the run's folder is left as it was
