"""``primo sdo``, ``primo nmt``, ``primo scan`` and ``primo drive``: one node
at a time, through the PyPI ``canopen`` package's SDO client and NMT master
(the object dictionaries from the EDS files)."""

from __future__ import annotations

import argparse
import contextlib
import queue
import re
import threading
import time
from typing import Iterator

import can
import canopen
from canopen.objectdictionary import datatypes as dt
from canopen.profiles.p402 import State402
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from . import texts
from .common import CliError, close_network, eds_for, load_od, open_bus, parse_node


@contextlib.contextmanager
def network(ns: argparse.Namespace) -> Iterator[canopen.Network]:
    bus, _ = open_bus(ns, receive_own_messages=False)
    net = canopen.Network(bus)
    try:
        net.connect()
    except BaseException:
        bus.shutdown()
        raise
    try:
        yield net
    finally:
        close_network(net)


def remote_node(net: canopen.Network, ns: argparse.Namespace, node: int) -> canopen.RemoteNode:
    od = load_od(eds_for(ns, node), node)
    rn = canopen.RemoteNode(node, od)
    rn.sdo.RESPONSE_TIMEOUT = float(ns.timeout)
    rn.sdo.MAX_RETRIES = 1  # one request, no repeat (canopen counts the first try)
    net.add_node(rn)
    return rn


# --- object lookup -----------------------------------------------------------------------

_IDX = re.compile(r"(?:0x)?([0-9A-Fa-f]{1,4})(?::(?:0x)?([0-9A-Fa-f]{1,2}))?")


def find_object(od, text: str):
    """An ODVariable by ``INDEX[:SUB]`` (hex) or by name (``Statusword``,
    ``Identity object:Product code``, ``Identity object:2``), case-insensitive."""
    m = _IDX.fullmatch(text.strip())
    if m and not _name_exists(od, text):
        index = int(m.group(1), 16)
        sub = int(m.group(2), 16) if m.group(2) is not None else None
        if index not in od:
            raise CliError(f"object 0x{index:04X} is not in the EDS of the node")
        obj = od[index]
        return _sub_of(obj, sub, f"0x{index:04X}")
    name, _, sub_text = text.partition(":") if not _name_exists(od, text) else (text, "", "")
    obj = _by_name(od, name.strip())
    if obj is None:
        raise CliError(f'no object named "{name.strip()}" in the EDS')
    if not sub_text:
        return _sub_of(obj, None, obj.name)
    sub_text = sub_text.strip()
    if isinstance(obj, canopen.objectdictionary.ODVariable):
        raise CliError(f'"{obj.name}" has no sub-indices')
    for sv in obj.values():
        if sv.name.lower() == sub_text.lower():
            return sv
    try:
        return _sub_of(obj, int(sub_text, 0), obj.name)
    except ValueError:
        raise CliError(f'"{obj.name}" has no sub-object "{sub_text}"') from None


def _name_exists(od, text: str) -> bool:
    return _by_name(od, text.strip()) is not None


def _by_name(od, name: str):
    low = name.lower()
    for obj in od.values():
        if obj.name.lower() == low:
            return obj
    return None


def _sub_of(obj, sub, label):
    if isinstance(obj, canopen.objectdictionary.ODVariable):
        if sub not in (None, 0):
            raise CliError(f"{label} is a variable: it has no sub-index {sub}")
        return obj
    if sub is None:
        raise CliError(f"{label} ({obj.name}) is a record/array: give a sub-index, "
                       f"e.g. {label}:1")
    try:
        return obj[sub]
    except KeyError:
        raise CliError(f"{label} ({obj.name}) has no sub-index {sub}") from None


def type_name(var) -> str:
    for name in dir(dt):
        if name.isupper() and getattr(dt, name) == var.data_type:
            return name
    return f"type 0x{var.data_type:04X}"


def format_value(var, raw: bytes) -> str:
    value = var.decode_raw(raw)
    if var.data_type in dt.INTEGER_TYPES:
        width = max(2, 2 * len(raw))
        s = f"{value} (0x{value & ((1 << (8 * len(raw))) - 1):0{width}X})" if raw else str(value)
        desc = var.value_descriptions.get(value) if var.value_descriptions else None
        if desc:
            s += f" {desc}"
        return s
    if var.data_type in (dt.VISIBLE_STRING, dt.UNICODE_STRING):
        return repr(value)
    if var.data_type in dt.FLOAT_TYPES:
        return repr(value)
    return bytes(raw).hex(" ").upper() or "(empty)"


