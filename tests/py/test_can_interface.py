"""The python-can interface ``primo`` against a real primo-bus hub."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import can
import pytest

from conftest import ROOT, sigint_default, stop_process

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
RECV_TIMEOUT = 10.0  # generous: only a failure waits this long


def payload(n: int, seed: int = 0) -> bytes:
    return bytes((seed * 31 + i * 7 + 1) & 0xFF for i in range(n))


def recv_exactly(bus: can.BusABC, n: int, timeout: float = RECV_TIMEOUT) -> list[can.Message]:
    out = []
    for _ in range(n):
        m = bus.recv(timeout)
        assert m is not None, f"only {len(out)} of {n} frames arrived"
        out.append(m)
    return out


def assert_same(sent: can.Message, got: can.Message) -> None:
    assert got.arbitration_id == sent.arbitration_id
    assert got.is_extended_id == sent.is_extended_id
    assert got.is_fd == sent.is_fd
    assert got.is_remote_frame == sent.is_remote_frame
    assert got.is_error_frame is False
    assert got.bitrate_switch == sent.bitrate_switch
    assert got.error_state_indicator == sent.error_state_indicator
    assert got.dlc == sent.dlc
    if not sent.is_remote_frame:
        assert bytes(got.data) == bytes(sent.data)


def test_entry_point_registered():
    assert "primo" in can.VALID_INTERFACES
    from primo_tools.can_interface import PrimoBus

    assert can.interfaces.BACKENDS["primo"] == ("primo_tools.can_interface", "PrimoBus")
    assert issubclass(PrimoBus, can.BusABC)


def test_classic_round_trip_all_lengths(bus_factory):
    a, b = bus_factory(), bus_factory()
    sent = []
    for ext in (False, True):
        for n in range(9):
            arb = (0x1ABCDE00 + n) if ext else (0x100 + n)
            sent.append(can.Message(arbitration_id=arb, is_extended_id=ext, data=payload(n, arb)))
    for m in sent:
        a.send(m)
    got = recv_exactly(b, len(sent))
    # the hub arbitrates queued frames by id: compare as sets keyed by id
    by_id = {m.arbitration_id: m for m in got}
    assert len(by_id) == len(sent)
    for m in sent:
        assert_same(m, by_id[m.arbitration_id])
        assert by_id[m.arbitration_id].channel == a.channel
    assert b.recv(0.2) is None  # nothing extra, and a sender does not hear itself
    assert a.recv(0.2) is None


def test_fd_round_trip_all_lengths(bus_factory):
    a, b = bus_factory(fd=True), bus_factory(fd=True)
    assert a.protocol == can.CanProtocol.CAN_FD
    sent = []
    for i, n in enumerate(FD_LENGTHS):
        for brs in (False, True):
            ext = i % 2 == 1
            arb = (0x10000 + 2 * i + brs) if ext else (0x200 + 2 * i + brs)
            sent.append(
                can.Message(
                    arbitration_id=arb,
                    is_extended_id=ext,
                    is_fd=True,
                    bitrate_switch=brs,
                    data=payload(n, i),
                )
            )
    sent.append(can.Message(arbitration_id=0x7FF, is_extended_id=False, is_fd=True,
                            error_state_indicator=True, data=payload(64, 9)))
    for m in sent:
        b.send(m)
    got = {m.arbitration_id: m for m in recv_exactly(a, len(sent))}
    for m in sent:
        assert_same(m, got[m.arbitration_id])


def test_fd_length_is_padded_to_a_valid_dlc(bus_factory):
    a, b = bus_factory(), bus_factory()
    a.send(can.Message(arbitration_id=0x55, is_extended_id=False, is_fd=True, data=b"\x01" * 10))
    m = b.recv(RECV_TIMEOUT)
    assert m is not None and m.is_fd
    assert bytes(m.data) == b"\x01" * 10 + b"\x00\x00"


def test_remote_frames(bus_factory):
    a, b = bus_factory(), bus_factory()
    for dlc, arb, ext in ((0, 0x10, False), (3, 0x11, False), (8, 0x1FFFFFFF, True)):
        a.send(can.Message(arbitration_id=arb, is_extended_id=ext, is_remote_frame=True, dlc=dlc))
        m = b.recv(RECV_TIMEOUT)
        assert m is not None
        assert m.is_remote_frame and not m.is_fd
        assert (m.arbitration_id, m.is_extended_id, m.dlc) == (arb, ext, dlc)


def test_burst_keeps_order_and_loses_nothing(bus_factory):
    a, b = bus_factory(), bus_factory()
    n = 500
    got: list[can.Message] = []

    def reader():  # receives while the sender sends: a hub may drop frames for a client that stalls
        while len(got) < n:
            m = b.recv(RECV_TIMEOUT)
            if m is None:
                return
            got.append(m)

    t = threading.Thread(target=reader)
    t.start()
    for i in range(n):
        a.send(can.Message(arbitration_id=0x300, is_extended_id=False, data=i.to_bytes(2, "little")))
    t.join(RECV_TIMEOUT * 3)
    assert not t.is_alive()
    # one id from one sender: the hub keeps the sender's order
    assert [int.from_bytes(m.data, "little") for m in got] == list(range(n))


def test_asyncio_notifier_uses_fileno(bus_factory):
    import asyncio

    a, b = bus_factory(), bus_factory()

    async def main():
        reader = can.AsyncBufferedReader()
        notifier = can.Notifier(b, [reader], loop=asyncio.get_running_loop())
        try:
            for i in range(5):
                a.send(can.Message(arbitration_id=0x700 + i, is_extended_id=False, data=bytes([i])))
            return [await asyncio.wait_for(reader.get_message(), RECV_TIMEOUT) for _ in range(5)]
        finally:
            notifier.stop()

    got = asyncio.run(main())
    assert sorted(m.arbitration_id for m in got) == [0x700 + i for i in range(5)]


def test_timestamps_are_bus_time_and_monotonic(bus_factory):
    a, b = bus_factory(), bus_factory()
    for i in range(50):
        a.send(can.Message(arbitration_id=0x400 + (i % 4), is_extended_id=False, data=bytes([i])))
    got = recv_exactly(b, 50)
    ts = [m.timestamp for m in got]
    assert all(isinstance(t, float) for t in ts)
    assert all(t2 >= t1 for t1, t2 in zip(ts, ts[1:])), ts
    assert ts[-1] > ts[0]  # frames take bus time


def test_receive_own_messages(bus_factory):
    own = bus_factory(receive_own_messages=True)
    other = bus_factory()
    m = can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\xde\xad")
    own.send(m)
    echo = own.recv(RECV_TIMEOUT)
    assert echo is not None
    assert_same(m, echo)
    got = other.recv(RECV_TIMEOUT)
    assert got is not None
    assert_same(m, got)
    # the one without the flag does not hear itself
    other.send(can.Message(arbitration_id=0x124, is_extended_id=False, data=b"\x01"))
    heard = own.recv(RECV_TIMEOUT)
    assert heard is not None and heard.arbitration_id == 0x124
    assert other.recv(0.3) is None


def test_filters_apply(bus_factory):
    a = bus_factory()
    b = bus_factory(can_filters=[{"can_id": 0x500, "can_mask": 0x7F0, "extended": False}])
    for arb in (0x123, 0x501, 0x600, 0x50F):
        a.send(can.Message(arbitration_id=arb, is_extended_id=False))
    got = sorted(m.arbitration_id for m in recv_exactly(b, 2))
    assert got == [0x501, 0x50F]
    assert b.recv(0.3) is None


def test_notifier_with_listener(bus_factory):
    a, b = bus_factory(), bus_factory()
    buf = can.BufferedReader()
    seen = []
    done = threading.Event()

    class Counter(can.Listener):
        def on_message_received(self, msg):
            seen.append(msg.arbitration_id)
            if len(seen) == 20:
                done.set()

    notifier = can.Notifier(b, [buf, Counter()], timeout=0.1)
    try:
        for i in range(20):
            a.send(can.Message(arbitration_id=0x600 + i, is_extended_id=False, data=bytes([i])))
        assert done.wait(RECV_TIMEOUT), f"listener saw {len(seen)} of 20 frames"
    finally:
        notifier.stop()
    assert sorted(seen) == [0x600 + i for i in range(20)]
    got = []
    while (m := buf.get_message(0.05)) is not None:
        got.append(m.arbitration_id)
    assert sorted(got) == sorted(seen)


def test_fileno_is_selectable(bus_factory):
    import select

    a, b = bus_factory(), bus_factory()
    fd = b.fileno()
    assert isinstance(fd, int) and fd >= 0
    r, _, _ = select.select([fd], [], [], 0)
    assert r == []
    a.send(can.Message(arbitration_id=0x42, is_extended_id=False))
    r, _, _ = select.select([fd], [], [], RECV_TIMEOUT)
    assert r == [fd]
    assert b.recv(0).arbitration_id == 0x42


def test_state_is_active_on_a_healthy_bus(bus_factory):
    a, b = bus_factory(), bus_factory()
    a.send(can.Message(arbitration_id=0x1, is_extended_id=False))
    assert b.recv(RECV_TIMEOUT) is not None
    assert a.state == can.BusState.ACTIVE
    assert b.state == can.BusState.ACTIVE


def test_invalid_messages_raise_clear_errors(bus_factory):
    a = bus_factory()
    with pytest.raises(can.CanOperationError, match="standard id"):
        a.send(can.Message(arbitration_id=0x800, is_extended_id=False, check=False))
    with pytest.raises(can.CanOperationError, match="classic CAN length"):
        a.send(can.Message(arbitration_id=0x1, is_extended_id=False, data=bytes(9), check=False))
    with pytest.raises(can.CanOperationError, match="error frames"):
        a.send(can.Message(arbitration_id=0x1, is_error_frame=True))
    # the session survives a refused frame
    b = bus_factory()
    a.send(can.Message(arbitration_id=0x2, is_extended_id=False))
    assert b.recv(RECV_TIMEOUT).arbitration_id == 0x2


def test_bad_channel_paths(tmp_path):
    missing = "/tmp/primo-no-such-dir/bus.sock"
    with pytest.raises(can.CanInitializationError, match="does not exist"):
        can.Bus(interface="primo", channel=missing)
    plain = tmp_path / "not-a-socket"
    plain.write_text("x")
    with pytest.raises(can.CanInitializationError, match="not a socket"):
        can.Bus(interface="primo", channel=str(plain))
    with pytest.raises(can.CanInitializationError, match="channel"):
        can.Bus(interface="primo", channel="")
    with pytest.raises(can.CanInitializationError, match="too long"):
        can.Bus(interface="primo", channel="/tmp/" + "x" * 200)


def test_stale_socket_is_refused():
    import socket
    import tempfile

    d = tempfile.mkdtemp(prefix="primo-py-", dir="/tmp")
    p = os.path.join(d, "stale.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    s.bind(p)
    s.close()  # bound, never listening: what a crashed hub leaves behind
    try:
        with pytest.raises(can.CanInitializationError, match="refused"):
            can.Bus(interface="primo", channel=p)
    finally:
        os.unlink(p)
        os.rmdir(d)


def test_stream_socket_is_not_a_hub():
    import socket
    import tempfile

    d = tempfile.mkdtemp(prefix="primo-py-", dir="/tmp")
    p = os.path.join(d, "stream.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(p)
    s.listen(1)
    try:
        with pytest.raises(can.CanInitializationError, match="not a simbus hub"):
            can.Bus(interface="primo", channel=p)
    finally:
        s.close()
        os.unlink(p)
        os.rmdir(d)


@pytest.mark.hub_complaints_expected
def test_version_mismatch_is_reported(hub, monkeypatch):
    from primo_tools import simbus

    monkeypatch.setattr(simbus, "VERSION", 99)
    with pytest.raises(can.CanInitializationError, match="version"):
        can.Bus(interface="primo", channel=hub.path)


def test_hub_going_away_is_an_operation_error(hub, bus_factory):
    a = bus_factory()
    stop_process(hub.proc)
    with pytest.raises(can.CanOperationError):
        for _ in range(100):  # bounded: the first recv/send after the hub left raises
            a.recv(0.2)
            a.send(can.Message(arbitration_id=0x1, is_extended_id=False))


def test_detect_available_configs(hub, monkeypatch):
    monkeypatch.setenv("PRIMO_BUS", os.pathsep.join([hub.path, "/tmp/primo-none/x.sock"]))
    configs = can.detect_available_configs(interfaces=["primo"])
    assert configs == [{"interface": "primo", "channel": hub.path}]
    monkeypatch.delenv("PRIMO_BUS")
    assert can.detect_available_configs(interfaces=["primo"]) == []


def test_simbus_prefix_accepted(hub):
    with can.Bus(interface="primo", channel=hub.spec) as a, can.Bus(interface="primo", channel=hub.path) as b:
        a.send(can.Message(arbitration_id=0x77, is_extended_id=False, data=b"\x07"))
        m = b.recv(RECV_TIMEOUT)
        assert m is not None and bytes(m.data) == b"\x07"


def test_stats_is_json(bus_factory):
    a, b = bus_factory(), bus_factory()
    a.send(can.Message(arbitration_id=0x101, is_extended_id=False, data=b"\x01\x02"))
    assert b.recv(RECV_TIMEOUT) is not None
    st = b.stats()
    assert isinstance(st, dict) and st


def _env():
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def test_can_logger_captures_frames(hub, bus_factory, tmp_path):
    out = tmp_path / "out.log"
    errf = open(tmp_path / "logger.err", "wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "can.logger", "-i", "primo", "-c", hub.path, "-f", str(out)],
        stdout=subprocess.PIPE, stderr=errf, stdin=subprocess.DEVNULL, env=_env(), cwd=ROOT,
        preexec_fn=sigint_default,  # it stops on the SIGINT below
    )
    try:
        # the logger prints "Connected to ..." once its bus is open
        line = proc.stdout.readline().decode(errors="replace")
        assert "Connected" in line, f"logger said {line!r}; stderr: {(tmp_path / 'logger.err').read_text()}"
        a = bus_factory()
        witness = bus_factory()  # another client: the hub delivers to every client in order
        sent = [
            can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x11\x22"),
            can.Message(arbitration_id=0x1F334455, is_extended_id=True, data=b"\xaa"),
            can.Message(arbitration_id=0x124, is_extended_id=False, is_fd=True, bitrate_switch=True,
                        data=payload(16)),
            # python-can's candump writer drops an RTR's DLC ("125#R"): use 0
            can.Message(arbitration_id=0x125, is_extended_id=False, is_remote_frame=True, dlc=0),
        ]
        for m in sent:
            a.send(m)
        # the log file is buffered until the logger stops: the witness tells
        # when the hub has delivered all of them, to the logger as well
        seen = [witness.recv(RECV_TIMEOUT) for _ in sent]
        assert all(m is not None for m in seen), seen
        time.sleep(1.0)  # the logger's own receive of the last one
    finally:
        proc.send_signal(signal.SIGINT)
        killed = False
        try:
            proc.wait(60)  # a loaded machine (make test beside a benchmark) is slow to stop Python
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            killed = True
        errf.close()
    got = list(can.LogReader(str(out)))
    assert len(got) == len(sent), (f"the logger did not stop within 60 s of SIGINT (killed: its file unflushed); "
                                   if killed else "") + f"log: {out.read_text()!r}; stderr: " + \
        (tmp_path / "logger.err").read_text()
    by_id = {m.arbitration_id: m for m in got}
    for m in sent:
        assert_same(m, by_id[m.arbitration_id])


def test_can_viewer_starts_and_shows_frames(hub, bus_factory):
    """can.viewer is curses-based: run it on a pseudo-terminal, look for the
    frame's id on the screen, quit with 'q'."""
    import pty
    import select

    master, slave = pty.openpty()
    import fcntl
    import struct
    import termios

    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    env = _env()
    env["TERM"] = "xterm"
    proc = subprocess.Popen(
        [sys.executable, "-m", "can.viewer", "-i", "primo", "-c", hub.path],
        stdin=slave, stdout=slave, stderr=slave, env=env, cwd=ROOT, start_new_session=True,
    )
    os.close(slave)
    screen = b""

    def read_for(seconds: float) -> None:
        nonlocal screen
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r, _, _ = select.select([master], [], [], 0.1)
            if r:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    return
                if not chunk:
                    return
                screen += chunk

    try:
        a = bus_factory()
        # the viewer connects after start-up; resend until its screen shows the id
        deadline = time.monotonic() + 30
        while b"0x5A5" not in screen and time.monotonic() < deadline and proc.poll() is None:
            a.send(can.Message(arbitration_id=0x5A5, is_extended_id=False, data=b"\x12\x34"))
            read_for(0.5)
        assert proc.poll() is None, f"viewer exited with {proc.returncode}: {screen[-2000:]!r}"
        assert b"0x5A5" in screen, f"frame not shown; screen tail: {screen[-2000:]!r}"
        os.write(master, b"q")
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            pytest.fail("viewer did not quit on 'q'")
        read_for(0.2)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)


