"""python-can interface ``primo``: a client of the simbus userspace bus hub.

    bus = can.Bus(interface="primo", channel="/tmp/primo-bus.sock")
    python -m can.logger -i primo -c /tmp/primo-bus.sock -f out.log

The channel is the hub's socket path (a leading ``simbus:`` as in the C
HAL's channel strings is accepted too). Classic and FD frames, remote
frames, extended ids and error frames are carried. Timestamps are the
hub's epoch (wall-clock time of bus time 0: its start, or ``primo-bus
--epoch``) plus the bus time, in seconds, so that logs written from the bus
carry real dates. Received messages name their channel ``simbus0`` (or
``channel_name=``): a short interface name that canplayer accepts.
"""

from __future__ import annotations

import logging
import os
import re
import stat
from typing import Any, Optional

import can
from can import BusState, CanProtocol

from . import simbus

LOG = logging.getLogger(__name__)

#: environment variable listing hub sockets for interface auto-detection
ENV_BUS = "PRIMO_BUS"
#: the channel name received messages carry (an interface name: <= 15 chars)
DEFAULT_CHANNEL_NAME = "simbus0"
_IFNAME = re.compile(r"[A-Za-z0-9_.-]{1,15}")

_STATE_MAP = {
    simbus.STATE_ERROR_ACTIVE: BusState.ACTIVE,
    simbus.STATE_ERROR_WARNING: BusState.ACTIVE,
    simbus.STATE_ERROR_PASSIVE: BusState.PASSIVE,
    simbus.STATE_BUS_OFF: BusState.ERROR,
    simbus.STATE_STOPPED: BusState.ERROR,
}


def _channel_path(channel: Any) -> str:
    if channel is None:
        raise can.CanInitializationError(
            "interface primo needs channel=<path of the primo-bus socket>"
        )
    path = os.fspath(channel) if isinstance(channel, os.PathLike) else str(channel)
    if path.startswith("simbus:"):
        path = path[len("simbus:"):]
    if not path:
        raise can.CanInitializationError("interface primo: empty channel (socket path)")
    return path


def message_to_frame(msg: can.Message) -> simbus.Frame:
    """Frame to send for a python-can message; ValueError if it cannot be sent."""
    if msg.is_error_frame:
        raise ValueError("error frames cannot be sent")
    flags = 0
    if msg.is_extended_id:
        flags |= simbus.FLAG_EFF
    data = bytes(msg.data or b"")
    length = None
    if msg.is_fd:
        flags |= simbus.FLAG_FD
        if msg.bitrate_switch:
            flags |= simbus.FLAG_BRS
        if msg.error_state_indicator:
            flags |= simbus.FLAG_ESI
        if len(data) > simbus.MAX_PAYLOAD:
            raise ValueError(f"CAN FD payload of {len(data)} bytes (max 64)")
        padded = next(n for n in simbus.FD_LENGTHS if n >= len(data))
        data += bytes(padded - len(data))  # FD DLC semantics: pad to a valid length
    elif msg.is_remote_frame:
        flags |= simbus.FLAG_RTR
        length = msg.dlc
        data = b""
    frame = simbus.Frame(msg.arbitration_id, flags, data, 0, length)
    simbus.check_frame(frame)
    return frame


def frame_to_message(frame: simbus.Frame, channel: Any = None, epoch_ns: int = 0) -> can.Message:
    """python-can message of a received frame (timestamp: epoch_ns + bus clock, in seconds)."""
    ts = (epoch_ns + frame.ts_ns) / 1e9
    if frame.flags & simbus.FLAG_ERR:
        return can.Message(
            timestamp=ts,
            arbitration_id=frame.id,
            is_extended_id=False,
            is_error_frame=True,
            data=frame.data,
            dlc=len(frame.data),
            channel=channel,
            check=False,
        )
    is_fd = bool(frame.flags & simbus.FLAG_FD)
    is_rtr = bool(frame.flags & simbus.FLAG_RTR) and not is_fd
    return can.Message(
        timestamp=ts,
        arbitration_id=frame.id,
        is_extended_id=bool(frame.flags & simbus.FLAG_EFF),
        is_remote_frame=is_rtr,
        is_fd=is_fd,
        bitrate_switch=bool(frame.flags & simbus.FLAG_BRS),
        error_state_indicator=bool(frame.flags & simbus.FLAG_ESI),
        data=None if is_rtr else frame.data,
        dlc=frame.len,
        channel=channel,
        check=False,
    )