def parse_value(var, text: str) -> bytes:
    try:
        if var.data_type in dt.INTEGER_TYPES:
            value = int(text, 0)
        elif var.data_type in dt.FLOAT_TYPES:
            value = float(text)
        elif var.data_type == dt.BOOLEAN:
            value = {"true": 1, "false": 0, "1": 1, "0": 0}[text.lower()]
        elif var.data_type in (dt.VISIBLE_STRING, dt.UNICODE_STRING):
            value = text
        else:
            return bytes.fromhex(text.replace(" ", ""))
        return var.encode_raw(value)
    except (ValueError, KeyError, OverflowError, TypeError) as exc:
        raise CliError(f'bad value "{text}" for {var.name} ({type_name(var)}): {exc}', 2) from None
    except Exception as exc:  # struct.error for values out of the type's range
        raise CliError(f'value "{text}" does not fit {var.name} ({type_name(var)}): {exc}', 2) from None


def label(var) -> str:
    return f"0x{var.index:04X}:{var.subindex:02X} {var.qualname if hasattr(var, 'qualname') else var.name}"


def sdo_error(exc: Exception, node: int, var, timeout: float) -> CliError:
    if isinstance(exc, SdoAbortedError):
        return CliError(f"node {node}: SDO abort 0x{exc.code:08X} on {label(var)}: "
                        f"{texts.sdo_abort_text(exc.code)}")
    if isinstance(exc, SdoCommunicationError):
        text = str(exc)
        if "No SDO response" in text:
            return CliError(f"node {node} did not answer (no SDO response within {timeout:g} s)")
        return CliError(f"node {node}: SDO failed on {label(var)}: {text}")
    return CliError(f"node {node}: {exc}")


def cmd_sdo(ns: argparse.Namespace) -> int:
    node = parse_node(ns.node)
    od = load_od(eds_for(ns, node), node)
    var = find_object(od, ns.object)
    if ns.action == "write" and ns.value is None:
        raise CliError("sdo write needs a VALUE", 2)
    if ns.action == "read" and ns.value is not None:
        raise CliError("sdo read takes no VALUE", 2)
    if ns.action == "write":
        data = parse_value(var, ns.value)
    with network(ns) as net:
        rn = remote_node(net, ns, node)
        try:
            if ns.action == "read":
                raw = rn.sdo.upload(var.index, var.subindex)
                kind = "expedited" if len(raw) <= 4 else "segmented"
                print(f"{label(var)} = {format_value(var, raw)}  [{type_name(var)}, {len(raw)} bytes, {kind}]")
            else:
                rn.sdo.download(var.index, var.subindex, data, force_segment=ns.segmented)
                kind = "segmented" if ns.segmented or len(data) > 4 else "expedited"
                print(f"{label(var)} := {format_value(var, data)}  [{type_name(var)}, {len(data)} bytes, {kind}]")
        except (SdoAbortedError, SdoCommunicationError) as exc:
            raise sdo_error(exc, node, var, ns.timeout) from None
    return 0


# --- NMT ------------------------------------------------------------------------------

NMT_CMD = {"start": 0x01, "stop": 0x02, "preop": 0x80, "reset": 0x81, "reset-comm": 0x82}
NMT_EXPECT = {"start": 0x05, "stop": 0x04, "preop": 0x7F, "reset": 0x00, "reset-comm": 0x00}


class HeartbeatWatch(can.Listener):
    """Collects heartbeats/boot-ups (0x700+id) as (node, state byte)."""

    def __init__(self) -> None:
        self.q: "queue.Queue[tuple[int, int]]" = queue.Queue()

    def on_message_received(self, msg: can.Message) -> None:
        if (not msg.is_extended_id and 0x701 <= msg.arbitration_id <= 0x77F and
                len(msg.data) >= 1 and not msg.is_remote_frame):
            self.q.put((msg.arbitration_id - 0x700, msg.data[0] & 0x7F))


