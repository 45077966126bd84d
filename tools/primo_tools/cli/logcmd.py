"""``primo log`` (python-can's writers, a progress line) and ``primo replay``
(a log back onto a bus with its original timing, interface-name mapping)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import can

from .busreader import BusReader, drops_said
from .common import CliError, open_bus, parse_can_spec

WRITE_SUFFIXES = (".log", ".asc", ".blf", ".trc", ".csv", ".db", ".txt", ".mf4")


def add_log_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="output; its extension chooses the format")
    p.add_argument("--duration", type=float, default=None, help="stop after S s (wall clock)")
    p.add_argument("--count", type=int, default=None, help="stop after N frames")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--append", action="store_true", help="append to FILE (formats that can)")


def _progress(n: int, first: float | None, last: float | None, wall: float) -> str:
    dur = (last - first) if first is not None and last is not None else 0.0
    rate = n / wall if wall > 0 else 0.0
    return f"\rprimo log: {n} frames, {dur:.3f} s of bus time, {rate:.0f} frames/s   "


def cmd_log(ns: argparse.Namespace) -> int:
    path = Path(ns.file)
    suffix = "".join(path.suffixes[-2:]) if path.suffix == ".gz" else path.suffix.lower()
    if path.suffix.lower() not in WRITE_SUFFIXES and path.suffix.lower() != ".gz":
        raise CliError(f'cannot tell the format of "{path}": use one of '
                       f"{', '.join(WRITE_SUFFIXES)} (or .gz after one)", 2)
    if not path.parent.exists():
        raise CliError(f"no such directory: {path.parent}")
    bus, bc = open_bus(ns, receive_own_messages=False)
    reader = None
    try:
        try:
            writer = can.Logger(str(path), append=ns.append) if ns.append else can.Logger(str(path))
        except Exception as exc:
            raise CliError(f"cannot write {path} ({suffix}): {exc}") from None
        # the interface column: a primo hub's socket path is no interface name; "simbus" is
        # what primo-bus --log writes
        iface_name = "simbus" if bc.interface == "primo" else None
        # a thread drains the bus (the socket's 8 MiB buffer, the kernel's or the hub's drop
        # counter: busreader), the writer works here; what was lost is said at the end
        reader = BusReader(bus)
        n = 0
        first = last = None
        t0 = time.monotonic()
        next_print = t0 + 0.5
        tty = sys.stderr.isatty()
        interrupted = False

        def write(batch: list) -> bool:
            """Writes the batch up to --count; False once the count is reached."""
            nonlocal n, first, last
            for msg in batch:
                if ns.count is not None and n >= ns.count:
                    return False
                if iface_name is not None:
                    msg.channel = iface_name
                writer.on_message_received(msg)
                n += 1
                first = msg.timestamp if first is None else first
                last = msg.timestamp
            return ns.count is None or n < ns.count

        try:
            reader.start()
            while ns.count is None or n < ns.count:
                if ns.duration is not None and time.monotonic() - t0 >= ns.duration:
                    break
                if reader.error is not None:
                    raise CliError(f"the bus failed after {n} frames: {reader.error}") from None
                if not write(reader.get(0.1)):
                    break
                now = time.monotonic()
                if not ns.quiet and now >= next_print:
                    line = _progress(n, first, last, now - t0)
                    sys.stderr.write(line if tty else line.strip("\r ") + "\n")
                    sys.stderr.flush()
                    next_print = now + (0.5 if tty else 5.0)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            reader.stop()
            try:  # what the reader had taken off the bus goes into the file too
                while write(reader.get(0)) and reader.waiting:
                    pass
            except KeyboardInterrupt:
                interrupted = True
            writer.stop()
        lost = reader.dropped()
        lost_text = drops_said(lost, reader.source)
        if reader.monitor_drops:
            lost_text += f"; {reader.monitor_drops} dropped by primo log (it fell behind)"
        if not ns.quiet:
            sys.stderr.write(_progress(n, first, last, time.monotonic() - t0).strip("\r ")
                             + f" -> {path}" + (" (interrupted)" if interrupted else "")
                             + f"; {lost_text}\n")
        elif lost or reader.monitor_drops:
            sys.stderr.write(f"primo log: {lost_text}\n")
        return 0
    finally:
        if reader is not None:
            reader.stop()
        bus.shutdown()


def add_replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG", help="log file (.log candump -L, .asc, .blf, .trc, .csv)")
    p.add_argument("--map", metavar="NAME=SPEC|-", action="append", default=[],
                   help="frames logged on interface NAME go to the bus SPEC (simbus:PATH, "
                        "socketcan:IF), or are dropped with -; repeatable")
    p.add_argument("--speed", type=float, default=1.0,
                   help="time scale: 2 plays twice as fast; 0 sends as fast as possible")
    p.add_argument("--skip", type=float, default=None,
                   help="gaps longer than S s are cut to S s")
    p.add_argument("--loop", type=int, default=1, help="play the log N times (default 1)")


def cmd_replay(ns: argparse.Namespace) -> int:
    from .logfile import LogTruncated, read_log

    if ns.speed < 0:
        raise CliError("--speed must be >= 0", 2)
    routes: dict[str, object] = {}
    specs: dict[str, str] = {}
    for item in ns.map:
        if "=" not in item:
            raise CliError(f'bad --map "{item}" (expected NAME=SPEC or NAME=-)', 2)
        name, spec = item.split("=", 1)
        specs[name] = spec
        if spec != "-":
            parse_can_spec(spec)
    # read the whole log first: a bad log fails before anything is sent
    msgs = []
    truncated = None
    try:
        for m in read_log(ns.log):
            msgs.append(m)
    except LogTruncated as exc:
        truncated = exc
    buses = []
    default_bus = None
    try:
        need_default = any(str(m.channel) not in specs for m in msgs)
        if need_default:
            default_bus, _ = open_bus(ns)
            buses.append(default_bus)
        for name, spec in specs.items():
            if spec == "-":
                routes[name] = None
            else:
                sub = argparse.Namespace(can_spec=spec)
                b, _ = open_bus(sub)
                buses.append(b)
                routes[name] = b
        sent = dropped = 0
        t_start = time.monotonic()
        try:
            for _ in range(max(1, ns.loop)):
                base_log = msgs[0].timestamp if msgs else 0.0
                base_wall = time.monotonic()
                shift = 0.0
                prev = base_log
                for m in msgs:
                    gap = m.timestamp - prev
                    if ns.skip is not None and gap > ns.skip:
                        shift += gap - ns.skip
                    prev = m.timestamp
                    if ns.speed > 0:
                        due = base_wall + (m.timestamp - base_log - shift) / ns.speed
                        delay = due - time.monotonic()
                        if delay > 0:
                            time.sleep(delay)
                    ch = str(m.channel)
                    bus = routes[ch] if ch in routes else default_bus
                    if bus is None:
                        dropped += 1
                        continue
                    out = can.Message(arbitration_id=m.arbitration_id, is_extended_id=m.is_extended_id,
                                      is_remote_frame=m.is_remote_frame, is_fd=m.is_fd,
                                      bitrate_switch=m.bitrate_switch,
                                      error_state_indicator=m.error_state_indicator,
                                      dlc=m.dlc, data=m.data, check=False)
                    if m.is_error_frame:
                        dropped += 1
                        continue
                    try:
                        bus.send(out, timeout=1.0)
                    except can.CanError as exc:
                        raise CliError(f"send failed after {sent} frames: {exc}") from None
                    sent += 1
        except KeyboardInterrupt:
            print(f"primo replay: interrupted after {sent} frames", file=sys.stderr)
            return 130
        print(f"primo replay: {sent} frames sent, {dropped} dropped, "
              f"{time.monotonic() - t_start:.3f} s", file=sys.stderr)
        if truncated is not None:
            raise truncated
        return 0
    finally:
        for b in buses:
            b.shutdown()
