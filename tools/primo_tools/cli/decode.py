"""The PDO layout of the cell and the decoding of CANopen traffic.

A layout is every node's PDOs (COB-ID, mapped objects with their bit
positions), read from the nodes over SDO (the active mapping) or taken from
the EDS defaults, each mapped object scaled to engineering units:

  position (0x6062 0x6064 0x607A 0x60F4)  rad    units x 2 pi / feed (0x6092:1 / 0x6092:2)
  velocity (0x606C 0x60FF 0x60B1)         rad/s  the same factor, per s
  torque   (0x6071 0x6074 0x6077 0x60B2)  N m    per mille x rated torque 0x6076 (motor side)
  F/T 0x2000:1-3 / :4-6                    N / N m  mN / mN m x 1e-3
  distance 0x2100 (um)  0x2102 (m)         mm

`primo monitor`, `primo dbc` and `primo plot` share it, so that the DBC
decodes a log to the values the monitor shows.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass, field
from typing import Callable, Optional

from canopen.objectdictionary import ODVariable
from canopen.objectdictionary import datatypes as dt

from . import texts
from ..simbus import fd_frame_length

POSITION = {0x6062, 0x6064, 0x607A, 0x60F4}
VELOCITY = {0x606C, 0x60FF, 0x60B1}
TORQUE = {0x6071, 0x6074, 0x6077, 0x60B2}

_FMT = {dt.INTEGER8: "b", dt.INTEGER16: "h", dt.INTEGER32: "i", dt.INTEGER64: "q",
        dt.UNSIGNED8: "B", dt.UNSIGNED16: "H", dt.UNSIGNED32: "I", dt.UNSIGNED64: "Q",
        dt.REAL32: "f", dt.REAL64: "d", dt.BOOLEAN: "?"}


@dataclass
class Field:
    node: int
    index: int
    sub: int
    name: str          # the EDS parameter name
    signal: str        # the DBC signal name, e.g. N1_PositionActualValue
    start: int         # bit offset in the payload (little-endian, Intel)
    bits: int
    signed: bool
    is_float: bool
    scale: float
    unit: str

    def raw(self, data: bytes) -> Optional[float]:
        nbytes = (self.start + self.bits + 7) // 8
        if len(data) < nbytes:
            return None
        if self.is_float:
            chunk = bytes(data[self.start // 8:self.start // 8 + self.bits // 8])
            return struct.unpack("<f" if self.bits == 32 else "<d", chunk)[0]
        v = (int.from_bytes(bytes(data), "little") >> self.start) & ((1 << self.bits) - 1)
        if self.signed and v >> (self.bits - 1):
            v -= 1 << self.bits
        return v

    def value(self, data: bytes) -> Optional[float]:
        r = self.raw(data)
        return None if r is None else r * self.scale if self.scale != 1 else r


@dataclass
class Pdo:
    node: int
    kind: str          # "TPDO" or "RPDO"
    num: int           # 1..512
    cob_id: int
    fields: list = field(default_factory=list)
    length: int = 0    # bytes

    @property
    def name(self) -> str:
        return f"N{self.node}_{self.kind}{self.num}"

    def raws(self, data: bytes) -> list:
        """The raw value of every field (None where the frame is too short).
        Byte-aligned layouts (all of the plant's) are unpacked in one struct call."""
        fmt = self.__dict__.get("_fmt")
        if fmt is None:
            fmt = self.__dict__["_fmt"] = _struct_of(self.fields) or ""
        if fmt and len(data) >= fmt.size:
            return list(fmt.unpack_from(data))
        return [f.raw(data) for f in self.fields]


_SIZES = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h", (32, False): "I",
          (32, True): "i", (64, False): "Q", (64, True): "q"}


