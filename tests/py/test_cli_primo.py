"""`primo`, the command line, against a running primo-plant.

Over the `primo` interface (a primo-bus hub) on the host; the VM suite runs
the same file with PRIMO_TEST_CAN=socketcan:vcan0. The plant runs in
realtime mode (its heartbeats and state machines keep time without SYNC);
one test repeats the SDO read against a lockstep plant.
"""

from __future__ import annotations

import os
import pty
import re
import select
import signal
import struct
import subprocess
import time
from pathlib import Path

import can
import pytest

from cli_rig import (PRIMO, ROOT, UNITS_PER_RAD, assert_one_line_error, primo, rpdo1,
                     start_rig, stop_rig)

ON_VCAN = bool(os.environ.get("PRIMO_TEST_CAN"))


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    r = start_rig(tmp_path_factory.mktemp("rig"))
    yield r
    stop_rig(r)


SUBCOMMANDS = {
    "sdo": ["INDEX[:SUB]|NAME", "--segmented", "--eds", "--can", "-i", "-c", "-b"],
    "nmt": ["start", "reset-comm", "NODE|all", "--timeout"],
    "scan": ["--nodes", "identity"],
    "drive": ["status", "quick-stop", "fault-reset", "MODE", "--wait"],
    "monitor": ["--plain", "--input", "--layout", "--window", "--show"],
    "log": ["FILE", "--duration", ".blf", ".trc", ".asc"],
    "replay": ["LOG", "--map", "--speed"],
    "plot": ["LOG", "--events", "--per-axis"],
    "dbc": ["--from-eds", ".kcd"],
}


@pytest.mark.parametrize("cmd", sorted(SUBCOMMANDS))
def test_help(cmd):
    rc, out, err = primo(cmd, "--help", check=0, subprocess_=True)
    flat = " ".join(out.split())
    for needle in SUBCOMMANDS[cmd]:
        assert needle in flat, f"primo {cmd} --help lacks {needle!r}:\n{out}"


def test_top_level_help_lists_every_subcommand():
    rc, out, _ = primo("--help", check=0)
    for cmd in SUBCOMMANDS:
        assert re.search(rf"^\s+{cmd}\s", out, re.M), out


# --- sdo -------------------------------------------------------------------------------

def test_sdo_read_by_name_index_and_sub(rig):
    _, out, _ = primo("sdo", "read", "1", "Statusword", *rig.can, check=0)
    assert out.startswith("0x6041:00 Statusword = ") and "UNSIGNED16" in out and "expedited" in out
    _, out, _ = primo("sdo", "read", "1", "0x1018:2", *rig.can, check=0)
    assert "= 1026 (0x00000402)" in out
    _, out, _ = primo("sdo", "read", "1", "Identity object:Product code", *rig.can, check=0)
    assert "= 1026 (0x00000402)" in out
    _, out, _ = primo("sdo", "read", "16", "1008", *rig.can, check=0)
    assert "'primo F/T sensor'" in out and "segmented" in out


def test_sdo_write_typed_and_segmented(rig):
    _, out, _ = primo("sdo", "write", "2", "Following error window", "123456", *rig.can, check=0)
    assert "123456" in out
    _, out, _ = primo("sdo", "read", "2", "0x6065", *rig.can, check=0)
    assert "= 123456 (0x0001E240)" in out
    _, out, _ = primo("sdo", "write", "2", "0x6065", "0x186A0", "--segmented", *rig.can, check=0)
    assert "segmented" in out
    _, out, _ = primo("sdo", "read", "2", "0x6065", *rig.can, check=0)
    assert "= 100000 " in out
    _, out, _ = primo("sdo", "write", "2", "0x60C2:2", "-3", *rig.can, check=0)  # INTEGER8


def test_sdo_abort_printed_with_meaning(rig):
    rc, out, err = primo("sdo", "write", "1", "Statusword", "1", *rig.can)
    assert_one_line_error(rc, out, err, "abort 0x06010002", "read only", "0x6041")
    rc, out, err = primo("sdo", "write", "1", "0x6060", "5", *rig.can)  # mode not supported
    assert_one_line_error(rc, out, err, "abort 0x0609003")


def test_sdo_bad_input(rig):
    assert_one_line_error(*primo("sdo", "read", "1", "No such object", *rig.can), "no object named")
    assert_one_line_error(*primo("sdo", "read", "1", "0x2000", *rig.can), "0x2000", "not in the EDS")
    assert_one_line_error(*primo("sdo", "read", "1", "0x1018", *rig.can), "sub-index")
    assert_one_line_error(*primo("sdo", "write", "1", "0x6065", "lots", *rig.can), "bad value",
                          status=2)
    assert_one_line_error(*primo("sdo", "write", "1", "0x6060", "300", *rig.can), "does not fit",
                          status=2)
    assert_one_line_error(*primo("sdo", "read", "0", "0x1000", *rig.can), "out of range", status=2)
    assert_one_line_error(*primo("sdo", "read", "9", "0x1000", *rig.can), "unknown node 9")


