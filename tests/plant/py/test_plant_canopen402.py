"""primo-plant against a CANopen master nobody here wrote: the PyPI canopen package.

`primo-plant --mode lockstep --profile classic` joins a primo-bus hub through
the C HAL; canopen joins the same hub through the python-can interface
"primo" and drives node 1 as a `BaseNode402` built from the shipped EDS
(plant/eds/primo-drive.eds): boot-up, PDO configuration read over SDO, NMT
OPERATIONAL, CSP, OPERATION ENABLED through canopen's own state machine,
target positions streamed with SYNC (the plant advances one cycle per SYNC,
so the test sends RPDO1 + SYNC every cycle from a thread), the actual
position following, quick stop (0x605A = 6: stay in QUICK STOP ACTIVE),
a following-error fault provoked by a set-point jump (EMCY 0x8611) and the
fault reset. Nothing depends on the speed of the machine beyond canopen's own
timeouts: the plant's time is the SYNC count.
"""
import importlib.util
import math
import shutil
import subprocess
import threading
import time
from pathlib import Path

import canopen
import pytest

ROOT = Path(__file__).resolve().parents[3]
_spec = importlib.util.spec_from_file_location("primo_py_fixtures", ROOT / "tests" / "py" / "conftest.py")
fx = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fx)

NODE = 1
EDS = ROOT / "plant" / "eds" / "primo-drive.eds"
# position units: encoder increments at the motor, 2^20 per motor revolution, gear 100
UNITS_PER_RAD = (1 << 20) * 100 / (2 * math.pi)


class Cycler(threading.Thread):
    """Every `period` s of wall time: RPDO1 (controlword + target position) then SYNC."""

    def __init__(self, network, node, period=0.002):
        super().__init__(daemon=True)
        self.network, self.node, self.period = network, node, period
        self.stop_flag = threading.Event()
        self.count = 0
        self.target_fn = None  # cycle count -> target position (units), or None: keep
        self.lock = threading.Lock()

    def run(self):
        rpdo = self.node.rpdo[1]
        while not self.stop_flag.is_set():
            with self.lock:
                if self.target_fn is not None:
                    rpdo["Target position"].raw = int(self.target_fn(self.count))
                rpdo.transmit()
                self.network.sync.transmit()
                self.count += 1
            time.sleep(self.period)

    def wait_cycles(self, n, timeout=30.0):
        end = self.count + n
        deadline = time.monotonic() + timeout
        while self.count < end:
            assert time.monotonic() < deadline, "the cycler stalled"
            time.sleep(0.005)

    def stop(self):
        self.stop_flag.set()
        self.join(5)