def _struct_of(fields) -> Optional[struct.Struct]:
    fmt = "<"
    pos = 0
    for f in fields:
        if f.start % 8 or f.start < pos:
            return None
        fmt += "x" * ((f.start - pos) // 8)
        if f.is_float:
            c = {32: "f", 64: "d"}.get(f.bits)
        else:
            c = _SIZES.get((f.bits, f.signed))
        if c is None:
            return None
        fmt += c
        pos = f.start + f.bits
    return struct.Struct(fmt) if fields else None


def camel(name: str) -> str:
    words = re.findall(r"[A-Za-z0-9]+", name)
    return "".join(w[:1].upper() + w[1:] for w in words) or "Object"


def _unit_of(index: int, sub: int, getter) -> tuple[float, str]:
    if index in POSITION or index in VELOCITY:
        try:
            num, den = getter(0x6092, 1), getter(0x6092, 2)
            k = 2 * math.pi * den / num if num else 1.0
        except LookupError:
            k = 1.0
        return k, ("rad" if index in POSITION else "rad/s")
    if index in TORQUE:
        try:
            rated_mnm = getter(0x6076, 0)
        except LookupError:
            return 1.0, "permille"
        return rated_mnm / 1e6, "N m"
    if index == 0x2000:
        return 1e-3, ("N" if sub <= 3 else "N m")
    if index == 0x2001:
        return 1.0, ("N" if sub <= 3 else "N m")
    if index == 0x2100:
        return 1e-3, "mm"
    if index == 0x2102:
        return 1e3, "mm"
    return 1.0, ""


def _od_var(od, index, sub) -> Optional[ODVariable]:
    if index not in od:
        return None
    obj = od[index]
    if isinstance(obj, ODVariable):
        return obj if sub == 0 else None
    try:
        return obj[sub]
    except KeyError:
        return None


def node_pdos(node: int, od, getter: Callable[[int, int], int]) -> list[Pdo]:
    """The PDOs of one node; getter(index, sub) gives an object's value
    (from the node over SDO or the EDS default), LookupError if absent."""
    out = []
    for kind, com0, map0 in (("RPDO", 0x1400, 0x1600), ("TPDO", 0x1800, 0x1A00)):
        for n in range(512):
            if com0 + n not in od:
                if n >= 4:
                    break
                continue
            try:
                cob = getter(com0 + n, 1)
            except LookupError:
                continue
            if cob & 0x80000000:
                continue  # not valid
            try:
                count = getter(map0 + n, 0)
            except LookupError:
                continue
            pdo = Pdo(node, kind, n + 1, cob & 0x1FFFFFFF)
            bit = 0
            for s in range(1, min(count, 64) + 1):
                entry = getter(map0 + n, s)
                idx, sub, bits = entry >> 16, (entry >> 8) & 0xFF, entry & 0xFF
                var = _od_var(od, idx, sub)
                if var is None:  # a dummy mapping or an unknown object: a gap
                    bit += bits
                    continue
                scale, unit = _unit_of(idx, sub, getter)
                name = var.name
                if unit:  # the EDS name's own unit, e.g. "Fx (mN)", gives way to ours
                    name = re.sub(r"\s*\([^)]*\)\s*$", "", name) or var.name
                pdo.fields.append(Field(
                    node, idx, sub, name, f"N{node}_{camel(name)}", bit, bits,
                    var.data_type in dt.SIGNED_TYPES, var.data_type in dt.FLOAT_TYPES,
                    scale, unit))
                bit += bits
            pdo.length = (bit + 7) // 8
            out.append(pdo)
    return out


def eds_getter(od):
    def get(index, sub):
        var = _od_var(od, index, sub)
        if var is None or var.default is None:
            raise LookupError((index, sub))
        return int(var.default)
    return get


def sdo_getter(rn, od):
    """Values read from the node over SDO (objects the node lacks: LookupError)."""
    from canopen.sdo.exceptions import SdoAbortedError

    cache: dict = {}

    def get(index, sub):
        if (index, sub) not in cache:
            cache[(index, sub)] = _get(index, sub)
        return cache[(index, sub)]

    def _get(index, sub):
        var = _od_var(od, index, sub)
        try:
            raw = rn.sdo.upload(index, sub)
        except SdoAbortedError:
            raise LookupError((index, sub)) from None
        if var is not None:
            return int(var.decode_raw(raw))
        return int.from_bytes(raw, "little")
    return get


@dataclass
class Layout:
    pdos: dict = field(default_factory=dict)   # cob_id -> Pdo
    ods: dict = field(default_factory=dict)    # node -> ObjectDictionary
    source: dict = field(default_factory=dict)  # node -> "sdo" / "eds"
    getters: dict = field(default_factory=dict)  # node -> the getter its PDOs came from
    written: dict = field(default_factory=dict)  # node -> {(index, sub): value} seen on the bus

    def add(self, node: int, od, pdos: list[Pdo], source: str, getter: Callable[[int, int], int]) -> None:
        self.ods[node] = od
        self.source[node] = source
        self.getters[node] = getter
        for p in pdos:
            self.pdos[p.cob_id] = p

    def pdo_param_seen(self, node: int, index: int, sub: int, value: int) -> bool:
        """A PDO communication or mapping parameter (0x1400..0x1BFF) whose
        value an SDO transfer on the bus showed: a confirmed download (the
        master configuring the node) or an upload's answer (the master
        reading it back). The node's PDOs are built anew from what was seen
        over what they came from (the EDS or the node). False when the node
        or the object is not one the layout knows, or nothing changed."""
        if not 0x1400 <= index <= 0x1BFF or node not in self.ods:
            return False
        w = self.written.setdefault(node, {})
        if w.get((index, sub)) == value:
            return False
        w[(index, sub)] = value
        base = self.getters[node]

        def get(i, s):
            if (i, s) in w:
                return w[(i, s)]
            try:
                return base(i, s)
            except LookupError:
                raise
            except Exception:  # e.g. a node no longer asked over SDO
                raise LookupError((i, s)) from None
        for cob in [c for c, p in self.pdos.items() if p.node == node]:
            del self.pdos[cob]
        for p in node_pdos(node, self.ods[node], get):
            self.pdos[p.cob_id] = p
        return True


def format_number(v: float) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, int):
        return str(v)
    return f"{v:.9g}"


def format_fields(pdo: Pdo, data: bytes, raws: Optional[list] = None) -> str:
    parts = []
    for f, raw in zip(pdo.fields, raws if raws is not None else pdo.raws(data)):
        if raw is None:
            parts.append(f"{f.name}=<short>")
            continue
        v = raw * f.scale if f.scale != 1 else raw
        s = f"{f.name}={format_number(v)}" + (f" {f.unit}" if f.unit else "")
        if f.index == 0x6041:
            s += f" [0x{int(raw):04X} {texts.drive_state(int(raw))}]"
        elif f.index == 0x6040:
            s += f" [0x{int(raw):04X}]"
        elif f.index in (0x6060, 0x6061):
            s += f" [{texts.mode_name(int(raw))}]"
        elif f.index == 0x603F and raw:
            s += f" [{texts.emcy_text(int(raw))}]"
        parts.append(s)
    if len(data) != pdo.length and len(data) != fd_frame_length(pdo.length):
        parts.append(f"(length {len(data)}, mapping says {pdo.length})")
    return "; ".join(parts)