def cmd_nmt(ns: argparse.Namespace) -> int:
    node = parse_node(ns.node, allow_all=True)
    with network(ns) as net:
        watch = HeartbeatWatch()
        net.notifier.add_listener(watch)
        t0 = time.monotonic()
        net.send_message(0x000, bytes([NMT_CMD[ns.command], node]))
        target = "all nodes" if node == 0 else f"node {node}"
        print(f"NMT {ns.command} -> {target}")
        if ns.no_wait:
            return 0
        want = NMT_EXPECT[ns.command]
        seen: dict[int, int] = {}
        deadline = t0 + ns.timeout
        while time.monotonic() < deadline:
            try:
                n, st = watch.q.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            if node in (0, n):
                if st == want or n not in seen:
                    seen[n] = st
                if node != 0 and st == want:
                    break
        if node != 0:
            if seen.get(node) == want:
                print(f"node {node}: {texts.nmt_state_name(want)} "
                      f"({time.monotonic() - t0:.3f} s)")
                return 0
            if node in seen:
                raise CliError(f"node {node} reports {texts.nmt_state_name(seen[node])}, "
                               f"not {texts.nmt_state_name(want)}, after {ns.timeout:g} s")
            raise CliError(f"node {node} did not answer (no heartbeat or boot-up within "
                           f"{ns.timeout:g} s; --no-wait sends without waiting)")
        if not seen:
            raise CliError(f"no node answered (no heartbeat or boot-up within {ns.timeout:g} s)")
        bad = 0
        for n in sorted(seen):
            ok = seen[n] == want
            bad += not ok
            print(f"node {n}: {texts.nmt_state_name(seen[n])}" + ("" if ok else "  (not confirmed)"))
        return 1 if bad else 0


# --- scan -------------------------------------------------------------------------------

def cmd_scan(ns: argparse.Namespace) -> int:
    lo, hi = 1, 127
    if ns.nodes:
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", ns.nodes)
        if not m:
            raise CliError(f'bad --nodes "{ns.nodes}" (expected N or N-M)', 2)
        lo = parse_node(m.group(1))
        hi = parse_node(m.group(2)) if m.group(2) else lo
    found: dict[int, bytes] = {}
    lock = threading.Lock()
    with network(ns) as net:
        def on_resp(cob_id, data, ts):
            if len(data) == 8 and data[0] & 0xE0 == 0x40 and data[1:4] == b"\x00\x10\x00":
                with lock:
                    found.setdefault(cob_id - 0x580, bytes(data[4:8]))

        for n in range(lo, hi + 1):
            net.subscribe(0x580 + n, on_resp)
        for n in range(lo, hi + 1):  # the request canopen's NodeScanner sends, per node
            net.send_message(0x600 + n, b"\x40\x00\x10\x00\x00\x00\x00\x00")
        time.sleep(ns.timeout)
        for n in range(lo, hi + 1):
            net.unsubscribe(0x580 + n, on_resp)
        if not found:
            raise CliError(f"no node answered an SDO read of 0x1000 on nodes {lo}..{hi} "
                           f"within {ns.timeout:g} s")
        print(f"{'node':>4}  {'device type':<10}  {'vendor':<10}  {'product':<10}  "
              f"{'revision':<10}  {'serial':<10}  name")
        for n in sorted(found):
            devtype = int.from_bytes(found[n], "little")
            rn = canopen.RemoteNode(n, canopen.ObjectDictionary())
            rn.sdo.RESPONSE_TIMEOUT = float(ns.timeout)
            net.add_node(rn)
            ident = []
            for sub in (1, 2, 3, 4):
                try:
                    ident.append(f"0x{int.from_bytes(rn.sdo.upload(0x1018, sub)[:4], 'little'):08X}")
                except (SdoAbortedError, SdoCommunicationError):
                    ident.append("-")
            try:
                name = rn.sdo.upload(0x1008, 0).decode("latin-1").rstrip("\0")
            except (SdoAbortedError, SdoCommunicationError):
                name = "-"
            profile = devtype & 0xFFFF
            print(f"{n:>4}  0x{devtype:08X}  {ident[0]:<10}  {ident[1]:<10}  {ident[2]:<10}  "
                  f"{ident[3]:<10}  {name}  (CiA {profile})")
    return 0


# --- drive ------------------------------------------------------------------------------

def _read(rn, index, sub, node, timeout):
    try:
        return rn.sdo.upload(index, sub)
    except (SdoAbortedError, SdoCommunicationError) as exc:
        var = rn.object_dictionary[index]
        if not isinstance(var, canopen.objectdictionary.ODVariable):
            var = var[sub]
        raise sdo_error(exc, node, var, timeout) from None


def _u(b: bytes) -> int:
    return int.from_bytes(b, "little")


def _s(b: bytes) -> int:
    return int.from_bytes(b, "little", signed=True)


