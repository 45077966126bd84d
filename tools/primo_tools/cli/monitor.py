"""``primo monitor``: the bus decoded — live (rich) or as plain lines.

Plain lines (``--plain``, or whenever stdout is not a terminal), one per event:

    TIME KIND ID node N: TEXT

KIND is NMT, HB (heartbeat: on a change of state only), SYNC (with --show
sync), TPDOn/RPDOn (the mapped objects ``name=value unit``), SDO, EMCY,
TIME or ?? (an ID no layout knows). Every --interval seconds (of the
frames' time) and at the end, summary lines starting with ``--``: the bus
load, the SYNC rate and jitter, per node its NMT state, heartbeat age, CiA
402 state and mode and last EMCY, the busiest IDs, and (on a bus) the frames
the monitor could not see:

    -- 0 frames dropped by the kernel (receive buffer 16777216 bytes)

The kernel's count comes from SocketCAN (SO_RXQ_OVFL, as ``candump -d``),
the hub's from the primo interface; an interface that counts nothing is
said to ("drops unknown"). When frames were dropped, the load and the
rates count only the frames seen: they are lower bounds, and say so.
A reader thread drains the bus in batches (busreader.py); the decoding and
the view (refreshed every 0.5 s, the summaries every --interval) follow.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Optional

import can

from . import texts
from .busload import LoadWindow
from .busreader import BusReader, drops_said
from .common import CliError, bus_bitrate, bus_data_bitrate, eds_map, load_od
from .decode import Layout, _od_var, eds_getter, format_fields, node_pdos, sdo_getter

KINDS = ("nmt", "hb", "sync", "pdo", "sdo", "emcy", "time", "other")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plain", action="store_true",
                   help="plain lines even on a terminal (the default when stdout is not one)")
    p.add_argument("--input", metavar="LOG", help="decode a log file instead of a bus")
    p.add_argument("--layout", choices=["sdo", "eds"], default=None,
                   help="PDO mapping: read from the nodes over SDO when attaching (default on "
                        "a bus; nodes that do not answer get their EDS defaults) or the EDS "
                        "defaults (default with --input)")
    p.add_argument("--show", default="nmt,hb,pdo,sdo,emcy,time,other",
                   help=f"plain-mode event kinds to print, comma-separated from {','.join(KINDS)} "
                        "(default all but sync)")
    p.add_argument("--window", type=float, default=1.0,
                   help="sliding window of the bus load and the SYNC statistics, s (default 1)")
    p.add_argument("--interval", type=float, default=1.0,
                   help="plain mode: summary lines every S s of frame time (0: only at the end)")
    p.add_argument("--duration", type=float, default=None, help="stop after S s (wall clock)")
    p.add_argument("--count", type=int, default=None, help="stop after N frames")
    p.add_argument("--sdo-timeout", type=float, default=0.3,
                   help="SDO timeout per read of the mapping when attaching, s (default 0.3)")
    p.add_argument("--rcvbuf", type=int, default=8 << 20, metavar="BYTES",
                   help="socket receive buffer to ask for, bytes (default 8 MiB; as candump -r); "
                        "the frames the kernel drops when it is full are counted and shown")


@dataclass
class NodeInfo:
    nmt: Optional[str] = None
    hb_t: Optional[float] = None
    sw: Optional[int] = None
    mode: Optional[int] = None
    emcy: Optional[str] = None
    emcy_t: Optional[float] = None
    values: dict = field(default_factory=dict)


class Traffic:
    """Decodes frames into event lines and keeps the state the views show."""

    def __init__(self, layout: Layout, bitrate: int, dbitrate: int, window: float) -> None:
        self.layout = layout
        self.load = LoadWindow(bitrate, dbitrate, window)
        self.window = window
        self.nodes: dict[int, NodeInfo] = {}
        self.sync_t: deque = deque()
        self.sync_count = 0
        self.frames = 0
        self.t0: Optional[float] = None
        self.now = 0.0
        self.events: deque = deque(maxlen=200)
        self.sdo_pending: dict[int, tuple] = {}
        self.sdo_buf: dict[int, bytearray] = {}
        # what the monitor could not see: who counts (None: no input of drops,
        # e.g. a log; "unknown": the interface counts nothing), how many
        self.drop_source: Optional[str] = None
        self.dropped: Optional[int] = None
        self.own_drops = 0
        self.waiting = 0
        self.rcvbuf: Optional[int] = None

    def node(self, n: int) -> NodeInfo:
        return self.nodes.setdefault(n, NodeInfo())

    # --- statistics ---
    def sync_stats(self) -> Optional[tuple[float, float, float]]:
        """(rate Hz, jitter peak-to-peak s, std s) of the SYNCs in the window."""
        ts = list(self.sync_t)
        if len(ts) < 3:
            return None
        d = [b - a for a, b in zip(ts, ts[1:])]
        mean = sum(d) / len(d)
        return (1.0 / mean if mean > 0 else float("inf"), max(d) - min(d), statistics.pstdev(d))

    def lost(self) -> int:
        """Frames known to be missing from the figures (kernel, hub and monitor)."""
        return (self.dropped or 0) + self.own_drops

    def drop_text(self) -> Optional[str]:
        """The line on what was not seen (None when decoding a log)."""
        if self.drop_source is None:
            return None
        known = self.drop_source != "unknown"
        s = drops_said(self.dropped if known else None, self.drop_source)
        if known and self.rcvbuf:
            s += f" (receive buffer {self.rcvbuf} bytes)"
        if self.own_drops:
            s += f"; {self.own_drops} dropped by the monitor (it fell behind)"
        if self.lost():
            s += "; the figures count only the frames seen"
        if self.waiting:
            s += f"; {self.waiting} frames still to decode"
        return s

    def summary_lines(self, now: Optional[float] = None) -> list[str]:
        now = self.now if now is None else now
        self.load.expire(now)
        low = " at least" if self.lost() else ""
        out = [f"-- t={now - (self.t0 or now):.3f} s  frames {self.frames}  bus load{low} "
               f"{100 * self.load.load():.1f} % over {self.window:g} s "
               f"({self.load.bitrate // 1000} kbit/s)"]
        st = self.sync_stats()
        if st:
            out.append(f"-- SYNC {st[0]:.1f} Hz (period {1e6 / st[0]:.1f} us), jitter "
                       f"{1e6 * st[1]:.1f} us peak-to-peak, {1e6 * st[2]:.1f} us std")
        else:
            out.append("-- SYNC none in the window")
        for n in sorted(self.nodes):
            ni = self.nodes[n]
            s = f"-- node {n}: {ni.nmt or 'NMT ?'}"
            if ni.hb_t is not None:
                s += f", heartbeat {now - ni.hb_t:.3f} s ago"
            if ni.sw is not None:
                s += f"; {texts.drive_state(ni.sw)} (0x{ni.sw:04X})"
            if ni.mode is not None:
                s += f", {texts.mode_name(ni.mode)}"
            if ni.emcy:
                s += f"; last EMCY {ni.emcy}"
            out.append(s)
        top = self.load.top(8)
        if top:
            out.append("-- load per ID: " + ", ".join(
                f"{k & 0x1FFFFFFF:03X} {100 * v:.1f} % ({c})" for k, v, c in top))
        drops = self.drop_text()
        if drops:
            out.append("-- " + drops)
        return out

    # --- decoding ---
    def feed(self, msg: can.Message) -> list[tuple[str, str]]:
        """(kind, line) events of one frame."""
        t = msg.timestamp
        if self.t0 is None:
            self.t0 = t
        self.now = t
        self.frames += 1
        self.load.add(t, msg)
        ev: list[tuple[str, str]] = []
        cid = msg.arbitration_id
        data = bytes(msg.data or b"")
        ts = f"{t:.6f}"

        def emit(kind, tag, text):
            line = f"{ts} {tag:<5} {cid:03X} {text}"
            ev.append((kind, line))
            if kind not in ("pdo", "sync", "hb"):
                self.events.append(line)

        if msg.is_error_frame:
            emit("other", "ERR", "error frame")
            return ev
        if msg.is_extended_id:
            emit("other", "??", f"extended frame {cid:08X}#{data.hex().upper()}")
            return ev
        if cid in self.layout.pdos and not msg.is_remote_frame:
            pdo = self.layout.pdos[cid]
            raws = pdo.raws(data)
            text = format_fields(pdo, data, raws)
            ni = self.node(pdo.node)
            for f, raw in zip(pdo.fields, raws):
                if raw is None:
                    continue
                if f.index == 0x6041:
                    ni.sw = int(raw)
                elif f.index == 0x6061:
                    ni.mode = int(raw)
                ni.values[f.name] = (raw * f.scale if f.scale != 1 else raw, f.unit)
            emit("pdo", f"{pdo.kind}{pdo.num}", f"node {pdo.node}: {text}")
            return ev
        fn, n = cid & 0x780, cid & 0x7F
        if cid == 0x000:
            if len(data) >= 2:
                what = texts.NMT_COMMANDS.get(data[0], f"command 0x{data[0]:02X}")
                emit("nmt", "NMT", f"{what} -> {'all nodes' if data[1] == 0 else f'node {data[1]}'}")
            else:
                emit("nmt", "NMT", f"malformed NMT ({len(data)} bytes)")
        elif cid == 0x080:
            self.sync_count += 1
            self.sync_t.append(t)
            while self.sync_t and self.sync_t[0] < t - self.window:
                self.sync_t.popleft()
            emit("sync", "SYNC", f"#{self.sync_count}" + (f" counter {data[0]}" if data else ""))
        elif fn == 0x080 and n:
            desc = texts.emcy_describe(data)
            ni = self.node(n)
            ni.emcy, ni.emcy_t = desc, t
            emit("emcy", "EMCY", f"node {n}: {desc}")
        elif cid == 0x100:
            emit("time", "TIME", data.hex().upper())
        elif fn == 0x700 and n:
            st = texts.nmt_state_name(data[0]) if data else "?"
            ni = self.node(n)
            changed = ni.nmt != st
            ni.nmt, ni.hb_t = st, t
            if data and data[0] == 0:
                ni.nmt = "PRE-OPERATIONAL"  # a boot-up is followed by pre-operational
                emit("hb", "HB", f"node {n}: boot-up")
            elif changed:
                emit("hb", "HB", f"node {n}: {st}")
        elif fn == 0x600 and n:
            emit("sdo", "SDO", f"node {n} <- {self._sdo_request(n, data)}")
        elif fn == 0x580 and n:
            emit("sdo", "SDO", f"node {n} -> {self._sdo_response(n, data)}")
        else:
            emit("other", "??", f"{'R' if msg.is_remote_frame else ''}{data.hex().upper()}")
        return ev

    def _obj(self, n: int, index: int, sub: int):
        od = self.layout.ods.get(n)
        return None if od is None else _od_var(od, index, sub)

    def _objname(self, n, index, sub) -> str:
        var = self._obj(n, index, sub)
        name = f" {var.name}" if var is not None else ""
        return f"0x{index:04X}:{sub:02X}{name}"

    def _value(self, n, index, sub, raw: bytes) -> str:
        var = self._obj(n, index, sub)
        if var is not None:
            try:
                from .nodes import format_value
                return format_value(var, raw)
            except Exception:
                pass
        return raw.hex(" ").upper()

    def _sdo_request(self, n: int, d: bytes) -> str:
        if len(d) != 8:
            return f"malformed SDO request ({len(d)} bytes)"
        ccs = d[0] >> 5
        index, sub = int.from_bytes(d[1:3], "little"), d[3]
        if ccs == 1:
            self.sdo_pending[n] = ("write", index, sub)
            if d[0] & 0x02:
                size = 4 - ((d[0] >> 2) & 3) if d[0] & 0x01 else 4
                self.sdo_pending[n] = ("write", index, sub, int.from_bytes(d[4:4 + size], "little"))
                return f"write {self._objname(n, index, sub)} = {self._value(n, index, sub, d[4:4 + size])}"
            return (f"write {self._objname(n, index, sub)} segmented"
                    + (f", {int.from_bytes(d[4:8], 'little')} bytes" if d[0] & 1 else ""))
        if ccs == 2:
            self.sdo_pending[n] = ("read", index, sub)
            self.sdo_buf[n] = bytearray()
            return f"read {self._objname(n, index, sub)}"
        if ccs == 0:
            size = 7 - ((d[0] >> 1) & 7)
            return f"write segment {d[1:1 + size].hex(' ').upper()}" + (" (last)" if d[0] & 1 else "")
        if ccs == 3:
            return "read segment request"
        if ccs == 4:
            code = int.from_bytes(d[4:8], "little")
            return f"abort {self._objname(n, index, sub)}: 0x{code:08X} {texts.sdo_abort_text(code)}"
        if ccs in (5, 6):
            return f"block {'download' if ccs == 6 else 'upload'} {self._objname(n, index, sub)}"
        return f"SDO client command {ccs}"

    def _sdo_response(self, n: int, d: bytes) -> str:
        if len(d) != 8:
            return f"malformed SDO response ({len(d)} bytes)"
        scs = d[0] >> 5
        index, sub = int.from_bytes(d[1:3], "little"), d[3]
        if scs == 2:
            if d[0] & 0x02:
                size = 4 - ((d[0] >> 2) & 3) if d[0] & 0x01 else 4
                said = f"{self._objname(n, index, sub)} = {self._value(n, index, sub, d[4:4 + size])}"
                if self.layout.pdo_param_seen(n, index, sub, int.from_bytes(d[4:4 + size], "little")):
                    said += " (the PDO layout follows)"
                return said
            self.sdo_buf[n] = bytearray()
            return (f"{self._objname(n, index, sub)} segmented"
                    + (f", {int.from_bytes(d[4:8], 'little')} bytes" if d[0] & 1 else ""))
        if scs == 3:
            pend = self.sdo_pending.get(n)
            if pend and len(pend) == 4 and pend[1:3] == (index, sub) and \
                    self.layout.pdo_param_seen(n, index, sub, pend[3]):
                return f"{self._objname(n, index, sub)} written (the PDO layout follows)"
            return f"{self._objname(n, index, sub)} written"
        if scs == 0:
            size = 7 - ((d[0] >> 1) & 7)
            buf = self.sdo_buf.setdefault(n, bytearray())
            buf += d[1:1 + size]
            if d[0] & 1:
                pend = self.sdo_pending.get(n)
                if pend:
                    return f"{self._objname(n, pend[1], pend[2])} = {self._value(n, pend[1], pend[2], bytes(buf))}"
                return f"segment data {bytes(buf).hex(' ').upper()} (last)"
            return f"segment {d[1:1 + size].hex(' ').upper()}"
        if scs == 1:
            return "segment written" + (" (last)" if d[0] & 0x10 else "")
        if scs == 4:
            code = int.from_bytes(d[4:8], "little")
            return f"abort {self._objname(n, index, sub)}: 0x{code:08X} {texts.sdo_abort_text(code)}"
        return f"SDO server command {scs}"


def build_layout(ns, net=None) -> Layout:
    """Every known node's PDOs: over SDO from the nodes that answer (net given
    and --layout sdo), otherwise the EDS defaults."""
    import canopen
    from canopen.sdo.exceptions import SdoCommunicationError

    lay = Layout()
    for n, path in sorted((k, v) for k, v in eds_map(ns).items() if isinstance(k, int)):
        if not path.is_file():
            raise CliError(f"EDS of node {n} missing: {path}")
        od = load_od(path, n)
        pdos = None
        if net is not None:
            rn = canopen.RemoteNode(n, od)
            rn.sdo.RESPONSE_TIMEOUT = ns.sdo_timeout
            rn.sdo.MAX_RETRIES = 1  # one request, no repeat (canopen counts the first try)
            net.add_node(rn)
            try:
                rn.sdo.upload(0x1000, 0)
                get = sdo_getter(rn, od)
                pdos = node_pdos(n, od, get)
                lay.add(n, od, pdos, "sdo", get)
            except SdoCommunicationError:
                pdos = None
        if pdos is None:
            get = eds_getter(od)
            lay.add(n, od, node_pdos(n, od, get), "eds", get)
    return lay


def cmd_monitor(ns: argparse.Namespace) -> int:
    show = {k.strip() for k in ns.show.split(",") if k.strip()}
    bad = show - set(KINDS)
    if bad:
        raise CliError(f"--show: unknown kind {', '.join(sorted(bad))} (kinds: {', '.join(KINDS)})", 2)
    if ns.window <= 0:
        raise CliError("--window must be > 0", 2)
    plain = ns.plain or not sys.stdout.isatty()
    if ns.input:
        from .logfile import read_log

        if ns.layout == "sdo":
            raise CliError("--layout sdo needs a bus, not --input", 2)
        lay = build_layout(ns)
        tr = Traffic(lay, int(getattr(ns, "bitrate", None) or 1_000_000),
                     int(getattr(ns, "data_bitrate", None) or 5_000_000), ns.window)
        return _run_log(ns, tr, read_log(ns.input), show, plain)
    import canopen

    from .common import close_network, open_bus
    if ns.rcvbuf <= 0:
        raise CliError("--rcvbuf must be > 0", 2)
    over_sdo = ns.layout in (None, "sdo")
    # the EDS layout first, without a bus: nothing to read (and lose) meanwhile
    lay = None if over_sdo else build_layout(ns)
    bus, bc = open_bus(ns, receive_own_messages=False)
    net = canopen.Network(bus)
    tr = None
    reader = None
    try:
        if over_sdo:
            net.connect()
            lay = build_layout(ns, net)
            # from here on the monitor only listens: canopen's receive thread
            # stops (the attach's own SDO reads stay out) and the reader drains
            net.notifier.stop()
        reader = BusReader(bus, ns.rcvbuf)
        reader.start()
        tr = Traffic(lay, bus_bitrate(bus, bc), bus_data_bitrate(bus, bc), ns.window)
        tr.drop_source = reader.source or "unknown"
        tr.rcvbuf = reader.rcvbuf
        tr.dropped = reader.dropped()
        if plain:
            srcs = ", ".join(f"{n}:{s}" for n, s in sorted(lay.source.items()))
            print(f"-- monitoring {bc.describe()}; PDO layout per node {srcs}", flush=True)
            return _run_live_plain(ns, tr, reader, show)
        return _run_live_rich(ns, tr, reader, bc.describe())
    except KeyboardInterrupt:  # Ctrl-C is how a monitor ends, whenever it comes
        if tr is not None:
            if reader is not None:
                _account(tr, reader)
            print("\n".join(tr.summary_lines()), flush=True)
        return 0
    finally:
        if reader is not None:
            reader.stop()
        close_network(net)


def _stop_check(ns, tr, t_start) -> bool:
    if ns.count is not None and tr.frames >= ns.count:
        return True
    return ns.duration is not None and time.monotonic() - t_start >= ns.duration


def _run_log(ns, tr: Traffic, msgs, show, plain) -> int:
    out = sys.stdout
    next_sum = None
    try:
        for msg in msgs:
            for kind, line in tr.feed(msg):
                if kind in show:
                    out.write(line + "\n")
            if ns.interval > 0:
                if next_sum is None:
                    next_sum = msg.timestamp + ns.interval
                elif msg.timestamp >= next_sum:
                    out.write("\n".join(tr.summary_lines()) + "\n")
                    next_sum += ns.interval * max(1, int((msg.timestamp - next_sum) / ns.interval) + 1)
            if ns.count is not None and tr.frames >= ns.count:
                break
    finally:
        if tr.frames:
            out.write("\n".join(tr.summary_lines()) + "\n")
        out.flush()
    return 0


def _account(tr: Traffic, reader: BusReader) -> None:
    """The reader's counts of what was not seen, into the figures."""
    tr.dropped = reader.dropped()
    tr.own_drops = reader.monitor_drops
    tr.waiting = reader.waiting