def test_bus_off_state_and_error_frame_from_hub(hub_factory):
    hub = hub_factory(["--bus-off", "victim@1"])
    with can.Bus(interface="primo", channel=hub.path, client_name="victim") as victim, \
            can.Bus(interface="primo", channel=hub.path, client_name="other") as other:
        assert victim.state == can.BusState.ACTIVE
        seen_err = []
        for i in range(100):  # bounded: bus time passes 1 ms with these frames
            other.send(can.Message(arbitration_id=0x10, is_extended_id=False, data=bytes(8)))
            m = victim.recv(0.1)
            if m is not None and m.is_error_frame:
                seen_err.append(m)
            if victim.state == can.BusState.ERROR:
                break
        assert victim.state == can.BusState.ERROR, victim.hal_state
        assert victim.hal_state == "bus-off"
        assert other.state == can.BusState.ACTIVE
        # a bus-off node's frames are discarded by the hub
        try:
            victim.send(can.Message(arbitration_id=0x20, is_extended_id=False, data=b"\x01"))
        except can.CanOperationError:
            pass
        for _ in range(5):
            m = other.recv(0.2)
            assert m is None or m.arbitration_id != 0x20


def test_corrupted_frames_give_error_frames_and_error_states(hub_factory):
    hub = hub_factory(["--corrupt", "1"])
    with can.Bus(interface="primo", channel=hub.path, client_name="tx") as tx, \
            can.Bus(interface="primo", channel=hub.path, client_name="rx") as rx:
        tx.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x01\x02"))
        errs = []
        for _ in range(400):  # every try is destroyed: TEC +8 each, bus-off after 32
            m = rx.recv(0.5)
            if m is None:
                break
            assert m.is_error_frame, m
            errs.append(m)
        assert errs, "no error frame for a corrupted frame"
        assert all(m.arbitration_id & 0x008 for m in errs)  # HAL_CAN_ERR_PROT
        assert all(len(m.data) == 8 for m in errs)
        ts = [m.timestamp for m in errs]
        assert ts == sorted(ts)
        states = set()
        for _ in range(50):
            m = tx.recv(0.1)
            states.add(tx.hal_state)
            if tx.state == can.BusState.ERROR:
                break
        assert tx.state == can.BusState.ERROR and tx.hal_state == "bus-off", states
        assert tx.error_counters[0] >= 128


