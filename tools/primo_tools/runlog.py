"""What a ``tools/cell.sh`` run left behind, read for the demo's checks and plots.

Shared by :mod:`primo_tools.demo` (the moves demo) and :mod:`primo_tools.mpdemo`
(the MP nets): the trace CSV of ``primo-ctrl --trace`` with errors that name the
line and the column, finite differences of the joint set-points against the
joint limits, the statistics primo-ctrl prints at its end (``ctrl.out``), the
bus load, and the plot style (switch instants, shaded spans).
"""

from __future__ import annotations

import csv
import math
import re
import sys
from array import array
from pathlib import Path

#: joint limits primo-ctrl plans with (firmware/app/app.c, app_cfg_default)
VMAX = [1.0, 1.0, 1.2, 1.5, 1.5, 2.0]
AMAX = [3.0, 3.0, 3.0, 4.0, 4.0, 4.0]
JMAX = [30.0, 30.0, 30.0, 40.0, 40.0, 40.0]
#: rounding of the finite differences of exact samples
TOL = 1.01

#: the columns every trace has (primo-ctrl --trace, hal/linux/primo_ctrl.c)
BASE_COLUMNS = (["cycle", "t_s", "state", "move", "switched", "cart", "ik_flags"]
                + [f"{n}{j}" for n in ("q", "dq", "ddq", "qa") for j in range(1, 7)]
                + ["x", "y", "z", "rx", "ry", "rz"])


class TraceError(ValueError):
    """A trace that cannot be read: the message names the file and line."""


def read_header(path: Path) -> list[str]:
    """The column names of a trace CSV (its first line)."""
    try:
        with open(path, newline="") as f:
            header = next(csv.reader(f), None)
    except OSError as e:
        raise TraceError(f"{path}: cannot read the trace: {e.strerror}") from None
    if not header:
        raise TraceError(f"{path}: empty file, expected a CSV header line")
    return [h.strip() for h in header]


class Trace:
    """The columns of a trace CSV: ``col(name)`` a numeric column (an
    array of floats, ``nan`` allowed), ``text(name)`` one of the columns named
    in ``text``. Only the columns in ``required`` and ``text`` are kept (read
    a block of rows at a time: a long trace costs 8 bytes per number); a
    value that is not a number raises TraceError naming the file, the line and
    the column."""

    BLOCK = 4096

    def __init__(self, path: Path, required=BASE_COLUMNS, text=("state",)):
        self.path = Path(path)
        try:
            f = open(self.path, newline="")
        except OSError as e:
            raise TraceError(f"{self.path}: cannot read the trace: {e.strerror}") from None
        with f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header:
                raise TraceError(f"{self.path}: empty file, expected a CSV header line")
            self.header = [h.strip() for h in header]
            self.index = {h: i for i, h in enumerate(self.header)}
            missing = [c for c in list(required) + list(text) if c not in self.index]
            if missing:
                raise TraceError(f"{self.path}:1: header lacks the column(s) {', '.join(dict.fromkeys(missing))}")
            self._num = {c: array("d") for c in required if c not in text}
            self._txt: dict[str, list[str]] = {c: [] for c in text}
            self.lines = array("l")
            block: list[list[str]] = []
            for row in reader:
                if not row:
                    continue
                if len(row) != len(self.header):
                    raise TraceError(f"{self.path}:{reader.line_num}: {len(row)} fields, the header has "
                                     f"{len(self.header)}")
                block.append(row)
                self.lines.append(reader.line_num)
                if len(block) == self.BLOCK:
                    self._take(block)
                    block = []
            self._take(block)
        self.n = len(self.lines)

    def _take(self, block: list[list[str]]) -> None:
        if not block:
            return
        first = len(self.lines) - len(block)
        for name, out in self._num.items():
            i = self.index[name]
            raw = [r[i] for r in block]
            try:
                out.extend(map(float, raw))
            except ValueError:
                for n, v in enumerate(raw):
                    try:
                        float(v)
                    except ValueError:
                        raise TraceError(f"{self.path}:{self.lines[first + n]}: column {name}: expected a "
                                         f"number, got '{v.strip()}'") from None
                raise
        for name, out in self._txt.items():
            i = self.index[name]
            out.extend(r[i].strip() for r in block)

    def __len__(self) -> int:
        return self.n

    def has(self, name: str) -> bool:
        return name in self.index

    def text(self, name: str) -> list[str]:
        return self._txt[name]

    def col(self, name: str) -> array:
        return self._num[name]

    def cols(self, prefix: str, n: int = 6) -> list[list[float]]:
        """Rows of the columns PREFIX1..PREFIXn: one list of n values per cycle."""
        cs = [self.col(f"{prefix}{j}") for j in range(1, n + 1)]
        return [list(v) for v in zip(*cs)]


def diffs(p: list[float], dt: float):
    """Forward finite differences: velocity, acceleration, jerk."""
    v = [(p[k + 1] - p[k]) / dt for k in range(len(p) - 1)]
    a = [(v[k + 1] - v[k]) / dt for k in range(len(v) - 1)]
    jk = [(a[k + 1] - a[k]) / dt for k in range(len(a) - 1)]
    return v, a, jk


