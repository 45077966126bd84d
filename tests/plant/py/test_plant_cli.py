"""primo-plant's command line: --help, precise errors for bad values (exit 2),
--write-eds, the realtime mode over primo-bus, the fd profile, clean exit on
SIGTERM with the counters."""
import importlib.util
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
_spec = importlib.util.spec_from_file_location("primo_py_fixtures", ROOT / "tests" / "py" / "conftest.py")
fx = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fx)


def plant(*args, timeout=30):
    return subprocess.run([str(fx.binary("primo-plant")), *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def test_help():
    r = plant("--help")
    assert r.returncode == 0
    for opt in ("--can", "--mode", "--profile", "--cycle-us", "--physics-hz", "--urdf", "--scene", "--node-base",
                "--ft-id", "--dist-id", "--ft-noise", "--ft-bias", "--seed", "--q0", "--log", "--stats",
                "--quiet", "--write-eds"):
        assert opt in r.stdout


@pytest.mark.parametrize("args,msg", [
    ([], "--can CHANNEL is required"),
    (["--can", "foo:bar"], 'unknown CAN backend "foo"'),
    (["--can", "loopback:0", "--mode", "fast"], "--mode: expected lockstep or realtime, got 'fast'"),
    (["--can", "loopback:0", "--profile", "xl"], "--profile: expected classic or fd, got 'xl'"),
    (["--can", "loopback:0", "--cycle-us", "12x"], "--cycle-us: expected an integer 100..100000, got '12x'"),
    (["--can", "loopback:0", "--physics-hz", "7300"], "is not a multiple of the cycle rate"),
    (["--can", "loopback:0", "--node-base", "0"], "--node-base: expected an integer 1..122, got '0'"),
    (["--can", "loopback:0", "--ft-id", "3"], "sensor node-ID 3 clashes with the drives 1..6"),
    (["--can", "loopback:0", "--ft-id", "17"], "share node-ID 17"),
    (["--can", "loopback:0", "--io-id", "16"], "F/T sensor and I/O node share node-ID 16"),
    (["--can", "loopback:0", "--enc-id", "18"], "I/O node and encoder node share node-ID 18"),
    (["--can", "loopback:0", "--enc-id", "2"], "sensor node-ID 2 clashes with the drives 1..6"),
    (["--can", "loopback:0", "--io-id", "128"], "--io-id: expected an integer 1..127, got '128'"),
    (["--can", "loopback:0", "--q0", "1,2,3"], "--q0: expected 6 numbers, got 3 in '1,2,3'"),
    (["--can", "loopback:0", "--q0", "1,2,nan,4,5,6"], "--q0: expected 6 finite numbers"),
    (["--can", "loopback:0", "--ft-bias", "1,2"], "--ft-bias: expected 6 numbers, got 2"),
    (["--can", "loopback:0", "--ft-noise", "-1"], "--ft-noise: a standard deviation must be >= 0"),
    (["--can", "loopback:0", "--seed"], "--seed needs a value"),
    (["--can", "loopback:0", "--bogus"], "unknown option '--bogus'"),
])
def test_bad_arguments(args, msg):
    r = plant(*args)
    assert r.returncode == 2, r.stderr
    assert msg in r.stderr, r.stderr


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.scene"
    bad.write_text("table top size 1 2\n")
    r = plant("--can", "loopback:0", "--scene", str(bad))
    assert r.returncode == 1
    assert "bad.scene:1" in r.stderr, r.stderr
    r = plant("--can", "loopback:0", "--urdf", str(tmp_path / "missing.urdf"))
    assert r.returncode == 1 and "missing.urdf" in r.stderr, r.stderr


def test_write_eds(tmp_path):
    r = plant("--write-eds", str(tmp_path), "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("primo-drive.eds", "primo-ft.eds", "primo-dist.eds", "primo-io.eds", "primo-enc.eds"):
        assert (tmp_path / name).read_bytes() == (ROOT / "plant" / "eds" / name).read_bytes(), name
    r = plant("--write-eds", str(tmp_path / "no" / "such"))
    assert r.returncode == 1 and "cannot write" in r.stderr


def _run_on_hub(extra, cycles=50):
    import can

    hub, d = fx.start_hub()
    proc = subprocess.Popen([str(fx.binary("primo-plant")), "--can", hub.spec, *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
    got = []
    try:
        with can.Bus(interface="primo", channel=hub.path, receive_own_messages=False, fd=True) as bus:
            deadline = time.monotonic() + 20
            while True:
                m = bus.recv(0.5)
                if m is not None and m.arbitration_id == 0x711:
                    break
                assert time.monotonic() < deadline, "no boot-up from primo-plant"
            bus.send(can.Message(arbitration_id=0, data=b"\x01\x00", is_extended_id=False))
            for _ in range(cycles):
                bus.send(can.Message(arbitration_id=0x80, data=b"", is_extended_id=False))
                time.sleep(0.002)
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                m = bus.recv(0.1)
                if m is not None:
                    got.append(m)
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=10)
        fx.stop_process(hub.proc)
        shutil.rmtree(d, ignore_errors=True)
    assert proc.returncode == 0, err
    return got, err


def test_cell_nodes_on_the_bus():
    """Lockstep over primo-bus: NMT start, do1 over RPDO 0x212, 100 SYNCs: the I/O TPDO
    0x192 on entering OPERATIONAL and with din1 50 SYNCs after do1, the encoder's 0x193
    (6 bytes) every 10th SYNC, and --trace-cell names the event with its time."""
    import can

    hub, d = fx.start_hub()
    proc = subprocess.Popen([str(fx.binary("primo-plant")), "--can", hub.spec, "--trace-cell", "--quiet"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                            text=True)
    io, enc = [], []
    try:
        with can.Bus(interface="primo", channel=hub.path, receive_own_messages=False, fd=True) as bus:
            deadline = time.monotonic() + 20
            while True:
                m = bus.recv(0.5)
                if m is not None and m.arbitration_id == 0x713:
                    break
                assert time.monotonic() < deadline, "no boot-up of the encoder node from primo-plant"

            def drain(t):
                end = time.monotonic() + t
                while time.monotonic() < end:
                    m = bus.recv(0.01)
                    if m is None:
                        continue
                    if m.arbitration_id == 0x192:
                        io.append((sync_no, bytes(m.data)))
                    elif m.arbitration_id == 0x193:
                        enc.append((sync_no, bytes(m.data)))

            sync_no = 0
            bus.send(can.Message(arbitration_id=0x80, data=b"", is_extended_id=False))  # simulated time from here
            sync_no = 1
            drain(0.2)
            bus.send(can.Message(arbitration_id=0, data=b"\x01\x00", is_extended_id=False))
            bus.send(can.Message(arbitration_id=0x212, data=b"\x01", is_extended_id=False))
            drain(0.2)
            for k in range(100):
                bus.send(can.Message(arbitration_id=0x80, data=b"", is_extended_id=False))
                sync_no = k + 2
                drain(0.004)
            drain(0.5)
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=10)
        fx.stop_process(hub.proc)
        shutil.rmtree(d, ignore_errors=True)
    assert proc.returncode == 0, err
    assert io and io[0] == (1, b"\x00"), io  # on entering OPERATIONAL
    assert any(data[0] & 1 for _, data in io), io  # din1 (its time: the trace's, below)
    assert len(enc) == 10 and all(len(data) == 6 for _, data in enc), enc
    assert "t = 0.051 s: gripper closed (din1 = 1)" in err, err
    assert "cell: outputs 0x01, inputs 0x01" in err, err


def test_realtime_mode():
    got, err = _run_on_hub(["--mode", "realtime", "--quiet"], cycles=30)
    # the physics ran on the wall clock; SYNCs brought TPDOs
    assert "realtime:" in err and " cycles, " in err, err
    assert any(m.arbitration_id == 0x181 and len(m.data) == 6 for m in got)
    assert "SYNCs" in err  # the counters at the SIGTERM exit


def test_fd_profile():
    got, err = _run_on_hub(["--profile", "fd", "--quiet"], cycles=10)
    t1 = [m for m in got if m.arbitration_id == 0x181]
    assert t1 and all(m.is_fd and m.bitrate_switch and len(m.data) == 12 for m in t1)  # sw, pos, vel, torque
    ft = [m for m in got if m.arbitration_id == 0x190]
    assert ft and all(m.is_fd and len(m.data) == 32 for m in ft)  # 6 x INTEGER32 + status, padded
