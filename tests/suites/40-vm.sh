#!/usr/bin/env bash
# SocketCAN tests in a qemu VM with vcan0 (the host kernel has no CAN):
# one boot runs tests/vm/vm-suite.sh, i.e. an environment check, the
# can-utils self-test, the HAL
# contract suite ($BUILD/tests/contract/test_can_contract socketcan:vcan0),
# tests/py/test_interop.py and the primo command line's tests that use the
# bus (tests/py/test_cli_primo.py, the monitor's included) with
# PRIMO_TEST_CAN=socketcan:vcan0, tests/fieldbus_sim/bridge-vm.sh and
# tests/ctrl/ctrl-vm.sh (primo-ctrl driving primo-plant over vcan0). About
# 13 minutes under TCG on the shared 2-core machine.
# Fails when the VM does not boot, or a test fails or is missing.
# PRIMO_VM_TIMEOUT (seconds, default 1800) bounds the whole VM run;
# PRIMO_VM_PYTHON (default .venv/bin/python) is the Python that runs pytest.
set -euo pipefail
ROOT=${ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BUILD=${BUILD:-build}
export ROOT BUILD
cd "$ROOT"
exec tests/vm/run-in-vm.sh --timeout "${PRIMO_VM_TIMEOUT:-1800}" -- bash tests/vm/vm-suite.sh
