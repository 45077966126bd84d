"""primo-plant and its bus (issue 10): it says why the bus went away and
exits non-zero, a standard CANopen master that knows nothing of lockstep sees
heartbeats before the first SYNC and finds 0x6061 in a TPDO, --stats counts
every EMCY, the log is visible while it runs, and it starts from any
directory."""
import importlib.util
import logging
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
EDS = ROOT / "plant" / "eds" / "primo-drive.eds"


@pytest.fixture
def cell(tmp_path):
    """(hub, start_plant): a hub; start_plant(*args) starts primo-plant on it."""
    hub, d = fx.start_hub()
    procs = []

    def start_plant(*args, cwd=ROOT):
        p = subprocess.Popen([str(fx.binary("primo-plant")), "--can", hub.spec, "--quiet", *args], cwd=cwd,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
        procs.append(p)
        return p

    yield hub, start_plant
    for p in procs:
        fx.stop_process(p)
    fx.stop_process(hub.proc)
    shutil.rmtree(d, ignore_errors=True)


def wait_bootup(bus, timeout=20):
    deadline = time.monotonic() + timeout
    while True:
        m = bus.recv(0.5)
        if m is not None and m.arbitration_id == 0x711:
            return
        assert time.monotonic() < deadline, "no boot-up from primo-plant"


@pytest.mark.parametrize("how,why", [(signal.SIGKILL, "connection to the bus hub was lost"),
                                     (signal.SIGTERM, "the bus hub stopped")])
def test_hub_gone_is_said_and_fails(cell, how, why):
    import can

    hub, start_plant = cell
    p = start_plant()
    with can.Bus(interface="primo", channel=hub.path) as bus:
        wait_bootup(bus)
    hub.proc.send_signal(how)
    hub.proc.wait(10)
    _, err = p.communicate(timeout=20)
    assert p.returncode == 1, err
    assert "was closed" in err and why in err, err


def test_standard_master_before_the_first_sync(cell):
    """canopen's wait_for_heartbeat() and setup_402_state_machine() on the
    default plant (lockstep) without any SYNC: heartbeats run on the wall
    clock until the first SYNC, and TPDO3 carries 0x6061."""
    import canopen

    hub, start_plant = cell
    p = start_plant()
    network = canopen.Network()
    network.connect(interface="primo", channel=hub.path)
    records = []

    class Keep(logging.Handler):
        def emit(self, record):
            records.append(record.getMessage())

    h = Keep(level=logging.WARNING)
    logging.getLogger("canopen").addHandler(h)
    try:
        node = canopen.BaseNode402(1, str(EDS))
        network.add_node(node)
        time.sleep(0.3)
        assert node.nmt.wait_for_heartbeat(2) == "PRE-OPERATIONAL"
        node.setup_402_state_machine(read_pdos=True)
        assert 0x6061 in node.tpdo_values
        assert not [r for r in records if "not configured" in r], records
    finally:
        logging.getLogger("canopen").removeHandler(h)
        network.disconnect()
    assert p.poll() is None


def test_stats_count_every_emcy_and_the_log_is_live(cell, tmp_path):
    import can

    hub, start_plant = cell
    log = tmp_path / "plant.log"
    p = start_plant("--stats", "--log", str(log))
    with can.Bus(interface="primo", channel=hub.path) as bus:
        wait_bootup(bus)
        # the log is line-buffered: the boot-up lines are there while it runs
        text = log.read_text()
        assert text.endswith("\n") and " tx 711#00" in text, text
        bus.send(can.Message(arbitration_id=0, data=b"\x01\x00", is_extended_id=False))
        bus.send(can.Message(arbitration_id=0x201, data=b"\x06\x00\x00", is_extended_id=False))  # 3 bytes
        emcy = 0
        for _ in range(3):
            bus.send(can.Message(arbitration_id=0x80, data=b"", is_extended_id=False))
        end = time.monotonic() + 2
        while time.monotonic() < end:
            m = bus.recv(0.2)
            if m is not None and 0x81 <= m.arbitration_id <= 0xFF:
                emcy += 1
        bus.flush()
    assert emcy == 1  # EMCY 0x8210 of drive 1, from the CANopen stack
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=10)
    assert p.returncode == 0, err
    assert "EMCY 1," in err, err
    # the log's time base: the hub's epoch (its start) + bus time: real dates
    first = list(can.LogReader(str(log)))[0]
    assert abs(first.timestamp - time.time()) < 120


def test_starts_from_any_directory(tmp_path):
    """The default URDF and scene are found from the install, not the cwd."""
    r = subprocess.run([str(fx.binary("primo-plant")), "--write-eds", str(tmp_path), "--quiet"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "primo-drive.eds").read_bytes() == EDS.read_bytes()
