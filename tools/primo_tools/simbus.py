"""Client of the simbus hub protocol (fieldbus_sim/include/simbus/proto.h).

The hub (``primo-bus``) listens on a Unix-domain SOCK_SEQPACKET socket; one
datagram is one message: a 16-byte little-endian header

    u8 type, u8 flags, u8 len, u8 reserved, u32 id, u64 ts_ns

followed by ``len`` payload bytes (STATS: the rest of the datagram).

This module knows nothing of python-can; :mod:`primo_tools.can_interface`
builds the python-can bus on top of it.
"""

from __future__ import annotations

import collections
import dataclasses
import errno
import json
import os
import select
import socket
import stat
import struct
import time
from typing import Deque, Optional, Union

VERSION = 1
HDR = struct.Struct("<BBBBIQ")
HDR_SIZE = HDR.size  # 16
MAX_PAYLOAD = 64
MAX_MSG = HDR_SIZE + MAX_PAYLOAD
MAX_STATS_MSG = 65536
MAX_NAME = 64
BYE_WAIT_S = 5.0  # close(): longest wait for the hub's BYE (it comes once our frames are out)

# message types
MSG_HELLO = 0x01
MSG_TX = 0x02
MSG_ADVANCE = 0x03
MSG_STATS_REQ = 0x04
MSG_FLUSH = 0x05
MSG_BYE = 0x0F
MSG_WELCOME = 0x81
MSG_RX = 0x82
MSG_STATE = 0x85
MSG_STATS = 0x86
MSG_FLUSHED = 0x87
MSG_DROPPED = 0x88

# BYE reasons (id of a BYE from the hub)
BYE_ORDERLY = 0
BYE_FULL = 1
BYE_NO_HELLO = 2
BYE_STALLED = 3
BYE_SHUTDOWN = 4
BYE_REASONS = {
    BYE_ORDERLY: "the hub ended the session",
    BYE_FULL: "hub full: every client slot is in use (64 clients)",
    BYE_NO_HELLO: "the hub dropped this client (no HELLO in time)",
    BYE_STALLED: "the hub dropped this client: it read nothing while the bus waited for it",
    BYE_SHUTDOWN: "the hub stopped",
}

HELLO_RECV_OWN = 0x01

# frame flags (hal/include/hal/can.h)
FLAG_EFF = 0x01
FLAG_RTR = 0x02
FLAG_FD = 0x04
FLAG_BRS = 0x08
FLAG_ESI = 0x10
FLAG_ERR = 0x20
FLAG_WIRE_MASK = 0x1F

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def fd_frame_length(n: int) -> int:
    """The length of the CAN FD frame that carries n bytes (the rest padding):
    a 25-byte PDO goes in a 32-byte frame."""
    return next((k for k in FD_LENGTHS if k >= n), n)

# enum hal_can_state
STATE_ERROR_ACTIVE = 0
STATE_ERROR_WARNING = 1
STATE_ERROR_PASSIVE = 2
STATE_BUS_OFF = 3
STATE_STOPPED = 4
STATE_NAMES = {
    STATE_ERROR_ACTIVE: "error-active",
    STATE_ERROR_WARNING: "error-warning",
    STATE_ERROR_PASSIVE: "error-passive",
    STATE_BUS_OFF: "bus-off",
    STATE_STOPPED: "stopped",
}


class SimbusError(Exception):
    """Any failure talking to the hub."""


class SimbusConnectError(SimbusError):
    """The hub cannot be reached or refused the session."""


class SimbusProtocolError(SimbusError):
    """The peer sent something that is not simbus protocol version 1."""


class SimbusClosed(SimbusError):
    """The hub closed the session (BYE or end of connection)."""


class SimbusHubFull(SimbusConnectError):
    """Every client slot of the hub is in use."""


@dataclasses.dataclass
class Frame:
    """A CAN frame as carried by TX / RX messages."""

    id: int
    flags: int = 0
    data: bytes = b""
    ts_ns: int = 0
    #: for remote requests (FLAG_RTR): the requested length; else len(data)
    length: Optional[int] = None

    @property
    def len(self) -> int:
        return len(self.data) if self.length is None else self.length


