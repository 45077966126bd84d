"""The listening side of ``primo monitor``: a thread that drains the bus in
batches, and the count of the frames it could not see.

On SocketCAN the thread reads python-can's raw socket (``bus.socket``)
itself, without decoding, ``recvmsg`` after ``recvmsg`` until the socket is
empty, so that the kernel's receive queue is emptied as fast as Python can;
the frames are turned into ``can.Message`` and decoded in the caller's
thread. The socket has the kernel's drop counter turned on (SO_RXQ_OVFL, as
``candump -d``): the kernel attaches to each frame the number of frames it
has thrown away because the queue was full, since the socket was opened.
Other interfaces are read through ``bus.recv``; the primo interface counts
the frames its hub could not deliver (``bus.rx_dropped``). An interface
with no such counter is reported as one: its drops are unknown.

The counts start when the reader does: what the socket holds then (frames
of the time before, e.g. of the attach) is read and dropped, and the kernel
counter it carries is the zero; the hub's count likewise.

The frames waiting between the thread and the decoder are bounded
(``backlog`` frames); what does not fit is counted as dropped by the
monitor itself.
"""

from __future__ import annotations

import os
import queue
import select
import socket
import struct
import sys
import threading
from typing import Optional

import can

#: Linux's SO_RXQ_OVFL (include/uapi/asm-generic/socket.h); Python has no name for it
SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)
#: SO_RCVBUFFORCE (Linux, CAP_NET_ADMIN: above net.core.rmem_max); Python has no name for it
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33 if sys.platform.startswith("linux") else None)
#: SO_TIMESTAMPNS (python-can turns it on for every SocketCAN socket)
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
CANFD_MTU = 72
_TIMESPEC = struct.Struct("@ll")
_U32 = struct.Struct("=I")
_ANC_SIZE = socket.CMSG_SPACE(_TIMESPEC.size) + socket.CMSG_SPACE(_U32.size)

#: frames taken from the socket in one go (one batch)
BATCH_MAX = 512
#: frames that may wait for the decoder before the monitor drops them itself
BACKLOG_MAX = 200_000


def set_receive_buffer(sock: socket.socket, size: int) -> Optional[int]:
    """Asks for a receive buffer of size bytes (SO_RCVBUFFORCE when allowed,
    else SO_RCVBUF, which net.core.rmem_max caps); returns what the kernel
    granted (its figure, which counts its own overhead: about twice the
    request), or None when the socket has no such option."""
    for opt in (SO_RCVBUFFORCE, socket.SO_RCVBUF):
        if opt is None:
            continue
        try:
            sock.setsockopt(socket.SOL_SOCKET, opt, size)
            break
        except OSError:
            continue
    try:
        return int(sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF))
    except OSError:
        return None


def parse_socketcan(raw: tuple, channel: Optional[str]) -> tuple[can.Message, int]:
    """(message, kernel drop count or 0) of one ``recvmsg`` result of a CAN_RAW
    socket with SO_TIMESTAMPNS and SO_RXQ_OVFL on. The kernel sends the
    SO_RXQ_OVFL message only once its counter is not zero."""
    from can.interfaces.socketcan import constants
    from can.interfaces.socketcan.socketcan import dissect_can_frame

    cf, anc, msg_flags, _addr = raw
    can_id, dlc, flags, data = dissect_can_frame(cf)
    ts = 0.0
    drops = 0
    for level, kind, payload in anc:
        if level != socket.SOL_SOCKET:
            continue
        if kind == SO_TIMESTAMPNS and len(payload) >= _TIMESPEC.size:
            sec, nsec = _TIMESPEC.unpack_from(payload)
            ts = sec + nsec * 1e-9
        elif kind == SO_RXQ_OVFL and len(payload) >= _U32.size:
            drops = _U32.unpack_from(payload)[0]
    ext = bool(can_id & constants.CAN_EFF_FLAG)
    msg = can.Message(
        timestamp=ts, channel=channel,
        arbitration_id=can_id & (0x1FFFFFFF if ext else 0x7FF),
        is_extended_id=ext,
        is_remote_frame=bool(can_id & constants.CAN_RTR_FLAG),
        is_error_frame=bool(can_id & constants.CAN_ERR_FLAG),
        is_fd=len(cf) == CANFD_MTU,
        is_rx=not msg_flags & socket.MSG_DONTROUTE,
        bitrate_switch=bool(flags & constants.CANFD_BRS),
        error_state_indicator=bool(flags & constants.CANFD_ESI),
        dlc=dlc, data=data)
    return msg, drops


def drops_said(dropped: Optional[int], source: Optional[str]) -> str:
    """What an interface lost, said: "N frames dropped by the kernel|hub", or
    that it counts nothing (dropped None)."""
    if dropped is None:
        return "drops unknown: this interface does not count the frames it loses"
    return f"{dropped} frames dropped by the {source}"