def test_hub_log_is_read_by_python_can(hub_factory, tmp_path):
    """primo-bus --log writes the candump -L trace that can.LogReader reads."""
    log = tmp_path / "bus.log"
    hub = hub_factory(["--log", str(log)])
    sent = [
        can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x11\x22"),
        can.Message(arbitration_id=0x1F334455, is_extended_id=True, data=b"\xaa"),
        can.Message(arbitration_id=0x124, is_extended_id=False, is_fd=True, bitrate_switch=True,
                    data=payload(12)),
        can.Message(arbitration_id=0x125, is_extended_id=False, is_fd=True, data=payload(64)),
    ]
    with can.Bus(interface="primo", channel=hub.path) as a, can.Bus(interface="primo", channel=hub.path) as b:
        for m in sent:
            a.send(m)
        got_live = recv_exactly(b, len(sent))
    stop_process(hub.proc)
    logged = list(can.LogReader(str(log)))
    assert len(logged) == len(sent), log.read_text()
    by_id = {m.arbitration_id: m for m in logged}
    for m in sent:
        assert_same(m, by_id[m.arbitration_id])
    live = {m.arbitration_id: m.timestamp for m in got_live}
    # The log carries the bus clock, as the clients see it, cut to whole
    # microseconds (candump -L); the live stamp has nanoseconds. A float64 of
    # an epoch near 1.8e9 s resolves 0.24 us, hence the 0.5 us of slack.
    for m in logged:
        lag = live[m.arbitration_id] - m.timestamp
        assert -0.5e-6 <= lag < 1.5e-6, (m.arbitration_id, lag)