def test_sdo_node_that_does_not_answer(rig):
    # node 9 exists in no plant; its EDS is given, so only the bus can tell
    rc, out, err = primo("sdo", "read", "9", "0x1000", "--eds", f"9={ROOT}/plant/eds/primo-drive.eds",
                         "--timeout", "0.3", *rig.can)
    assert_one_line_error(rc, out, err, "node 9 did not answer")


def test_sdo_missing_eds(rig, tmp_path):
    rc, out, err = primo("sdo", "read", "1", "0x1000", "--eds", f"1={tmp_path}/none.eds", *rig.can)
    assert_one_line_error(rc, out, err, "EDS of node 1 missing", "none.eds")
    bad = tmp_path / "bad.eds"
    bad.write_text("this is no EDS\n")
    rc, out, err = primo("sdo", "read", "1", "0x1000", "--eds", f"1={bad}", *rig.can)
    assert_one_line_error(rc, out, err, "cannot read EDS")


def test_sdo_interface_from_environment_and_canrc(rig, tmp_path):
    if not rig.spec.startswith("simbus:"):
        iface, chan = "socketcan", rig.spec.split(":", 1)[1]
    else:
        iface, chan = "primo", rig.spec[7:]
    env = {"CAN_INTERFACE": iface, "CAN_CHANNEL": chan}
    _, out, _ = primo("sdo", "read", "1", "0x1000", env=env, check=0)
    assert "0x00020192" in out
    (tmp_path / ".canrc").write_text(f"[default]\ninterface = {iface}\nchannel = {chan}\n")
    env = {"HOME": str(tmp_path), "CAN_INTERFACE": "", "CAN_CHANNEL": ""}
    e = {k: v for k, v in os.environ.items() if k not in ("CAN_INTERFACE", "CAN_CHANNEL")}
    e["HOME"] = str(tmp_path)
    p = subprocess.run([str(PRIMO), "sdo", "read", "1", "0x1000"], capture_output=True, text=True,
                       env=e, cwd=ROOT, timeout=60)
    assert p.returncode == 0 and "0x00020192" in p.stdout, p.stderr
    _, out, _ = primo("sdo", "read", "1", "0x1000", "-i", iface, "-c", chan, check=0)
    assert "0x00020192" in out


# --- scan, nmt --------------------------------------------------------------------------

def test_scan_lists_every_node_with_identity(rig):
    _, out, _ = primo("scan", *rig.can, check=0)
    rows = {int(ln.split()[0]): ln for ln in out.splitlines()[1:] if ln.strip()}
    assert sorted(rows) == [1, 2, 3, 4, 5, 6, 16, 17, 18, 19], out
    assert "0x00020192" in rows[1] and "0x00000402" in rows[1] and "primo servo drive" in rows[1]
    assert "0x00000194" in rows[16] and "0x0000404F" in rows[16] and "F/T" in rows[16]
    assert "0x0000404D" in rows[17]
    assert "0x00030191" in rows[18] and "0x00000401" in rows[18] and "primo-io" in rows[18]
    assert "0x00050196" in rows[19] and "0x00000406" in rows[19] and "primo-enc" in rows[19]
    _, out, _ = primo("scan", "--nodes", "16-17", *rig.can, check=0)
    assert len(out.splitlines()) == 3


def test_nmt_commands_confirmed_by_heartbeat(rig):
    _, out, _ = primo("nmt", "start", "4", *rig.can, check=0)
    assert "node 4: OPERATIONAL" in out
    _, out, _ = primo("nmt", "stop", "4", *rig.can, check=0)
    assert "node 4: STOPPED" in out
    _, out, _ = primo("nmt", "preop", "all", *rig.can, check=0)
    for n in (1, 2, 3, 4, 5, 6, 16, 17):
        assert f"node {n}: PRE-OPERATIONAL" in out, out
    _, out, _ = primo("nmt", "reset", "5", *rig.can, check=0)
    assert "node 5: BOOT-UP" in out
    _, out, _ = primo("nmt", "reset-comm", "6", *rig.can, check=0)
    assert "node 6: BOOT-UP" in out
    _, out, _ = primo("nmt", "start", "6", "--no-wait", *rig.can, check=0)


