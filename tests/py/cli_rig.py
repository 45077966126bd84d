"""The rig of the `primo` CLI tests: a primo-bus hub and primo-plant on it
(or, with PRIMO_TEST_CAN=socketcan:IF, the plant on that SocketCAN
interface, as the VM runs them), and `primo` run as the console script."""

from __future__ import annotations

import math
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import conftest as fx  # noqa: E402  (the tests/py fixtures: binaries, hubs)

ROOT = fx.ROOT
PRIMO = Path(sys.executable).with_name("primo")
UNITS_PER_RAD = (1 << 20) * 100 / (2 * math.pi)
#: on SocketCAN in the VM (PRIMO_TEST_CAN): code runs several times slower under TCG
SLOW = bool(os.environ.get("PRIMO_TEST_CAN"))


def primo(*args, timeout=60, env=None, check=None, input_=None, subprocess_=False):
    """Runs `primo ARGS`; (returncode, stdout, stderr). In this process
    (primo_tools.cli.main.run, the console script's body without its signal
    set-up: a Python start-up per call would make the suite slow), or as the
    installed console script with env or subprocess_."""
    argv = [str(a) for a in args]
    if SLOW and argv:
        # in the VM (TCG, several times slower) the node-facing waits get room
        if argv[0] in ("sdo", "drive", "nmt", "scan") and "--timeout" not in argv and "--help" not in argv:
            argv += ["--timeout", "15"]
        if argv[0] == "drive" and "--wait" not in argv:
            argv += ["--wait", "60"]
        if argv[0] in ("monitor", "dbc") and "--sdo-timeout" not in argv and "--input" not in argv:
            argv += ["--sdo-timeout", "3"]
    if env is None and not subprocess_:
        import contextlib
        import io

        from primo_tools.cli.main import run
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = run(argv)
            except SystemExit as exc:  # argparse
                rc = exc.code if isinstance(exc.code, int) else 1
        rc, o, e = rc, out.getvalue(), err.getvalue()
    else:
        e_ = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        e_.update(env or {})
        if not PRIMO.exists():
            pytest.fail(f"{PRIMO} missing: `make setup` installs the console script", pytrace=False)
        p = subprocess.run([str(PRIMO), *argv], capture_output=True, text=True,
                           timeout=timeout, env=e_, cwd=ROOT, input=input_)
        rc, o, e = p.returncode, p.stdout, p.stderr
    if check is not None:
        assert rc == check, f"primo {' '.join(argv)}: rc {rc}\nstdout:\n{o}\nstderr:\n{e}"
    return rc, o, e


def assert_one_line_error(rc, out, err, *needles, status=1):
    assert rc == status, (rc, out, err)
    assert "Traceback" not in err and "Traceback" not in out, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one error line, got:\n{err}"
    for n in needles:
        assert n.lower() in lines[0].lower(), f"{n!r} not in {lines[0]!r}"


class Rig:
    """A bus (hub socket or SocketCAN interface) with primo-plant on it."""

    def __init__(self, spec: str, hub, plant: subprocess.Popen, tmp: Path, mode: str):
        self.spec, self.hub, self.plant, self.tmp, self.mode = spec, hub, plant, tmp, mode

    @property
    def can(self) -> list[str]:
        return ["--can", self.spec]

    def bus(self, **kw):
        import can
        if self.spec.startswith("simbus:"):
            return can.Bus(interface="primo", channel=self.spec[7:], **kw)
        return can.Bus(interface="socketcan", channel=self.spec.split(":", 1)[1], **kw)

    def send(self, frames, gap=0.001):
        """Sends python-can messages (or (id, bytes) pairs), gap s apart."""
        import can
        with self.bus() as b:
            for f in frames:
                if not isinstance(f, can.Message):
                    f = can.Message(arbitration_id=f[0], data=f[1], is_extended_id=False)
                b.send(f, timeout=2.0)
                if gap:
                    time.sleep(gap)
                while b.recv(0) is not None:  # read what the bus carries: a client that
                    pass                      # does not read is dropped by the hub

    def syncs(self, n, gap=0.001):
        self.send([(0x080, b"")] * n, gap)

    def stop(self):
        fx.stop_process(self.plant)
        if self.hub is not None:
            fx.stop_process(self.hub.proc)