def drive_status_lines(rn, node: int, timeout: float) -> list[str]:
    sw = _u(_read(rn, 0x6041, 0, node, timeout))
    mode = _s(_read(rn, 0x6061, 0, node, timeout))
    err = _u(_read(rn, 0x603F, 0, node, timeout))
    ferr = _s(_read(rn, 0x60F4, 0, node, timeout))
    fwin = _u(_read(rn, 0x6065, 0, node, timeout))
    feed = _read_feed(rn, node, timeout)
    nerr = _u(_read(rn, 0x1003, 0, node, timeout))
    last = _u(_read(rn, 0x1003, 1, node, timeout)) if nerr else 0
    lines = [
        f"node {node}: {texts.drive_state(sw)}",
        f"  statusword    0x{sw:04X}: " + (", ".join(texts.statusword_bits(sw)) or "no bit set"),
        f"  mode          {mode} {texts.mode_name(mode)}",
        f"  error code    0x{err:04X} {texts.emcy_text(err)}" if err else "  error code    0x0000 none",
        (f"  last EMCY     0x{last & 0xFFFF:04X} {texts.emcy_text(last & 0xFFFF)} "
         f"({nerr} in the history 0x1003)") if nerr else "  last EMCY     none (history 0x1003 empty)",
        f"  following err {ferr} units = {ferr * feed:.6g} rad (window "
        + ("off" if fwin == 0xFFFFFFFF else f"{fwin} units = {fwin * feed:.6g} rad") + ")",
    ]
    return lines


def _read_feed(rn, node, timeout) -> float:
    """rad per position unit from the feed constant 0x6092 (units per shaft revolution)."""
    import math
    num = _u(_read(rn, 0x6092, 1, node, timeout))
    den = _u(_read(rn, 0x6092, 2, node, timeout))
    return 2 * math.pi * den / num if num else float("nan")


DRIVE_TARGET = {"enable": "OPERATION ENABLED", "disable": "SWITCH ON DISABLED",
                "quick-stop": "QUICK STOP ACTIVE", "shutdown": "READY TO SWITCH ON",
                "switch-on": "SWITCHED ON"}


def _walk(rn, node, target: str, timeout: float, step_timeout: float) -> str:
    """Walks the CiA 402 state machine to target with canopen's transition table,
    the controlword written and the statusword read over SDO."""
    deadline = time.monotonic() + timeout
    for _ in range(16):  # the longest path has 4 steps; bounded against a drive that flips
        state = texts.drive_state(_u(_read(rn, 0x6041, 0, node, step_timeout)))
        if state == target:
            return state
        if state in ("FAULT", "FAULT REACTION ACTIVE") and target != "SWITCH ON DISABLED":
            raise CliError(f"node {node} is in {state}: run `primo drive {node} fault-reset` first")
        if (state, target) in State402.TRANSITIONTABLE:
            nxt = target
        elif target == "QUICK STOP ACTIVE":
            raise CliError(f"node {node}: quick stop is only possible from OPERATION ENABLED "
                           f"(the drive is {state})")
        elif state == "QUICK STOP ACTIVE" and target != "OPERATION ENABLED":
            nxt = "SWITCH ON DISABLED"
        else:
            nxt = State402.next_state_indirect(state)
            if nxt is None:
                raise CliError(f"node {node}: no path from {state} to {target}")
        cw = State402.TRANSITIONTABLE.get((state, nxt))
        if cw is None:
            raise CliError(f"node {node}: no transition from {state} to {nxt}")
        try:
            rn.sdo.download(0x6040, 0, cw.to_bytes(2, "little"))
        except (SdoAbortedError, SdoCommunicationError) as exc:
            raise sdo_error(exc, node, rn.object_dictionary[0x6040], step_timeout) from None
        while True:
            now_state = texts.drive_state(_u(_read(rn, 0x6041, 0, node, step_timeout)))
            if now_state != state:
                break
            if time.monotonic() > deadline:
                raise CliError(f"node {node} stayed in {state} after controlword 0x{cw:04X} "
                               f"for {timeout:g} s")
            time.sleep(0.005)
        if now_state in ("FAULT", "FAULT REACTION ACTIVE") and target != "SWITCH ON DISABLED":
            err = _u(_read(rn, 0x603F, 0, node, step_timeout))
            raise CliError(f"node {node} went to {now_state}: 0x{err:04X} {texts.emcy_text(err)}")
    raise CliError(f"node {node} did not reach {target}")