def test_nmt_bad_input(rig):
    assert_one_line_error(*primo("nmt", "start", "200", *rig.can), "out of range", status=2)
    assert_one_line_error(*primo("nmt", "start", "eleven", *rig.can), "bad node", status=2)
    assert_one_line_error(*primo("nmt", "start", "9", "--timeout", "0.4", *rig.can),
                          "node 9 did not answer")


# --- drive -------------------------------------------------------------------------------

def test_drive_operations_and_status(rig):
    n = "2"
    primo("nmt", "start", n, *rig.can, check=0)
    _, out, _ = primo("drive", n, "mode", "csv", *rig.can, check=0)
    assert "mode 9 CYCLIC SYNCHRONOUS VELOCITY" in out
    _, out, _ = primo("drive", n, "mode", "CYCLIC SYNCHRONOUS POSITION", *rig.can, check=0)
    assert "mode 8" in out
    _, out, _ = primo("drive", n, "enable", *rig.can, check=0)
    assert "OPERATION ENABLED" in out
    _, out, _ = primo("drive", n, "status", *rig.can, check=0)
    assert out.startswith(f"node {n}: OPERATION ENABLED")
    assert "2 operation enabled" in out and "5 quick stop" in out
    assert "8 CYCLIC SYNCHRONOUS POSITION" in out and "following err" in out and "rad" in out
    _, out, _ = primo("sdo", "write", n, "0x605A", "6", *rig.can, check=0)
    _, out, _ = primo("drive", n, "quick-stop", *rig.can, check=0)
    assert "QUICK STOP ACTIVE" in out
    _, out, _ = primo("drive", n, "enable", *rig.can, check=0)
    _, out, _ = primo("sdo", "write", n, "0x605A", "2", *rig.can, check=0)
    _, out, _ = primo("drive", n, "quick-stop", *rig.can, check=0)
    assert "now SWITCH ON DISABLED" in out and "0x605A = 2" in out
    _, out, _ = primo("drive", n, "disable", *rig.can, check=0)
    assert "SWITCH ON DISABLED" in out
    rc, out, err = primo("drive", n, "quick-stop", *rig.can)
    assert_one_line_error(rc, out, err, "only possible from OPERATION ENABLED")


def test_drive_fault_status_and_reset(rig):
    n = 3
    primo("nmt", "start", str(n), *rig.can, check=0)
    primo("drive", str(n), "mode", "csp", *rig.can, check=0)
    primo("drive", str(n), "enable", *rig.can, check=0)
    pos = int(primo("sdo", "read", str(n), "0x6064", *rig.can, check=0)[1].split("= ")[1].split()[0])
    # a set-point 0.5 rad away, streamed with SYNC: following error (EMCY 0x8611)
    frames = []
    for _ in range(60):
        frames += [rpdo1(n, 0x0F, pos + 0.5 * UNITS_PER_RAD), (0x080, b"")]
    rig.send(frames, gap=0.0005)
    deadline = time.monotonic() + 10
    while True:
        _, out, _ = primo("drive", str(n), "status", *rig.can, check=0)
        if out.startswith(f"node {n}: FAULT"):
            break
        assert time.monotonic() < deadline, out
        rig.syncs(20)
    assert "3 fault" in out
    assert "0x8611 following error" in out  # the error code and the last EMCY
    assert re.search(r"last EMCY\s+0x8611 following error", out), out
    _, out, _ = primo("drive", str(n), "fault-reset", *rig.can, check=0)
    assert "SWITCH ON DISABLED" in out
    _, out, _ = primo("drive", str(n), "fault-reset", *rig.can, check=0)
    assert "no fault to reset" in out


def test_drive_bad_input(rig):
    assert_one_line_error(*primo("drive", "1", "mode", "warp", *rig.can), "unknown mode", status=2)
    assert_one_line_error(*primo("drive", "1", "mode", "pp", *rig.can), "does not support")
    assert_one_line_error(*primo("drive", "16", "status", *rig.can), "no CiA 402 drive")
    assert_one_line_error(*primo("drive", "1", "enable", "now", *rig.can), "no further argument",
                          status=2)
    rc, out, err = primo("drive", "1", "fly", *rig.can)
    assert rc == 2 and "invalid choice" in err and "Traceback" not in err


# --- monitor -------------------------------------------------------------------------------

def _monitor_proc(rig, *args):
    # in the VM the EDS layout: the attach's ~130 SDO reads would take minutes under TCG
    slow = ["--layout", "eds"] if ON_VCAN else []
    return subprocess.Popen([str(PRIMO), "monitor", *rig.can, *slow, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))