def joint_limits(q: list[list[float]], t: list[float], dt: float):
    """The joint set-points q (one row of six per cycle) against the joint
    velocity, acceleration and jerk limits, by finite differences.
    Returns (violations, peak fraction of a limit, peak jerk fraction)."""
    bad: list[str] = []
    worst = 0.0
    worst_jerk = 0.0
    for j in range(6):
        v, a, jk = diffs([r[j] for r in q], dt)
        for name, xs, lim in (("velocity", v, VMAX[j]), ("acceleration", a, AMAX[j]), ("jerk", jk, JMAX[j])):
            if not xs:
                continue
            peak = max(abs(x) for x in xs)
            worst = max(worst, peak / lim)
            if name == "jerk":
                worst_jerk = max(worst_jerk, peak / lim)
            if not peak <= lim * TOL:
                k = max(range(len(xs)), key=lambda i: abs(xs[i]) if math.isfinite(xs[i]) else math.inf)
                bad.append(f"joint {j + 1}: commanded {name} {peak:.4g} beyond its limit {lim} at t = {t[k]:.3f} s")
    return bad, worst, worst_jerk


def joint_switch(q: list[list[float]], dt: float, k: int, offsets=(0,)):
    """Continuity of the joint set-points at a switch in cycle k: max over
    the joints, and over the cycles k + offsets, of |dv| / (amax Tc) and
    |da| / (jmax Tc) by finite differences (dv at cycle i: the velocity over
    (i, i+1) less the one over (i-1, i); da at i: the change of acceleration
    ending there), and the joint of each."""
    dv = da = 0.0
    jv = ja = 0
    lo = max(0, k + min(offsets) - 3)
    hi = min(len(q), k + max(offsets) + 3)
    for j in range(6):
        v, a, _ = diffs([r[j] for r in q[lo:hi]], dt)
        for off in offsets:
            o = k + off - lo  # index of cycle k + off in the slice
            if o < 2 or o >= len(v):
                continue
            dvj = abs(v[o] - v[o - 1]) / (AMAX[j] * dt)
            daj = abs(a[o - 1] - a[o - 2]) / (JMAX[j] * dt)
            if dvj > dv:
                dv, jv = dvj, j
            if daj > da:
                da, ja = daj, j
    return dv, da, jv, ja


_STATS = re.compile(r"^primo-ctrl: (\d+) cycles, (.*)$", re.M)


def ctrl_stats(text: str) -> dict[str, int]:
    """The counters of primo-ctrl's last line ("N cycles, TPDOs missing 0,
    late 0, EMCY 0, SDO 195 (aborts 0, timeouts 0), frames rx .. tx ..,
    send failures 0, switches 3, ..."): name -> value; {} when absent."""
    found = list(_STATS.finditer(text))
    if not found:
        return {}
    m = found[-1]
    out = {"cycles": int(m.group(1))}
    for part in m.group(2).replace("(", ",").replace(")", "").split(","):
        part = part.strip()
        fr = re.fullmatch(r"frames rx (\d+) tx (\d+)", part)
        kv = re.fullmatch(r"(.*\D) (\d+)", part)
        if fr:
            out["frames rx"], out["frames tx"] = int(fr.group(1)), int(fr.group(2))
        elif kv:
            out[kv.group(1)] = int(kv.group(2))
    return out


def tpdo_missing(text: str) -> int:
    """primo-ctrl's TPDOs-missing counter (the working counter); -1 when absent."""
    m = re.search(r"TPDOs missing (\d+)", text)
    return int(m.group(1)) if m else -1


def bus_load(text: str) -> float | None:
    """The bus load cell.sh appended to ctrl.out, in %; None when absent."""
    m = re.search(r"bus load ([0-9.]+) %", text)
    return float(m.group(1)) if m else None


def bus_stats(text: str) -> dict[str, int]:
    """primo-bus --stats counters (bus-stats.txt): lost, dropped, error frames ..."""
    out = {}
    for key, pat in (("lost", r"\blost (\d+)"), ("dropped", r"dropped (\d+)"),
                     ("error frames", r"(\d+) error frames"), ("queue overflows", r"queue overflows (\d+)")):
        m = re.search(pat, text)
        if m:
            out[key] = int(m.group(1))
    return out


def profile_of(ctrl_out: str) -> str:
    return "fd" if " fd profile" in ctrl_out else "classic"


# ---------- plot style ----------

def pyplot():
    """matplotlib.pyplot on the Agg backend, or None when matplotlib is missing."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plots")
        return None
    return plt


def mark_switches(axes, times, labels=None, linestyles=None) -> None:
    """Vertical lines at the switch instants on every axis; labels (one per
    instant) are written at the top of the first axis."""
    for i, t in enumerate(times):
        ls = linestyles[i] if linestyles else "--"
        for ax in axes:
            ax.axvline(t, color="k", linestyle=ls, linewidth=0.7)
        if labels and labels[i]:
            ax0 = axes[0]
            ax0.annotate(labels[i], xy=(t, 1.0), xycoords=("data", "axes fraction"), xytext=(2, 2),
                         textcoords="offset points", fontsize="x-small", rotation=45, ha="left", va="bottom")


def spans(t: list[float], flags: list) -> list[tuple[float, float, object]]:
    """Maximal runs of equal flags as (t_start, t_end, flag)."""
    out = []
    k0 = 0
    for k in range(1, len(flags) + 1):
        if k == len(flags) or flags[k] != flags[k0]:
            out.append((t[k0], t[min(k, len(t) - 1)], flags[k0]))
            k0 = k
    return out


def shade(axes, t: list[float], flags: list, colors: dict, alpha: float = 0.08) -> None:
    """Shades the spans where flags[k] is a key of colors."""
    for a, b, f in spans(t, flags):
        c = colors.get(f)
        if c is None:
            continue
        for ax in axes:
            ax.axvspan(a, b, color=c, alpha=alpha, linewidth=0)


def run_main(main, prog: str, argv: list[str] | None = None) -> int:
    """main(argv), with Ctrl-C as exit status 130 and one line on stderr, not a traceback"""
    try:
        return main(argv)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
