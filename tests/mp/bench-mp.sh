#!/usr/bin/env bash
# Benchmark of firmware/mp: ns per mp_parse of the three-switches example and
# per mp_eval_step of its first MP (median and minimum of short passes; noisy
# on a shared machine), and instructions per call counted by valgrind
# (callgrind, collecting only inside the function: the stable figure).
set -u
BUILD=${BUILD:-build}
bench="$BUILD/tests/bench/mp_bench"
[ -x "$bench" ] || { echo "mp bench: $bench is missing (run make tests)" >&2; exit 1; }
"$bench" --repeat "${MP_BENCH_REPEAT:-51}"
command -v valgrind >/dev/null || { echo "mp bench: no valgrind, no instruction counts"; exit 0; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-mp-bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
for fn in mp_parse mp_eval_step; do
	n=1000
	valgrind --tool=callgrind --toggle-collect="$fn" --callgrind-out-file="$tmp/cg" \
		"$bench" --only "$fn" --count "$n" >/dev/null 2>"$tmp/vg.log" || { echo "$fn: valgrind failed"; continue; }
	ir=$(sed -n 's/^summary: //p; s/^totals: //p' "$tmp/cg" | head -1)
	echo "fn=$fn instructions_per_call=$(( ${ir:-0} / n ))"
done
