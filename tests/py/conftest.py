"""Fixtures of the primo Python tests.

The binaries come from $BUILD/bin (BUILD defaults to "build", relative to
the repository root). A missing binary FAILS the tests that need it, with
the command that builds it; it never skips them.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def build_dir() -> Path:
    b = Path(os.environ.get("BUILD", "build"))
    return b if b.is_absolute() else ROOT / b


def binary(name: str) -> Path:
    """Path of $BUILD/bin/NAME; fails the test when it is missing."""
    p = build_dir() / "bin" / name
    if not (p.is_file() and os.access(p, os.X_OK)):
        pytest.fail(
            f"{p} is missing: build it first (`make BUILD={os.environ.get('BUILD', 'build')} all`)",
            pytrace=False,
        )
    return p


def short_tmpdir() -> str:
    """A fresh directory with a short path (sun_path holds 107 bytes)."""
    base = "/tmp" if os.path.isdir("/tmp") else None
    return tempfile.mkdtemp(prefix="primo-py-", dir=base)


def wait_for_socket(path: str, proc: subprocess.Popen, log: Path, timeout: float = 20.0) -> None:
    """Waits until a hub accepts connections on path (or fails the test)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(
                f"`{' '.join(map(str, proc.args))}` exited with status {proc.returncode} "
                f"before its socket appeared:\n{log.read_text(errors='replace')}",
                pytrace=False,
            )
        if os.path.exists(path):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
            try:
                s.connect(path)
                return  # connect-then-close: the hub sees a client leave without HELLO
            except OSError:
                pass
            finally:
                s.close()
        time.sleep(0.05)
    pytest.fail(f"primo-bus did not open {path} within {timeout:g} s", pytrace=False)


class Hub:
    """A running primo-bus on a private socket."""

    def __init__(self, path: str, proc: subprocess.Popen, log: Path) -> None:
        self.path = path
        self.proc = proc
        self.log = log

    @property
    def spec(self) -> str:
        return f"simbus:{self.path}"

    def stderr_text(self) -> str:
        try:
            return self.log.read_text(errors="replace")
        except OSError:
            return ""


def start_hub(extra_args: list[str] | None = None) -> tuple[Hub, str]:
    exe = binary("primo-bus")
    d = short_tmpdir()
    path = os.path.join(d, "bus.sock")
    log = Path(d) / "primo-bus.log"
    args = [str(exe), "--socket", path, "--clock", "virtual", *(extra_args or [])]
    with open(log, "wb") as logf:
        proc = subprocess.Popen(args, stdout=logf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    hub = Hub(path, proc, log)
    try:
        wait_for_socket(path, proc, log)
    except BaseException:
        stop_process(proc)
        shutil.rmtree(d, ignore_errors=True)
        raise
    return hub, d


def sigint_default() -> None:
    """preexec_fn for a child the test stops with SIGINT: a run in the
    background (nohup make test &) hands its children SIGINT ignored, and
    Python then installs no KeyboardInterrupt handler, so the child would
    never stop on it"""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop_process(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout: float = 10.0) -> None:
    if proc.poll() is None:
        try:
            proc.send_signal(sig)
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


#: hub stderr lines that mean a client broke the protocol (proto.h)
PROTOCOL_COMPLAINTS = ("malformed", "closed without BYE", "Connection reset")


def protocol_complaints(h: "Hub") -> list[str]:
    return [ln for ln in h.stderr_text().splitlines() if any(c in ln for c in PROTOCOL_COMPLAINTS)]


@pytest.fixture
def hub(request):
    """A fresh primo-bus hub (virtual clock) on a temporary socket. At
    teardown the hub's stderr must hold no complaint about the clients
    (tests that break the protocol on purpose mark themselves
    @pytest.mark.hub_complaints_expected)."""
    h, d = start_hub()
    yield h
    stop_process(h.proc)
    bad = protocol_complaints(h)
    shutil.rmtree(d, ignore_errors=True)
    if bad and request.node.get_closest_marker("hub_complaints_expected") is None:
        pytest.fail("primo-bus complained about a python-can client:\n" + "\n".join(bad), pytrace=False)


def pytest_configure(config):
    config.addinivalue_line("markers", "hub_complaints_expected: the test breaks the protocol on purpose")


@pytest.fixture
def bus_factory(hub):
    """Opens PrimoBus instances on the hub; all are shut down at teardown."""
    import can

    opened = []

    def make(**kwargs):
        b = can.Bus(interface="primo", channel=hub.path, **kwargs)
        opened.append(b)
        return b

    yield make
    for b in opened:
        b.shutdown()


@pytest.fixture
def python():
    return sys.executable


@pytest.fixture
def hub_factory():
    """Starts hubs with extra primo-bus options: hub_factory(["--corrupt", "1"])."""
    started = []

    def make(extra_args):
        h, d = start_hub(list(extra_args))
        started.append((h, d))
        return h

    yield make
    bad = []
    for h, d in started:
        stop_process(h.proc)
        bad += protocol_complaints(h)
        shutil.rmtree(d, ignore_errors=True)
    if bad:
        pytest.fail("primo-bus complained about a python-can client:\n" + "\n".join(bad), pytrace=False)