def _feed_batch(ns, tr: Traffic, reader: BusReader, show, out) -> None:
    """Decodes one batch from the reader (plain lines to out when given)."""
    if reader.error is not None:
        raise CliError(f"the bus failed: {reader.error}")
    for msg in reader.get(0.05):
        ev = tr.feed(msg)
        if out is not None:
            for kind, line in ev:
                if kind in show:
                    out.write(line + "\n")
        if ns.count is not None and tr.frames >= ns.count:
            break
    _account(tr, reader)


def _run_live_plain(ns, tr: Traffic, reader: BusReader, show) -> int:
    t_start = time.monotonic()
    next_sum = time.monotonic() + ns.interval if ns.interval > 0 else None
    out = sys.stdout
    try:
        while not _stop_check(ns, tr, t_start):
            _feed_batch(ns, tr, reader, show, out)
            if next_sum is not None and time.monotonic() >= next_sum:
                out.write("\n".join(tr.summary_lines()) + "\n")
                out.flush()
                next_sum = max(next_sum + ns.interval, time.monotonic())
    except KeyboardInterrupt:
        pass  # Ctrl-C is how a monitor ends
    _account(tr, reader)
    out.write("\n".join(tr.summary_lines()) + "\n")
    out.flush()
    return 0


def _render(tr: Traffic, source: str):
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    tr.load.expire(tr.now)
    st = tr.sync_stats()
    head = Text(f"primo monitor  {source}   frames {tr.frames}   bus load "
                f"{100 * tr.load.load():5.1f} % ({tr.window:g} s window)   ", style="bold")
    head.append(f"SYNC {st[0]:.1f} Hz, jitter {1e6 * st[1]:.1f} us p-p / {1e6 * st[2]:.1f} us std"
                if st else "SYNC none", style="cyan")
    drops = tr.drop_text()
    if drops:
        head.append("\n" + drops, style="bold red" if tr.lost() else "dim")
    nodes = Table(title="nodes", expand=True)
    for c in ("node", "NMT", "heartbeat age", "CiA 402 state", "mode", "last EMCY"):
        nodes.add_column(c)
    for n in sorted(tr.nodes):
        ni = tr.nodes[n]
        nodes.add_row(str(n), ni.nmt or "?",
                      f"{tr.now - ni.hb_t:.2f} s" if ni.hb_t is not None else "-",
                      texts.drive_state(ni.sw) if ni.sw is not None else "-",
                      texts.mode_name(ni.mode) if ni.mode is not None else "-",
                      ni.emcy or "-")
    vals = Table(title="PDO values", expand=True)
    vals.add_column("node")
    vals.add_column("values")
    for n in sorted(tr.nodes):
        if tr.nodes[n].values:
            vals.add_row(str(n), "  ".join(
                f"{k}={v:.6g} {u}".rstrip() if isinstance(v, float) else f"{k}={v} {u}".rstrip()
                for k, (v, u) in tr.nodes[n].values.items()))
    load = Table(title="load per ID", expand=False)
    for c in ("ID", "load", "frames"):
        load.add_column(c, justify="right")
    for k, v, c in tr.load.top(10):
        load.add_row(f"{k & 0x1FFFFFFF:03X}", f"{100 * v:.2f} %", str(c))
    ev = Table(title="SDO, EMCY, NMT (latest)", expand=True)
    ev.add_column("event")
    for line in list(tr.events)[-12:]:
        ev.add_row(line)
    return Group(head, nodes, vals, load, ev)


def _run_live_rich(ns, tr: Traffic, reader: BusReader, source: str) -> int:
    from rich.live import Live

    t_start = time.monotonic()
    last_draw = 0.0
    try:
        with Live(_render(tr, source), refresh_per_second=2, screen=True) as live:
            while not _stop_check(ns, tr, t_start):
                _feed_batch(ns, tr, reader, (), None)
                if time.monotonic() - last_draw >= 0.5:  # the view at its own pace
                    live.update(_render(tr, source))
                    last_draw = time.monotonic()
    except KeyboardInterrupt:
        pass
    _account(tr, reader)
    print("\n".join(tr.summary_lines()))
    return 0