def cmd_drive(ns: argparse.Namespace) -> int:
    node = parse_node(ns.node)
    op = ns.operation
    if op == "mode":
        if ns.mode is None:
            raise CliError("drive mode needs MODE (csp, csv, cst, ... or a number)", 2)
        try:
            mode = texts.parse_mode(ns.mode)
        except ValueError as exc:
            raise CliError(str(exc), 2) from None
    elif ns.mode is not None:
        raise CliError(f"drive {op} takes no further argument (got {ns.mode!r})", 2)
    with network(ns) as net:
        rn = remote_node(net, ns, node)
        if 0x6041 not in rn.object_dictionary:
            raise CliError(f"node {node} is no CiA 402 drive (its EDS has no statusword 0x6041)")
        to = ns.timeout
        if op == "status":
            print("\n".join(drive_status_lines(rn, node, to)))
            return 0
        if op == "mode":
            supported = _u(_read(rn, 0x6502, 0, node, to))
            if 1 <= mode <= 10 and not supported & (1 << (mode - 1)):
                raise CliError(f"node {node} does not support {texts.mode_name(mode)} "
                               f"(supported drive modes 0x6502 = 0x{supported:08X})")
            try:
                rn.sdo.download(0x6060, 0, mode.to_bytes(1, "little", signed=True))
            except (SdoAbortedError, SdoCommunicationError) as exc:
                raise sdo_error(exc, node, rn.object_dictionary[0x6060], to) from None
            deadline = time.monotonic() + ns.wait
            while True:
                shown = _s(_read(rn, 0x6061, 0, node, to))
                if shown == mode:
                    print(f"node {node}: mode {mode} {texts.mode_name(mode)}")
                    return 0
                if time.monotonic() > deadline:
                    raise CliError(f"node {node}: 0x6061 shows {shown} {texts.mode_name(shown)}, "
                                   f"not {mode}, after {ns.wait:g} s")
                time.sleep(0.005)
        if op == "fault-reset":
            sw = _u(_read(rn, 0x6041, 0, node, to))
            state = texts.drive_state(sw)
            if state != "FAULT":
                print(f"node {node}: {state}, no fault to reset")
                return 0
            for cw in (0x0000, 0x0080):  # the rising edge of bit 7
                try:
                    rn.sdo.download(0x6040, 0, cw.to_bytes(2, "little"))
                except (SdoAbortedError, SdoCommunicationError) as exc:
                    raise sdo_error(exc, node, rn.object_dictionary[0x6040], to) from None
            deadline = time.monotonic() + ns.wait
            while True:
                sw = _u(_read(rn, 0x6041, 0, node, to))
                state = texts.drive_state(sw)
                if state != "FAULT":
                    print(f"node {node}: {state}")
                    return 0
                if time.monotonic() > deadline:
                    err = _u(_read(rn, 0x603F, 0, node, to))
                    raise CliError(f"node {node} stays in FAULT after the reset: "
                                   f"0x{err:04X} {texts.emcy_text(err)}")
                time.sleep(0.005)
        if op == "quick-stop":
            return _quick_stop(rn, node, ns.wait, to)
        state = _walk(rn, node, DRIVE_TARGET[op], ns.wait, to)
        print(f"node {node}: {state}")
        return 0


def _quick_stop(rn, node: int, wait: float, to: float) -> int:
    """Controlword quick stop (transition 11). With 0x605A = 1..4 the drive
    stops and goes on to SWITCH ON DISABLED by itself (transition 12); 5..8
    keep it in QUICK STOP ACTIVE, holding."""
    state = texts.drive_state(_u(_read(rn, 0x6041, 0, node, to)))
    if state == "QUICK STOP ACTIVE":
        print(f"node {node}: QUICK STOP ACTIVE (already)")
        return 0
    if state != "OPERATION ENABLED":
        raise CliError(f"node {node}: quick stop is only possible from OPERATION ENABLED "
                       f"(the drive is {state})")
    option = _s(_read(rn, 0x605A, 0, node, to))
    # 1..4: the drive stops, then disables by itself (transition 12); else it stays, holding
    final = "SWITCH ON DISABLED" if 1 <= option <= 4 else "QUICK STOP ACTIVE"
    try:
        rn.sdo.download(0x6040, 0, State402.CW_QUICK_STOP.to_bytes(2, "little"))
    except (SdoAbortedError, SdoCommunicationError) as exc:
        raise sdo_error(exc, node, rn.object_dictionary[0x6040], to) from None
    deadline = time.monotonic() + wait
    while True:
        state = texts.drive_state(_u(_read(rn, 0x6041, 0, node, to)))
        if state == final or state == "SWITCH ON DISABLED":
            break
        if state in ("FAULT", "FAULT REACTION ACTIVE"):
            err = _u(_read(rn, 0x603F, 0, node, to))
            raise CliError(f"node {node} went to {state}: 0x{err:04X} {texts.emcy_text(err)}")
        if time.monotonic() > deadline:
            raise CliError(f"node {node} is in {state} {wait:g} s after the quick stop, "
                           f"not {final} (quick stop option 0x605A = {option})")
        time.sleep(0.005)
    if state == "SWITCH ON DISABLED":
        print(f"node {node}: quick stop done, now SWITCH ON DISABLED "
              f"(quick stop option 0x605A = {option}: stop, then disable)")
    else:
        print(f"node {node}: QUICK STOP ACTIVE (quick stop option 0x605A = {option})")
    return 0
