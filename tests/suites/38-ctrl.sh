#!/usr/bin/env bash
# primo-ctrl against primo-plant over primo-bus (tests/ctrl): joint and
# Cartesian moves reach their targets within the limits, lockstep determinism,
# replay bit for bit, the fault tests (EMCY, following error, absurd input,
# lost TPDOs, plant killed, bus-off, Ctrl-C, a node missing at boot), bad input,
# realtime mode.
set -u
cd "${ROOT:-$(dirname "$0")/../..}"
export BUILD=${BUILD:-build}
PY=.venv/bin/python
if [ ! -x "$PY" ]; then
	echo "38-ctrl: $PY missing: run tools/bootstrap.sh (make setup) first" >&2
	exit 1
fi
PYTHONDONTWRITEBYTECODE=1 "$PY" -m pytest -p no:cacheprovider -rfEs tests/ctrl "$@"
rc=$?
[ "$rc" -eq 5 ] && echo "38-ctrl: no tests collected" >&2
exit $rc