def _wait_line(proc, pattern, timeout=120 if ON_VCAN else 20, stream=None):
    stream = stream or proc.stdout
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        r, _, _ = select.select([stream], [], [], 0.2)
        if r:
            line = stream.readline()
            if not line:
                break
            seen.append(line)
            if re.search(pattern, line):
                return seen
    raise AssertionError(f"no line matching {pattern!r}; got:\n{''.join(seen[-30:])}")


def test_monitor_plain_decodes_the_bus(rig, tmp_path):
    primo("nmt", "start", "all", "--timeout", "0.5", *rig.can)
    # its output to a file: a pipe nobody reads would stall it until the SIGINT
    out_path = tmp_path / "monitor.txt"
    slow = ["--layout", "eds"] if ON_VCAN else []
    outf = open(out_path, "w")
    proc = subprocess.Popen([str(PRIMO), "monitor", *rig.can, *slow, "--plain", "--interval", "0.5"],
                            stdout=outf, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    try:
        deadline = time.monotonic() + (120 if ON_VCAN else 20)
        while not out_path.read_text().startswith("-- monitoring"):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.1)
        # attached: SYNCs (TPDOs answer), an SDO read, a wrong-length RPDO (EMCY 0x8210)
        rig.syncs(150, gap=0.004)
        primo("sdo", "read", "1", "0x1008", *rig.can, check=0)
        rig.send([(0x201, b"\x11\x22\x33")])
        rig.syncs(50, gap=0.004)
        deadline = time.monotonic() + (120 if ON_VCAN else 10)
        while "0x8210" not in out_path.read_text() and time.monotonic() < deadline:
            time.sleep(0.2)  # the plant's EMCY, and all before it, has been shown
        time.sleep(1)
        proc.send_signal(signal.SIGINT)    # and ends as Ctrl-C ends it: summary, status 0
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        outf.close()
    out = out_path.read_text()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    lines = out.splitlines()
    print("\n".join(ln for ln in lines if ln.startswith("-- ")))  # shown by pytest -rP
    tp = [ln for ln in lines if re.match(r"^\S+ TPDO1 181 node 1: Statusword=\d+ \[0x[0-9A-F]{4} ", ln)]
    assert tp and "Position actual value=" in tp[-1] and tp[-1].endswith(" rad")
    assert any(re.search(r"TPDO2 281 node 1: Velocity actual value=\S+ rad/s; Torque actual value=\S+ N m", ln)
               for ln in lines)
    assert any(re.search(r"TPDO1 190 node 16: Fx=\S+ N; Fy=\S+ N", ln) for ln in lines)
    assert any(re.search(r"TPDO1 191 node 17: Distance=\S+ mm", ln) for ln in lines)
    # what it could not see, it says: the kernel's count on SocketCAN, the hub's on primo
    drops = [re.match(r"^-- (\d+) frames dropped by the (kernel|hub) \(receive buffer \d+ bytes\)", ln)
             for ln in lines if ln.startswith("-- ") and "dropped by the" in ln]
    assert drops and all(drops), [ln for ln in lines if "dropped" in ln]
    assert {m.group(2) for m in drops} == {"kernel" if ON_VCAN else "hub"}
    if ON_VCAN:  # root in the VM: SO_RCVBUFFORCE gets the 8 MiB asked for (the kernel shows 16)
        assert int(re.search(r"receive buffer (\d+)", drops[-1].group(0)).group(1)) >= 8 << 20
    dropped = int(drops[-1].group(1))
    assert ON_VCAN or dropped == 0, lines[-20:]  # the host's hub waits for a reader that keeps up
    sdo = [ln for ln in lines if " SDO " in ln and " node 1 " in ln]
    if dropped:
        # on vcan under TCG, if the kernel did drop frames, they are reported and the
        # figures are marked as lower bounds; what was decoded is still right
        assert "the figures count only the frames seen" in lines[-1], lines[-12:]
        assert any(re.search(r"bus load at least \d+\.\d % over 1 s", ln) for ln in lines)
        assert any("0x1008:00 Manufacturer device name" in ln for ln in sdo), sdo
    else:
        assert any("SDO   601 node 1 <- read 0x1008:00 Manufacturer device name" in ln for ln in lines), sdo
        assert any("node 1 -> 0x1008:00 Manufacturer device name = 'primo servo drive'" in ln
                   for ln in lines)
        emcy = [ln for ln in lines if " EMCY " in ln and "node 1:" in ln]
        assert emcy and "0x8210 PDO not processed due to length error" in emcy[0], lines[-40:]
    assert any(re.match(r"-- SYNC \d+\.\d Hz \(period \d+\.\d us\), jitter", ln) for ln in lines)
    assert any(re.match(r"-- node 1: OPERATIONAL, heartbeat \d+\.\d+ s ago; SWITCH ON DISABLED", ln)
               for ln in lines), lines[-20:]
    load = [ln for ln in lines if ln.startswith("-- load per ID:")]
    assert load and re.search(r"18[1-6] \d+\.\d %", "".join(load))
    assert any(re.search(r"bus load (at least )?\d+\.\d % over 1 s", ln) for ln in lines)
    assert dropped or "last EMCY 0x8210" in out