@pytest.fixture
def rig(tmp_path):
    """(network, node, plant process): the plant booted, canopen connected."""
    hub, d = fx.start_hub()
    network = canopen.Network()
    network.connect(interface="primo", channel=hub.path)
    node = canopen.BaseNode402(NODE, str(EDS))
    network.add_node(node)
    booted = threading.Event()

    def on_bootup(cob, data, ts):
        if data[:1] == b"\x00":
            booted.set()

    network.subscribe(0x700 + NODE, on_bootup)
    log = open(tmp_path / "plant.log", "wb")
    proc = subprocess.Popen(
        [str(fx.binary("primo-plant")), "--can", hub.spec, "--mode", "lockstep", "--profile", "classic",
         "--q0", "0,0.4,1.2,0,0.8,0", "--stats", "--log", str(tmp_path / "plant.candump")],
        cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    try:
        assert booted.wait(20), "no boot-up message from drive 1"
        network.unsubscribe(0x700 + NODE, on_bootup)
        yield network, node, proc
    finally:
        network.disconnect()
        fx.stop_process(proc)
        log.close()
        fx.stop_process(hub.proc)
        shutil.rmtree(d, ignore_errors=True)
    text = (tmp_path / "plant.log").read_text(errors="replace")
    assert proc.returncode == 0, text
    assert "SYNCs" in text, text  # the counters printed at the clean exit


def wait_until(pred, timeout=10.0, what="condition"):
    deadline = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def test_csp_follow_quick_stop_fault_reset(rig):
    network, node, _ = rig
    # identity and modes over SDO, as the EDS describes them
    assert node.sdo[0x1000].raw == 0x00020192
    assert node.sdo["Supported drive modes"].raw & (1 << 7)  # CSP
    assert node.nmt.state == "PRE-OPERATIONAL"
    node.setup_402_state_machine(read_pdos=True)
    assert 0x6040 in node.rpdo_pointers and 0x607A in node.rpdo_pointers
    assert 0x6041 in node.tpdo_values and 0x6064 in node.tpdo_values
    assert node.tpdo[1].enabled and node.tpdo[1].trans_type == 1

    node.sdo[0x6060].raw = 8  # cyclic synchronous position
    node.sdo[0x605A].raw = 6  # quick stop: ramp, then stay in QUICK STOP ACTIVE
    pos0 = node.sdo[0x6064].raw
    node.rpdo_pointers[0x607A].raw = pos0
    node.nmt.state = "OPERATIONAL"
    cyc = Cycler(network, node)
    cyc.start()
    try:
        cyc.wait_cycles(5)
        assert node.state == "SWITCH ON DISABLED"
        node.state = "OPERATION ENABLED"  # canopen's own walk through the state machine
        assert node.state == "OPERATION ENABLED"
        assert node.op_mode == "CYCLIC SYNCHRONOUS POSITION"

        # stream a smooth move of joint 1: 0.2 rad in 400 cycles (1 - cos), then hold
        amp = 0.2 * UNITS_PER_RAD
        start = cyc.count + 1
        errs = []

        def target(k):
            s = min(max((k - start) / 400.0, 0.0), 1.0)
            return pos0 + amp * 0.5 * (1 - math.cos(math.pi * s))

        with cyc.lock:
            cyc.target_fn = target
        for _ in range(20):
            cyc.wait_cycles(25)
            actual = node.tpdo_values[0x6064]
            errs.append(abs(actual - target(cyc.count)) / UNITS_PER_RAD)
        cyc.wait_cycles(200)
        final = node.tpdo[1]["Position actual value"].raw
        assert abs(final - (pos0 + amp)) / UNITS_PER_RAD < 1e-3, (final, pos0 + amp)
        # during the move the actual position trails by the few cycles in flight
        assert max(errs) < 0.02, errs
        assert node.state == "OPERATION ENABLED"

        # quick stop (0x605A = 6): QUICK STOP ACTIVE and at rest, then back to OPERATION ENABLED
        node.state = "QUICK STOP ACTIVE"
        cyc.wait_cycles(100)
        assert node.state == "QUICK STOP ACTIVE"
        assert abs(node.tpdo[2]["Velocity actual value"].raw) / UNITS_PER_RAD < 0.01
        with cyc.lock:
            held = node.tpdo_values[0x6064]
            cyc.target_fn = lambda k: held
        cyc.wait_cycles(5)
        node.state = "OPERATION ENABLED"
        assert node.state == "OPERATION ENABLED"

        # a set-point jump of 0.5 rad in one cycle: following error, EMCY 0x8611, FAULT
        with cyc.lock:
            cyc.target_fn = lambda k: held + 0.5 * UNITS_PER_RAD
        wait_until(lambda: any(e.code == 0x8611 for e in node.emcy.log), what="EMCY 0x8611")
        wait_until(lambda: node.state == "FAULT", what="FAULT")
        assert node.sdo[0x603F].raw == 0x8611
        assert node.sdo[0x1001].raw != 0
        # fault reset: set-point back at the actual position, canopen walks FAULT -> ... -> OPERATION ENABLED
        cyc.wait_cycles(50)
        with cyc.lock:
            here = node.tpdo_values[0x6064]
            cyc.target_fn = lambda k: here
        cyc.wait_cycles(5)
        node.state = "OPERATION ENABLED"
        assert node.state == "OPERATION ENABLED"
        wait_until(lambda: any(e.code == 0x0000 for e in node.emcy.log), what="EMCY error reset")
        cyc.wait_cycles(50)
        assert abs(node.tpdo_values[0x6064] - here) / UNITS_PER_RAD < 1e-3
        assert node.sdo[0x603F].raw == 0
    finally:
        cyc.stop()


def test_sensor_nodes_and_bad_rpdo(rig, tmp_path):
    network, node, _ = rig
    ft = canopen.RemoteNode(0x10, str(ROOT / "plant" / "eds" / "primo-ft.eds"))
    dist = canopen.RemoteNode(0x11, str(ROOT / "plant" / "eds" / "primo-dist.eds"))
    network.add_node(ft)
    network.add_node(dist)
    ft.tpdo.read()
    dist.tpdo.read()
    assert dist.sdo[0x1018][2].raw == 0x404D
    network.nmt.state = "OPERATIONAL"  # broadcast
    got = {}
    ev = threading.Event()

    def on_ft(m):
        got["fz"] = m["Wrench.Fz (mN)"].raw
        ev.set()

    ft.tpdo[2].add_callback(on_ft)
    for _ in range(200):
        network.sync.transmit()
        time.sleep(0.001)
    assert ev.wait(5), "no F/T TPDO2"
    # the tool (0.5 kg) hangs on the sensor: |F| about 4.9 N in some direction
    fx_, fy_ = ft.sdo[0x2000][1].raw, ft.sdo[0x2000][2].raw
    assert abs(math.sqrt(fx_ ** 2 + fy_ ** 2 + got["fz"] ** 2) - 4905) < 300
    d_um = dist.sdo[0x2100].raw
    assert abs(dist.sdo[0x2102].raw * 1e6 - d_um) < 1.0
    # a wrong-length RPDO1 to drive 1: EMCY 0x8210, and the node keeps answering
    network.send_message(0x200 + NODE, b"\x06\x00\x00")
    wait_until(lambda: any(e.code == 0x8210 for e in node.emcy.log), what="EMCY 0x8210")
    assert node.sdo[0x6041].raw & 0x4F == 0x40


def test_cell_nodes_with_their_eds(rig):
    """The I/O node 18 and the encoder node 19 through the PyPI canopen package with the
    shipped EDS files: identity, the PDO set-up read over SDO, do1 by SDO and din1 in the
    event TPDO after the gripper's 50 ms, the encoder's TPDO every 10th SYNC."""
    network, _, _ = rig
    io = canopen.RemoteNode(18, str(ROOT / "plant" / "eds" / "primo-io.eds"))
    enc = canopen.RemoteNode(19, str(ROOT / "plant" / "eds" / "primo-enc.eds"))
    network.add_node(io)
    network.add_node(enc)
    assert io.sdo[0x1000].raw == 0x00030191 and io.sdo[0x1018][2].raw == 0x0401
    assert enc.sdo[0x1000].raw == 0x00050196 and enc.sdo[0x1018][2].raw == 0x0406
    assert enc.sdo[0x6005].raw == 1000
    assert io.sdo[0x6206][1].raw == 0xFF and io.sdo[0x6207][1].raw == 0
    io.tpdo.read()
    io.rpdo.read()
    enc.tpdo.read()
    assert io.tpdo[1].cob_id == 0x192 and io.tpdo[1].trans_type == 255
    assert io.tpdo[1].inhibit_time == 10 and io.tpdo[1].event_timer == 100
    assert io.rpdo[1].cob_id == 0x212
    assert enc.tpdo[1].cob_id == 0x193 and enc.tpdo[1].trans_type == 10
    assert [v.index for v in enc.tpdo[1].map] == [0x6004, 0x6030]
    din, pos = [], []
    io.tpdo[1].add_callback(lambda m: din.append(m[0].raw))
    enc.tpdo[1].add_callback(lambda m: pos.append(m[0].raw))
    network.nmt.state = "OPERATIONAL"
    io.sdo[0x6200][1].raw = 0x01  # close the gripper
    for _ in range(120):
        network.sync.transmit()
        time.sleep(0.001)
    wait_until(lambda: any(v & 1 for v in din), what="din1 in the I/O TPDO")
    assert io.sdo[0x6000][1].raw & 1
    wait_until(lambda: len(pos) >= 10, what="ten encoder TPDOs")
    assert all(p == 0 for p in pos)  # the conveyor stands still (do2 = 0)


def _scripted_run(tmp_path, tag, jump):
    """primo-plant fed one fixed frame sequence; returns its candump log without timestamps."""
    import can
    import struct

    hub, d = fx.start_hub()
    logf = tmp_path / f"{tag}.candump"
    out = open(tmp_path / f"{tag}.out", "wb")
    q0 = [0.1, 0.4, 1.2, 0.2, 0.8, -0.3]
    proc = subprocess.Popen(
        [str(fx.binary("primo-plant")), "--can", hub.spec, "--quiet", "--q0", ",".join(map(str, q0)),
         "--log", str(logf)], cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    try:
        with can.Bus(interface="primo", channel=hub.path, receive_own_messages=False) as bus:
            deadline = time.monotonic() + 20
            while True:  # the boot-up of the last node: the plant is listening
                m = bus.recv(0.5)
                if m is not None and m.arbitration_id == 0x711:
                    break
                assert time.monotonic() < deadline, "no boot-up from primo-plant"
            bus.send(can.Message(arbitration_id=0, data=b"\x01\x00", is_extended_id=False))
            n = 300
            for k in range(n):  # lockstep master: one cycle, then wait for its answer
                cw = 0x06 if k < 2 else (0x07 if k < 4 else 0x0F)
                for j in range(6):
                    t = q0[j] + (2e-4 * (k - 100) * jump if k > 100 else 0.0)  # 0.2 rad/s x jump
                    data = struct.pack("<Hi", cw, int(round(t * UNITS_PER_RAD)))
                    bus.send(can.Message(arbitration_id=0x201 + j, data=data, is_extended_id=False))
                bus.send(can.Message(arbitration_id=0x80, data=b"", is_extended_id=False))
                deadline = time.monotonic() + 10
                while True:
                    m = bus.recv(0.5)
                    if m is not None and m.arbitration_id == 0x191:  # the last TPDO of a cycle (distance)
                        break
                    assert time.monotonic() < deadline, f"cycle {k}: no distance TPDO"
    finally:
        fx.stop_process(proc)
        out.close()
        fx.stop_process(hub.proc)
        shutil.rmtree(d, ignore_errors=True)
    assert proc.returncode == 0, (tmp_path / f"{tag}.out").read_text(errors="replace")
    lines = logf.read_text().splitlines()
    return [ln.split(" ", 1)[1] for ln in lines]


def test_lockstep_deterministic(tmp_path):
    a = _scripted_run(tmp_path, "a", 1)
    b = _scripted_run(tmp_path, "b", 1)
    c = _scripted_run(tmp_path, "c", 2)
    assert sum(1 for ln in a if ln.startswith("rx 080#")) == 300
    assert len(a) > 300 * 20  # 7 frames in, ~16 out per cycle
    assert a == b  # same frames in, same frames out (timestamps aside)
    assert a != c  # and the comparison can tell a different input
