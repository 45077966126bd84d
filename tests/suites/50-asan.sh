#!/usr/bin/env bash
# The sanitizer build (ASan + UBSan, no recovery) in $BUILD/asan and the
# unit tests, the plant fuzz, the hub's and the HAL's suites run with it
# (make check-asan; tests/check-asan.sh). The build runs with make -s,
# which must print no compile lines. PRIMO_SKIP_ASAN=1 skips it (a local
# shortcut; CI runs it).
set -u
BUILD=${BUILD:-build}
if [ "${PRIMO_SKIP_ASAN:-0}" = 1 ]; then
	echo "50-asan: skipped (PRIMO_SKIP_ASAN=1)"
	echo "[  SKIPPED ] 1 test(s)"
	exit 0
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
make --no-print-directory -s -j"$(nproc)" BUILD="$BUILD" check-asan 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
if grep -qE '^  (CC|CC32|CXX|LD|LD32) ' "$log"; then
	echo "50-asan: make -s printed compile lines" >&2
	rc=1
fi
exit "$rc"