@pytest.mark.skipif(not ON_VCAN, reason="the kernel's drop counter (SO_RXQ_OVFL): SocketCAN, the VM run")
def test_monitor_reports_kernel_drops(rig, tmp_path):
    """A monitor that cannot keep up (stopped, with a tiny receive buffer) loses
    frames in the kernel; it says how many, and marks its figures as lower bounds."""
    out_path = tmp_path / "monitor.txt"
    outf = open(out_path, "w")
    proc = subprocess.Popen([str(PRIMO), "monitor", *rig.can, "--layout", "eds", "--plain",
                             "--interval", "0", "--show", "other", "--rcvbuf", "4096"],
                            stdout=outf, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    sent = 1000
    try:
        deadline = time.monotonic() + 120
        while not out_path.read_text().startswith("-- monitoring"):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.1)
        proc.send_signal(signal.SIGSTOP)  # it reads nothing: the kernel's queue fills
        with rig.bus() as b:
            for i in range(sent):
                b.send(can.Message(arbitration_id=0x7E1, data=i.to_bytes(2, "little"),
                                   is_extended_id=False), timeout=1)
        proc.send_signal(signal.SIGCONT)
        time.sleep(5)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        outf.close()
    assert proc.returncode == 0 and "Traceback" not in err, err
    lines = out_path.read_text().splitlines()
    seen = sum(1 for ln in lines if re.match(r"^\S+ \?\?\s+7E1 ", ln))
    m = [re.match(r"^-- (\d+) frames dropped by the kernel \(receive buffer (\d+) bytes\)", ln)
         for ln in lines if "dropped by the kernel" in ln]
    assert m and m[-1], lines[-12:]
    dropped, rcvbuf = int(m[-1].group(1)), int(m[-1].group(2))
    assert rcvbuf < 64 * 1024  # --rcvbuf was applied (the kernel doubles it, with a floor)
    # the plant's frames fill the few places first, so maybe none of ours is seen;
    # every frame sent is either shown or counted (the drops count the plant's too)
    assert dropped > 0 and seen < sent and seen + dropped >= sent, (seen, dropped)
    assert "the figures count only the frames seen" in lines[-1]
    assert any(re.search(r"bus load at least \d+\.\d %", ln) for ln in lines)


def test_monitor_full_screen_on_a_terminal(rig):
    """On a terminal: rich's full-screen view with the nodes, load and events tables."""
    master, slave = pty.openpty()
    # in the VM the EDS layout (the SDO attach alone outlasts the wait under TCG)
    slow = ["--layout", "eds"] if ON_VCAN else []
    proc = subprocess.Popen([str(PRIMO), "monitor", *rig.can, *slow, "--duration", "4"], stdin=slave,
                            stdout=slave, stderr=slave, cwd=ROOT,
                            env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1", COLUMNS="160",
                                     LINES="60", TERM="xterm"))
    os.close(slave)
    buf = b""
    sent = False
    try:
        t_end = time.monotonic() + (240 if ON_VCAN else 60)
        while time.monotonic() < t_end:
            r, _, _ = select.select([master], [], [], 0.3)
            if r:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    break
                if not chunk:
                    break
                buf += chunk
            elif proc.poll() is not None:
                break
            if not sent and b"nodes" in buf and b"load per ID" in buf:
                rig.syncs(20, gap=0.005)
                sent = True
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    text = buf.decode(errors="replace")
    assert proc.returncode == 0, text[-2000:]
    assert "\x1b[?1049h" in text  # the alternate screen
    for needle in ("primo monitor", "nodes", "heartbeat age", "CiA 402 state", "load per ID",
                   "PDO values", "bus load", "dropped by the kernel" if ON_VCAN else "dropped by the hub"):
        assert needle in text, needle
    assert "Traceback" not in text


def test_monitor_sigint_ends_cleanly(rig):
    proc = _monitor_proc(rig, "--plain")
    _wait_line(proc, r"^-- monitoring")
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert "-- t=" in out  # the final summary


