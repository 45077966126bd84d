"""``primo plot LOG``: the motion of a candump log as PNG figures.

Per drive the set-point (0x607A in an RPDO, while its controlword says
"enable operation": the line breaks where the drive stops following) and
the actual position (0x6064 in a TPDO), and their velocity, acceleration
and jerk (finite differences over the frames' time; the actual velocity
0x606C where a TPDO carries it), stacked over one time axis as the paper's figures are; under
them a timeline of the CiA 402 state per drive (statusword), the NMT
state per node (heartbeats), EMCY events, and the MP switch instants.

MP switch instants (``--events FILE``), in the log's time base:

  CSV  (.csv)             a header with the columns ``t`` (s) and ``label``
                          (and optionally ``kind``), one row per event
  JSON lines (.jsonl)     one object per line: {"t": 1.25, "label": "MP2"}

Lines starting with ``#`` and blank lines are skipped.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from . import texts
from .common import CliError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG", help="candump -L log (or any format python-can reads)")
    p.add_argument("-o", "--output", metavar="PNG", default=None,
                   help="output file (default LOG with .png); with --per-axis the axis number "
                        "is added before .png")
    p.add_argument("--events", metavar="FILE", default=None,
                   help="MP switch instants: .csv (columns t, label[, kind]) or .jsonl "
                        '({"t": s, "label": text} per line)')
    p.add_argument("--axes", metavar="N,M,...", default=None,
                   help="drive node-IDs to plot (default every drive found)")
    p.add_argument("--per-axis", action="store_true", help="one PNG per axis as well")
    p.add_argument("--span", type=int, default=1, metavar="N",
                   help="differentiate over N frames (default 1: frame to frame; a set-point's "
                        "quantization to counts shows in the jerk as noise of up to 4 counts/T^3, "
                        "which N divides by N^3)")
    p.add_argument("--dpi", type=int, default=120)


def read_events(path: str) -> list[tuple[float, str]]:
    p = Path(path)
    if not p.is_file():
        raise CliError(f"no such events file: {p}")
    out = []
    text = p.read_text(errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if p.suffix.lower() in (".jsonl", ".json", ".ndjson"):
        for i, ln in enumerate(lines, 1):
            try:
                o = json.loads(ln)
                t = float(o["t"])
                label = str(o.get("label", o.get("kind", "switch")))
            except (ValueError, KeyError, TypeError) as exc:
                raise CliError(f"{p}: event {i}: expected {{\"t\": s, \"label\": text}}: {exc}") from None
            if not math.isfinite(t):
                raise CliError(f"{p}: event {i}: time {t} is not finite")
            out.append((t, label))
        return out
    rows = list(csv.DictReader(lines))
    if lines and ("t" not in (rows[0].keys() if rows else csv.DictReader(lines).fieldnames or [])):
        raise CliError(f"{p}: the CSV header needs a column t (and label)")
    for i, r in enumerate(rows, 2):
        try:
            t = float(r["t"])
        except (ValueError, TypeError):
            raise CliError(f"{p}:{i}: bad time {r.get('t')!r}") from None
        if not math.isfinite(t):
            raise CliError(f"{p}:{i}: time {t} is not finite")
        out.append((t, (r.get("label") or r.get("kind") or "switch").strip()))
    return out


def _diff(ts, xs, span: int = 1):
    """Differences over `span` samples at their middle time: a set-point
    quantized to one count q at period T carries jerk noise of up to
    4 q / T^3 when span is 1; a span of n divides it by n^3 and spreads a
    jerk step over 3 n samples."""
    out_t, out_x = [], []
    for i in range(span, len(ts)):
        dt = ts[i] - ts[i - span]
        if dt > 0:
            out_t.append(0.5 * (ts[i] + ts[i - span]))
            out_x.append((xs[i] - xs[i - span]) / dt)
    return out_t, out_x


def _commands_motion(controlword: int) -> bool:
    """The drive follows its set-point: "enable operation" (bits 0-3 set,
    fault reset 7 clear). A target sent with shutdown or disable (the
    master's last frames, often the actual position) moves nothing and is
    not part of the commanded motion."""
    return controlword & 0x8F == 0x0F


def collect(msgs, layout):
    """Per drive: set-points, actual positions and velocities; states, EMCY."""
    sp: dict[int, tuple[list, list]] = {}
    act: dict[int, tuple[list, list]] = {}
    vel: dict[int, tuple[list, list]] = {}
    state: dict[int, list] = {}
    nmt: dict[int, list] = {}
    emcy: list = []
    t0 = None
    for m in msgs:
        if m.is_error_frame or m.is_remote_frame or m.is_extended_id:
            continue
        t = m.timestamp
        t0 = t if t0 is None else t0
        cid, data = m.arbitration_id, bytes(m.data)
        pdo = layout.pdos.get(cid)
        if pdo is not None:
            enabled = True  # a PDO without the controlword: every set-point counts
            if pdo.kind == "RPDO":
                for f in pdo.fields:
                    if f.index == 0x6040 and f.value(data) is not None:
                        enabled = _commands_motion(int(f.raw(data)))
            for f in pdo.fields:
                v = f.value(data)
                if v is None:
                    continue
                if f.index == 0x607A and pdo.kind == "RPDO":
                    seq = sp.setdefault(pdo.node, ([], []))
                    if enabled:
                        seq[0].append(t)
                        seq[1].append(v)
                    elif seq[1] and not math.isnan(seq[1][-1]):
                        seq[0].append(t)  # the line breaks where the drive stops following
                        seq[1].append(math.nan)
                elif f.index == 0x6064 and pdo.kind == "TPDO":
                    act.setdefault(pdo.node, ([], []))[0].append(t)
                    act[pdo.node][1].append(v)
                elif f.index == 0x606C and pdo.kind == "TPDO":
                    vel.setdefault(pdo.node, ([], []))[0].append(t)
                    vel[pdo.node][1].append(v)
                elif f.index == 0x6041:
                    s = texts.drive_state(int(f.raw(data)))
                    seq = state.setdefault(pdo.node, [])
                    if not seq or seq[-1][1] != s:
                        seq.append((t, s))
            continue
        fn, n = cid & 0x780, cid & 0x7F
        if fn == 0x080 and n and len(data) >= 2:
            code = int.from_bytes(data[:2], "little")
            emcy.append((t, n, code))
        elif fn == 0x700 and n and data:
            s = "PRE-OPERATIONAL" if data[0] == 0 else texts.nmt_state_name(data[0])
            seq = nmt.setdefault(n, [])
            if not seq or seq[-1][1] != s:
                seq.append((t, s))
    return dict(sp=sp, act=act, vel=vel, state=state, nmt=nmt, emcy=emcy, t0=t0)


STATE_COLORS = {
    "NOT READY TO SWITCH ON": "#dddddd", "SWITCH ON DISABLED": "#bbbbbb",
    "READY TO SWITCH ON": "#9ecae1", "SWITCHED ON": "#4292c6", "OPERATION ENABLED": "#41ab5d",
    "QUICK STOP ACTIVE": "#fd8d3c", "FAULT REACTION ACTIVE": "#fb6a4a", "FAULT": "#cb181d",
    "UNKNOWN": "#ffffff", "PRE-OPERATIONAL": "#fee391", "OPERATIONAL": "#41ab5d",
    "STOPPED": "#cb181d",
}


def _style(plt):
    plt.rcParams.update({"font.family": "serif", "font.size": 8, "axes.grid": True,
                         "grid.linestyle": ":", "grid.linewidth": 0.5, "lines.linewidth": 1.0,
                         "axes.spines.top": False, "axes.spines.right": False})


def draw(data, drives, events, path: Path, dpi: int, title: str, span: int = 1) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _style(plt)
    t0 = data["t0"] or 0.0
    fig, axs = plt.subplots(5, 1, sharex=True, figsize=(8.0, 9.5),
                            gridspec_kw={"height_ratios": [3, 3, 3, 3, 2.2]})
    names = ["position (rad)", "velocity (rad/s)", "acceleration (rad/s²)", "jerk (rad/s³)"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    sp_peak = [0.0] * 4  # the set-points' range bounds the rows of derivatives of measurements
    for k, n in enumerate(drives):
        c = colors[k % len(colors)]
        series = []
        if n in data["sp"]:
            ts, xs = data["sp"][n]
            series.append(("set-point", "-", ts, xs))
        if n in data["act"]:
            ts, xs = data["act"][n]
            series.append(("actual", "--", ts, xs))
        for label, ls, ts, xs in series:
            tt = [t - t0 for t in ts]
            d = [(tt, xs)]
            if label == "actual" and n in data["vel"]:
                vt, vx = data["vel"][n]
                d.append(([t - t0 for t in vt], vx))
            else:
                d.append(_diff(tt, xs, span))
            d.append(_diff(*d[1], span))
            d.append(_diff(*d[2], span))
            for row in range(4):
                if label == "set-point":
                    sp_peak[row] = max([sp_peak[row]] + [abs(v) for v in d[row][1] if math.isfinite(v)])
                axs[row].plot(d[row][0], d[row][1], ls, color=c, lw=0.9 if ls == "-" else 0.8,
                              label=f"axis {n} {label}" if row == 0 else None)
    for row in range(4):
        axs[row].set_ylabel(names[row])
        if row >= 2 and sp_peak[row] > 0:
            axs[row].set_ylim(-1.6 * sp_peak[row], 1.6 * sp_peak[row])
    axs[0].legend(loc="upper right", ncol=max(1, min(4, len(drives))), fontsize=6, frameon=False)
    axs[0].set_title(title, fontsize=9)
    # timeline: one lane per drive (CiA 402) and per node (NMT), EMCY markers
    tl = axs[4]
    lanes = []
    tend = 0.0
    for seqs in (data["state"], data["nmt"]):
        for seq in seqs.values():
            if seq:
                tend = max(tend, seq[-1][0] - t0)
    for series in list(data["sp"].values()) + list(data["act"].values()):
        if series[0]:
            tend = max(tend, series[0][-1] - t0)
    tend = max(tend, 1e-3)
    for n in drives:
        if n in data["state"]:
            lanes.append((f"402 {n}", data["state"][n]))
    for n in sorted(data["nmt"]):
        lanes.append((f"NMT {n}", data["nmt"][n]))
    seen_labels = set()
    for y, (name, seq) in enumerate(lanes):
        for i, (t, s) in enumerate(seq):
            t_next = seq[i + 1][0] if i + 1 < len(seq) else tend + t0
            tl.barh(y, t_next - t, left=t - t0, height=0.8, color=STATE_COLORS.get(s, "#ffffff"),
                    edgecolor="none", label=s if s not in seen_labels else None)
            seen_labels.add(s)
    for t, n, code in data["emcy"]:
        tl.axvline(t - t0, color="#cb181d", lw=0.8)
        tl.annotate(f"EMCY {n}: 0x{code:04X}", (t - t0, len(lanes) - 0.4), fontsize=5,
                    rotation=90, va="top", color="#cb181d")
    tl.set_yticks(range(len(lanes)), [name for name, _ in lanes], fontsize=5)
    tl.set_ylim(-0.6, max(len(lanes), 1) - 0.4)
    tl.grid(False)
    if seen_labels:
        tl.legend(loc="upper left", bbox_to_anchor=(0, -0.35), ncol=4, fontsize=5, frameon=False)
    for t, label in events:
        for ax in axs:
            ax.axvline(t - t0, color="k", lw=0.8, ls="-.")
        axs[0].annotate(label, (t - t0, 1.0), xycoords=("data", "axes fraction"), fontsize=6,
                        ha="left", va="bottom")
    tl.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def cmd_plot(ns: argparse.Namespace) -> int:
    from .logfile import LogTruncated, read_log
    from .monitor import build_layout

    out = Path(ns.output) if ns.output else Path(ns.log).with_suffix(".png")
    if out.suffix.lower() != ".png":
        raise CliError(f'"{out}": the output must end in .png', 2)
    events = read_events(ns.events) if ns.events else []
    layout = build_layout(ns)
    msgs = []
    truncated = None
    try:
        for m in read_log(ns.log):
            msgs.append(m)
    except LogTruncated as exc:
        truncated = exc
    data = collect(msgs, layout)
    drives = sorted(set(data["sp"]) | set(data["act"]))
    if ns.axes:
        from .common import parse_node
        want = [parse_node(x) for x in ns.axes.split(",") if x.strip()]
        missing = [n for n in want if n not in drives]
        if missing:
            raise CliError(f"{ns.log}: no set-points or positions of drive(s) "
                           f"{', '.join(map(str, missing))} in the log")
        drives = want
    if not drives:
        raise CliError(f"{ns.log}: no drive set-points (0x607A) or actual positions (0x6064) "
                       "in the log's PDOs")
    if ns.span < 1:
        raise CliError(f"--span {ns.span}: expected a number of frames >= 1", 2)
    if not out.parent.exists():
        raise CliError(f"no such directory: {out.parent}")
    title = f"{Path(ns.log).name}: set-points (solid) and actual values (dashed)"
    if ns.span > 1:
        title += f"; derivatives over {ns.span} frames"
    draw(data, drives, events, out, ns.dpi, title, ns.span)
    written = [str(out)]
    if ns.per_axis:
        for n in drives:
            p = out.with_name(f"{out.stem}-axis{n}.png")
            draw(data, [n], events, p, ns.dpi, f"{Path(ns.log).name}: axis {n}", ns.span)
            written.append(str(p))
    if truncated is not None:
        raise CliError(f"{truncated} (plotted the frames before it: {', '.join(written)})")
    import sys
    print(f"primo plot: {len(msgs)} frames, drives {', '.join(map(str, drives))}, "
          f"{len(data['emcy'])} EMCY, {len(events)} MP switches -> {', '.join(written)}",
          file=sys.stderr)
    return 0
