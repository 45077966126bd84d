#!/usr/bin/env bash
# The cross targets (mk/target.mk): builds `make TARGET=cortex-m7` and
# `make TARGET=aarch64-linux` into $BUILD/<target>/, then runs
# tests/target/test_target.py: the OTG test vectors and the firmware
# vectors (kinematics, MP parser and evaluator, CANopen master; fw_vectors)
# on the emulated Cortex-M7 (qemu -M mps2-an500 -semihosting) and on aarch64
# (qemu-aarch64-static) against the host's results, the no-heap proof, the
# stack bound and the budgets, the SLCAN link both ways through primo-slcan,
# the cross-built HAL on the host's bus, the cross-built primo-ctrl driving
# the host's plant through the demo moves and the MP net three_switches.mp
# (tools/cell.sh) like the host build,
# and the controller firmware on the emulated M7 driving the plant over
# SLCAN (tests/target/ctrl_m7.c, tests/target/ctrl-m7.sh) like the host build. OTG_VEC_CASES (default 4000) and
# OTG_VEC_TOL (default 1e-12) override. Fails, never skips, when a tool
# chain or an emulator is missing.
set -u
cd "${ROOT:-$(dirname "$0")/../..}"
export BUILD=${BUILD:-build}
PY=.venv/bin/python
rc=0
for tool in arm-none-eabi-gcc aarch64-linux-gnu-gcc qemu-system-arm qemu-aarch64-static; do
	command -v "$tool" >/dev/null || { echo "50-target: $tool is missing (tools/bootstrap.sh installs it)" >&2; rc=1; }
done
[ -x "$PY" ] || { echo "50-target: $PY missing: run tools/bootstrap.sh (make setup) first" >&2; exit 1; }
[ $rc -eq 0 ] || exit 1
for t in cortex-m7 aarch64-linux; do
	echo "--- make TARGET=$t"
	make --no-print-directory BUILD="$BUILD" TARGET="$t" -j2 || { echo "50-target: make TARGET=$t failed" >&2; rc=1; }
done
PYTHONDONTWRITEBYTECODE=1 "$PY" -m pytest -p no:cacheprovider -rfEs tests/target "$@" || rc=1
exit $rc