@dataclasses.dataclass
class Welcome:
    client_index: int
    bitrate: int
    dbitrate: int
    bus_time_ns: int
    #: wall-clock time (ns since 1970) of bus time 0; 0 from an older hub
    epoch_ns: int = 0


@dataclasses.dataclass
class StateChange:
    state: int
    tec: int
    rec: int
    ts_ns: int = 0

    @property
    def name(self) -> str:
        return STATE_NAMES.get(self.state, f"unknown({self.state})")


Event = Union[Frame, StateChange]


def check_frame(frame: Frame) -> None:
    """Raises ValueError with a one-line reason when frame cannot be sent."""
    if frame.flags & ~FLAG_WIRE_MASK:
        raise ValueError(
            f"invalid frame flags 0x{frame.flags:02X}: only 0x{FLAG_WIRE_MASK:02X} may be sent"
        )
    if frame.flags & FLAG_EFF:
        if not 0 <= frame.id <= 0x1FFFFFFF:
            raise ValueError(f"extended id 0x{frame.id:X} out of range (0..0x1FFFFFFF)")
    elif not 0 <= frame.id <= 0x7FF:
        raise ValueError(f"standard id 0x{frame.id:X} out of range (0..0x7FF)")
    n = frame.len
    if frame.flags & FLAG_FD:
        if frame.flags & FLAG_RTR:
            raise ValueError("CAN FD has no remote frames")
        if n not in FD_LENGTHS:
            raise ValueError(f"invalid CAN FD length {n} (one of {FD_LENGTHS})")
    else:
        if frame.flags & (FLAG_BRS | FLAG_ESI):
            raise ValueError("BRS/ESI flags need an FD frame")
        if not 0 <= n <= 8:
            raise ValueError(f"invalid classic CAN length {n} (0..8)")
    if frame.flags & FLAG_RTR and frame.length is not None and frame.data:
        raise ValueError("a remote frame carries no data")


def pack(msg_type: int, flags: int = 0, msg_id: int = 0, payload: bytes = b"", ts_ns: int = 0) -> bytes:
    """One protocol datagram."""
    if len(payload) > 255:
        raise ValueError("payload too long")
    return HDR.pack(msg_type, flags, len(payload), 0, msg_id, ts_ns) + payload


def unpack(datagram: bytes) -> tuple[int, int, int, int, bytes]:
    """(type, flags, id, ts_ns, payload) of a datagram; raises SimbusProtocolError."""
    if len(datagram) < HDR_SIZE:
        raise SimbusProtocolError(
            f"short datagram ({len(datagram)} bytes, header is {HDR_SIZE}): not a simbus hub?"
        )
    msg_type, flags, n, _reserved, msg_id, ts_ns = HDR.unpack_from(datagram)
    if msg_type == MSG_STATS:
        payload = datagram[HDR_SIZE:]
    else:
        if len(datagram) != HDR_SIZE + n:
            raise SimbusProtocolError(
                f"message type 0x{msg_type:02X}: datagram of {len(datagram)} bytes, "
                f"header says {HDR_SIZE}+{n}"
            )
        payload = datagram[HDR_SIZE:]
    return msg_type, flags, msg_id, ts_ns, payload


def frame_to_tx(frame: Frame) -> bytes:
    """TX datagram of a frame (validated)."""
    check_frame(frame)
    if frame.flags & FLAG_RTR:
        payload = bytes(frame.len)  # an RTR frame carries its DLC as len, no data
    else:
        payload = bytes(frame.data)
    return pack(MSG_TX, frame.flags, frame.id, payload)


