#!/usr/bin/env bash
# The MP file parser under libFuzzer (clang -fsanitize=fuzzer,address,undefined;
# Debian: clang libclang-rt-14-dev, installed by tools/bootstrap.sh): a short run
# of FUZZ_SECONDS (default 30) from tests/mp/corpus and the example nets. Any
# crash, leak, sanitizer report or timeout fails the suite; libFuzzer writes the
# input that did it into build/fuzz/ (keep it in tests/mp/corpus as a
# regression case). `make fuzz` is the long run (300 s).
set -u
cd "${ROOT:-$(dirname "$0")/../..}"
BUILD=${BUILD:-build}
if ! printf 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' |
	clang -fsanitize=fuzzer -x c - -o /dev/null 2>/dev/null; then
	echo "12-fuzz: clang with libFuzzer is missing (Debian 12: apt-get install clang libclang-rt-14-dev; make setup)" >&2
	exit 1
fi
make --no-print-directory BUILD="$BUILD" fuzz FUZZ_SECONDS="${FUZZ_SECONDS:-30}"
rc=$?
# one line in the form tests/run-tests.sh counts
if [ "$rc" -eq 0 ]; then
	echo "[  PASSED  ] 1 test(s)."
else
	echo "[  FAILED  ] 1 test(s), listed below:"
	echo "[  FAILED  ] the MP parser under libFuzzer (rc $rc)"
fi
exit $rc
