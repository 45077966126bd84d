"""``make demo``'s MP part: checks, summary table and plots of MP-net runs.

    python -m primo_tools.mpdemo --out DIR [--naive] [--expect NAME=WHAT,...] RUN_DIR [RUN_DIR ...]

Each RUN_DIR is the output of one ``tools/cell.sh --mp FILE`` run: ``trace.csv``
(``primo-ctrl --trace`` with the MP columns: the active MP, the kind of each
switch, the controller of every DOF, the commanded and measured state in the
MP's coordinates, the OTG's limits, the set-points, the sensors, the external
frame), ``ctrl.out``, ``bus-stats.txt``, ``ctrl.log`` and ``bus.log``. Per run
this checks:

- at every switch, on the DOFs the OTG guides on both sides (the pose
  controller, and a force / distance / velocity controller whose output the
  firmware passes through the OTG: it reports that cycle's limits for it),
  |dv| <= amax Tc and |da| <= jmax Tc (the limits of either side), from the
  commanded state cv, ca; for ``to_joint`` / ``to_task`` the joint set-points
  by finite differences against the joint limits; for ``new_frame`` the
  tool's commanded path in the base frame (the task-frame components of two
  frames cannot be compared);
- the commanded jerk never above its limit (cj against jmax on the DOFs the
  OTG guides), and the joint set-points within the joint velocity,
  acceleration and jerk limits over the whole run (finite differences);
- no TPDO missing (the working counter);
- the force held in contact: on each force-controlled DOF, from 0.3 s after it
  became force-controlled, mean |F - sp| within 1.5 N (0.15 N m);
- the conveyor tracked: during the MPs whose task frame moves with the
  external frame, the measured tool position relative to it against the
  commanded one, max within 1 mm and RMS within 0.5 mm;
- the net ended in success.

With --naive (runs of ``primo-ctrl --switching naive``) the same figures are
printed and a violation is listed as "naive: violated (expected)"; it does not
fail the exit status. --expect NAME=WHAT,... (repeatable) states what the run
whose folder is named NAME must show: a switch kind (ctrl, same_frame,
new_frame, to_joint, to_task, joint, end), ``force`` (a DOF force-controlled
for 0.3 s past its settling time) or ``track`` (an MP whose frame moves with
the external frame). --no-plots: checks and summary only.

Writes DIR/summary.md and DIR/summary.csv (every switch with its time, kind,
MPs, |dv| and |da| against their bounds; the jerk; cycle statistics, bus
load, missed frames, the force and the tracking error) and per run the PNGs
NAME-task.png, NAME-joint.png (position, velocity, acceleration, jerk with the
switch instants and the controllers shaded), NAME-force.png, NAME-path.png and
NAME-switches.png (each switch up close), over which a naive run of the same
name beside the normal one (RUN_DIR/../naive/NAME, or the other way round) is
drawn dashed; and NAME-events.csv, the switch instants in the controller's
time base (the trace's t_s, which its ctrl.log shares) for
``primo plot RUN_DIR/ctrl.log --events NAME-events.csv``. Exit status: 0 when every check holds, 1 when one fails, 2 for
bad input.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from . import runlog
from .runlog import AMAX, JMAX, TOL

KINDS = ("same_frame", "new_frame", "to_joint", "to_task", "joint", "end", "ctrl")
CTRLS = "PVFD"
#: the trace's text columns (the others are numbers)
MP_TEXT = ("state", "mp_name", "space", "switch", "sel")
TASK_DOFS = ("x", "y", "z", "rx", "ry", "rz")
MP_COLUMNS = (list(runlog.BASE_COLUMNS) + ["mp", "mp_name", "space", "switch", "sel"]
              + [f"{p}{j}" for p in ("c", "cv", "ca", "cj", "m", "vmax", "amax", "jmax", "sp", "F")
                 for j in range(1, 7)]
              + ["dist", "din", "dout", "ef_x", "ef_y", "ef_z", "ef_v", "xa", "ya", "za"])

#: force held in contact: mean |F - sp| after the settling time. The plant's
#: contact is stiff (0.1 mm into the table pushes 20.9 N, test_plant_main), so
#: 1.5 N is about 7 um of position: an admittance loop that settles holds it,
#: one that bounces or loses contact does not; 1.5 N is also 15 % of the 10 N
#: a demo presses with, the accuracy a robot programmer would ask of a touch.
#: Torques: a tenth (the tool's lever is about 0.1 m).
SETTLE_S = 0.3
FORCE_MEAN_N = 1.5
TORQUE_MEAN_NM = 0.15
#: conveyor tracking: the CSP pipeline puts the measured position two cycles
#: behind the set-point (2 ms at 1 kHz: 0.2 mm at the 0.1 m/s of a conveyor);
#: the drives follow the moves demo within 0.77 mrad of joint angle (about
#: 0.4 mm at the tool) at that lag. 1 mm max / 0.5 mm RMS leaves room for
#: both and catches a tool that falls behind the workpiece.
TRACK_MAX_MM = 1.0
TRACK_RMS_MM = 0.5
#: a task frame moves with the external frame when the EF moved this much
#: during the MP (m); below it an EF MP cannot be told from a WF one
EF_MOVE_M = 2e-3

CTRL_COLORS = {"V": "tab:green", "F": "tab:red", "D": "tab:purple"}
CTRL_NAMES = {"P": "pose (OTG)", "V": "velocity", "F": "force", "D": "distance"}


@dataclass
class Item:
    """One line of the summary: a figure against its bound."""
    run: str
    what: str
    value: float | str
    limit: float | str = ""
    unit: str = ""
    ok: bool | None = None
    t: float | None = None
    kind: str = ""
    frm: str = ""
    to: str = ""
    note: str = ""

    @property
    def ratio(self) -> float | None:
        if isinstance(self.value, (int, float)) and isinstance(self.limit, (int, float)) and self.limit:
            return self.value / self.limit
        return None


class MpRun:
    def __init__(self, path: Path, naive: bool = False):
        self.path = Path(path)
        self.name = self.path.name
        self.naive = naive
        if not self.path.is_dir():
            raise runlog.TraceError(f"{self.path}: no such folder (expected a tools/cell.sh output folder)")
        header = runlog.read_header(self.path / "trace.csv")
        missing = [c for c in MP_COLUMNS if c not in header]
        if missing:
            raise runlog.TraceError(f"{self.path / 'trace.csv'}:1: not an MP trace (primo-ctrl --mp): the header "
                                    f"lacks {', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}")
        tr = runlog.Trace(self.path / "trace.csv", required=MP_COLUMNS, text=MP_TEXT)
        n = len(tr)
        if n < 10:
            faults = [ln for ln in _read(self.path / "ctrl.out").splitlines() if "FAULT" in ln or "failed" in ln]
            raise runlog.TraceError(f"{tr.path}: only {n} cycles: the run did not get going"
                                    + (f" ({self.path / 'ctrl.out'}: {faults[0].strip()})" if faults else ""))
        self.n = n
        self.t = tr.col("t_s")
        self.dt = self.t[1] - self.t[0]
        if not self.dt > 0:
            raise runlog.TraceError(f"{tr.path}:{tr.lines[1]}: t_s does not increase")
        self.mp = [int(v) if math.isfinite(v) else -1 for v in tr.col("mp")]
        self.mp_name = tr.text("mp_name")
        self.space = tr.text("space")
        self.switch = tr.text("switch")
        self.sel = tr.text("sel")
        for k in range(n):
            line = tr.lines[k]
            if self.switch[k] and self.switch[k] not in KINDS:
                raise runlog.TraceError(f"{tr.path}:{line}: column switch: expected one of {', '.join(KINDS)} "
                                        f"or nothing, got '{self.switch[k]}'")
            s = self.sel[k]
            if s and (len(s) != 6 or any(c not in CTRLS for c in s)):
                raise runlog.TraceError(f"{tr.path}:{line}: column sel: expected 6 of the letters P V F D, "
                                        f"got '{s}'")
            if self.space[k] not in ("task", "joint", ""):
                raise runlog.TraceError(f"{tr.path}:{line}: column space: expected task or joint, "
                                        f"got '{self.space[k]}'")
        self.sel = [s if s else "------" for s in self.sel]
        for p in ("c", "cv", "ca", "cj", "m", "vmax", "amax", "jmax", "sp", "F"):
            setattr(self, p, tr.cols(p))
        self.q, self.qa = tr.cols("q"), tr.cols("qa")
        self.x = [list(v) for v in zip(tr.col("x"), tr.col("y"), tr.col("z"))]
        self.xa = [list(v) for v in zip(tr.col("xa"), tr.col("ya"), tr.col("za"))]
        self.ef = [list(v) for v in zip(tr.col("ef_x"), tr.col("ef_y"), tr.col("ef_z"))]
        self.ef_v = tr.col("ef_v")
        self.dist = tr.col("dist")
        self.switches = [k for k in range(1, n) if self.switch[k]]
        self.out = _read(self.path / "ctrl.out")
        self.busstats = _read(self.path / "bus-stats.txt")
        self.profile = runlog.profile_of(self.out)


def _read(p: Path) -> str:
    try:
        return p.read_text(errors="replace")
    except OSError:
        return ""


def _fin(*xs) -> bool:
    return all(math.isfinite(x) for x in xs)


# ---------- checks ----------

def switch_figures(run: MpRun, k: int) -> Item:
    """|dv| and |da| at the switch in cycle k (the first cycle of the new
    parameters), the worst DOF against its bound."""
    kind = run.switch[k]
    base = dict(run=run.name, t=run.t[k], kind=kind, frm=_mpname(run, k - 1), to=_mpname(run, k))
    dt = run.dt
    if kind in ("to_joint", "to_task"):
        # k is the first cycle of the new trajectory: a jump shows between
        # the steps into k-1 and into k, or one later
        dv, da, jv, ja = runlog.joint_switch(run.q, dt, k, offsets=(-1, 0, 1))
        return _pair(base, dv * AMAX[jv] * dt, AMAX[jv] * dt, da * JMAX[ja] * dt, JMAX[ja] * dt,
                     f"joint set-points (finite differences), worst joints {jv + 1} / {ja + 1}", "rad/s", "rad/s²")
    pose = [d for d in range(6) if _guided(run, k - 1, d) and _guided(run, k, d)]
    if kind == "new_frame":
        # the task frames differ: compare the tool's commanded path in the base
        # frame (a rotation keeps lengths: the vector's change is bounded by
        # the norm of the per-DOF bounds)
        if not all(d in pose for d in range(3)):
            it = Item(**base, what="switch", value="n/a", note="a translational DOF is not rate-limited "
                      "on both sides: no bound across a change of frame")
            it.ok = True
            return it
        lo, hi = max(0, k - 3), min(run.n, k + 3)
        xs = run.x[lo:hi]
        o = k - lo
        v = [[(xs[i][c] - xs[i - 1][c]) / dt for c in range(3)] for i in range(1, len(xs))]  # v[i-1]: (i-1, i)
        a = [[(v[i][c] - v[i - 1][c]) / dt for c in range(3)] for i in range(1, len(v))]
        dv = max((math.dist(v[i], v[i - 1]) for i in (o - 1, o) if 1 <= i < len(v)), default=0.0)
        da = max((math.dist(a[i], a[i - 1]) for i in (o - 2, o - 1) if 1 <= i < len(a)), default=0.0)
        am = math.sqrt(sum(max(run.amax[k - 1][d], run.amax[k][d]) ** 2 for d in range(3)))
        jm = math.sqrt(sum(max(run.jmax[k - 1][d], run.jmax[k][d]) ** 2 for d in range(3)))
        return _pair(base, dv, am * dt, da, jm * dt, "tool path in the base frame (x y z, finite differences)",
                     "m/s", "m/s²")
    worst = None
    for d in pose:
        for i in (k, k + 1):
            if i >= run.n or not (_guided(run, i - 1, d) and _guided(run, i, d)):
                continue
            if not _fin(run.cv[i][d], run.cv[i - 1][d], run.ca[i][d], run.ca[i - 1][d]):
                continue
            dv = abs(run.cv[i][d] - run.cv[i - 1][d])
            da = abs(run.ca[i][d] - run.ca[i - 1][d])
            bv = max(run.amax[i - 1][d], run.amax[i][d]) * dt
            ba = max(run.jmax[i - 1][d], run.jmax[i][d]) * dt
            r = max(dv / bv if bv > 0 else math.inf, da / ba if ba > 0 else math.inf)
            if worst is None or r > worst[0]:
                worst = (r, d, dv, bv, da, ba)
    if worst is None:
        it = Item(**base, what="switch", value="n/a", note="no DOF rate-limited on both sides")
        it.ok = True
        return it
    _, d, dv, bv, da, ba = worst
    task = run.space[k] != "joint"
    name = TASK_DOFS[d] if task else f"q{d + 1}"
    unit = ("m" if d < 3 else "rad") if task else "rad"
    changed = [e for e in pose if run.sel[k - 1][e] != run.sel[k][e]]
    note = f"OTG-guided DOFs {' '.join(_dofname(run, k, e) for e in pose)}"
    if changed:
        note += " (" + ", ".join(f"{_dofname(run, k, e)} {run.sel[k - 1][e]}->{run.sel[k][e]}" for e in changed) + ")"
    return _pair(base, dv, bv, da, ba, f"{note}, worst {name}", f"{unit}/s", f"{unit}/s²")


def _guided(run: MpRun, k: int, d: int) -> bool:
    """DOF d in cycle k moves under the OTG's limits: the pose controller, or
    another controller whose output the firmware passes through the OTG (it
    reports that cycle's limits for the DOF)."""
    c = run.sel[k][d]
    if c == "P":
        return True
    return c in "VFD" and run.amax[k][d] > 0 and run.jmax[k][d] > 0 and _fin(run.amax[k][d], run.jmax[k][d])


def _mpname(run: MpRun, k: int) -> str:
    return run.mp_name[k] or {-2: "(success)", -3: "(error)"}.get(run.mp[k], f"({run.mp[k]})")


def _dofname(run, k, d):
    return TASK_DOFS[d] if run.space[k] != "joint" else f"q{d + 1}"


def _pair(base, dv, bv, da, ba, note, uv, ua) -> Item:
    it = Item(**base, what="switch", value=dv, limit=bv, unit=uv, note=note.strip())
    it.da, it.da_limit, it.da_unit = da, ba, ua
    it.ok = dv <= bv * TOL and da <= ba * TOL
    return it


def jerk_figures(run: MpRun):
    """The commanded jerk against its limit on the DOFs the OTG guides (see
    _guided; a pose-controlled DOF moving without a limit is a violation):
    (worst ratio, its row, its DOF) over the run."""
    worst = (0.0, -1, -1)
    for k in range(run.n):
        s = run.sel[k]
        for d in range(6):
            if s[d] != "P" and not _guided(run, k, d):
                continue
            j, lim = run.cj[k][d], run.jmax[k][d]
            if not math.isfinite(j) or (not lim > 0 and j == 0):
                continue  # before the net starts: no limit and no motion
            r = abs(j) / lim if lim > 0 else math.inf
            if r > worst[0]:
                worst = (r, k, d)
    return worst


def force_figures(run: MpRun) -> list[dict]:
    """Per force-controlled DOF: the settled samples of |F - sp|."""
    out = []
    for d in range(6):
        errs, unavailable, t_f = [], 0, 0.0
        k0 = None
        for k in range(run.n + 1):
            is_f = k < run.n and run.sel[k][d] == "F" and run.space[k] == "task"
            if is_f and k0 is None:
                k0 = k
            if not is_f:
                if k0 is not None:
                    t_f += run.t[k - 1] - run.t[k0] + run.dt
                k0 = None
                continue
            if run.t[k] - run.t[k0] < SETTLE_S - 1e-9:
                continue
            f, sp = run.F[k][d], run.sp[k][d]
            if not _fin(f, sp):
                unavailable += 1
                continue
            errs.append(abs(f - sp))
        if t_f == 0.0:
            continue
        tol = FORCE_MEAN_N if d < 3 else TORQUE_MEAN_NM
        sps = [run.sp[k][d] for k in range(run.n) if run.sel[k][d] == "F" and math.isfinite(run.sp[k][d])]
        out.append(dict(dof=d, n=len(errs), unavailable=unavailable, t_f=t_f, tol=tol,
                        mean=sum(errs) / len(errs) if errs else math.nan, max=max(errs) if errs else math.nan,
                        sp=(min(sps), max(sps)) if sps else (math.nan, math.nan),
                        unit="N" if d < 3 else "N m"))
    return out


def ef_mps(run: MpRun) -> tuple[list[tuple[int, int, str, bool]], bool]:
    """The task-space MP segments (first row, end row, name, moves with the
    EF) while the conveyor moves, and whether it moves at all. A task frame
    moves with the EF when the commanded tool, seen from the EF, travels the
    distance the MP commands in its frame (rotations keep lengths), better
    than seen from the base."""
    moving = any(math.isfinite(v) and abs(v) > 1e-6 for v in run.ef_v)
    segs = []
    k0 = 0
    for k in range(1, run.n + 1):
        if k < run.n and run.mp[k] == run.mp[k0] and run.space[k] == run.space[k0]:
            continue
        if run.mp[k0] >= 0 and run.space[k0] == "task" and moving:
            rows = [i for i in range(k0, k) if _fin(*run.ef[i], *run.x[i], *run.c[i][:3])]
            if len(rows) > 2:
                r0 = rows[0]
                ef_move = max(math.dist(run.ef[i], run.ef[r0]) for i in rows)
                if ef_move >= EF_MOVE_M:
                    dev_ef = dev_wf = 0.0
                    for i in rows:
                        lc = math.dist(run.c[i][:3], run.c[r0][:3])
                        rel = [run.x[i][c] - run.ef[i][c] - run.x[r0][c] + run.ef[r0][c] for c in range(3)]
                        dev_ef = max(dev_ef, abs(math.hypot(*rel) - lc))
                        dev_wf = max(dev_wf, abs(math.dist(run.x[i], run.x[r0]) - lc))
                    segs.append((k0, k, run.mp_name[k0], dev_ef < dev_wf))
        k0 = k
    return segs, moving


def track_figures(run: MpRun):
    """Tracking error over the EF MPs: (max mm, RMS mm, samples, names)."""
    segs, moving = ef_mps(run)
    errs, names = [], []
    for k0, k1, name, with_ef in segs:
        if not with_ef:
            continue
        names.append(name)
        for i in range(k0, k1):
            if _fin(*run.xa[i], *run.x[i], *run.ef[i]):
                rel_meas = [run.xa[i][c] - run.ef[i][c] for c in range(3)]
                rel_cmd = [run.x[i][c] - run.ef[i][c] for c in range(3)]
                errs.append(1e3 * math.dist(rel_meas, rel_cmd))
    if not errs:
        return None, moving, names
    return (max(errs), math.sqrt(sum(e * e for e in errs) / len(errs)), len(errs)), moving, names


def check(run: MpRun, expect: set[str]) -> tuple[list[str], list[Item]]:
    """Prints the run's figures; returns (violations, summary items)."""
    bad: list[str] = []
    items: list[Item] = []
    say = print
    say(f"\n== {run.name}{' (naive switching)' if run.naive else ''}: {run.profile} profile, cycle "
        f"{run.dt * 1e3:g} ms, {run.n} cycles ({run.n * run.dt:.2f} s), {len(run.switches)} switches")
    # switches
    say("switches (ratio 1.0 = one cycle of the limit):")
    kinds = set()
    for k in run.switches:
        it = switch_figures(run, k)
        items.append(it)
        kinds.add(it.kind)
        if isinstance(it.value, str):
            say(f"  t = {it.t:7.3f} s  {it.kind:10s} {it.frm} -> {it.to}: {it.value} ({it.note})")
            continue
        say(f"  t = {it.t:7.3f} s  {it.kind:10s} {it.frm} -> {it.to}: |dv| {it.value:.4g} {it.unit} "
            f"(bound {it.limit:.4g}, ratio {it.ratio:.3f})  |da| {it.da:.4g} {it.da_unit} (bound "
            f"{it.da_limit:.4g}, ratio {it.da / it.da_limit:.3f})  [{it.note}]")
        if not it.ok:
            bad.append(f"switch {it.kind} at t = {it.t:.3f} s ({it.frm} -> {it.to}): |dv| or |da| beyond one "
                       "cycle of the limits")
    for want in sorted(expect & set(KINDS)):
        if want not in kinds:
            bad.append(f"expected a switch of kind {want}: there is none")
    # jerk
    r, k, d = jerk_figures(run)
    if k >= 0:
        dof = TASK_DOFS[d] if run.space[k] != "joint" else f"q{d + 1}"
        say(f"OTG jerk: peak {100 * r:.1f} % of its limit ({dof}, t = {run.t[k]:.3f} s)")
        unit = "rad/s³" if run.space[k] == "joint" or d >= 3 else "m/s³"
        items.append(Item(run.name, "max jerk of the OTG (cj vs jmax)", abs(run.cj[k][d]), run.jmax[k][d], unit,
                          r <= TOL, run.t[k], note=f"{dof} at t = {run.t[k]:.3f} s"))
        if r > TOL:
            bad.append(f"commanded jerk {abs(run.cj[k][d]):.4g} on {dof} beyond its limit {run.jmax[k][d]:.4g} "
                       f"at t = {run.t[k]:.3f} s")
    else:
        say("OTG jerk: no pose-controlled DOF")
    jbad, worst, worst_j = runlog.joint_limits(run.q, run.t, run.dt)
    say(f"joint set-points within v/a/j limits: {'yes' if not jbad else 'NO'} (peak {100 * worst:.1f} % of a "
        f"limit, jerk {100 * worst_j:.1f} %)")
    items.append(Item(run.name, "joint set-points' v/a/j peak (fraction of the limit)", worst, 1.0, "", not jbad,
                      note=f"jerk {worst_j:.3f} of its limit" + (f"; {jbad[0]}" if jbad else "")
                      + (f" (+{len(jbad) - 1} more)" if len(jbad) > 1 else "")))
    bad += jbad
    # working counter, statistics, bus
    st = runlog.ctrl_stats(run.out)
    missing = runlog.tpdo_missing(run.out)
    say(f"working counter: TPDOs missing {missing if missing >= 0 else 'unknown (no statistics in ctrl.out)'}")
    if missing != 0:
        bad.append(f"TPDOs missing: {missing}" if missing > 0 else "ctrl.out has no statistics line")
    if st.get("OTG fallbacks", 0):
        bad.append(f"OTG fallbacks: {st['OTG fallbacks']} plans failed (each braked its cycle, planned anew the next)")
    bs = runlog.bus_stats(run.busstats)
    missed = {k: st[k] for k in ("TPDOs missing", "late", "send failures") if k in st}
    missed.update({f"bus {k}": v for k, v in bs.items() if k in ("lost", "dropped")})
    stats = ", ".join(f"{k} {v}" for k, v in st.items())
    say(f"cycle statistics: {stats or 'none in ctrl.out'}")
    items.append(Item(run.name, "cycle statistics", stats or "none"))
    items.append(Item(run.name, "missed frames", ", ".join(f"{k} {v}" for k, v in missed.items()) or "unknown",
                      ok=missing == 0))
    load = runlog.bus_load(run.out)
    say(f"bus load: {f'{load:g} %' if load is not None else 'not measured'}")
    items.append(Item(run.name, "bus load", load if load is not None else "not measured", "", "%"))
    # force
    ff = force_figures(run)
    for f in ff:
        dof = TASK_DOFS[f["dof"]]
        if f["n"] == 0:
            say(f"force {dof}: force-controlled {f['t_f']:.3f} s, never {SETTLE_S:g} s in a row: no settled sample")
            items.append(Item(run.name, f"force {dof} mean |F - sp|", "no settled sample", f["tol"], f["unit"], None))
        else:
            ok = f["mean"] <= f["tol"] and f["unavailable"] == 0
            say(f"force {dof}: {f['n']} settled cycles ({f['t_f']:.3f} s force-controlled), set-point "
                f"{f['sp'][0]:g}..{f['sp'][1]:g} {f['unit']}: mean |F - sp| {f['mean']:.3f} {f['unit']} "
                f"(tolerance {f['tol']:g}), max {f['max']:.3f}"
                + (f", F unavailable in {f['unavailable']} cycles" if f["unavailable"] else ""))
            items.append(Item(run.name, f"force {dof} mean |F - sp|", f["mean"], f["tol"], f["unit"], ok,
                              note=f"max {f['max']:.3f} {f['unit']}, {f['n']} cycles"))
            if not ok:
                bad.append(f"force {dof} not held: mean |F - sp| {f['mean']:.3f} {f['unit']} (tolerance "
                           f"{f['tol']:g})" + (f", F unavailable in {f['unavailable']} cycles"
                                               if f["unavailable"] else ""))
    if not ff:
        say("force: no DOF force-controlled")
    if "force" in expect and not any(f["n"] * run.dt >= SETTLE_S - 1e-9 for f in ff):
        bad.append(f"expected the force held in contact: no DOF held {SETTLE_S:g} s after settling")
    # tracking
    tf, moving, names = track_figures(run)
    if tf:
        mx, rms, n = tf
        ok = mx <= TRACK_MAX_MM and rms <= TRACK_RMS_MM
        say(f"conveyor tracking ({', '.join(names)}, {n} cycles): measured vs commanded tool position relative "
            f"to the EF: max {mx:.3f} mm (bound {TRACK_MAX_MM:g}), RMS {rms:.3f} mm (bound {TRACK_RMS_MM:g})")
        items.append(Item(run.name, "tracking error max", mx, TRACK_MAX_MM, "mm", mx <= TRACK_MAX_MM,
                          note=", ".join(names)))
        items.append(Item(run.name, "tracking error RMS", rms, TRACK_RMS_MM, "mm", rms <= TRACK_RMS_MM))
        if not ok:
            bad.append(f"conveyor not tracked: max {mx:.3f} mm, RMS {rms:.3f} mm")
    else:
        say("conveyor tracking: " + ("the EF moves but no MP's frame moves with it" if moving
                                      else "no moving external frame"))
    if "track" in expect and not tf:
        bad.append("expected the conveyor tracked: no MP moves with the external frame")
    # the end
    end = run.mp[-1]
    how = {-2: "success", -3: "error"}.get(end, f"not ended (MP {end} active at the last cycle)")
    say(f"net ended: {how}")
    items.append(Item(run.name, "net ended", how, "success", ok=end == -2))
    if end != -2:
        bad.append(f"the net ended in {how}" if end == -3 else f"the net {how}")
    for b in bad:
        say(("  naive: violated (expected): " if run.naive else "  FAILED: ") + b)
    return bad, items


# ---------- summary ----------

def _fmt(x, digits=4):
    if isinstance(x, float):
        return f"{x:.{digits}g}" if math.isfinite(x) else "nan"
    return "" if x is None else str(x)


def _result(it: Item, naive: bool) -> str:
    if it.ok is None:
        return ""
    if it.ok:
        return "pass"
    return "naive: violated (expected)" if naive else "FAIL"


def write_summary(out: Path, runs: list[MpRun], items_by_run: dict[str, list[Item]]) -> list[Path]:
    md = ["# MP demo summary", ""]
    sw_head = ["run", "t (s)", "kind", "MP from -> to", "max \\|Δv\\|", "bound a·Tc", "ratio", "max \\|Δa\\|",
               "bound j·Tc", "ratio", "result", "measured on"]
    md += ["## Switches", "", "| " + " | ".join(sw_head) + " |", "|" + "---|" * len(sw_head)]
    csv_rows = [["run", "naive", "what", "t_s", "kind", "from", "to", "value", "limit", "ratio", "unit", "value2",
                 "limit2", "ratio2", "unit2", "result", "note"]]
    text = ["", "switches:"]
    for run in runs:
        for it in items_by_run[run.name]:
            if it.what != "switch":
                continue
            res = _result(it, run.naive)
            if isinstance(it.value, str):
                cells = [run.name, f"{it.t:.3f}", it.kind, f"{it.frm} -> {it.to}", it.value, "", "", "", "", "",
                         res, it.note]
                csv_rows.append([run.name, int(run.naive), "switch", f"{it.t:.6f}", it.kind, it.frm, it.to,
                                 it.value, "", "", "", "", "", "", "", res, it.note])
            else:
                rd = it.da / it.da_limit if it.da_limit else math.nan
                cells = [run.name, f"{it.t:.3f}", it.kind, f"{it.frm} -> {it.to}", f"{it.value:.4g} {it.unit}",
                         f"{it.limit:.4g}", f"{it.ratio:.3f}", f"{it.da:.4g} {it.da_unit}", f"{it.da_limit:.4g}",
                         f"{rd:.3f}", res, it.note]
                csv_rows.append([run.name, int(run.naive), "switch", f"{it.t:.6f}", it.kind, it.frm, it.to,
                                 f"{it.value:.6g}", f"{it.limit:.6g}", f"{it.ratio:.4f}", it.unit, f"{it.da:.6g}",
                                 f"{it.da_limit:.6g}", f"{rd:.4f}", it.da_unit, res, it.note])
            md.append("| " + " | ".join(cells) + " |")
            text.append("  " + "  ".join(c for c in cells[:11] if c != ""))
    head = ["run", "figure", "value", "bound", "ratio", "result", "note"]
    md += ["", "## Runs", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    text += ["", "runs:"]
    for run in runs:
        for it in items_by_run[run.name]:
            if it.what == "switch":
                continue
            res = _result(it, run.naive)
            r = it.ratio
            val = f"{_fmt(it.value)} {it.unit}".strip()
            cells = [run.name, it.what, val, _fmt(it.limit), "" if r is None else f"{r:.3f}", res, it.note]
            md.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
            text.append(f"  {run.name:16s} {it.what:38s} {val:24s} " + (f"bound {_fmt(it.limit)}  " if it.limit != ""
                                                                          else "") + (f"{res}" if res else ""))
            csv_rows.append([run.name, int(run.naive), it.what, "" if it.t is None else f"{it.t:.6f}", it.kind, "",
                             "", _fmt(it.value, 6), _fmt(it.limit, 6), "" if r is None else f"{r:.4f}", it.unit,
                             "", "", "", "", res, it.note])
    md += ["", f"Tolerances: switch continuity ×{TOL} of one cycle of the limits (rounding); force mean "
           f"|F − sp| ≤ {FORCE_MEAN_N:g} N / {TORQUE_MEAN_NM:g} N m after {SETTLE_S:g} s in force control; "
           f"tracking ≤ {TRACK_MAX_MM:g} mm max, ≤ {TRACK_RMS_MM:g} mm RMS.", ""]
    p_md, p_csv = out / "summary.md", out / "summary.csv"
    p_md.write_text("\n".join(md) + "\n")
    with open(p_csv, "w", newline="") as f:
        csv.writer(f).writerows(csv_rows)
    print("\n".join(text))
    return [p_md, p_csv] + write_events(out, runs, items_by_run)


def write_events(out: Path, runs: list[MpRun], items_by_run: dict[str, list[Item]]) -> list[Path]:
    """NAME-events.csv per run (t, label, kind: primo plot --events): every
    switch, at its trace time, labelled with the MPs it went between."""
    files = []
    for run in runs:
        rows = [["t", "label", "kind"]]
        rows += [[f"{it.t:.6f}", f"{it.frm} -> {it.to}" if it.frm != it.to else it.to, it.kind]
                 for it in items_by_run[run.name] if it.what == "switch"]
        p = out / f"{run.name}-events.csv"
        with open(p, "w", newline="") as f:
            csv.writer(f).writerows(rows)
        files.append(p)
    return files


# ---------- plots ----------

def _moved(cols: list[list[float]], rows: list[int], eps: float = 1e-6) -> list[int]:
    out = []
    for d in range(6):
        vs = [cols[k][d] for k in rows if math.isfinite(cols[k][d])]
        if vs and max(vs) - min(vs) > eps:
            out.append(d)
    return out


def _cdiff(p: list[float], dt: float, cuts: set[int], h: int = 2) -> list[float]:
    """Central differences over 2h cycles: the measured state's derivatives
    without the encoder's quantization blown up by 1/dt per order; none
    across a cut (a row where the coordinates change: a new frame)."""
    n = len(p)
    out = [math.nan] * n
    for k in range(h, n - h):
        if not any(i in cuts for i in range(k - h + 1, k + h + 1)):
            out[k] = (p[k + h] - p[k - h]) / (2 * h * dt)
    return out


def _ylim(ax, series, margin=0.15):
    vs = [v for s in series for v in s if math.isfinite(v)]
    if not vs:
        return
    lo, hi = min(vs), max(vs)
    pad = (hi - lo) * margin or max(abs(hi), 1e-9) * margin
    ax.set_ylim(lo - pad, hi + pad)


def _switch_marks(run: MpRun, axes):
    ks = run.switches
    runlog.mark_switches(axes, [run.t[k] for k in ks], labels=[run.switch[k] for k in ks])


def _title(run: MpRun) -> str:
    return (f"{run.name}{' — naive switching' if run.naive else ''}: primo-ctrl, {run.profile} profile, "
            f"{run.dt * 1e3:g} ms cycle")


def plot_task(plt, run: MpRun, out: Path) -> Path | None:
    """The paper's Figs. 5, 7 and 8 (left): per group of DOFs that moved
    (translations, rotations) the commanded (solid) and measured (light)
    position, velocity, acceleration and jerk in the task frame, the
    controllers other than the OTG shaded, the switches marked."""
    rows = [k for k in range(run.n) if run.space[k] == "task"]
    moved = set(_moved(run.c, rows)) | {d for k in rows for d in range(6) if run.sel[k][d] in "VFD"}
    groups = [g for g in ((0, 1, 2), (3, 4, 5)) if moved & set(g)]
    if not groups:
        return None
    t = run.t
    nan = math.nan
    task = [run.space[k] == "task" for k in range(run.n)]
    cuts = {k for k in run.switches if run.switch[k] in ("new_frame", "to_task", "to_joint")}
    fig, axes = plt.subplots(4, len(groups), figsize=(max(12.0, 7.5 * len(groups) + 1), 11), sharex=True,
                             squeeze=False)
    for col, g in enumerate(groups):
        unit = "m" if g[0] == 0 else "rad"
        labels = [f"position ({unit})", f"velocity ({unit}/s)", f"acceleration ({unit}/s²)", f"jerk ({unit}/s³)"]
        colsax = [axes[r][col] for r in range(4)]
        drawn: list[list[list[float]]] = [[], [], [], []]
        for d in g:
            if d not in moved:
                continue
            color = f"C{d % 3}"
            c = [run.c[k][d] if task[k] else nan for k in range(run.n)]
            m = [run.m[k][d] if task[k] else nan for k in range(run.n)]
            mv = _cdiff(m, run.dt, cuts)
            ma = _cdiff(mv, run.dt, cuts)
            mj = _cdiff(ma, run.dt, cuts)
            cmd = [c, [run.cv[k][d] if task[k] else nan for k in range(run.n)],
                   [run.ca[k][d] if task[k] else nan for k in range(run.n)],
                   [run.cj[k][d] if task[k] else nan for k in range(run.n)]]
            meas = [(t, m), (t, mv), (t, ma), (t, mj)]
            for r in range(4):
                ax = colsax[r]
                ax.plot(meas[r][0], meas[r][1], color=color, linewidth=0.7, alpha=0.35 if r < 3 else 0.2)
                ax.plot(t, cmd[r], color=color, linewidth=1.2, label=TASK_DOFS[d] if r == 0 else None)
                drawn[r].append(cmd[r])
            # the controllers other than the OTG: a band per DOF, in its row
            for a, b, f in runlog.spans(t, [run.sel[k][d] if task[k] else "-" for k in range(run.n)]):
                if f in CTRL_COLORS:
                    for ax in colsax:
                        ax.axvspan(a, b, color=CTRL_COLORS[f], alpha=0.12, linewidth=0)
                    colsax[0].annotate(f"{TASK_DOFS[d]}: {CTRL_NAMES[f]}", xy=((a + b) / 2, 0.02),
                                       xycoords=("data", "axes fraction"), ha="center", fontsize="x-small",
                                       color=CTRL_COLORS[f])
        for r, ax in enumerate(colsax):
            _ylim(ax, drawn[r])
            ax.grid(True, alpha=0.3)
            ax.set_ylabel(labels[r])
        runlog.shade(colsax, t, [not x for x in task], {True: "tab:gray"}, 0.12)
        _switch_marks(run, colsax)
        colsax[0].legend(fontsize="small", loc="upper right", ncol=3)
        colsax[0].set_title("translation" if g[0] == 0 else "rotation (rotation vector from the MP's start)",
                            fontsize="medium", pad=30)
        colsax[-1].set_xlabel("time (s)")
    fig.suptitle(_title(run) + "\ncommanded (solid) and measured (light; central differences over 4 cycles) "
                 "state in the task frame\nshaded: force (red), distance (purple), velocity (green) control, "
                 "joint space (gray); dashed: switches", fontsize="medium")
    fig.subplots_adjust(left=0.08, right=0.98, top=0.84, bottom=0.05, hspace=0.12, wspace=0.18)
    p = out / f"{run.name}-task.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def plot_joint(plt, run: MpRun, out: Path) -> Path | None:
    rows = list(range(run.n))
    joints = _moved(run.q, rows)
    if not joints:
        return None
    t = run.t
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    for j in joints:
        p = [q[j] for q in run.q]
        v, a, jk = runlog.diffs(p, run.dt)
        line, = axes[0].plot(t, p, label=f"q{j + 1}")
        col = line.get_color()
        axes[0].plot(t[2:], [qa[j] for qa in run.qa[2:]], color=col, linewidth=0.7, alpha=0.35)
        mv = runlog.diffs([qa[j] for qa in run.qa], run.dt)[0]
        axes[1].plot(t[1:], mv, color=col, linewidth=0.7, alpha=0.35)
        axes[1].plot(t[1:], v, color=col)
        axes[2].plot(t[2:], a, color=col)
        axes[3].plot(t[3:], jk, color=col, linewidth=0.8)
    for ax, lab in zip(axes, ["position (rad)\ncommanded, measured (light)", "velocity (rad/s)",
                              "acceleration (rad/s²)", "jerk (rad/s³)"]):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    runlog.shade(axes, t, [s == "joint" for s in run.space], {True: "tab:blue"}, 0.08)
    _switch_marks(run, list(axes))
    axes[0].legend(ncol=6, fontsize="small", loc="lower right")
    axes[3].set_xlabel("time (s) — joint set-points sent to the drives (finite differences); shaded: "
                       "joint-space MPs; dashed: switches")
    fig.suptitle(_title(run))
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.06, hspace=0.1)
    p = out / f"{run.name}-joint.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def plot_force(plt, run: MpRun, out: Path) -> Path | None:
    dofs = [d for d in range(6) if any(run.sel[k][d] == "F" and run.space[k] == "task" for k in range(run.n))]
    if not dofs:
        return None
    t = run.t
    fig, axes = plt.subplots(len(dofs), 1, figsize=(11, 3 + 2.5 * len(dofs)), sharex=True, squeeze=False)
    for i, d in enumerate(dofs):
        ax = axes[i][0]
        isf = [run.sel[k][d] == "F" and run.space[k] == "task" for k in range(run.n)]
        ax.plot(t, [run.F[k][d] for k in range(run.n)], color="tab:red", linewidth=0.9,
                label=f"F{TASK_DOFS[d]} measured (tool on the environment)")
        ax.plot(t, [run.sp[k][d] if isf[k] else math.nan for k in range(run.n)], color="k", linestyle="--",
                label="set-point")
        runlog.shade([ax], t, isf, {True: "tab:red"}, 0.1)
        for a, b, f in runlog.spans(t, isf):
            if f and b - a > SETTLE_S:
                ax.axvline(a + SETTLE_S, color="tab:red", linestyle=":", linewidth=0.8)
        ax.set_ylabel(f"{TASK_DOFS[d]}: {'N' if d < 3 else 'N m'}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper right")
        _switch_marks(run, [ax])
    axes[-1][0].set_xlabel(f"time (s) — shaded: force control; dotted: {SETTLE_S:g} s settling, the check "
                           "starts there")
    fig.suptitle(_title(run) + ": force held in contact", fontsize="medium")
    fig.tight_layout()
    p = out / f"{run.name}-force.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def plot_path(plt, run: MpRun, out: Path) -> Path:
    """The paper's Fig. 6: the tool's XY path (and XZ beside it), one line
    style per MP, from the cycle the net starts (before it the arm boots)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.5))
    k_start = next((k for k in range(run.n) if run.mp[k] >= 0), 0)
    idx = list(range(k_start, run.n))
    segs = runlog.spans(idx, [run.mp[k] for k in idx])
    styles = ["-", "--", "-.", ":"]
    colors = [c for c in (f"C{i}" for i in range(10)) if c != "C7"]  # C7 (gray) is the EF's
    still = max((abs(v) for v in run.ef_v[k_start:] if math.isfinite(v)), default=0.0) == 0
    for ax, (h, v) in zip(axes, ((0, 1), (0, 2))):
        for i, (k0, k1, mp) in enumerate(segs):
            rows = range(int(k0), int(k1) + 1)
            name = run.mp_name[int(k0)] or {-2: "success", -3: "error"}.get(mp, "—")
            ax.plot([1e3 * run.x[k][h] for k in rows], [1e3 * run.x[k][v] for k in rows], linewidth=1.6,
                    linestyle=styles[i % len(styles)], color=colors[i % len(colors)], label=f"commanded: {name}")
        ax.plot([1e3 * run.xa[k][h] for k in idx], [1e3 * run.xa[k][v] for k in idx], color="k", linewidth=0.6,
                alpha=0.6, label="measured")
        if any(math.isfinite(run.ef[k][0]) for k in idx):
            ax.plot([1e3 * run.ef[k][h] for k in idx], [1e3 * run.ef[k][v] for k in idx], color="tab:gray",
                    linewidth=2, alpha=0.5, marker="o" if still else None, markersize=4,
                    label="external frame" + (" (at rest)" if still else " (conveyor)"))
        for k in run.switches:
            ax.plot(1e3 * run.x[k][h], 1e3 * run.x[k][v], "ko", markersize=3)
            ax.annotate(run.switch[k], (1e3 * run.x[k][h], 1e3 * run.x[k][v]), fontsize="x-small",
                        xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("x (mm, base frame)")
        ax.set_ylabel("y (mm, base frame)" if v == 1 else "z (mm, base frame)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="x-small")
    axes[0].set_title("XY: from above (dots: switches)", fontsize="medium")
    axes[1].set_title("XZ: from the side", fontsize="medium")
    fig.suptitle(_title(run) + ": the tool's path", fontsize="medium")
    fig.subplots_adjust(left=0.07, right=0.98, top=0.88, bottom=0.09, wspace=0.2)
    p = out / f"{run.name}-path.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def plot_switches(plt, run: MpRun, naive: MpRun | None, out: Path, window_s: float = 0.05) -> Path | None:
    """Each switch up close (at most 8): the joint set-points sent to the
    drives (finite differences: what the drives see, in any frame) around
    it; with a naive run of the same net, its switches (paired in order)
    dashed over them."""
    ks = run.switches[:8]
    if not ks:
        return None
    # the naive run's switch of the same kind between the same MPs, in order
    pair: dict[int, int] = {}
    if naive:
        used: set[int] = set()
        for ka in ks:
            key = (run.switch[ka], _mpname(run, ka - 1), _mpname(run, ka))
            kb = next((k for k in naive.switches if k not in used
                       and (naive.switch[k], _mpname(naive, k - 1), _mpname(naive, k)) == key), None)
            if kb is not None:
                used.add(kb)
                pair[ka] = kb
    fig, axes = plt.subplots(3, len(ks), figsize=(3.1 * len(ks) + 1.2, 8.5), squeeze=False)
    for c, ka in enumerate(ks):
        cases = [(run, ka, "-")] + ([(naive, pair[ka], "--")] if ka in pair else [])
        normal_y: list[list[float]] = [[], [], []]
        naive_peak = [0.0, 0.0, 0.0]
        for r, k, ls in cases:
            w = max(4, int(round(window_s / r.dt)))
            lo, hi = max(0, k - w), min(r.n, k + w)
            for j in _moved(r.q, list(range(lo, hi))):
                v, a, jk = runlog.diffs([r.q[i][j] for i in range(lo, hi)], r.dt)
                tt = [1e3 * (r.t[i] - r.t[k]) for i in range(lo, hi)]
                kw = dict(color=f"C{j}", linestyle=ls, linewidth=1.3 if ls == "-" else 1.0)
                axes[0][c].plot(tt[1:], v, label=f"q{j + 1}" if ls == "-" else None, **kw)
                axes[1][c].plot(tt[2:], a, **kw)
                axes[2][c].plot(tt[3:], jk, **kw)
                for row, ys in enumerate((v, a, jk)):
                    if ls == "-":
                        normal_y[row].append(ys)
                    else:
                        naive_peak[row] = max([naive_peak[row]] + [abs(y) for y in ys if math.isfinite(y)])
        for row in range(3):
            # the scale of primo's switching; the naive one's peaks are written out
            _ylim(axes[row][c], normal_y[row], margin=0.6)
            if ka in pair:
                axes[row][c].text(0.02, 0.96, f"naive peak {naive_peak[row]:.3g}", transform=axes[row][c].transAxes,
                                  fontsize="x-small", va="top")
        title = f"{run.switch[ka]} at {run.t[ka]:.3f} s\n{_mpname(run, ka - 1)} -> {_mpname(run, ka)}"
        if ka in pair:
            title += f"\n(naive: at {naive.t[pair[ka]]:.3f} s)"
        elif naive:
            title += "\n(no such switch in the naive run)"
        axes[0][c].set_title(title, fontsize="small")
        for r in range(3):
            axes[r][c].axvline(0, color="k", linewidth=0.7, linestyle="--")
            axes[r][c].grid(True, alpha=0.3)
            axes[r][c].tick_params(labelsize="x-small")
        axes[2][c].set_xlabel("ms from the switch", fontsize="small")
    axes[0][0].set_ylabel("joint velocity (rad/s)")
    axes[1][0].set_ylabel("joint acceleration (rad/s²)")
    axes[2][0].set_ylabel("joint jerk (rad/s³)")
    axes[0][0].legend(fontsize="x-small")
    what = ("primo's switching (solid) against the naive one (dashed: each new controller restarts from the "
            "measured state with zero acceleration)" if naive else "the joint set-points at each switch")
    fig.suptitle(f"{run.name}: {what}", fontsize="medium")
    fig.subplots_adjust(left=0.07, right=0.99, top=0.82 if naive else 0.86, bottom=0.07, hspace=0.25, wspace=0.3)
    p = out / f"{run.name}-switches.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def plots(run: MpRun, out: Path) -> list[Path]:
    plt = runlog.pyplot()
    if plt is None:
        return []
    files = [plot_task(plt, run, out), plot_joint(plt, run, out), plot_force(plt, run, out),
             plot_path(plt, run, out)]
    # a naive run beside the normal one (DIR/naive/NAME), or the normal one beside a naive run
    partner = (run.path.parent.parent / run.name) if run.naive else (run.path.parent / "naive" / run.name)
    other = None
    if (partner / "trace.csv").exists():
        try:
            other = MpRun(partner, naive=not run.naive)
        except (OSError, ValueError) as e:
            print(f"mpdemo: no comparison with {partner}: {e}")
    if other is None:
        files.append(plot_switches(plt, run, None, out))
    else:
        normal, naive = (other, run) if run.naive else (run, other)
        files.append(plot_switches(plt, normal, naive, out))
    return [f for f in files if f]


def parse_expect(specs: list[str]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    ok = set(KINDS) | {"force", "track"}
    for s in specs:
        name, sep, what = s.partition("=")
        if not sep or not name or not what:
            raise ValueError(f"--expect {s}: expected NAME=WHAT[,WHAT...]")
        ws = {w.strip() for w in what.split(",") if w.strip()}
        unknown = ws - ok
        if unknown:
            raise ValueError(f"--expect {s}: unknown {', '.join(sorted(unknown))} (expected one of "
                             f"{', '.join(sorted(ok))})")
        out.setdefault(name, set()).update(ws)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m primo_tools.mpdemo", description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for summary.md, summary.csv and the plots")
    ap.add_argument("--naive", action="store_true", help="the runs used --switching naive: violations expected")
    ap.add_argument("--expect", action="append", default=[], metavar="NAME=WHAT,...",
                    help="what the run in the folder NAME must show: switch kinds, force, track")
    ap.add_argument("--no-plots", action="store_true", help="checks and summary only")
    ap.add_argument("runs", nargs="+", metavar="RUN_DIR", help="tools/cell.sh --mp output folders")
    args = ap.parse_args(argv)
    try:
        expect = parse_expect(args.expect)
        runs = [MpRun(Path(r), naive=args.naive) for r in args.runs]
    except (OSError, ValueError) as e:
        print(f"mpdemo: {e}", file=sys.stderr)
        return 2
    names = [r.name for r in runs]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        print(f"mpdemo: two runs named {', '.join(sorted(dup))}: the plots would overwrite each other",
              file=sys.stderr)
        return 2
    unknown = set(expect) - set(names)
    if unknown:
        print(f"mpdemo: --expect names no run given: {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        print(f"mpdemo: cannot create {out}: {e.strerror}", file=sys.stderr)
        return 2
    failed = n_naive = 0
    items: dict[str, list[Item]] = {}
    files: list[Path] = []
    try:
        for r in runs:
            bad, items[r.name] = check(r, expect.get(r.name, set()))
            if bad and not r.naive:
                failed += 1
            n_naive += len(bad) if r.naive else 0
            if not args.no_plots:
                files += plots(r, out)
        files = write_summary(out, runs, items) + files
    except OSError as e:
        print(f"mpdemo: cannot write into {out}: {e.strerror or e}", file=sys.stderr)
        return 2
    print()
    for f in files:
        print(f"mpdemo: wrote {f}")
    if args.naive:
        print(f"mpdemo: naive switching: {n_naive} violation(s), expected; they do not fail the exit status")
    else:
        print("mpdemo: every check holds" if not failed else f"mpdemo: {failed} run(s) FAILED their checks")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(runlog.run_main(main, "mpdemo"))