# ---- issue 10: no frame lost, no failure silent, logs with real dates ----


def test_send_then_close_on_a_realtime_hub_delivers_every_frame(hub_factory):
    """A frame a send accepted reaches the bus although the bus closes right
    after it (the realtime hub used to discard the queue on BYE: 0 of 20)."""
    hub = hub_factory(["--clock", "realtime"])
    with can.Bus(interface="primo", channel=hub.path, client_name="reader") as rd:
        for i in range(20):
            with can.Bus(interface="primo", channel=hub.path) as b:
                b.send(can.Message(arbitration_id=0x000, is_extended_id=False, data=b"\x01\x00"))
                b.send(can.Message(arbitration_id=0x080, is_extended_id=False, data=b""))
        got = recv_exactly(rd, 40)
        assert [m.arbitration_id for m in got] == [0x000, 0x080] * 20
        assert rd.recv(0.2) is None


def test_can_player_sends_its_last_frame(hub_factory, tmp_path, python):
    hub = hub_factory(["--clock", "realtime"])
    trace = tmp_path / "in.log"
    trace.write_text("".join(f"({1.0 + i * 0.001:.6f}) can0 12{i}#0{i}\n" for i in range(5)))
    with can.Bus(interface="primo", channel=hub.path, client_name="reader") as rd:
        r = subprocess.run([python, "-m", "can.player", "-i", "primo", "-c", hub.path, str(trace)],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        got = recv_exactly(rd, 5)
        assert [m.arbitration_id for m in got] == [0x120 + i for i in range(5)]


def test_tight_loop_reader_gets_a_20000_frame_burst(hub):
    """Virtual clock back-pressure: a reader that keeps up is never dropped
    (it was, after 487 frames)."""
    n = 20000
    got: list[int] = []
    with can.Bus(interface="primo", channel=hub.path, client_name="reader") as rd, \
            can.Bus(interface="primo", channel=hub.path, client_name="burst") as tx:
        def read():
            for _ in range(n):
                m = rd.recv(RECV_TIMEOUT)
                if m is None:
                    return
                got.append(int.from_bytes(m.data, "little"))

        t = threading.Thread(target=read)
        t.start()
        for i in range(n):
            tx.send(can.Message(arbitration_id=0x321, is_extended_id=False, data=i.to_bytes(2, "little")))
        t.join(120)
        stats = rd.stats()
    assert got == list(range(n))
    assert stats["clients_dropped"] == 0 and stats["rx_missed"] == 0


def test_realtime_slow_reader_counts_drops_and_stays(hub_factory):
    hub = hub_factory(["--clock", "realtime"])
    with can.Bus(interface="primo", channel=hub.path, client_name="sleeper") as slow, \
            can.Bus(interface="primo", channel=hub.path, client_name="reader") as rd, \
            can.Bus(interface="primo", channel=hub.path, client_name="burst") as tx:
        for i in range(3000):
            tx.send(can.Message(arbitration_id=0x321, is_extended_id=False, data=b"\x00"))
            if i % 100 == 99:
                recv_exactly(rd, 100)
        tx.flush()
        n = 0
        while slow.recv(0.3) is not None:
            n += 1
        assert slow.rx_dropped > 0
        assert n + slow.rx_dropped == 3000
        assert slow.state == can.BusState.ACTIVE  # still connected
        slow.send(can.Message(arbitration_id=0x322, is_extended_id=False, data=b""))
        assert recv_exactly(rd, 1)[0].arbitration_id == 0x322


@pytest.mark.hub_complaints_expected
def test_hub_full_is_reported_as_such(hub):
    import socket

    idle = []
    time.sleep(0.2)  # the fixture's probe connection is gone
    try:
        for _ in range(64):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
            s.connect(hub.path)
            idle.append(s)
        time.sleep(0.1)
        with pytest.raises(can.CanInitializationError, match="hub full"):
            can.Bus(interface="primo", channel=hub.path)
        # slots without HELLO time out: a client gets in after ~2 s
        deadline = time.monotonic() + 10
        while True:
            try:
                can.Bus(interface="primo", channel=hub.path).shutdown()
                break
            except can.CanInitializationError:
                assert time.monotonic() < deadline, "the idle connections were never dropped"
                time.sleep(0.2)
    finally:
        for s in idle:
            s.close()


def test_error_frames_in_the_hub_log_are_error_frames_for_python_can(hub_factory, tmp_path):
    """The hub logs a destroyed frame as a bus error (CAN_ERR_PROT |
    CAN_ERR_BUSERROR), which can.LogReader reads as an error frame, not as a
    data frame with the extended id 0x00000008."""
    log = tmp_path / "bus.log"
    hub = hub_factory(["--corrupt", "1", "--log", str(log)])
    with can.Bus(interface="primo", channel=hub.path, client_name="tx") as tx, \
            can.Bus(interface="primo", channel=hub.path, client_name="rx") as rx:
        tx.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x01"))
        live = []
        while (m := rx.recv(0.5)) is not None:
            live.append(m)
    stop_process(hub.proc)
    logged = list(can.LogReader(str(log)))
    assert live and all(m.is_error_frame for m in live)
    assert len(logged) == len(live)
    assert all(m.is_error_frame for m in logged), logged[:3]


def test_timestamps_are_dates_and_channels_short_names(bus_factory, tmp_path):
    a = bus_factory()
    b = bus_factory(channel_name="cell0")
    raw = bus_factory(epoch=False)
    a.send(can.Message(arbitration_id=0x10, is_extended_id=False, data=b"\x01"))
    m, r = b.recv(RECV_TIMEOUT), raw.recv(RECV_TIMEOUT)
    assert abs(m.timestamp - time.time()) < 120  # the hub's start + bus time
    assert m.timestamp - r.timestamp == pytest.approx(b.epoch_ns / 1e9, abs=1e-6)
    assert r.timestamp < 10  # bus time
    assert m.channel == "cell0"
    assert a.channel == "simbus0"
    # a log written from the bus: a short interface name, a real date
    out = tmp_path / "t.log"
    with can.Logger(str(out)) as w:
        w(m)
    line = out.read_text().split()
    assert line[1] == "cell0"
    asc = tmp_path / "t.asc"
    with can.ASCWriter(str(asc)) as w:
        w(m)
    assert time.strftime("%Y") in asc.read_text().splitlines()[0]  # "date ... 2026", not 1970
    with pytest.raises(can.CanInitializationError, match="not an interface name"):
        bus_factory(channel_name="/tmp/a/very/long/socket/path.sock")
