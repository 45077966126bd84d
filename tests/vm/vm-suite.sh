#!/usr/bin/env bash
# The SocketCAN tests, run INSIDE the VM by tests/suites/40-vm.sh (one boot
# for all of them): the environment check, the can-utils self-test, the HAL
# contract suite on socketcan:vcan0, the python-can / can-utils
# interoperability test, the primo command line's tests, and (when present)
# the primo-bus SocketCAN bridge test and primo-ctrl over vcan0.
# Exits non-zero when any of them fails or is missing.
set -uo pipefail
cd "${ROOT:?}"
BUILD=${BUILD:-build}
rc=0
note() { printf '\n--- vm: %s\n' "$*"; }

note "VM environment"
sh tests/vm/env-check.sh || rc=1

note "can-utils self-test on vcan0"
sh tests/vm/selftest.sh vcan0 || rc=1

contract=$BUILD/tests/contract/test_can_contract
note "$contract socketcan:vcan0"
if [ -x "$contract" ]; then
	"$contract" socketcan:vcan0 || { echo "vm: contract suite FAILED"; rc=1; }
else
	echo "vm: FAILED: $contract missing (make BUILD=$BUILD tests)"
	rc=1
fi

interop=tests/py/test_interop.py
py=${PRIMO_VM_PYTHON:-.venv/bin/python}
note "pytest $interop (PRIMO_TEST_CAN=socketcan:vcan0)"
if [ ! -f "$interop" ]; then
	echo "vm: FAILED: $interop missing"
	rc=1
elif [ ! -x "$py" ]; then
	echo "vm: FAILED: $py missing (make setup creates the venv)"
	rc=1
else
	# No -q: the summary line keeps its "=== N passed in Xs ===" frame,
	# which tests/run-tests.sh counts. The root share is read-only: no cache.
	PRIMO_TEST_CAN=socketcan:vcan0 "$py" -m pytest -rfEs -p no:cacheprovider "$interop" ||
		{ echo "vm: interop test FAILED"; rc=1; }
fi
# The primo command line (tests/py/test_cli_primo.py) against primo-plant on
# vcan0, with the can-bcm module loaded (periodic sends, canopen's SYNC producer).
# Every test of the file runs here but test_help and test_top_level_help
# (argparse only, no bus: the same on the host); the monitor tests included,
# with test_monitor_reports_kernel_drops (SO_RXQ_OVFL, VM only). The file skips
# test_lockstep_plant_answers_sdo here itself (a primo-bus hub in lockstep).
# tests/py/test_cli_logs.py stays on the host: log files, plots and DBCs, and
# the bus-load model checked against a primo-bus hub (no SocketCAN in it).
# Under TCG the file takes about 11 minutes (63 s the slowest test).
cli=tests/py/test_cli_primo.py
note "pytest $cli (PRIMO_TEST_CAN=socketcan:vcan0)"
if [ ! -f "$cli" ]; then
	echo "vm: FAILED: $cli missing"
	rc=1
elif [ ! -x "$py" ]; then
	echo "vm: FAILED: $py missing (make setup creates the venv)"
	rc=1
else
	PYTHONDONTWRITEBYTECODE=1 PRIMO_TEST_CAN=socketcan:vcan0 "$py" -m pytest -rfEs -p no:cacheprovider \
		-k "not test_help and not test_top_level_help" "$cli" ||
		{ echo "vm: primo CLI test FAILED"; rc=1; }
fi
# The fieldbus_sim worker's SocketCAN bridge check (primo-bus --bridge
# socketcan:vcan0, both ways), run here to share the boot when it exists.
bridge=tests/fieldbus_sim/bridge-vm.sh
if [ -f "$bridge" ]; then
	note "$bridge (primo-bus --bridge socketcan:vcan0)"
	bash "$bridge" || { echo "vm: bridge test FAILED"; rc=1; }
fi
# primo-ctrl drives primo-plant over vcan0 (tests/ctrl, issue 8)
ctrlvm=tests/ctrl/ctrl-vm.sh
if [ -f "$ctrlvm" ]; then
	note "$ctrlvm (primo-ctrl + primo-plant over socketcan:vcan0)"
	bash "$ctrlvm" || { echo "vm: ctrl test FAILED"; rc=1; }
fi
exit $rc