def test_socketcan_frame_and_drop_counter_parsed():
    """The reader's parse of a CAN_RAW recvmsg: the frame, python-can's
    timestamp message and the kernel's SO_RXQ_OVFL count (sent only once not 0)."""
    import socket

    from can.interfaces.socketcan.socketcan import build_can_frame

    from primo_tools.cli.busreader import SO_RXQ_OVFL, SO_TIMESTAMPNS, parse_socketcan

    cf = build_can_frame(can.Message(arbitration_id=0x181, data=b"\x01\x02\x03", is_extended_id=False))
    ts = (socket.SOL_SOCKET, SO_TIMESTAMPNS, struct.pack("@ll", 1_700_000_000, 250_000_000))
    msg, drops = parse_socketcan((cf, [ts], 0, ("vcan0",)), "vcan0")
    assert (msg.arbitration_id, bytes(msg.data), msg.is_extended_id, drops) == (0x181, b"\x01\x02\x03", False, 0)
    assert abs(msg.timestamp - 1_700_000_000.25) < 1e-6 and msg.channel == "vcan0"
    ovfl = (socket.SOL_SOCKET, SO_RXQ_OVFL, struct.pack("=I", 42))
    cf = build_can_frame(can.Message(arbitration_id=0x1ABCDEF, data=bytes(12), is_fd=True,
                                     bitrate_switch=True))
    msg, drops = parse_socketcan((cf, [ts, ovfl], 0, ("vcan0",)), "vcan0")
    assert drops == 42 and msg.is_extended_id and msg.arbitration_id == 0x1ABCDEF
    assert msg.is_fd and msg.bitrate_switch and len(msg.data) == 12


def test_monitor_says_what_it_cannot_see():
    """The drop line: counted drops make the figures lower bounds; an interface
    that counts nothing is said to; a log has no such line."""
    from primo_tools.cli.decode import Layout
    from primo_tools.cli.monitor import Traffic

    tr = Traffic(Layout(), 1_000_000, 5_000_000, 1.0)
    tr.feed(can.Message(timestamp=1.0, arbitration_id=0x701, data=b"\x05", is_extended_id=False))
    assert not any("dropped" in ln or "drops" in ln for ln in tr.summary_lines())  # a log
    tr.drop_source, tr.dropped, tr.rcvbuf = "kernel", 0, 425984
    last = tr.summary_lines()
    assert last[-1] == "-- 0 frames dropped by the kernel (receive buffer 425984 bytes)"
    assert " bus load 0." in last[0]
    tr.dropped, tr.own_drops, tr.waiting = 17, 3, 5
    last = tr.summary_lines()
    assert last[-1] == ("-- 17 frames dropped by the kernel (receive buffer 425984 bytes); 3 dropped "
                        "by the monitor (it fell behind); the figures count only the frames seen; "
                        "5 frames still to decode")
    assert " bus load at least " in last[0]
    tr.drop_source, tr.dropped, tr.own_drops, tr.waiting = "unknown", None, 0, 0
    assert tr.summary_lines()[-1] == ("-- drops unknown: this interface does not count the "
                                      "frames it loses")


def test_monitor_bad_input(rig, tmp_path):
    assert_one_line_error(*primo("monitor", "--input", tmp_path / "none.log"), "no such log file")
    assert_one_line_error(*primo("monitor", "--show", "pdo,gossip", *rig.can), "gossip", status=2)


# --- log, replay ------------------------------------------------------------------------------