class BusReader:
    """Reads a bus in its own thread; ``get`` hands the frames over in batches.

    Attributes: ``source`` names who counts the drops ("kernel", "hub") or is
    None when nobody does; ``rcvbuf`` is the socket's receive buffer (bytes,
    the kernel's figure) or None; ``error`` is what ended the thread.
    """

    def __init__(self, bus: can.BusABC, rcvbuf: int = 8 << 20) -> None:
        self.bus = bus
        self.error: Optional[BaseException] = None
        self.source: Optional[str] = None
        self.rcvbuf: Optional[int] = None
        self.kernel_drops = 0
        self.kernel_base = 0
        self.hub_base = 0
        self.monitor_drops = 0
        self._waiting = 0  # frames in the queue (both threads update it: under the lock)
        self._lock = threading.Lock()
        self._q: "queue.Queue[list]" = queue.Queue()
        self._stop = threading.Event()
        sock = getattr(bus, "socket", None)
        self._raw = isinstance(sock, socket.socket) and sock.family == getattr(socket, "AF_CAN", -1)
        if self._raw:
            self.rcvbuf = set_receive_buffer(sock, rcvbuf)
            try:
                sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
                self.source = "kernel"
            except OSError:
                self.source = None
            self._sock = sock
            target = self._drain_socket
        else:
            self.rcvbuf = grow_receive_buffer(bus, rcvbuf)
            if isinstance(getattr(bus, "rx_dropped", None), int):
                self.source = "hub"
            target = self._drain_recv
        self._thread = threading.Thread(target=self._run, args=(target,), name="primo-reader",
                                        daemon=True)

    # --- the reader thread ---
    def start(self) -> None:
        """Drops what the bus holds from before (counting from here), then reads."""
        if self._raw:
            self._discard_socket()
        elif self.source == "hub":
            self.hub_base = int(self.bus.rx_dropped)
        self._thread.start()

    def _discard_socket(self) -> None:
        sock = self._sock
        most = max(1, (self.rcvbuf or 1 << 20) // 256)  # more than the buffer can hold
        for _ in range(most):
            try:
                raw = sock.recvmsg(CANFD_MTU, _ANC_SIZE, socket.MSG_DONTWAIT)
            except BlockingIOError:
                break
            _, drops = parse_socketcan(raw, None)
            self.kernel_base = max(self.kernel_base, drops)
        self.kernel_drops = self.kernel_base

    def _run(self, target) -> None:
        try:
            target()
        except BaseException as exc:  # handed to the decoding thread, which reports it
            if not self._stop.is_set():
                self.error = exc

    def _put(self, batch: list) -> None:
        with self._lock:
            if self._waiting + len(batch) > BACKLOG_MAX:
                self.monitor_drops += len(batch)
                return
            self._waiting += len(batch)
        self._q.put(batch)

    def _drain_socket(self) -> None:
        sock, flags = self._sock, socket.MSG_DONTWAIT
        while not self._stop.is_set():
            r, _, _ = select.select([sock], [], [], 0.1)
            if not r:
                continue
            batch = []
            for _ in range(BATCH_MAX):
                try:
                    batch.append(sock.recvmsg(CANFD_MTU, _ANC_SIZE, flags))
                except BlockingIOError:
                    break
            if batch:
                self._put(batch)

    def _drain_recv(self) -> None:
        bus = self.bus
        while not self._stop.is_set():
            msg = bus.recv(0.1)
            if msg is None:
                continue
            batch = [msg]
            while len(batch) < BATCH_MAX:
                msg = bus.recv(0)
                if msg is None:
                    break
                batch.append(msg)
            self._put(batch)

    # --- the decoding thread ---
    def get(self, timeout: float) -> list[can.Message]:
        """The next batch of frames (empty after timeout s without any)."""
        try:
            batch = self._q.get(timeout=timeout)
        except queue.Empty:
            return []
        with self._lock:
            self._waiting -= len(batch)
        if not self._raw:
            return batch
        out = []
        chan = getattr(self.bus, "channel", None)
        for raw in batch:
            msg, drops = parse_socketcan(raw, chan)
            if drops > self.kernel_drops:
                self.kernel_drops = drops
            out.append(msg)
        return out

    @property
    def waiting(self) -> int:
        """Frames read from the bus and not yet handed over by ``get``."""
        with self._lock:
            return self._waiting

    def dropped(self) -> Optional[int]:
        """Frames lost before the decoder: by the kernel or the hub (None when
        the interface does not count them), not counting the monitor's own."""
        if self.source == "kernel":
            return self.kernel_drops - self.kernel_base
        if self.source == "hub":
            return int(self.bus.rx_dropped) - self.hub_base
        return None

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)


def grow_receive_buffer(bus: can.BusABC, size: int = 8 << 20) -> Optional[int]:
    """set_receive_buffer on the socket behind bus.fileno(), if it has one, for
    the commands that only listen (monitor, log): a burst is not lost, nor is
    the client dropped by the hub, while the process is busy. Returns the
    buffer granted, or None."""
    try:
        fd = bus.fileno()
    except Exception:
        return None
    if not isinstance(fd, int) or fd < 0:
        return None
    try:
        s = socket.socket(fileno=os.dup(fd))
    except OSError:
        return None
    try:
        return set_receive_buffer(s, size)
    finally:
        s.close()
