"""Bus load: the exact length of a frame on the wire, and a sliding window of it.

The bit stream is built field by field (ISO 11898-1) and stuffed as a
transmitter stuffs it, so a frame's length includes the stuff bits of its
real content — the model of primo-bus (fieldbus_sim/include/simbus/bittime.h),
which `canbusload -e` approximates the same way: classic frames are stuffed
from SOF to the last CRC-15 bit (CRC over the unstuffed bits); FD frames
dynamically up to the last data bit, then a fixed stuff bit, the stuff count
and the CRC-17/21 with a fixed stuff bit after every 4th bit. Then 13 bits:
CRC delimiter, ACK slot and delimiter, EOF, intermission. With BRS the bits
after BRS up to the last CRC bit run at the data bit rate.
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass

import can

from ..simbus import FD_LENGTHS

TAIL_BITS = 13


_RUNS = re.compile(r"0+|1+")


def _crc15_table() -> list[int]:
    t = []
    for byte in range(256):
        crc = byte << 7
        for _ in range(8):
            crc = ((crc << 1) ^ 0x4599) if crc & 0x4000 else crc << 1
            crc &= 0x7FFF
        t.append(crc)
    return t


_CRC15 = _crc15_table()


def _crc15(bits: str) -> int:
    """CRC-15 (poly 0x4599, init 0) of a bit string. With init 0 leading zero
    bits change nothing, so the string is padded in front to whole bytes and
    taken a byte at a time."""
    pad = -len(bits) % 8
    value = int(bits, 2) if bits else 0
    data = value.to_bytes((len(bits) + pad) // 8, "big")
    crc = 0
    for byte in data:
        crc = ((crc << 8) & 0x7FFF) ^ _CRC15[((crc >> 7) ^ byte) & 0xFF]
    return crc


def _stuff_count(bits: str, drop_final: bool = False) -> int:
    """Number of dynamic stuff bits a transmitter inserts in bits: per run of
    equal bits, one after every 5 (counting a stuff bit of the same value that
    precedes the run). With drop_final, a stuff bit due right after the last
    bit is not counted (FD: the first fixed stuff bit takes its place)."""
    count = 0
    carry = 0
    k = 0
    r = 0
    for m in _RUNS.finditer(bits):
        r = m.end() - m.start()
        k = (r + carry) // 5
        count += k
        carry = 1 if k and (r + carry) % 5 == 0 else 0
    if drop_final and carry:
        count -= 1
    return count


@dataclass(frozen=True)
class FrameBits:
    nominal: int
    data: int

    def seconds(self, bitrate: int, dbitrate: int) -> float:
        return self.nominal / bitrate + (self.data / dbitrate if self.data else 0.0)

    @property
    def total(self) -> int:
        return self.nominal + self.data


def _bin(value: int, n: int) -> str:
    return format(value, f"0{n}b") if n else ""


def _data_bits(data: bytes) -> str:
    return _bin(int.from_bytes(data, "big"), 8 * len(data)) if data else ""


_CACHE: dict = {}


def frame_bits(msg: can.Message) -> FrameBits:
    """Exact on-the-wire bits of a frame (nominal-rate and data-rate parts)."""
    if msg.is_error_frame:
        return FrameBits(17, 0)
    data = bytes(msg.data or b"")
    key = (msg.arbitration_id, msg.is_extended_id, msg.is_remote_frame, msg.is_fd,
           msg.bitrate_switch, msg.error_state_indicator, msg.dlc if msg.is_remote_frame else 0, data)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    fb = _frame_bits(msg, data)
    if len(_CACHE) > 8192:  # frames repeat (SYNC, heartbeats, a drive at rest); bounded
        _CACHE.clear()
    _CACHE[key] = fb
    return fb


def _frame_bits(msg: can.Message, data: bytes) -> FrameBits:
    ident = msg.arbitration_id
    if msg.is_fd:
        n = len(data)
        dlc = next(i for i, ln in enumerate(FD_LENGTHS) if ln >= n)
        data = data + bytes(FD_LENGTHS[dlc] - n)
        if msg.is_extended_id:
            head = "0" + _bin(ident >> 18, 11) + "11" + _bin(ident & 0x3FFFF, 18)
        else:
            head = "0" + _bin(ident, 11) + "0"  # RRS
        head += "010"  # standard: IDE, FDF, res; extended: RRS, FDF, res
        brs = 1 if msg.bitrate_switch else 0
        head_until_brs = head + str(brs)
        rest = ("1" if msg.error_state_indicator else "0") + _bin(dlc, 4) + _data_bits(data)
        stuff_head = _stuff_count(head_until_brs)
        stuff_all = _stuff_count(head_until_brs + rest, drop_final=True)
        crcw = 17 if len(data) <= 16 else 21
        fixed = 1 + (4 + crcw) // 4
        after_brs = (len(rest) + stuff_all - stuff_head) + fixed + 4 + crcw
        before = len(head_until_brs) + stuff_head
        if brs:
            return FrameBits(before + TAIL_BITS, after_brs)
        return FrameBits(before + after_brs + TAIL_BITS, 0)
    # classic
    rtr = "1" if msg.is_remote_frame else "0"
    dlc = msg.dlc if msg.is_remote_frame else len(data)
    if msg.is_extended_id:
        stream = "0" + _bin(ident >> 18, 11) + "11" + _bin(ident & 0x3FFFF, 18) + rtr + "00"
    else:
        stream = "0" + _bin(ident, 11) + rtr + "00"
    stream += _bin(min(dlc, 15), 4)
    if rtr == "0":
        stream += _data_bits(data)
    stream += _bin(_crc15(stream), 15)
    return FrameBits(len(stream) + _stuff_count(stream) + TAIL_BITS, 0)


class LoadWindow:
    """Bus time used over the last `window` seconds, total and per ID."""

    def __init__(self, bitrate: int, dbitrate: int, window: float = 1.0) -> None:
        self.bitrate, self.dbitrate, self.window = bitrate, dbitrate, window
        self.q: deque = deque()
        self.busy = 0.0
        self.per_id: dict[int, float] = {}
        self.count_id: dict[int, int] = {}
        self.last = None

    def add(self, t: float, msg: can.Message) -> None:
        key = msg.arbitration_id | (0x80000000 if msg.is_extended_id else 0)
        s = frame_bits(msg).seconds(self.bitrate, self.dbitrate)
        self.q.append((t, key, s))
        self.busy += s
        self.per_id[key] = self.per_id.get(key, 0.0) + s
        self.count_id[key] = self.count_id.get(key, 0) + 1
        self.last = t
        self.expire(t)

    def expire(self, now: float) -> None:
        while self.q and self.q[0][0] <= now - self.window:
            _, key, s = self.q.popleft()
            self.busy -= s
            left = self.per_id[key] - s
            c = self.count_id[key] - 1
            if c <= 0:
                del self.per_id[key], self.count_id[key]
            else:
                self.per_id[key], self.count_id[key] = left, c

    def load(self) -> float:
        return max(0.0, self.busy) / self.window

    def top(self, n: int = 10) -> list[tuple[int, float, int]]:
        """(id key, load fraction, frames) of the busiest IDs."""
        items = sorted(self.per_id.items(), key=lambda kv: -kv[1])[:n]
        return [(k, v / self.window, self.count_id[k]) for k, v in items]