class PrimoBus(can.BusABC):
    """python-can bus on a primo-bus (simbus) hub.

    :param channel: path of the hub's socket (``simbus:PATH`` accepted)
    :param receive_own_messages: also receive the frames this bus sends
    :param client_name: name the hub shows for this client
    :param connect_timeout: seconds to wait for the hub's WELCOME
    :param bitrate, data_bitrate: checked against the hub's (warning only:
        the hub's bit rates are set when it starts)
    :param fd: accepted for compatibility; the hub always carries FD frames
    :param channel_name: the channel name of received messages (default
        ``simbus0``; 1..15 letters, digits, ``_.-``), what logs record
    :param epoch: False gives timestamps in bus time (seconds since the
        hub's bus time 0) instead of wall-clock dates
    """

    def __init__(
        self,
        channel: Any = None,
        can_filters: Optional[can.typechecking.CanFilters] = None,
        receive_own_messages: bool = False,
        client_name: str = "python-can",
        connect_timeout: float = 5.0,
        fd: bool = True,
        bitrate: Optional[int] = None,
        data_bitrate: Optional[int] = None,
        channel_name: str = DEFAULT_CHANNEL_NAME,
        epoch: bool = True,
        **kwargs: object,
    ) -> None:
        path = _channel_path(channel)
        channel_name = str(channel_name)
        if not _IFNAME.fullmatch(channel_name):
            raise can.CanInitializationError(
                f"interface primo: channel_name {channel_name!r} is not an interface name "
                "(1..15 letters, digits, '_', '.', '-')"
            )
        try:
            self._client = simbus.SimbusClient(
                path,
                name=str(client_name),
                recv_own=bool(receive_own_messages),
                timeout=float(connect_timeout),
            )
        except (simbus.SimbusError, ValueError) as exc:
            raise can.CanInitializationError(str(exc)) from None
        self.path = path
        self.channel = channel_name
        self.receive_own_messages = bool(receive_own_messages)
        w = self._client.welcome
        self._epoch_ns = w.epoch_ns if epoch else 0
        self.hub_bitrate = w.bitrate
        self.hub_data_bitrate = w.dbitrate
        for asked, have, what in ((bitrate, w.bitrate, "bitrate"), (data_bitrate, w.dbitrate, "data_bitrate")):
            if asked is not None and have and int(asked) != have:
                LOG.warning("primo: %s %s asked, the hub at %s runs at %s", what, asked, path, have)
        self.channel_info = (
            f"primo simbus hub {path} as {channel_name} (client {w.client_index}, "
            f"{w.bitrate} bit/s, data {w.dbitrate} bit/s)"
        )
        self._can_protocol = CanProtocol.CAN_FD if fd else CanProtocol.CAN_20
        super().__init__(channel=channel_name, can_filters=can_filters, **kwargs)

    def _recv_internal(self, timeout: Optional[float]) -> tuple[Optional[can.Message], bool]:
        try:
            frame = self._client.recv(timeout)
        except simbus.SimbusError as exc:
            raise can.CanOperationError(f"primo: {exc}") from None
        if frame is None:
            return None, False
        return frame_to_message(frame, self.channel, self._epoch_ns), False

    def send(self, msg: can.Message, timeout: Optional[float] = None) -> None:
        try:
            frame = message_to_frame(msg)
        except ValueError as exc:
            raise can.CanOperationError(f"primo: cannot send {msg}: {exc}") from None
        try:
            self._client.send(frame, timeout)
        except TimeoutError as exc:
            raise can.CanOperationError(f"primo: send timed out: {exc}") from None
        except simbus.SimbusError as exc:
            raise can.CanOperationError(f"primo: {exc}") from None

    def flush(self, timeout: float = 10.0) -> None:
        """Waits until every message sent so far is on the bus.
        CanOperationError when some were not transmitted (bus-off) or the
        hub does not answer within timeout seconds."""
        try:
            lost = self._client.flush(timeout)
        except (simbus.SimbusError, TimeoutError) as exc:
            raise can.CanOperationError(f"primo: {exc}") from None
        if lost:
            raise can.CanOperationError(f"primo: {lost} frame(s) sent were not transmitted (bus-off)")

    @property
    def rx_dropped(self) -> int:
        """Frames the hub could not deliver to this bus in time (realtime clock:
        this reader did not keep up), as a SocketCAN socket counts drops."""
        return self._client.rx_dropped

    @property
    def epoch_ns(self) -> int:
        """Wall-clock time (ns since 1970) of the hub's bus time 0."""
        return self._client.welcome.epoch_ns

    def fileno(self) -> int:
        try:
            return self._client.fileno()
        except simbus.SimbusError as exc:
            raise can.CanOperationError(f"primo: {exc}") from None

    def stats(self, timeout: float = 5.0) -> dict:
        """The hub's statistics (bus load, frames and bits per identifier)."""
        try:
            return self._client.stats(timeout)
        except (simbus.SimbusError, TimeoutError) as exc:
            raise can.CanOperationError(f"primo: {exc}") from None

    @property
    def state(self) -> BusState:
        """Controller state, as last reported by the hub (STATE messages are
        read along with the frames)."""
        return _STATE_MAP.get(self._client.state, BusState.ERROR)

    @state.setter
    def state(self, new_state: BusState) -> None:
        raise NotImplementedError("the primo bus state is set by the hub")

    @property
    def hal_state(self) -> str:
        """Detailed state name: error-active, error-warning, error-passive, bus-off, stopped."""
        return simbus.STATE_NAMES.get(self._client.state, "unknown")

    @property
    def error_counters(self) -> tuple[int, int]:
        """(TEC, REC) as last reported by the hub."""
        return self._client.tec, self._client.rec

    def shutdown(self) -> None:
        super().shutdown()
        client = getattr(self, "_client", None)
        if client is not None:
            client.close()  # waits until the frames this bus sent are on the bus
            if client.tx_lost:
                LOG.warning("primo: %d frame(s) sent on %s were not transmitted (bus-off)",
                            client.tx_lost, self.path)

    @staticmethod
    def _detect_available_configs() -> list[can.typechecking.AutoDetectedConfig]:
        """Hub sockets listed in $PRIMO_BUS (os.pathsep-separated) that exist."""
        out: list[can.typechecking.AutoDetectedConfig] = []
        for path in os.environ.get(ENV_BUS, "").split(os.pathsep):
            path = path.strip()
            if path.startswith("simbus:"):
                path = path[len("simbus:"):]
            if not path:
                continue
            try:
                if stat.S_ISSOCK(os.stat(path).st_mode):
                    out.append({"interface": "primo", "channel": path})
            except OSError:
                continue
        return out
