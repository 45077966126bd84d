"""The cross targets, run emulated (suite tests/suites/50-target.sh).

Needs `make tests`, `make TARGET=cortex-m7` and `make TARGET=aarch64-linux`
done (the suite does them), qemu-system-arm and qemu-aarch64-static. A
missing program fails the test that needs it, with the command that builds
it; nothing is skipped.

- OTG test vectors: the property test's generator (seed 20260314) makes the
  inputs on the host; the Cortex-M7 (qemu mps2-an500, semihosting files) and
  aarch64 (qemu-aarch64-static) compute them; the results are compared with
  the host's: every case equal in structure (return code, flags, sync mode,
  segment counts), and in value within OTG_VEC_TOL (relative; the C
  libraries' acos/cos/sin/cbrt differ in the last bits, the compiler
  contracts nothing: -ffp-contract=off); with one implementation of those
  functions linked into every build, bit-identical.
- The M7 link has no allocator (symbols), fits flash and RAM with the
  worst-case stack, whose static bound covers the measured high-water mark.
- SLCAN: frames cross both ways between the userspace bus and the M7's CAN
  driver over its UART, through primo-slcan; FD frames are refused loudly.
- aarch64: the HAL's primo-can, cross-built, talks to the host's bus;
  primo-ctrl, cross-built, drives the host's plant through the demo net with
  the host build's RPDOs (up to one count in a few).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CASES = int(os.environ.get("OTG_VEC_CASES", "4000"))
TOL = float(os.environ.get("OTG_VEC_TOL", "1e-12"))
AARCH64_SYSROOT = "/usr/aarch64-linux-gnu"


def build_dir() -> Path:
    b = Path(os.environ.get("BUILD", "build"))
    return b if b.is_absolute() else ROOT / b


def need(path: Path, how: str) -> Path:
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `{how}`", pytrace=False)
    return path


def host(name: str) -> Path:
    return need(build_dir() / "bin" / name, "make all")


def m7(name: str) -> Path:
    return need(build_dir() / "cortex-m7" / name, "make TARGET=cortex-m7")


def a64(name: str) -> Path:
    return need(build_dir() / "aarch64-linux" / "bin" / name, "make TARGET=aarch64-linux")


def vectors_tool() -> Path:
    return need(build_dir() / "tests" / "target" / "otg_vectors", "make tests")


def run(cmd, timeout=600, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)


def run_m7(elf: Path, *args, cwd=None, icount=False, uart=None, timeout=600):
    cmd = [ROOT / "tests/target/run-m7.sh", "--timeout", str(timeout)]
    if icount:
        cmd.append("--icount")
    if uart:
        cmd += ["--uart-socket", uart]
    return [str(c) for c in cmd + [elf, *args]]


@pytest.fixture(scope="module")
def tmp():
    d = tempfile.mkdtemp(prefix="primo-tgt-", dir="/tmp")
    yield Path(d)
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def vectors(tmp):
    """Inputs from the property test's generator and the host's results."""
    tool = vectors_tool()
    r = run([tool, "gen", "--cases", CASES, tmp / "in.bin"])
    assert r.returncode == 0, r.stderr
    assert "seed 20260314" in r.stdout
    r = run([tool, "run", tmp / "in.bin", tmp / "host.bin"])
    assert r.returncode == 0, r.stderr
    return tmp


@pytest.fixture(scope="module")
def m7_run(vectors):
    """The same inputs on the Cortex-M7 (instruction-counted)."""
    r = subprocess.run(run_m7(m7("otg_vectors.elf"), "in.bin", "m7.bin", icount=True), cwd=vectors,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return r.stderr


def cmp_line(tmp: Path, target: str, ref: str = "host.bin", tol: float = TOL) -> str:
    r = run([vectors_tool(), "cmp", "--tol", tol, tmp / "in.bin", tmp / ref, tmp / target])
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    m = re.search(r"cmp: (\d+) cases: (\d+) bit-identical, (\d+) differ in rounding only, (\d+) structurally", r.stdout)
    assert m, r.stdout
    n, same, rounding, structural = map(int, m.groups())
    assert n == CASES and structural == 0 and same + rounding == n
    # most cases are bit for bit the same: the differences come from a few
    # library functions, not from the arithmetic
    assert same >= 0.9 * n, r.stdout
    return r.stdout


def test_otg_vectors_m7_equal_host(vectors, m7_run):
    assert f"otg_vectors: {CASES} cases" in m7_run
    cmp_line(vectors, "m7.bin")


def test_otg_vectors_aarch64_equal_host(vectors):
    r = run(["qemu-aarch64-static", "-L", AARCH64_SYSROOT, a64("otg_vectors"), vectors / "in.bin",
             vectors / "a64.bin"], timeout=900)
    assert r.returncode == 0, r.stderr
    cmp_line(vectors, "a64.bin")


def test_otg_vectors_bit_identical_with_one_libm(vectors):
    """With one implementation of acos/cos/sin/sincos/cbrt linked into every
    build (tests/target/libm_same.c), the M7's and aarch64's results equal
    the host's bit for bit: the rest of the arithmetic agrees exactly."""
    same = need(build_dir() / "tests" / "target" / "otg_vectors_same", "make tests")
    r = run([same, "run", vectors / "in.bin", vectors / "host_same.bin"])
    assert r.returncode == 0, r.stderr
    r = subprocess.run(run_m7(m7("otg_vectors_same.elf"), "in.bin", "m7_same.bin"), cwd=vectors,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    r = run(["qemu-aarch64-static", "-L", AARCH64_SYSROOT, a64("otg_vectors_same"), vectors / "in.bin",
             vectors / "a64_same.bin"], timeout=900)
    assert r.returncode == 0, r.stderr
    for target in ("m7_same.bin", "a64_same.bin"):
        out = cmp_line(vectors, target, ref="host_same.bin", tol=0.0)
        assert f"{CASES} bit-identical" in out, out


def test_vectors_cmp_detects_a_difference(vectors):
    """The comparison can fail: one flipped low bit of one duration."""
    data = bytearray((vectors / "host.bin").read_bytes())
    rec = 944  # OTG_VEC_OUT_SIZE
    off = 7 * rec + 40  # case 7's duration
    data[off] ^= 0x01
    (vectors / "flipped.bin").write_bytes(bytes(data))
    r = run([vectors_tool(), "cmp", vectors / "in.bin", vectors / "host.bin", vectors / "flipped.bin"])
    assert r.returncode == 1
    assert "case 7:" in r.stdout and "1 differ in rounding only" in r.stdout
    data[off + 1000] ^= 0xFF  # garbage in a later record's samples
    (vectors / "flipped.bin").write_bytes(bytes(data[: rec * 5]))
    r = run([vectors_tool(), "cmp", vectors / "in.bin", vectors / "host.bin", vectors / "flipped.bin"])
    assert r.returncode == 1 and "differ in length" in r.stderr


def test_no_heap_in_m7_link():
    files = [m7("otg_vectors.elf"), m7("primo-fw.elf"), m7("can_echo.elf"), m7("libprimo-fw.a")]
    r = run([ROOT / "tests/target/check-no-heap.sh", *files])
    print(r.stdout)
    assert r.returncode == 0, r.stdout
    assert r.stdout.count(": ok (") == len(files)


def test_no_heap_check_catches_malloc(tmp):
    """An object that calls malloc is caught, and cannot link for the M7
    (no sbrk: the board provides no system calls)."""
    src = tmp / "uses_heap.c"
    src.write_text("#include <stdlib.h>\nvoid *grab(void);\nvoid *grab(void) { return malloc(64); }\n"
                   "int main(void) { return grab() != 0; }\n")
    obj = tmp / "uses_heap.o"
    flags = ["-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb", "-O2"]
    r = run(["arm-none-eabi-gcc", *flags, "-c", src, "-o", obj])
    assert r.returncode == 0, r.stderr
    r = run([ROOT / "tests/target/check-no-heap.sh", obj])
    assert r.returncode == 1 and "malloc" in r.stdout, r.stdout
    board = sorted((build_dir() / "cortex-m7/obj/hal/cortex-m").glob("*.o"))
    assert board, "board objects missing: make TARGET=cortex-m7"
    r = run(["arm-none-eabi-gcc", *flags, "-nostartfiles", "-T", ROOT / "hal/cortex-m/mps2-an500.ld", obj,
             *board, build_dir() / "cortex-m7/obj/hal/slcan.o", "-lm", "-lc", "-lgcc", "-o", tmp / "uses_heap.elf"])
    assert r.returncode != 0 and "sbrk" in r.stderr, r.stderr


def stack_bound(root: str, objdir: str = "obj") -> int:
    r = run([sys.executable, ROOT / "tests/target/stack_depth.py", build_dir() / "cortex-m7" / objdir, root])
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    return int(r.stdout.split()[1])


def test_stack_bound_and_budgets(m7_run):
    """The static worst case (call graph + -fstack-usage) covers what the
    vectors used (the high-water mark of the painted stack), give or take
    the C library's own frames, which have no call graph; the firmware
    image fits flash and RAM with that stack."""
    bound = stack_bound("tests/target/otg_vec_m7.c:main")
    used = int(re.search(r"stack used (\d+) bytes", m7_run).group(1))
    assert 0 < used <= bound + 1024, (used, bound)
    fw_bound = stack_bound("tests/target/fw_main_m7.c:main")
    r = run([ROOT / "tests/target/size-report.sh", "--stack", fw_bound, m7("primo-fw.elf")])
    print(r.stdout)
    assert r.returncode == 0, r.stdout
    # the MP controller (firmware/app running a net of up to 32 MPs from
    # flash, tests/target/ctrl_m7.c built apart in obj-ctrl): its control
    # cycle's whole chain (mpc_step > the OTG) is bounded, and the image
    # with that stack fits the 64 KiB RAM budget
    mp_bound = stack_bound("tests/target/ctrl_m7.c:main", "obj-ctrl")
    assert mp_bound > 10000
    nets = [m7(f"ctrl_m7_{n}.elf") for n in ("three_switches", "conveyor")]
    r = run([ROOT / "tests/target/size-report.sh", "--stack", mp_bound, *nets])
    print(r.stdout)
    assert r.returncode == 0, r.stdout
    r = run([ROOT / "tests/target/check-no-heap.sh", *nets])
    assert r.returncode == 0 and r.stdout.count(": ok (") == len(nets), r.stdout


def test_firmware_image_runs_the_cycle():
    r = run(run_m7(m7("primo-fw.elf"), icount=True, timeout=300), timeout=400)
    assert r.returncode == 0, r.stderr
    m = re.search(r"cycles (\d+) errors 0 worst cycle ticks (\d+)", r.stderr)
    assert m and int(m.group(1)) > 400, r.stderr


class Cell:
    """primo-bus + qemu (can_echo.elf, UART0 on a socket) + primo-slcan."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.bus_sock, self.uart_sock = str(tmp / "bus.sock"), str(tmp / "uart.sock")
        self.procs = {}
        self.logs = {}

    def start(self, name, cmd):
        self.logs[name] = open(self.tmp / f"{name}.log", "w+")
        self.procs[name] = subprocess.Popen([str(c) for c in cmd], stdout=self.logs[name], stderr=subprocess.STDOUT)

    def log(self, name) -> str:
        return (self.tmp / f"{name}.log").read_text()

    def wait_for(self, cond, what, timeout=30.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if cond():
                return
            for n, p in self.procs.items():
                if p.poll() is not None and n != "qemu":
                    pytest.fail(f"{n} ended ({p.returncode}) while waiting for {what}:\n{self.log(n)}")
            time.sleep(0.05)
        pytest.fail(f"timed out waiting for {what}: " + "; ".join(f"{n}: {self.log(n)}" for n in self.procs))

    def stop(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        for f in self.logs.values():
            f.close()


@pytest.fixture
def cell():
    d = Path(tempfile.mkdtemp(prefix="primo-slc-", dir="/tmp"))
    c = Cell(d)
    yield c
    c.stop()
    shutil.rmtree(d, ignore_errors=True)


def test_slcan_frames_cross_both_ways(cell):
    import can

    cell.start("bus", [host("primo-bus"), "--socket", cell.bus_sock])
    cell.wait_for(lambda: os.path.exists(cell.bus_sock), "the bus socket")
    cell.start("qemu", run_m7(m7("can_echo.elf"), uart=cell.uart_sock, timeout=120))
    cell.wait_for(lambda: os.path.exists(cell.uart_sock), "qemu's UART socket")
    cell.start("bridge", [host("primo-slcan"), "--serial", cell.uart_sock, "--can", f"simbus:{cell.bus_sock}"])
    cell.wait_for(lambda: "can_echo: ready" in cell.log("qemu"), "the M7 program")
    sent = [
        can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x11\x22"),
        can.Message(arbitration_id=0x1F334455, is_extended_id=True, data=bytes(range(8))),
        can.Message(arbitration_id=0x456, is_extended_id=False, is_remote_frame=True, dlc=3),
        can.Message(arbitration_id=0x080, is_extended_id=False, data=b""),
        can.Message(arbitration_id=0x181, is_extended_id=False, is_fd=True, data=bytes(12)),  # not carried
        can.Message(arbitration_id=0x7FF, is_extended_id=False, data=b"\xee"),  # ends the echo
    ]
    got = []
    with can.Bus(interface="primo", channel=cell.bus_sock, receive_own_messages=False) as bus:
        time.sleep(0.2)  # the bridge joined the hub before qemu started (it waits for it)
        for m in sent:
            bus.send(m)
        deadline = time.monotonic() + 60
        while len(got) < 5 and time.monotonic() < deadline:
            m = bus.recv(1.0)
            if m is not None and not m.is_error_frame:
                got.append(m)
    assert cell.procs["qemu"].wait(60) == 0, cell.log("qemu")
    assert cell.procs["bridge"].wait(20) == 0, cell.log("bridge")
    want = [(0x124, False, False, b"\x11\x22", 2), (0x1F334456, True, False, bytes(range(8)), 8),
            (0x457, False, True, b"", 3), (0x081, False, False, b"", 0), (0x000, False, False, b"\xee", 1)]
    have = [(m.arbitration_id, m.is_extended_id, m.is_remote_frame, bytes(m.data) if not m.is_remote_frame else b"",
             m.dlc) for m in got]
    assert have == want, (have, cell.log("bridge"))
    blog = cell.log("bridge")
    assert "cannot be carried by SLCAN" in blog and "181##" in blog, blog
    assert "serial side closed; serial->bus 5, bus->serial 5, lost 0 / 0, malformed 0, rejected 0, " \
           "not carried (FD/error) 1" in blog, blog


def test_slcan_bridge_ends_when_the_serial_side_stops_reading(cell):
    """A device that ends while frames are on their way to it (the M7's
    program done, qemu gone): the write finds no reader (EPIPE); the bridge
    reports that frame and counts it apart, and ends as on the serial
    side's end of data (status 0, nothing lost while both sides were up)."""
    import can
    import socket as so

    cell.start("bus", [host("primo-bus"), "--socket", cell.bus_sock])
    cell.wait_for(lambda: os.path.exists(cell.bus_sock), "the bus socket")
    srv = so.socket(so.AF_UNIX, so.SOCK_STREAM)
    srv.bind(cell.uart_sock)
    srv.listen(1)
    srv.settimeout(30)
    cell.start("bridge", [host("primo-slcan"), "--serial", cell.uart_sock, "--can", f"simbus:{cell.bus_sock}"])
    conn, _ = srv.accept()
    try:
        conn.settimeout(10)
        opened = b""
        while not opened.endswith(b"O\r"):
            opened += conn.recv(64)
        assert opened == b"C\rS8\rO\r"
        conn.shutdown(so.SHUT_RD)  # the device reads no more; its side stays open
        with can.Bus(interface="primo", channel=cell.bus_sock, receive_own_messages=False) as bus:
            time.sleep(0.2)
            bus.send(can.Message(arbitration_id=0x181, is_extended_id=False, data=b"\x31\x02"))
            assert cell.procs["bridge"].wait(20) == 0, cell.log("bridge")
    finally:
        conn.close()
        srv.close()
    blog = cell.log("bridge")
    assert "primo-slcan: frame 181#3102 not written: the serial side has closed" in blog, blog
    assert "serial side closed; serial->bus 0, bus->serial 0, lost 0 / 0, " in blog, blog
    assert blog.rstrip().endswith("for the closed serial side 1"), blog


def test_slcan_bridge_cli(tmp):
    r = run([host("primo-slcan")])
    assert r.returncode == 2 and "--serial and --can are required" in r.stderr
    r = run([host("primo-slcan"), "--serial", "x", "--can", "foo:1"])
    assert r.returncode == 2 and 'unknown CAN backend "foo"' in r.stderr
    r = run([host("primo-slcan"), "--serial", tmp / "nothing.sock", "--can", "loopback:0",
             "--connect-timeout-ms", "200"])
    assert r.returncode == 1 and "cannot connect to" in r.stderr and "within 200 ms" in r.stderr


def test_aarch64_primo_can_on_the_host_bus(cell):
    """The cross-built HAL (simbus backend) on aarch64 talks to the host's hub."""
    import can

    cell.start("bus", [host("primo-bus"), "--socket", cell.bus_sock])
    cell.wait_for(lambda: os.path.exists(cell.bus_sock), "the bus socket")
    with can.Bus(interface="primo", channel=cell.bus_sock, receive_own_messages=False) as bus:
        r = run(["qemu-aarch64-static", "-L", AARCH64_SYSROOT, a64("primo-can"), "send", "--can",
                 f"simbus:{cell.bus_sock}", "123#DEADBEEF", "1ABCDEF0#01"], timeout=60)
        assert r.returncode == 0, r.stderr
        got = [bus.recv(5.0) for _ in range(2)]
    assert [(m.arbitration_id, bytes(m.data)) for m in got if m] == [(0x123, b"\xde\xad\xbe\xef"),
                                                                      (0x1ABCDEF0, b"\x01")]


def test_make_target_errors():
    r = run(["make", "-s", "-C", ROOT, "TARGET=cortex-m3", "-n"])
    assert r.returncode != 0 and 'unknown TARGET "cortex-m3"' in r.stderr
    r = run(["make", "-s", "-C", ROOT, f"BUILD={build_dir()}", "TARGET=cortex-m7", "CROSS_COMPILE=no-such-", "-n",
             "-B", str(build_dir() / "cortex-m7/obj/firmware/common/err.o")])
    assert r.returncode == 0 and "no-such-gcc" in r.stdout, r.stdout + r.stderr


def cell_rpdos(bindir: Path, out: Path, mp: Path | None = None) -> list[str]:
    """Runs tools/cell.sh (bus + plant + controller, lockstep, fd profile)
    with the programs of bindir — the demo moves, or the MP net mp — and
    returns the controller's RPDOs (its ctrl.log's tx frames 0x201..0x27F)
    after checking the program ran through (the net: to success)."""
    env = dict(os.environ, BUILD=str(bindir.parent))
    prog = ["--mp", str(mp)] if mp is not None else ["--moves", str(ROOT / "tools/moves/demo.moves")]
    r = subprocess.run([str(ROOT / "tools/cell.sh"), *prog, "--out", str(out),
                        "--ctrl-arg=--rx-timeout-ms", "--ctrl-arg=5000"], env=env, capture_output=True, text=True,
                       timeout=900)
    said = r.stdout + r.stderr
    assert r.returncode == 0, said
    done = r"MP net done: success, \d+ cycles" if mp is not None else r"program done: \d+ moves, \d+ cycles"
    assert re.search(done, said), said
    assert "TPDOs missing 0" in said, said
    rpdos = []
    for line in (out / "ctrl.log").read_text().splitlines():
        f = line.split()
        if len(f) == 3 and f[1] == "tx" and re.match(r"2[0-7][0-9A-F]#", f[2]) and f[2][:3] != "200":
            rpdos.append(f[2])
    assert len(rpdos) > 1000
    return rpdos


def aarch64_bindir(tmp: Path, name: str) -> tuple[Path, Path]:
    """(the host's bin folder, a folder whose primo-ctrl is the aarch64 build
    under qemu-aarch64-static beside the host's bus, plant and primo-can)."""
    host_bin = host("primo-ctrl").parent
    for b in ("primo-bus", "primo-plant", "primo-can"):
        host(b)
    a64_bin = tmp / name / "bin"
    a64_bin.mkdir(parents=True)
    for b in ("primo-bus", "primo-plant", "primo-can"):
        (a64_bin / b).symlink_to(host_bin / b)
    wrapper = a64_bin / "primo-ctrl"
    wrapper.write_text(f'#!/bin/sh\nexec qemu-aarch64-static -L {AARCH64_SYSROOT} "{a64("primo-ctrl")}" "$@"\n')
    wrapper.chmod(0o755)
    return host_bin, a64_bin


def assert_fd_rpdos_within_one_count(ref: list[str], got: list[str], what: str) -> None:
    """The same RPDOs (fd profile: 12 bytes), up to one count of the target
    position or the velocity offset in at most 0.1 % of them."""
    assert len(got) == len(ref)
    differ = 0
    for x, y in zip(ref, got):
        if x == y:
            continue
        differ += 1
        idx, idy = x.split("#")[0], y.split("#")[0]
        bx, by = bytes.fromhex(x.split("##")[1][1:]), bytes.fromhex(y.split("##")[1][1:])
        assert idx == idy and len(bx) == len(by) == 12 and bx[:2] == by[:2] and bx[10:] == by[10:], (x, y)
        for o in (2, 6):  # target position, velocity offset
            vx, vy = (int.from_bytes(b[o:o + 4], "little", signed=True) for b in (bx, by))
            assert abs(vx - vy) <= 1, (x, y)
    print(f"{what}: {len(ref)} RPDOs, {differ} differ by one count")
    assert differ <= len(ref) // 1000


def test_aarch64_primo_ctrl_runs_the_demo_net_against_the_host_plant(tmp):
    """primo-ctrl cross-built for aarch64, under qemu-aarch64-static, drives
    the host's primo-plant over the userspace bus through the demo net
    (tools/moves/demo.moves: joint and Cartesian moves with three abrupt
    switches) to its end; its RPDOs equal the host build's, every one of
    them, up to one count of a set-point where the C libraries' atan2, pow,
    cos, ... round differently in the last place (measured: 10 of 54 600
    RPDOs, position off by one count)."""
    host_bin, a64_bin = aarch64_bindir(tmp, "a64")
    ref = cell_rpdos(host_bin, tmp / "cell-host")
    got = cell_rpdos(a64_bin, tmp / "cell-a64")
    assert_fd_rpdos_within_one_count(ref, got, "aarch64 vs host")


def bus_rpdos(out: Path) -> list[str]:
    """The RPDOs (0x201..0x206) on the bus, in order, from the hub's log."""
    rpdos = [f[2] for f in (line.split() for line in (out / "bus.log").read_text().splitlines())
             if len(f) == 3 and re.match(r"20[1-6]#", f[2])]
    assert len(rpdos) > 1000
    return rpdos


def test_m7_drives_the_plant(tmp):
    """The controller firmware (firmware/app) on the emulated Cortex-M7
    (tests/target/ctrl_m7.c: lockstep, classic profile; its CAN driver is
    SLCAN over UART0, joined to the bus by primo-slcan) drives primo-plant
    through a moves program with three abrupt switches (tests/target/m7.moves;
    PRIMO_M7_MOVES=tools/moves/demo.moves for the whole demo) to its end,
    and its RPDOs equal the host primo-ctrl's, up to one count of a
    set-point in at most 0.1 % of them (measured on the whole demo: 1 of
    13 776, where the C libraries' transcendentals round differently)."""
    moves = Path(os.environ.get("PRIMO_M7_MOVES", ROOT / "tests/target/m7.moves"))
    if not moves.is_absolute():
        moves = ROOT / moves
    m7("ctrl_m7.elf")
    program = ["--moves", str(moves)]
    _, host_dir = m7_cell(tmp, "host", program)
    m7_out, m7_dir = m7_cell(tmp, "m7", program)
    assert_m7_run_clean(m7_out)
    assert_classic_rpdos_within_one_count(bus_rpdos(host_dir), bus_rpdos(m7_dir), "M7 vs host")


def bus_rpdos_all(out: Path) -> list[str]:
    """Every RPDO (0x201..0x57F: the drives' set-points, the tool's outputs)
    on the bus, in order, from the hub's log."""
    return [f[2] for f in (line.split() for line in (out / "bus.log").read_text().splitlines())
            if len(f) == 3 and re.match(r"[2-5][0-7][0-9A-F]#", f[2]) and f[2][1:3] != "00"]


def assert_m7_run_clean(m7_out: str) -> None:
    """The M7 controller ran to its end, no cycle incomplete, no CAN error, and
    the SLCAN bridge lost, mangled or was refused no frame."""
    assert re.search(r"ctrl_m7: program done, cycles \d+, incomplete cycles 0, CAN rx \d+ tx \d+ errors 0", m7_out), \
        m7_out
    assert "lost 0 / 0, malformed 0, rejected 0" in m7_out, m7_out


def assert_classic_rpdos_within_one_count(ref: list[str], got: list[str], what: str) -> None:
    """The same RPDOs (classic profile), where they differ only a drive's
    set-point (0x201..0x206) by one count of its target position, in at
    most 0.1 % of them."""
    assert len(got) == len(ref), (len(ref), len(got))
    differ = 0
    for x, y in zip(ref, got):
        if x == y:
            continue
        differ += 1
        bx, by = bytes.fromhex(x.split("#")[1]), bytes.fromhex(y.split("#")[1])
        assert x[:4] == y[:4] and re.match(r"20[1-6]#", x) and len(bx) == len(by) and bx[:2] == by[:2] and \
            bx[6:] == by[6:], (x, y)
        vx, vy = (int.from_bytes(b[2:6], "little", signed=True) for b in (bx, by))
        assert abs(vx - vy) <= 1, (x, y)
    print(f"{what}: {len(ref)} RPDOs, {differ} differ by one count")
    assert differ <= len(ref) // 1000


def m7_cell(tmp: Path, name: str, program: list[str], icount=False) -> tuple[str, Path]:
    """tools/cell.sh with the M7 (tests/target/ctrl-m7.sh) as the controller
    (name "m7") or the host's primo-ctrl (name "host"), classic profile."""
    host_bin = host("primo-ctrl").parent
    for b in ("primo-bus", "primo-plant", "primo-can", "primo-slcan"):
        host(b)
    bindir = host_bin
    if name.startswith("m7"):
        bindir = tmp / name / "bin"
        bindir.mkdir(parents=True)
        for b in ("primo-bus", "primo-plant", "primo-can"):
            (bindir / b).symlink_to(host_bin / b)
        (bindir / "primo-ctrl").symlink_to(ROOT / "tests/target/ctrl-m7.sh")
    env = dict(os.environ, BUILD=str(bindir.parent), PRIMO_TARGET_BUILD=str(build_dir()))
    if icount:
        env["PRIMO_M7_ICOUNT"] = "1"
    out = tmp / f"cell-{name}"
    r = subprocess.run([str(ROOT / "tools/cell.sh"), *program, "--profile", "classic", "--out", str(out)], env=env,
                       capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout + r.stderr, out


@pytest.mark.parametrize("net", ["three_switches", "conveyor"])
def test_m7_runs_the_mp_net(tmp, net):
    """The MP controller image (ctrl_m7_NET.elf: firmware/app running the MP
    net of tools/mp/NET.mp, parsed at build time and linked into flash by
    hal/cortex-m/mp_flash) on the emulated Cortex-M7 drives primo-plant in
    lockstep over SLCAN through the whole net to its success, and every
    RPDO it sends equals the host primo-ctrl --mp's for the same net
    (classic profile) bit for bit, but for one count of a set-point in at
    most 0.1 % of them (the C libraries' transcendentals may round
    differently in the last place; measured: three_switches 24 922 RPDOs
    in 4126 cycles, conveyor 16 581, every one bit-identical)."""
    m7(f"ctrl_m7_{net}.elf")
    mp = ["--mp", str(ROOT / f"tools/mp/{net}.mp")]
    host_out, host_dir = m7_cell(tmp, f"host-{net}", mp)
    assert "MP net done: success" in host_out, host_out
    m7_out, m7_dir = m7_cell(tmp, f"m7-{net}", mp)
    assert_m7_run_clean(m7_out)
    ref, got = bus_rpdos_all(host_dir), bus_rpdos_all(m7_dir)
    assert len(ref) > 1000
    assert_classic_rpdos_within_one_count(ref, got, f"M7 vs host, {net}")


def test_m7_mp_image_refuses_another_net(tmp):
    """The MP image checks that the file it is given is the net in its flash
    (length and hash): another file, or the same one edited, is refused
    before the bus is touched."""
    elf = m7("ctrl_m7_three_switches.elf")
    edited = tmp / "three_switches.mp"
    edited.write_text((ROOT / "tools/mp/three_switches.mp").read_text().replace("q2 pose 30", "q2 pose 31", 1))
    for f in (ROOT / "tools/mp/conveyor.mp", edited):
        r = run(run_m7(elf, f, "4000", timeout=60), timeout=90)
        assert r.returncode == 1 and "the MP file is not the net in this image (three_switches.mp)" in r.stderr, \
            r.stderr
    r = run(run_m7(elf, tmp / "missing.mp", "4000", timeout=60), timeout=90)
    assert r.returncode == 1 and "cannot open the MP file" in r.stderr, r.stderr


def test_mp_flash_checks_the_target_pools(tmp):
    """The build-time parser (hal/cortex-m/mp_flash) reports the parser's
    errors with file, line and column, and the target's own pools (avg
    samples, filters: smaller than the host's) precisely; the net it writes
    holds the parser's doubles exactly (hexadecimal constants)."""
    tool = need(build_dir() / "cortex-m7/host/mp_flash", "make TARGET=cortex-m7")
    base = (ROOT / "tools/mp/three_switches.mp").read_text()
    bad = tmp / "pool.mp"
    # 90 cycles of a force average take 270 samples: more than the M7's 256
    bad.write_text(base.replace("when debounce(Fy > 8, 0.3) -> slide", "when avg(Fy, 90) > 8 -> slide"))
    r = run([tool, bad, tmp / "pool.c"])
    assert r.returncode == 1 and not (tmp / "pool.c").exists(), r.stderr
    assert re.search(r"pool\.mp:\d+:\d+: avg windows too long in total for this target \(at most 256 samples, "
                     r"270 asked", r.stderr), r.stderr
    ok = tmp / "pool_ok.mp"
    ok.write_text(base.replace("when debounce(Fy > 8, 0.3) -> slide", "when avg(Fy, 85) > 8 -> slide"))
    r = run([tool, ok, tmp / "ok.c"])
    assert r.returncode == 0, r.stderr
    assert ".n_ring = 255u" in (tmp / "ok.c").read_text()
    many = tmp / "filters.mp"
    conds = " or ".join(f"lowpass(Fy, 0.{i + 1:02d}) > 8" for i in range(17))
    many.write_text(base.replace("when debounce(Fy > 8, 0.3) -> slide", f"when {conds} -> slide"))
    r = run([tool, many, tmp / "f.c"])
    assert r.returncode == 1 and re.search(r"filters\.mp:\d+:\d+: too many filters for this target \(at most 16 "
                                           r"distinct; the net has \d+\)", r.stderr), r.stderr
    syn = tmp / "syntax.mp"
    syn.write_text(base.replace("when reached -> above", "when reached -> nowhere"))
    r = run([tool, syn, tmp / "s.c"])
    assert r.returncode == 1 and re.search(r"syntax\.mp:\d+:\d+: ", r.stderr), r.stderr
    out = (build_dir() / "cortex-m7/mp/three_switches.c").read_text()
    assert "0x1.999999999999ap-2" in out  # 400 mm: 0.4 exactly as the host's double


def test_mp_flash_net_of_32_mps_takes_no_ram(tmp):
    """A net of 32 MPs (MP_MAX_PRIMS, the issue's budget) goes through
    mp_flash, and the net it writes compiles for the M7 into read-only data
    only: the MP image's RAM is the same for every net (its lambda pools
    aside), the net takes flash."""
    tool = need(build_dir() / "cortex-m7/host/mp_flash", "make TARGET=cortex-m7")
    lines = ["start m0"]
    for i in range(32):
        nxt = f"m{i + 1}" if i < 31 else "success"
        lines += [f"mp m{i} joint", f"  q1 pose {i}", f"  q2 pose 30", f"  when reached -> {nxt}",
                  "  when t > 10 -> error", ""]
    src = tmp / "net32.mp"
    src.write_text("\n".join(lines))
    r = run([tool, src, tmp / "net32.c"])
    assert r.returncode == 0, r.stderr
    assert ".n_prims = 32u" in (tmp / "net32.c").read_text()
    obj = tmp / "net32.o"
    r = run(["arm-none-eabi-gcc", "-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb", "-std=c99",
             "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wconversion", "-I", ROOT / "firmware/include",
             "-I", ROOT / "hal/cortex-m", "-DOTG_MAX_DOF=6", "-DMP_AVG_POOL=256", "-DMP_MAX_FILTERS=16", "-c",
             tmp / "net32.c", "-o", obj])
    assert r.returncode == 0, r.stderr
    text, data, bss = map(int, run(["arm-none-eabi-size", "-B", obj]).stdout.splitlines()[1].split()[:3])
    assert data == 0 and bss == 0 and text > 20000, (text, data, bss)
    # one more MP is the parser's error, with its place
    src.write_text("\n".join(lines).replace("when reached -> success", "when reached -> m32") +
                   "\nmp m32 joint\n  q1 pose 0\n  when reached -> success\n")
    r = run([tool, src, tmp / "net33.c"])
    assert r.returncode == 1 and re.search(r"net32\.mp:\d+:\d+: too many MPs \(at most 32\)", r.stderr), r.stderr


def test_m7_mp_image_checks_the_joint_targets(tmp):
    """As the host primo-ctrl --mp refuses a net whose joint MP has a pose
    target beyond a joint's limits, so does the M7 image before the bus is
    touched (an image built for such a net: CM7_MP_NETS)."""
    net = tmp / "far_q3.mp"
    net.write_text((ROOT / "tools/mp/three_switches.mp").read_text().replace("q3 pose 60", "q3 pose 200", 1))
    r = run(["make", "-s", "-C", ROOT, f"BUILD={build_dir()}", "TARGET=cortex-m7", f"CM7_MP_NETS={net}",
             str(build_dir() / "cortex-m7/ctrl_m7_far_q3.elf")], timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    elf = build_dir() / "cortex-m7/ctrl_m7_far_q3.elf"
    try:
        r = run(run_m7(elf, net, "4000", timeout=60), timeout=90)
        assert r.returncode == 1 and "ctrl_m7: MP 'home' (line 9): q3 target outside its limits" in r.stderr, r.stderr
        r = run([host("primo-ctrl"), "--can", "loopback:0", "--mp", net])
        assert r.returncode == 1 and "MP 'home': q3 target" in r.stderr, r.stderr
    finally:
        for f in build_dir().glob("cortex-m7/**/*far_q3*"):
            f.unlink()


# ---- the firmware vectors: kinematics, MP parser and evaluator, CANopen master
# (tests/target/fw_vec.h; tests/target/fw_vec_cmp.py compares the streams)

FW_VEC_SCALE = int(os.environ.get("FW_VEC_SCALE", "4"))
FW_VEC_TOL = float(os.environ.get("FW_VEC_TOL", "1e-14"))
FW_VEC_TOL_ABS = float(os.environ.get("FW_VEC_TOL_ABS", "1e-7"))
FW_VEC_CMP = ROOT / "tests/target/fw_vec_cmp.py"


def fw_vec_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("fw_vec_cmp", FW_VEC_CMP)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def fw_host(name: str) -> Path:
    return need(build_dir() / "tests" / "target" / name, "make tests")


@pytest.fixture(scope="module")
def fw_vectors(tmp):
    """The host's streams, with the C library's and with one libm."""
    for name, out in (("fw_vectors", "fw_host.bin"), ("fw_vectors_same", "fw_host_same.bin")):
        r = run([fw_host(name), tmp / out, FW_VEC_SCALE])
        assert r.returncode == 0, r.stderr
        assert re.search(r"fw_vectors: kin \d+, mp \d+, co \d+ cases", r.stderr), r.stderr
    return tmp


def fw_cmp(tmp: Path, target: str, ref: str = "fw_host.bin", tol: float = FW_VEC_TOL,
           tol_abs: float = FW_VEC_TOL_ABS) -> dict:
    """Runs fw_vec_cmp.py; returns per suite (cases, bit-identical, rounding
    only, structural) after checking that it passed."""
    r = run([sys.executable, FW_VEC_CMP, "--tol", tol, "--tol-abs", tol_abs, tmp / ref, tmp / target])
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    res = {}
    for name in ("kin", "mp", "co"):
        m = re.search(rf"cmp {name}: (\d+) cases: (\d+) bit-identical, (\d+) differ in rounding only, "
                      rf"(\d+) structurally", r.stdout)
        assert m, r.stdout
        n, same, rounding, structural = map(int, m.groups())
        assert n > 0 and structural == 0 and same + rounding == n, r.stdout
        res[name] = (n, same, rounding, structural)
    return res


def check_fw_equal(res: dict):
    """MP parser/evaluator and master: bit-identical (no libm in their
    results); kinematics within the tolerances (the C libraries' sin, cos,
    atan2, hypot)."""
    for name in ("mp", "co"):
        n, same, _, _ = res[name]
        assert same == n, (name, res[name])
    n, same, _, _ = res["kin"]
    assert same >= 0.3 * n, res["kin"]


def test_fw_vectors_m7_equal_host(fw_vectors):
    """The M7 computes the kinematics, MP and master vectors as the host:
    MP and master bit for bit, kinematics within 1e-14 relative (measured
    1.9e-15; 41 % of the cases bit-identical) and the smallest singular
    value at singular configurations, which is zero up to rounding, within
    1e-7 absolute (measured 4.8e-9)."""
    r = subprocess.run(run_m7(m7("fw_vectors.elf"), "fw_m7.bin", str(FW_VEC_SCALE), timeout=300),
                       cwd=fw_vectors, capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr
    assert re.search(r"fw_vectors: kin \d+, mp \d+, co \d+ cases; stack used \d+ bytes", r.stderr), r.stderr
    check_fw_equal(fw_cmp(fw_vectors, "fw_m7.bin"))


def test_fw_vectors_aarch64_equal_host(fw_vectors):
    r = run(["qemu-aarch64-static", "-L", AARCH64_SYSROOT, a64("fw_vectors"), fw_vectors / "fw_a64.bin",
             FW_VEC_SCALE], timeout=400)
    assert r.returncode == 0, r.stderr
    check_fw_equal(fw_cmp(fw_vectors, "fw_a64.bin"))


def test_fw_vectors_bit_identical_with_one_libm(fw_vectors):
    """With tests/target/libm_same.c's sin, cos, atan2, hypot (and the
    OTG's acos, cbrt) in every build, every kinematics, MP and master result
    of the M7 and of aarch64 equals the host's bit for bit: the compilers
    contract and reorder nothing differently (-ffp-contract=off)."""
    r = subprocess.run(run_m7(m7("fw_vectors_same.elf"), "fw_m7_same.bin", str(FW_VEC_SCALE), timeout=300),
                       cwd=fw_vectors, capture_output=True, text=True, timeout=400)
    assert r.returncode == 0, r.stderr
    r = run(["qemu-aarch64-static", "-L", AARCH64_SYSROOT, a64("fw_vectors_same"), fw_vectors / "fw_a64_same.bin",
             FW_VEC_SCALE], timeout=400)
    assert r.returncode == 0, r.stderr
    for target in ("fw_m7_same.bin", "fw_a64_same.bin"):
        res = fw_cmp(fw_vectors, target, ref="fw_host_same.bin", tol=0.0, tol_abs=0.0)
        for name, (n, same, _, _) in res.items():
            assert same == n, (target, name, res[name])


def test_fw_vectors_exercise_the_firmware(fw_vectors):
    """The vectors are not vacuous: the IK both reaches and misses poses,
    the example nets parse and their transitions fire, mutants fail with
    placed messages, the master boots, fails to boot, faults and recovers."""
    fv = fw_vec_module()
    cases = list(fv.cases((fw_vectors / "fw_host.bin").read_bytes()))
    kin = [c for c in cases if c[0] == 1]
    mp = [c for c in cases if c[0] == 2]
    co = [c for c in cases if c[0] == 3]
    assert len(kin) == 400 * FW_VEC_SCALE + 1 and len(co) == 10 * FW_VEC_SCALE
    ik_rc = {it[106][1] for _, _, it in kin[1:]}  # the random pose's kin_ik (kin_vec.c's order)
    assert 0 in ik_rc and -2 in ik_rc, ik_rc  # PRIMO_ERANGE: out of reach
    originals = {it[0][1].decode(): it for _, _, it in mp if it[1][1] == 0}
    for net in ("tools/mp/three_switches.mp", "tools/mp/conveyor.mp"):
        assert originals[net][2][1] == 0, originals[net][:6]
    rc = [it[2][1] for _, _, it in mp]
    assert rc.count(0) > 0.1 * len(rc) and rc.count(-1) > 0.3 * len(rc)
    placed = [it for _, _, it in mp if it[2][1] != 0 and it[3][1] > 0 and it[5][1]]
    assert len(placed) > 0.3 * len(rc)
    # the evaluator: fired transitions (trans >= 0 after rc 0) in the example nets
    ints = [v for k, v in originals["tools/mp/three_switches.mp"] if k == "i"]
    assert ints.count(-8) + ints.count(-2) > 0  # the net ended (success or the end reported)
    kinds = set()
    phases = []
    for _, _, it in co:
        for k, v in it:
            if k == "i" and (v >> 16) == 0x4556:
                kinds.add((v >> 8) & 0xFF)
        frames = [v for k, v in it if k == "s"]
        phases.append(len(frames))
    # BOOT_DONE, BOOT_TIMEOUT, IDENTITY, SDO_ABORT, EMCY, HEARTBEAT_LOST,
    # TPDO_MISSING, DRIVE_FAULT, BUS_OFF, BUS_ERROR
    assert {0, 1, 2, 3, 5, 6, 8, 9, 11, 12} <= kinds, kinds
    assert max(phases) > 1000


def test_fw_vectors_cmp_detects_a_difference(fw_vectors):
    """The comparison fails on one flipped low bit of one double, one byte
    of one CAN frame, an ill-conditioned value, and on a cut stream."""
    fv = fw_vec_module()
    data = (fw_vectors / "fw_host.bin").read_bytes()
    suite, first = None, {}
    for off, t, v in fv.items(data):
        if t == "C":
            suite = v[0]
        elif (suite, t) not in first:
            first[(suite, t)] = off
    ref, cmp = fw_vectors / "fw_host.bin", [sys.executable, FW_VEC_CMP]

    def flipped(off: int, bit: int = 0x01) -> Path:
        d = bytearray(data)
        d[off] ^= bit
        p = fw_vectors / "fw_flipped.bin"
        p.write_bytes(bytes(d))
        return p

    n_co = 10 * FW_VEC_SCALE
    r = run(cmp + [ref, flipped(first[(3, "d")] + 1)])  # the master's first decoded input, last bit
    assert r.returncode == 1, r.stdout
    assert f"cmp co: {n_co} cases: {n_co - 1} bit-identical, 1 differ in rounding only" in r.stdout, r.stdout
    assert "co case 0: relative difference" in r.stdout, r.stdout
    r = run(cmp + [ref, flipped(first[(3, "s")] + 9)])  # a data byte of the master's first frame
    assert r.returncode == 1 and "co case 0: differs structurally" in r.stdout, r.stdout
    r = run(cmp + [ref, flipped(first[(2, "s")] + 3, 0x20)])  # an MP text's name
    assert r.returncode == 1 and "mp case 0: differs structurally" in r.stdout, r.stdout
    r = run(cmp + [ref, flipped(first[(1, "a")] + 1)])  # a smallest singular value
    assert r.returncode == 1 and "1 differ in rounding only" in r.stdout, r.stdout
    r = run(cmp + ["--tol-abs", "1e-12", ref, fw_vectors / "fw_flipped.bin"])
    assert r.returncode == 0, r.stdout
    (fw_vectors / "fw_cut.bin").write_bytes(data[: len(data) // 2])
    r = run(cmp + [ref, fw_vectors / "fw_cut.bin"])
    assert r.returncode != 0 and ("truncated" in r.stderr or "case lists differ" in r.stderr), r.stderr


def test_no_heap_in_fw_vectors_link():
    files = [m7("fw_vectors.elf"), m7("fw_vectors_same.elf")]
    r = run([ROOT / "tests/target/check-no-heap.sh", *files])
    print(r.stdout)
    assert r.returncode == 0, r.stdout
    assert r.stdout.count(": ok (") == len(files)


def test_aarch64_primo_ctrl_runs_the_mp_net_against_the_host_plant(tmp):
    """primo-ctrl cross-built for aarch64, under qemu-aarch64-static, runs
    the demo MP net (tools/mp/three_switches.mp: force control, a new task
    frame, joint space) against the host's plant to success; its RPDOs
    equal the host build's, up to one count of a set-point in at most 0.1 %
    of them (measured: all 106 588 equal)."""
    mp = ROOT / "tools/mp/three_switches.mp"
    host_bin, a64_bin = aarch64_bindir(tmp, "a64mp")
    ref = cell_rpdos(host_bin, tmp / "cell-mp-host", mp)
    got = cell_rpdos(a64_bin, tmp / "cell-mp-a64", mp)
    assert_fd_rpdos_within_one_count(ref, got, "aarch64 vs host, MP net")
