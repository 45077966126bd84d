#!/usr/bin/env bash
# Runs the sanitizer build ($BUILD, made with SANITIZE=address,undefined by
# `make check-asan`): the unit tests (the OTG's random tests with fewer
# cases: the same properties, a 3x slower build), the plant fuzz with more
# frames, the hub's integration tests and the HAL contract suite. Any
# sanitizer report fails (no recovery). Prints cmocka's counts.
set -u
BUILD=${BUILD:?BUILD is the sanitizer build folder}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export OTG_RANDOM_CASES=${OTG_RANDOM_CASES:-20000} OTG_CYCLE_CASES=${OTG_CYCLE_CASES:-100}
export OTG_INVARIANCE_CASES=${OTG_INVARIANCE_CASES:-2000} OTG_POLY_CASES=${OTG_POLY_CASES:-20000}
export PLANT_FUZZ_FRAMES=${PLANT_FUZZ_FRAMES:-100000}
rc=0
for t in "$BUILD"/tests/test_*; do
	[ -x "$t" ] || continue
	echo "--- asan: $t"
	"$t" || rc=1
done
echo "--- asan: plant fuzz, another seed"
PLANT_FUZZ_SEED=77 "$BUILD/tests/test_plant_fuzz" || rc=1
echo "--- asan: suite 15-bus"
BUILD=$BUILD tests/suites/15-bus.sh || rc=1
echo "--- asan: suite 20-hal"
BUILD=$BUILD tests/suites/20-hal.sh || rc=1
exit $rc