def start_rig(tmp: Path, mode: str = "realtime", extra=()) -> Rig:
    can_env = os.environ.get("PRIMO_TEST_CAN")
    hub = None
    if can_env:
        spec = can_env
    else:
        exe = fx.binary("primo-bus")
        d = fx.short_tmpdir()
        path = os.path.join(d, "bus.sock")
        log = Path(d) / "hub.log"
        clock = "realtime" if mode == "realtime" else "virtual"
        with open(log, "wb") as lf:
            proc = subprocess.Popen([str(exe), "--socket", path, "--clock", clock],
                                    stdout=lf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        hub = fx.Hub(path, proc, log)
        hub.dir = d
        fx.wait_for_socket(path, proc, log)
        spec = hub.spec
    plog = open(tmp / "plant.out", "wb")
    plant = subprocess.Popen([str(fx.binary("primo-plant")), "--can", spec, "--mode", mode,
                              "--quiet", "--log", str(tmp / "plant.log"),
                              # 1 kHz physics: an eighth of the default's CPU on the wall
                              # clock (a shared host, or the VM under TCG); enough for SDO,
                              # NMT and the 402 state machine these tests drive
                              "--physics-hz", "1000", *extra],
                             cwd=ROOT, stdout=plog, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    rig = Rig(spec, hub, plant, tmp, mode)
    # booted: node 17 (the last) answers an SDO read of its device type
    deadline = time.monotonic() + 30
    while True:
        rc, out, err = primo("sdo", "read", "17", "0x1000", *rig.can, "--timeout", "0.3")
        if rc == 0:
            break
        if plant.poll() is not None or time.monotonic() > deadline:
            rig.stop()
            pytest.fail(f"primo-plant did not come up: {err}\n{(tmp / 'plant.out').read_text()}",
                        pytrace=False)
        time.sleep(0.2)
    return rig


def stop_rig(rig: Rig):
    rig.stop()
    if rig.hub is not None:
        shutil.rmtree(rig.hub.dir, ignore_errors=True)


def rpdo1(node: int, controlword: int, target_units: int):
    return (0x200 + node, struct.pack("<Hi", controlword, int(target_units)))


def make_motion_log(tmp: Path) -> Path:
    """A lockstep run like the demo's, short: NMT start, drives 1..6 enabled
    through RPDO1, 300 cycles of a (1 - cos) move on every joint, then a
    set-point jump on drive 3 (following error, EMCY 0x8611). Returns the
    plant's candump log (iface rx: what it received, tx: what it sent)."""
    import can

    exe = fx.binary("primo-bus")
    d = fx.short_tmpdir()
    path = os.path.join(d, "bus.sock")
    hlog = Path(d) / "hub.log"
    with open(hlog, "wb") as lf:
        hub = subprocess.Popen([str(exe), "--socket", path, "--clock", "virtual"], stdout=lf,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    fx.wait_for_socket(path, hub, hlog)
    log = tmp / "motion.log"
    bus = can.Bus(interface="primo", channel=path)  # before the plant: its boot-ups are seen
    with open(tmp / "motion-plant.out", "wb") as po:
        plant = subprocess.Popen([str(fx.binary("primo-plant")), "--can", f"simbus:{path}",
                                  "--mode", "lockstep", "--quiet", "--log", str(log)],
                                 cwd=ROOT, stdout=po, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL)
    try:
        with bus:
            def cycle(frames):
                for f in frames:
                    bus.send(can.Message(arbitration_id=f[0], data=f[1], is_extended_id=False))
                bus.send(can.Message(arbitration_id=0x080, data=b"", is_extended_id=False))
                got = set()
                deadline = time.monotonic() + 10
                while len(got) < 6 and time.monotonic() < deadline:
                    m = bus.recv(0.5)
                    if m is not None and 0x181 <= m.arbitration_id <= 0x186:
                        got.add(m.arbitration_id)
                        pos[m.arbitration_id - 0x180] = struct.unpack_from("<i", m.data, 2)[0]
                assert len(got) == 6, f"TPDO1 of drives {sorted(got)} only"

            boot = set()
            deadline = time.monotonic() + 30
            while len(boot) < 10 and time.monotonic() < deadline:
                m = bus.recv(0.5)
                if m is not None and 0x701 <= m.arbitration_id <= 0x77F and m.data[:1] == b"\0":
                    boot.add(m.arbitration_id)
            assert len(boot) == 10, f"boot-ups: {sorted(boot)}"
            pos = {n: 0 for n in range(1, 7)}
            bus.send(can.Message(arbitration_id=0, data=b"\x01\x00", is_extended_id=False))
            for cw in (0x06, 0x07, 0x0F):
                for _ in range(3):
                    cycle([rpdo1(n, cw, pos[n]) for n in range(1, 7)])
            p0 = dict(pos)
            for k in range(300):
                s = 0.1 * (1 - math.cos(math.pi * k / 300)) * UNITS_PER_RAD
                cycle([rpdo1(n, 0x0F, p0[n] + s * (1 if n % 2 else -1)) for n in range(1, 7)])
            for k in range(30):  # drive 3 jumps 0.5 rad: following error
                cycle([rpdo1(n, 0x0F, p0[n] + 0.2 * UNITS_PER_RAD * (1 if n % 2 else -1)
                             + (0.5 * UNITS_PER_RAD if n == 3 else 0)) for n in range(1, 7)])
    finally:
        fx.stop_process(plant)
        fx.stop_process(hub)
        shutil.rmtree(d, ignore_errors=True)
    assert log.stat().st_size > 0
    return log


CANTOOLS = Path(sys.executable).with_name("cantools")


def cantools_values(dbc: Path, log: Path) -> list[tuple[int, dict]]:
    """(COB-ID, {signal: value}) of every frame `cantools decode` decodes."""
    p = subprocess.run([str(CANTOOLS), "decode", "--single-line", str(dbc)],
                       stdin=open(log), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    out = []
    for ln in p.stdout.splitlines():
        m = re.match(r"^\(\S+\)\s+\S+\s+([0-9A-F]+)#\S*\s+::\s+(\w+)\((.*)\)\s*$", ln)
        if not m:
            continue
        vals = {}
        for part in m.group(3).split(", "):
            k, v = part.split(": ", 1)
            vals[k] = float(v.split()[0])
        out.append((int(m.group(1), 16), vals))
    return out


def monitor_values(log: Path) -> list[tuple[int, list[float]]]:
    """(COB-ID, [values]) of every PDO line of `primo monitor --input`."""
    _, out, _ = primo("monitor", "--input", log, "--show", "pdo", "--interval", "0", check=0)
    res = []
    for ln in out.splitlines():
        m = re.match(r"^\S+ [TR]PDO\d+\s+([0-9A-F]{3}) node \d+: (.*)$", ln)
        if m:
            vals = [float(v) for v in re.findall(r"=(-?[0-9.]+(?:e[-+]?\d+)?)", m.group(2))]
            res.append((int(m.group(1), 16), vals))
    return res