class SimbusClient:
    """One session with a simbus hub.

    Not thread-safe for concurrent receives; sending from another thread
    while one thread receives is fine (one datagram per ``send`` call).
    """

    def __init__(
        self,
        path: str,
        name: str = "primo-tools",
        recv_own: bool = False,
        timeout: float = 5.0,
    ) -> None:
        self.path = os.fspath(path)
        self.name = name
        self.recv_own = recv_own
        self.state = STATE_ERROR_ACTIVE
        self.tec = 0
        self.rec = 0
        self.closed = False
        #: frames the hub could not deliver to us in time (realtime clock; DROPPED)
        self.rx_dropped = 0
        #: frames we queued that the hub did not transmit (told by BYE / FLUSHED)
        self.tx_lost = 0
        self.bye_reason: Optional[int] = None
        self._flushed: Optional[int] = None
        self._pending: Deque[Event] = collections.deque()
        self._sock: Optional[socket.socket] = None
        name_b = name.encode("utf-8")
        if len(name_b) > MAX_NAME:
            raise ValueError(f"client name longer than {MAX_NAME} bytes")
        self.welcome = self._connect(name_b, timeout)

    # -- session -----------------------------------------------------------

    def _connect(self, name_b: bytes, timeout: float) -> Welcome:
        path = self.path
        if not path:
            raise SimbusConnectError("empty simbus socket path")
        if len(os.fsencode(path)) >= 108:
            raise SimbusConnectError(f"simbus socket path too long (max 107 bytes): {path}")
        try:
            st = os.stat(path)
        except FileNotFoundError:
            raise SimbusConnectError(
                f"simbus socket {path} does not exist (is primo-bus running?)"
            ) from None
        except OSError as exc:
            raise SimbusConnectError(f"simbus socket {path}: {exc.strerror}") from None
        if not stat.S_ISSOCK(st.st_mode):
            raise SimbusConnectError(f"{path} is not a socket: not a simbus hub")
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        try:
            sock.settimeout(timeout)
            try:
                sock.connect(path)
            except OSError as exc:
                if exc.errno == errno.EPROTOTYPE:
                    why = "not a SOCK_SEQPACKET socket: not a simbus hub"
                elif exc.errno == errno.ECONNREFUSED:
                    why = "connection refused (stale socket, no hub listening)"
                else:
                    why = exc.strerror or str(exc)
                raise SimbusConnectError(f"cannot connect to simbus hub at {path}: {why}") from None
            flags = HELLO_RECV_OWN if self.recv_own else 0
            try:
                sock.sendall(pack(MSG_HELLO, flags, VERSION, name_b))
            except (BrokenPipeError, ConnectionResetError):
                pass  # the hub closed at once: its BYE (still queued) says why
            deadline = time.monotonic() + timeout
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise SimbusConnectError(
                        f"no WELCOME from {path} within {timeout:g} s: not a simbus hub?"
                    )
                sock.settimeout(left)
                try:
                    data = sock.recv(MAX_STATS_MSG)
                except socket.timeout:
                    continue
                except ConnectionResetError:
                    # the hub closed with our HELLO unread: the error comes
                    # first, then what it sent before (a BYE) is readable
                    try:
                        data = sock.recv(MAX_STATS_MSG, socket.MSG_DONTWAIT)
                    except OSError:
                        data = b""
                except OSError as exc:
                    raise SimbusConnectError(
                        f"simbus hub at {path} dropped the connection during the handshake: "
                        f"{exc.strerror} (protocol version mismatch? client speaks version {VERSION})"
                    ) from None
                if not data:
                    raise SimbusConnectError(
                        f"simbus hub at {path} closed the connection during the handshake "
                        f"(protocol version mismatch? client speaks version {VERSION})"
                    )
                try:
                    msg_type, _fl, msg_id, _ts, payload = unpack(data)
                except SimbusProtocolError as exc:
                    raise SimbusConnectError(f"{path}: {exc}") from None
                if msg_type == MSG_BYE:
                    if msg_id == BYE_FULL:
                        raise SimbusHubFull(f"simbus hub at {path}: {BYE_REASONS[BYE_FULL]}")
                    if msg_id in BYE_REASONS and msg_id != BYE_ORDERLY:
                        raise SimbusConnectError(f"simbus hub at {path}: {BYE_REASONS[msg_id]}")
                    raise SimbusConnectError(
                        f"simbus hub at {path} refused the session (BYE; protocol version "
                        f"mismatch? client speaks version {VERSION})"
                    )
                if msg_type != MSG_WELCOME:
                    raise SimbusConnectError(
                        f"{path}: expected WELCOME (0x{MSG_WELCOME:02X}), got message type "
                        f"0x{msg_type:02X}: not a simbus hub of version {VERSION}?"
                    )
                if len(payload) not in (16, 24):
                    raise SimbusConnectError(
                        f"{path}: WELCOME payload of {len(payload)} bytes, expected 24"
                    )
                bitrate, dbitrate, bus_time = struct.unpack_from("<IIQ", payload)
                epoch = struct.unpack_from("<Q", payload, 16)[0] if len(payload) == 24 else 0
                break
            sock.settimeout(None)
        except BaseException:
            sock.close()
            raise
        self._sock = sock
        return Welcome(msg_id, bitrate, dbitrate, bus_time, epoch)

    def fileno(self) -> int:
        """Pollable descriptor: readable when a message from the hub is waiting.

        Note that events buffered by :meth:`stats` are not signalled by it;
        :meth:`has_pending` tells.
        """
        if self._sock is None:
            raise SimbusClosed("session closed")
        return self._sock.fileno()

    def has_pending(self) -> bool:
        return bool(self._pending)

    def close(self) -> bool:
        """Sends BYE and waits (at most BYE_WAIT_S) for the hub's BYE, which
        comes once every frame this client queued is on the bus; then closes
        the socket. Idempotent. Returns True when the hub confirmed that
        every frame was transmitted (self.tx_lost counts those that were not)."""
        sock, self._sock = self._sock, None
        if sock is None or self.closed:
            self.closed = True
            if sock is not None:
                sock.close()
            return False
        self.closed = True
        confirmed = False
        try:
            sock.setblocking(True)
            sock.settimeout(BYE_WAIT_S)
            sock.send(pack(MSG_BYE))
            # Discard what still comes until the hub's BYE: a Unix socket
            # closed with unread data makes the peer's next recv fail with
            # ECONNRESET before it sees the BYE.
            deadline = time.monotonic() + BYE_WAIT_S
            for _ in range(1000000):
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([sock], [], [], left)[0]:
                    break
                data = sock.recv(MAX_STATS_MSG)
                if not data:
                    break
                if len(data) >= HDR_SIZE and data[0] == MSG_BYE:
                    if len(data) >= HDR_SIZE + 4:
                        self.tx_lost += struct.unpack_from("<I", data, HDR_SIZE)[0]
                        confirmed = self.tx_lost == 0
                    break
        except OSError:
            pass
        sock.close()
        return confirmed

    def __enter__(self) -> "SimbusClient":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- traffic -----------------------------------------------------------

    def _send_raw(self, datagram: bytes, timeout: Optional[float]) -> None:
        if self._sock is None:
            raise SimbusClosed("session closed")
        try:
            if timeout is None:
                self._sock.sendall(datagram)
                return
            r = select.select([], [self._sock], [], max(timeout, 0.0))
            if not r[1]:
                raise TimeoutError("simbus send: socket not writable within timeout")
            self._sock.send(datagram, socket.MSG_DONTWAIT)
        except BlockingIOError:
            raise TimeoutError("simbus send: socket buffer full") from None
        except (BrokenPipeError, ConnectionResetError):
            self.closed = True
            raise SimbusClosed(f"simbus hub at {self.path} closed the connection") from None

    def send(self, frame: Frame, timeout: Optional[float] = None) -> None:
        """Queues a frame on the bus. ValueError for an invalid frame,
        TimeoutError when the socket stays full, SimbusClosed when the hub left."""
        self._send_raw(frame_to_tx(frame), timeout)

    def flush(self, timeout: float = 10.0) -> int:
        """Waits until every frame sent so far has left the hub; returns how
        many of them were not transmitted (bus-off). Frames and state changes
        arriving meanwhile are kept for recv(). TimeoutError, SimbusClosed."""
        self._send_raw(pack(MSG_FLUSH), None)
        self._flushed = None
        deadline = time.monotonic() + timeout
        while self._flushed is None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no FLUSHED answer from {self.path} within {timeout:g} s")
            msg = self._read_one(left)
            if msg is None:
                continue
            ev = self._decode(msg)
            if isinstance(ev, (Frame, StateChange)):
                self._pending.append(ev)
        lost, self._flushed = self._flushed, None
        self.tx_lost += lost
        return lost

    def advance(self, ts_ns: int) -> None:
        """Virtual clock: tells the hub the bus may idle until ts_ns."""
        self._send_raw(pack(MSG_ADVANCE, 0, 0, struct.pack("<Q", ts_ns)), None)

    def _read_one(self, timeout: Optional[float]) -> Optional[tuple[int, int, int, int, bytes]]:
        """One datagram, or None on timeout."""
        if self._sock is None:
            raise SimbusClosed("session closed")
        if timeout is not None:
            r, _, _ = select.select([self._sock], [], [], max(timeout, 0.0))
            if not r:
                return None
        try:
            data = self._sock.recv(MAX_STATS_MSG, socket.MSG_DONTWAIT if timeout is not None else 0)
        except BlockingIOError:
            return None
        except ConnectionResetError:
            try:  # what the hub sent before it closed (its BYE) is still queued
                data = self._sock.recv(MAX_STATS_MSG, socket.MSG_DONTWAIT)
            except OSError:
                data = b""
        if not data:
            self.closed = True
            raise SimbusClosed(
                f"simbus hub at {self.path} closed the connection (the hub died or dropped "
                "this client; see its log)"
            )
        return unpack(data)

    def _decode(self, msg: tuple[int, int, int, int, bytes]) -> Optional[Union[Event, dict]]:
        msg_type, flags, msg_id, ts_ns, payload = msg
        if msg_type == MSG_RX:
            length = None
            data = payload
            if flags & FLAG_RTR and not flags & FLAG_ERR:
                length, data = len(payload), b""
            return Frame(msg_id, flags, bytes(data), ts_ns, length)
        if msg_type == MSG_STATE:
            if len(payload) != 4:
                raise SimbusProtocolError(f"STATE payload of {len(payload)} bytes, expected 4")
            tec, rec = struct.unpack("<HH", payload)
            self.state, self.tec, self.rec = msg_id, tec, rec
            return StateChange(msg_id, tec, rec, ts_ns)
        if msg_type == MSG_STATS:
            text = payload.rstrip(b"\0").decode("utf-8", errors="replace")
            try:
                return json.loads(text)
            except ValueError as exc:
                raise SimbusProtocolError(f"STATS payload is not JSON: {exc}") from None
        if msg_type == MSG_DROPPED:
            self.rx_dropped += msg_id
            return None
        if msg_type == MSG_FLUSHED:
            self._flushed = msg_id
            return None
        if msg_type == MSG_BYE:
            self.bye_reason = msg_id
            self.closed = True
            sock, self._sock = self._sock, None
            if sock is not None:
                sock.close()
            why = BYE_REASONS.get(msg_id, f"reason {msg_id}")
            raise SimbusClosed(f"simbus hub at {self.path} ended the session (BYE): {why}")
        raise SimbusProtocolError(f"unexpected message type 0x{msg_type:02X} from the hub")

    def recv_event(self, timeout: Optional[float] = None) -> Optional[Event]:
        """Next frame or state change; None when timeout (seconds) expires.
        timeout None waits forever, 0 polls."""
        if self._pending:
            return self._pending.popleft()
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            msg = self._read_one(left)
            if msg is None:
                return None
            ev = self._decode(msg)
            if isinstance(ev, (Frame, StateChange)):
                return ev
            # a STATS answer nobody waits for any more: dropped
            if deadline is not None and time.monotonic() >= deadline:
                return None

    def recv(self, timeout: Optional[float] = None) -> Optional[Frame]:
        """Next frame (state changes update self.state and are skipped)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            ev = self.recv_event(left)
            if ev is None or isinstance(ev, Frame):
                return ev
            if deadline is not None and time.monotonic() >= deadline:
                return None

    def stats(self, timeout: float = 5.0) -> dict:
        """Asks the hub for its statistics (a JSON object). Frames and state
        changes arriving meanwhile are kept for recv()."""
        self._send_raw(pack(MSG_STATS_REQ), None)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no STATS answer from {self.path} within {timeout:g} s")
            msg = self._read_one(left)
            if msg is None:
                continue
            ev = self._decode(msg)
            if isinstance(ev, dict):
                return ev
            if ev is not None:
                self._pending.append(ev)
