"""``make demo``'s checks and plots: what the controller firmware did to the cell.

    python -m primo_tools.demo --moves tools/moves/demo.moves RUN_DIR [RUN_DIR ...]

Each RUN_DIR is the output of one ``tools/cell.sh`` run (bus + plant +
``primo-ctrl``): ``trace.csv`` (the commanded and measured joint state of every
cycle), ``ctrl.out`` (what primo-ctrl printed), ``ctrl.log`` and ``bus.log``
(candump -L). For each run this checks what a motion engineer would:

- the commanded joint set-points (what went on the bus) stay within the
  joint velocity, acceleration and jerk limits, by finite differences, over
  the whole run and in particular across every switch;
- at every switch mid-motion |dv| <= amax * Tc and |da| <= jmax * Tc on every
  joint (the OTG continues from the commanded state of motion);
- every drive answered every SYNC (the working counter: no TPDO missing);
- the drives follow: the measured position against the set-point two
  cycles earlier (CSP: a set-point latched at the next SYNC is reached one
  SYNC later) while moving, and at rest at the end;
- each Cartesian move that is not re-targeted reaches its pose, and a
  Cartesian move from rest is a straight line;

and draws ``demo-PROFILE.png`` (joint position, velocity, acceleration and jerk
with the switch instants) and ``path-PROFILE.png`` (the tool's path seen from
above and from the side). Exit status 0 when every check holds.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import runlog
from .runlog import TOL


class Run:
    def __init__(self, path: Path):
        self.path = path
        self.name = path.name
        tr = runlog.Trace(path / "trace.csv", text=("state", "cart", "switched"))
        if len(tr) < 10:
            raise ValueError(f"{path}/trace.csv: only {len(tr)} cycles")
        self.t = tr.col("t_s")
        self.dt = self.t[1] - self.t[0]
        self.q = tr.cols("q")
        self.qa = tr.cols("qa")
        self.x = [list(v) for v in zip(tr.col("x"), tr.col("y"), tr.col("z"))]
        self.move = [int(m) for m in tr.col("move")]
        self.cart = [c == "1" for c in tr.text("cart")]
        self.state = tr.text("state")
        self.switch = [k for k, s in enumerate(tr.text("switched")) if s == "1"]
        self.out = (path / "ctrl.out").read_text() if (path / "ctrl.out").exists() else ""
        self.profile = runlog.profile_of(self.out)

    def diffs(self, j: int):
        return runlog.diffs([q[j] for q in self.q], self.dt)


def parse_moves(path: Path):
    moves = []
    for line in path.read_text().splitlines():
        w = line.split("#")[0].split()
        if not w:
            continue
        opts = dict(o.split("=", 1) for o in w[7:])
        moves.append({"kind": w[0], "v": [float(x) for x in w[1:7]], "after": "after" in opts})
    return moves


def check(run: Run, moves) -> list[str]:
    bad: list[str] = []
    say = print
    n = len(run.q)
    say(f"\n== {run.name}: {run.profile} profile, cycle {run.dt * 1e3:g} ms, {n} cycles "
        f"({n * run.dt:.2f} s), {len(run.switch)} move starts")
    # limits over the whole run
    bad, worst, _ = runlog.joint_limits(run.q, run.t, run.dt)
    say(f"joint set-points within v/a/j limits: {'yes' if not bad else 'NO'} "
        f"(peak {100 * worst:.1f} % of a limit)")
    # the switches mid-motion
    sw_lines = []
    for k in run.switch:
        m = run.move[k]
        if m <= 0 or m >= len(moves) or not moves[m]["after"] or k < 3 or k + 2 >= n:
            continue
        dv, da, _, _ = runlog.joint_switch(run.q, run.dt, k)
        kind = {(False, False): "joint -> joint", (True, True): "task -> task",
                (True, False): "task -> joint", (False, True): "joint -> task"}[(run.cart[k - 1], run.cart[k + 1])]
        sw_lines.append(f"  t = {run.t[k]:7.3f} s  move {m + 1} ({kind:14s}) |dv|/(amax Tc) = {dv:.3f}  "
                        f"|da|/(jmax Tc) = {da:.3f}")
        if dv > TOL or da > TOL:
            bad.append(f"switch at t = {run.t[k]:.3f} s: |dv| or |da| beyond one cycle of the limits")
    say("switches mid-motion (continuity, 1.0 = one cycle of the limit):")
    for line in sw_lines:
        say(line)
    # the working counter
    missing = runlog.tpdo_missing(run.out)
    say(f"working counter: TPDOs missing {missing}")
    if missing != 0:
        bad.append(f"TPDOs missing: {missing}")
    # tracking at the pipeline's lag of two cycles
    lag = 2
    moving = [k for k in range(lag + 10, n) if run.state[k] == "run"]
    track = max((abs(run.q[k - lag][j] - run.qa[k][j]) for k in moving for j in range(6)), default=0.0)
    rest = max(abs(run.q[-1][j] - run.qa[-1][j]) for j in range(6))
    say(f"tracking: measured vs the set-point {lag} cycles earlier: max {1e3 * track:.2f} mrad while moving; "
        f"{1e3 * rest:.3f} mrad at rest at the end")
    if track > 3e-3 or rest > 0.5e-3:
        bad.append(f"tracking {1e3 * track:.2f} mrad / at rest {1e3 * rest:.3f} mrad")
    # Cartesian moves
    for i, mv in enumerate(moves):
        if mv["kind"] != "cart":
            continue
        ks = [k for k in range(n) if run.move[k] == i]
        if not ks:
            bad.append(f"Cartesian move {i + 1} never ran")
            continue
        interrupted = i + 1 < len(moves) and moves[i + 1]["after"]
        if not interrupted:
            end = run.x[ks[-1]]
            err = math.dist(end, [c * 1e-3 for c in mv["v"][:3]])
            say(f"Cartesian move {i + 1}: reached {', '.join(f'{1e3 * c:.2f}' for c in end)} mm, "
                f"{1e6 * err:.1f} um from its target")
            if err > 1e-4:
                bad.append(f"Cartesian move {i + 1} ends {1e3 * err:.3f} mm from its target")
        if not mv["after"]:
            a, b = run.x[ks[0]], run.x[ks[-1]]
            dev = max(dist_to_line(run.x[k], a, b) for k in ks)
            say(f"Cartesian move {i + 1} from rest: largest distance from the straight line {1e6 * dev:.1f} um")
            if dev > 1e-4:
                bad.append(f"Cartesian move {i + 1} leaves its straight line by {1e3 * dev:.3f} mm")
    load = runlog.bus_load(run.out)
    say(f"bus load: {f'{load:g} %' if load is not None else 'not measured'}")
    for b in bad:
        say("  FAILED: " + b)
    return bad


def dist_to_line(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    L = math.sqrt(sum(c * c for c in ab))
    if L < 1e-12:
        return math.dist(p, a)
    t = sum(ab[i] * ap[i] for i in range(3)) / (L * L)
    t = min(1.0, max(0.0, t))
    return math.dist(p, [a[i] + t * ab[i] for i in range(3)])


def plot(run: Run, out: Path) -> list[Path]:
    plt = runlog.pyplot()
    if plt is None:
        return []
    t = run.t
    fig, axes = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
    for j in range(6):
        v, a, jk = run.diffs(j)
        line, = axes[0].plot(t, [q[j] for q in run.q], label=f"q{j + 1}")
        axes[0].plot(t[2:], [qa[j] for qa in run.qa[2:]], color=line.get_color(), linestyle=":", linewidth=1)
        axes[1].plot(t[1:], v, color=line.get_color())
        axes[2].plot(t[2:], a, color=line.get_color())
        axes[3].plot(t[3:], jk, color=line.get_color(), linewidth=0.8)
    runlog.mark_switches(axes, [t[k] for k in run.switch],
                         linestyles=["--" if run.move[k] > 0 else ":" for k in run.switch])
    labels = ["position (rad)\ncommanded, measured (dotted)", "velocity (rad/s)", "acceleration (rad/s²)", "jerk (rad/s³)"]
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    runlog.shade(axes, t, run.cart, {True: "tab:blue"}, alpha=0.06)
    axes[0].legend(ncol=6, fontsize="small", loc="upper right")
    axes[3].set_xlabel("time (s) — dashed: a move starts (shaded: task space, the OTG on x y z + rotation)")
    fig.suptitle(f"primo-ctrl, {run.profile} profile, {run.dt * 1e3:g} ms cycle: joint set-points sent to the six "
                 "CiA 402 drives")
    fig.tight_layout()
    p1 = out / f"demo-{run.profile}.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5))
    xs, ys, zs = ([1e3 * x[i] for x in run.x] for i in range(3))
    for ax, (h, v, hl, vl) in ((ax1, (xs, ys, "x (mm)", "y (mm)")), (ax2, (xs, zs, "x (mm)", "z (mm)"))):
        start = 0
        for k in range(1, len(xs) + 1):
            if k == len(xs) or run.cart[k] != run.cart[start]:
                ax.plot(h[start:k], v[start:k], color="tab:blue" if run.cart[start] else "tab:gray",
                        linestyle="-" if run.cart[start] else "--", linewidth=1.5 if run.cart[start] else 1)
                start = k
        for k in run.switch:
            ax.plot(h[k], v[k], "ko", markersize=3)
        ax.set_xlabel(hl)
        ax.set_ylabel(vl)
        ax.grid(True, alpha=0.3)
        ax.set_aspect("equal", adjustable="datalim")
    ax1.set_title("tool path from above (solid: Cartesian moves, dashed: joint moves; dots: move starts)",
                  fontsize="small")
    ax2.set_title("from the side", fontsize="small")
    fig.tight_layout()
    p2 = out / f"path-{run.profile}.png"
    fig.savefig(p2, dpi=100)
    plt.close(fig)
    return [p1, p2]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m primo_tools.demo", description=__doc__.splitlines()[0])
    ap.add_argument("--moves", required=True, help="the moves file the runs executed")
    ap.add_argument("--out", help="folder for the plots (default: the first run's parent)")
    ap.add_argument("runs", nargs="+", help="tools/cell.sh output folders")
    args = ap.parse_args(argv)
    try:
        moves = parse_moves(Path(args.moves))
        runs = [Run(Path(r)) for r in args.runs]
    except (OSError, ValueError) as e:
        print(f"demo: {e}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.runs[0]).parent
    out.mkdir(parents=True, exist_ok=True)
    failed = 0
    files = []
    for r in runs:
        if check(r, moves):
            failed += 1
        files += plot(r, out)
    print()
    for f in files:
        print(f"plot: {f}")
    print("demo: every check holds" if not failed else f"demo: {failed} run(s) FAILED their checks")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(runlog.run_main(main, "demo"))
