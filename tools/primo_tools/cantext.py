"""CAN frames as can-utils text (the contract of hal/include/hal/can_text.h),
for python-can messages:

    cansend syntax   123#DEADBEEF  1F334455#1122  123#R  123#R3  123##1DEADBEEF
    candump -L line  (1700000000.123456) vcan0 123#DEADBEEF

Hex digits are written in upper case, as candump does.
"""

from __future__ import annotations

import re
from typing import Optional

import can

from .simbus import FD_LENGTHS

CAN_ERR_FLAG = 0x20000000
CANFD_BRS = 0x1
CANFD_ESI = 0x2

_FRAME = re.compile(r"^([0-9A-Fa-f]{3}|[0-9A-Fa-f]{8})#(.*)$")
_LOG = re.compile(r"^\((\d+)\.(\d+)\)\s+(\S+)\s+(\S+)(?:\s+[RT])?\s*$")


def format_frame(msg: can.Message) -> str:
    """cansend / candump -L text of a message."""
    if msg.is_error_frame:
        return f"{CAN_ERR_FLAG | msg.arbitration_id:08X}#{bytes(msg.data).hex().upper()}"
    ident = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
    if msg.is_remote_frame:
        return f"{ident}#R" + (f"{msg.dlc:X}" if 0 < msg.dlc <= 8 else "")
    data = bytes(msg.data).hex().upper()
    if msg.is_fd:
        fl = (CANFD_BRS if msg.bitrate_switch else 0) | (CANFD_ESI if msg.error_state_indicator else 0)
        return f"{ident}##{fl:X}{data}"
    return f"{ident}#{data}"


def parse_frame(text: str) -> can.Message:
    """python-can message of cansend syntax; ValueError with the reason."""
    s = text.strip()
    m = _FRAME.match(s)
    if not m:
        raise ValueError(f"not a CAN frame in cansend syntax: {text!r}")
    ident_s, rest = m.groups()
    ident = int(ident_s, 16)
    ext = len(ident_s) == 8
    err = False
    if ext and ident & CAN_ERR_FLAG:
        err, ext, ident = True, False, ident & 0x1FFFFFFF
    elif ext and ident > 0x1FFFFFFF:
        raise ValueError(f"extended id out of range in {text!r}")
    elif not ext and ident > 0x7FF:
        raise ValueError(f"standard id out of range in {text!r}")
    if rest.startswith("#"):
        body = rest[1:]
        if not body or body[0] not in "0123456789abcdefABCDEF":
            raise ValueError(f"FD frame without its flags nibble: {text!r}")
        fl = int(body[0], 16)
        data = _hex(body[1:], text)
        if len(data) not in FD_LENGTHS:
            raise ValueError(f"invalid CAN FD length {len(data)} in {text!r}")
        return can.Message(arbitration_id=ident, is_extended_id=ext, is_fd=True,
                           bitrate_switch=bool(fl & CANFD_BRS),
                           error_state_indicator=bool(fl & CANFD_ESI), data=data)
    if rest[:1] in ("R", "r"):
        dlc_s = rest[1:]
        if dlc_s and not re.fullmatch(r"[0-8]", dlc_s):
            raise ValueError(f"invalid remote-frame DLC in {text!r}")
        return can.Message(arbitration_id=ident, is_extended_id=ext, is_remote_frame=True,
                           dlc=int(dlc_s or "0"))
    data = _hex(rest, text)
    if err:
        return can.Message(arbitration_id=ident, is_extended_id=False, is_error_frame=True,
                           data=data, check=False)
    if len(data) > 8:
        raise ValueError(f"classic frame with {len(data)} bytes in {text!r}")
    return can.Message(arbitration_id=ident, is_extended_id=ext, data=data)


def _hex(s: str, whole: str) -> bytes:
    s = s.replace(".", "")
    if len(s) % 2 or not re.fullmatch(r"[0-9A-Fa-f]*", s):
        raise ValueError(f"bad hex data in {whole!r}")
    return bytes.fromhex(s)


def parse_log_line(line: str) -> tuple[float, str, can.Message]:
    """(timestamp, iface, message) of a candump -L line; ValueError if it is not one.
    A trailing direction token (R / T, as python-can writes) is accepted."""
    m = _LOG.match(line.strip())
    if not m:
        raise ValueError(f"not a candump -L line: {line!r}")
    sec, frac, iface, frame = m.groups()
    ts = float(f"{sec}.{frac}")
    msg = parse_frame(frame)
    msg.timestamp = ts
    msg.channel = iface
    return ts, iface, msg


def frame_text_of_log_line(line: str) -> Optional[str]:
    """The id#data part of a candump -L line, or None if the line is not one."""
    m = _LOG.match(line.strip())
    return m.group(4) if m else None