@pytest.mark.parametrize("suffix", [".log"] if ON_VCAN else [".log", ".asc", ".blf", ".trc"])
def test_log_formats_read_back(rig, tmp_path, suffix):
    primo("nmt", "start", "all", "--timeout", "0.3", *rig.can)  # TPDOs answer the SYNCs
    out_file = tmp_path / f"rec{suffix}"
    proc = subprocess.Popen([str(PRIMO), "log", str(out_file), *rig.can, "--count", "600"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    _wait_line(proc, r"^primo log: \d+ frames", stream=proc.stderr)  # attached
    deadline = time.monotonic() + (300 if ON_VCAN else 60)
    while proc.poll() is None and time.monotonic() < deadline:  # until it has its 600
        rig.syncs(25, gap=0.004)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert re.search(r"primo log: 600 frames, \d+\.\d{3} s of bus time, \d+ frames/s -> ", err), err
    # what the interface lost is said, never left out (the hub's or the kernel's count)
    assert re.search(r"-> \S+; 0 frames dropped by the (hub|kernel)$", err.strip().splitlines()[-1]), err
    got = list(can.LogReader(str(out_file)))
    assert len(got) == 600
    ids = {m.arbitration_id for m in got}
    assert 0x080 in ids and 0x181 in ids, sorted(map(hex, ids))


def test_log_sigint_keeps_every_frame(rig, tmp_path):
    primo("nmt", "start", "all", "--timeout", "0.3", *rig.can)
    out_file = tmp_path / "int.log"
    proc = subprocess.Popen([str(PRIMO), "log", str(out_file), *rig.can], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)
    _wait_line(proc, r"^primo log: \d+ frames", stream=proc.stderr)  # running: its first progress line
    rig.syncs(50, gap=0.004)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and "Traceback" not in err, err
    m = re.search(r"primo log: (\d+) frames", err.splitlines()[-1])
    assert m and int(m.group(1)) > 50 * 6, err  # the SYNCs and the TPDOs answering them
    assert m and "(interrupted)" in err
    text = out_file.read_text()
    assert text.endswith("\n") and len(text.splitlines()) == int(m.group(1))


def test_log_bad_input(rig, tmp_path):
    assert_one_line_error(*primo("log", tmp_path / "x.xyz", *rig.can), "format", status=2)
    assert_one_line_error(*primo("log", tmp_path / "no" / "x.log", *rig.can), "no such directory")


def test_replay_with_timing_and_mapping(rig, tmp_path):
    """A log of two interfaces: rx frames go to the bus, tx frames are dropped."""
    log = tmp_path / "two.log"
    lines = []
    for k in range(20):
        lines.append(f"({100 + 0.01 * k:.6f}) rx 123#{k:02X}")
        lines.append(f"({100 + 0.01 * k + 0.001:.6f}) tx 456#{k:02X}")
    log.write_text("\n".join(lines) + "\n")
    with rig.bus(can_filters=[{"can_id": 0x123, "can_mask": 0x7FF}, {"can_id": 0x456, "can_mask": 0x7FF}]) as b:
        rc, out, err = primo("replay", log, *rig.can, "--map", "tx=-")
        assert rc == 0, err
        assert "20 frames sent, 20 dropped" in err
        got = []
        while True:
            m = b.recv(1.0)
            if m is None:
                break
            if m.arbitration_id in (0x123, 0x456):  # a kernel filter lets by what came before it
                got.append(m)
    assert [m.arbitration_id for m in got] == [0x123] * 20
    assert [m.data[0] for m in got] == list(range(20))
    if rig.mode == "realtime" and not ON_VCAN:
        # the hub's realtime clock stamps them: the gaps are the log's (10 ms) in order
        assert got[-1].timestamp - got[0].timestamp > 0.15


def test_replay_bad_input(rig, tmp_path):
    assert_one_line_error(*primo("replay", tmp_path / "none.log", *rig.can), "no such log file")
    junk = tmp_path / "junk.log"
    junk.write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0")
    assert_one_line_error(*primo("replay", junk, *rig.can), "not a candump -L log")
    text = tmp_path / "text.log"
    text.write_text("hello world\n")
    assert_one_line_error(*primo("replay", text, *rig.can), "text.log:1", "not a candump -L log")
    assert_one_line_error(*primo("replay", text, *rig.can, "--map", "nonsense"), "bad --map",
                          status=2)


def test_dbc_from_the_active_mapping(rig, tmp_path):
    """The layout read over SDO: a remapped TPDO3 of drive 4 shows in the DBC."""
    import cantools

    primo("nmt", "preop", "4", *rig.can, check=0)
    # TPDO3 of drive 4: following error actual value 0x60F4 only, enabled
    for obj, val in (("0x1802:1", 0x80000384), ("0x1A02:0", 0), ("0x1A02:1", 0x60F40020),
                     ("0x1A02:0", 1), ("0x1802:1", 0x384)):
        primo("sdo", "write", "4", obj, hex(val), *rig.can, check=0)
    db = tmp_path / "active.dbc"
    _, _, err = primo("dbc", db, *rig.can, check=0)
    assert "4:sdo" in err
    d = cantools.database.load_file(str(db))
    m = d.get_message_by_frame_id(0x384)
    assert [s.name for s in m.signals] == ["N4_FollowingErrorActualValue"] and m.signals[0].unit == "rad"
    # TPDO3 of drive 5 keeps the plant's default (on since issue 10: 0x6061, 0x603F, 0x60F4)
    assert len(d.get_message_by_frame_id(0x385).signals) == 3
    primo("nmt", "reset", "4", *rig.can, check=0)  # back to the defaults


# --- bus problems ----------------------------------------------------------------------------

def test_bus_not_running_and_interface_missing(tmp_path):
    sock = tmp_path / "gone.sock"
    for cmd in (["sdo", "read", "1", "0x1000"], ["nmt", "start", "all"], ["scan"],
                ["drive", "1", "status"], ["monitor"], ["log", tmp_path / "x.log"], ["dbc", tmp_path / "x.dbc"]):
        rc, out, err = primo(*cmd, "--can", f"simbus:{sock}")
        assert_one_line_error(rc, out, err, "bus not running", str(sock))
    # a stale socket file with no hub behind it
    import socket as so
    s = so.socket(so.AF_UNIX, so.SOCK_SEQPACKET)
    s.bind(str(sock))
    s.close()
    rc, out, err = primo("sdo", "read", "1", "0x1000", "--can", f"simbus:{sock}")
    assert_one_line_error(rc, out, err, "cannot open primo channel")
    rc, out, err = primo("sdo", "read", "1", "0x1000", "--can", "socketcan:nosuch0")
    assert_one_line_error(rc, out, err, "cannot open socketcan channel nosuch0")
    rc, out, err = primo("scan", "--can", "bogus:1")
    assert_one_line_error(rc, out, err, "bad --can", status=2)
    rc, out, err = primo("scan", env={"CAN_INTERFACE": "", "CAN_CHANNEL": "", "HOME": str(tmp_path)})
    assert_one_line_error(rc, out, err, "no CAN interface given", status=2)


def test_a_bus_without_the_plant(tmp_path):
    """A hub with no node on it: every node-facing command says nobody answered."""
    import cli_rig
    hub, d = cli_rig.fx.start_hub()
    try:
        spec = ["--can", hub.spec]
        assert_one_line_error(*primo("sdo", "read", "1", "0x1000", "--timeout", "0.3", *spec),
                              "node 1 did not answer")
        assert_one_line_error(*primo("scan", "--timeout", "0.3", *spec), "no node answered")
        assert_one_line_error(*primo("nmt", "start", "all", "--timeout", "0.3", *spec),
                              "no node answered")
        assert_one_line_error(*primo("drive", "1", "status", "--timeout", "0.3", *spec),
                              "node 1 did not answer")
        assert_one_line_error(*primo("dbc", tmp_path / "x.dbc", "--sdo-timeout", "0.1", *spec),
                              "no node answered")
    finally:
        cli_rig.fx.stop_process(hub.proc)
        import shutil
        shutil.rmtree(d, ignore_errors=True)


def test_ctrl_c_while_waiting(rig):
    """SIGINT during a wait (nmt for a node that never answers): 130, one line."""
    proc = subprocess.Popen([str(PRIMO), "nmt", "start", "9", "--timeout", "60", *rig.can],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    _wait_line(proc, r"^NMT start")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 130 and err.strip() == "primo nmt: interrupted", err


def test_lockstep_plant_answers_sdo(tmp_path):
    """The same reads against a lockstep plant (time only on SYNC)."""
    if ON_VCAN:
        pytest.skip("the lockstep run uses a primo-bus hub; this run is on SocketCAN")
    r = start_rig(tmp_path, mode="lockstep")
    try:
        _, out, _ = primo("sdo", "read", "6", "Device type", *r.can, check=0)
        assert "0x00020192" in out
        _, out, _ = primo("scan", "--nodes", "1-6", *r.can, check=0)
        assert len(out.splitlines()) == 7
    finally:
        stop_rig(r)


@pytest.mark.skipif(not ON_VCAN, reason="SocketCAN's broadcast manager (can-bcm): the VM run only")
def test_socketcan_periodic_sends_through_can_bcm(rig):
    """python-can's periodic send and canopen's SYNC producer on socketcan use
    the kernel's broadcast manager; primo monitor sees the SYNCs they make."""
    import canopen

    chan = rig.spec.split(":", 1)[1]
    with rig.bus() as b:
        task = b.send_periodic(can.Message(arbitration_id=0x7E0, data=b"\x01", is_extended_id=False), 0.01)
        got = 0
        deadline = time.monotonic() + 10
        while got < 5 and time.monotonic() < deadline:
            m = b.recv(0.5)
            got += m is not None and m.arbitration_id == 0x7E0
        task.stop()
    assert got >= 5
    net = canopen.Network()
    net.connect(interface="socketcan", channel=chan)
    try:
        net.sync.start(0.01)
        rc, out, err = primo("log", rig.tmp / "bcm.log", *rig.can, "--count", "40", "--quiet")
        net.sync.stop()
    finally:
        net.disconnect()
    assert rc == 0, err
    assert any("080#" in ln for ln in (rig.tmp / "bcm.log").read_text().splitlines())
