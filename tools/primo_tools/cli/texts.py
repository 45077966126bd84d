"""The meanings a CANopen engineer looks up: EMCY error codes (CiA 301 and
CiA 402 classes, and the codes primo-plant sends), statusword bits, NMT
states, modes of operation, SDO abort codes (canopen's table)."""

from __future__ import annotations

from canopen.profiles.p402 import OperationMode, State402
from canopen.sdo.exceptions import SdoAbortedError

#: exact EMCY codes (CiA 301 Table 21, CiA 402 annex; primo-plant's in plant/drive/README.md)
EMCY_CODES = {
    0x0000: "error reset or no error",
    0x1000: "generic error",
    0x2310: "continuous over-current",
    0x3210: "DC link over-voltage",
    0x3220: "DC link under-voltage",
    0x4310: "excess drive temperature",
    0x5000: "device hardware",
    0x5530: "EEPROM / data storage",
    0x6100: "internal software (non-finite SYNC time or step length)",
    0x6320: "parameter error",
    0x7305: "incremental sensor 1 fault (encoder: non-finite or absurd measurement)",
    0x7500: "communication",
    0x8110: "CAN overrun (objects lost)",
    0x8120: "CAN in error passive mode",
    0x8130: "life guard error or heartbeat error",
    0x8140: "recovered from bus off",
    0x8150: "CAN-ID collision",
    0x8210: "PDO not processed due to length error",
    0x8220: "PDO length exceeded",
    0x8250: "RPDO timeout",
    0x8611: "following error",
    0x8612: "reference limit",
    0xFF00: "device specific (non-finite set-point)",
}

#: EMCY code classes by the high byte / nibble (CiA 301 Table 21)
EMCY_CLASSES = [
    (0xFF00, 0x1000, "generic error"),
    (0xF000, 0x2000, "current"),
    (0xF000, 0x3000, "voltage"),
    (0xF000, 0x4000, "temperature"),
    (0xFF00, 0x5000, "device hardware"),
    (0xF000, 0x6000, "device software"),
    (0xFF00, 0x7000, "additional modules"),
    (0xF000, 0x7000, "additional modules"),
    (0xFF00, 0x8100, "communication"),
    (0xFF00, 0x8200, "protocol error"),
    (0xFF00, 0x8600, "positioning controller"),
    (0xF000, 0x8000, "monitoring"),
    (0xFF00, 0x9000, "external error"),
    (0xFF00, 0xF000, "additional functions"),
    (0xFF00, 0xFF00, "device specific"),
]

#: error register 0x1001 bits
ERROR_REGISTER_BITS = ["generic", "current", "voltage", "temperature", "communication",
                       "device profile", "reserved", "manufacturer"]


def emcy_text(code: int) -> str:
    if code in EMCY_CODES:
        return EMCY_CODES[code]
    for mask, value, text in EMCY_CLASSES:
        if code & mask == value:
            return f"{text} (0x{code:04X})"
    return f"unknown error code 0x{code:04X}"


def error_register_text(reg: int) -> str:
    bits = [n for i, n in enumerate(ERROR_REGISTER_BITS) if reg & (1 << i)]
    return ",".join(bits) if bits else "none"


def emcy_describe(data: bytes) -> str:
    """One line for an EMCY payload (code, error register, vendor bytes)."""
    if len(data) < 3:
        return f"malformed EMCY ({len(data)} bytes)"
    code = int.from_bytes(data[0:2], "little")
    reg = data[2]
    vendor = bytes(data[3:8])
    s = f"0x{code:04X} {emcy_text(code)}; error register 0x{reg:02X} ({error_register_text(reg)})"
    if any(vendor):
        s += f"; vendor {vendor.hex().upper()}"
    return s


#: CiA 402 statusword bits (0x6041)
STATUSWORD_BITS = [
    "ready to switch on", "switched on", "operation enabled", "fault", "voltage enabled",
    "quick stop", "switch on disabled", "warning", "manufacturer specific", "remote",
    "target reached", "internal limit active", "set-point acknowledge / following",
    "following error", "manufacturer specific 14", "manufacturer specific 15",
]
#: bits whose meaning is the 0 value (quick stop is active low)
STATUSWORD_ACTIVE_LOW = {5: "quick stop active"}


def drive_state(statusword: int) -> str:
    """The CiA 402 power state of a statusword (canopen's masks)."""
    for state, (mask, value) in State402.SW_MASK.items():
        if statusword & mask == value:
            return state
    return "UNKNOWN"


def statusword_bits(statusword: int) -> list[str]:
    out = []
    for i, name in enumerate(STATUSWORD_BITS):
        if statusword & (1 << i):
            out.append(f"{i} {name}")
    return out


MODES = dict(OperationMode.CODE2NAME)
MODE_ALIASES = {"csp": 8, "csv": 9, "cst": 10, "pp": 1, "pv": 3, "pt": 4, "hm": 6, "ip": 7,
                "vl": 2}


def mode_name(code: int) -> str:
    return MODES.get(code, f"mode {code}")


def parse_mode(text: str) -> int:
    t = text.strip().lower()
    if t in MODE_ALIASES:
        return MODE_ALIASES[t]
    for code, name in MODES.items():
        if name.lower() == t.replace("-", " ").replace("_", " "):
            return code
    try:
        return int(t, 0)
    except ValueError:
        raise ValueError(f'unknown mode "{text}" (csp, csv, cst, pp, pv, pt, hm, ip, vl, '
                         'a name such as "CYCLIC SYNCHRONOUS POSITION", or a number)') from None


NMT_STATES = {0x00: "BOOT-UP", 0x04: "STOPPED", 0x05: "OPERATIONAL", 0x7F: "PRE-OPERATIONAL"}
NMT_COMMANDS = {0x01: "start", 0x02: "stop", 0x80: "preop", 0x81: "reset", 0x82: "reset-comm"}


def nmt_state_name(b: int) -> str:
    return NMT_STATES.get(b & 0x7F, f"state 0x{b:02X}")


def sdo_abort_text(code: int) -> str:
    return SdoAbortedError.CODES.get(code, "unknown abort code")
