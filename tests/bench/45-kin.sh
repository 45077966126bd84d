#!/usr/bin/env bash
# Benchmark of the kinematics (firmware/kin): ns per call of kin_fk,
# kin_jacobian, kin_ik (closed form, 8 configurations, with the info's
# report: flags, sigma_min, pose error), kin_ik_noinfo (kin_ik with info
# NULL: the closed form alone) and kin_ik_step (the cycle IK) on random
# joint states within the limits —
# the median and minimum of many short passes (short, so that the minimum
# is a pass the shared machine's scheduler left alone); and instructions per
# call counted by valgrind (callgrind, collecting only inside the function:
# the stable figure on a shared machine), over all inputs and over the
# regular (sigma_min >= 0.05) and near-singular (< 0.02) ones apart. KIN_BENCH_INPUTS /
# KIN_BENCH_REPEAT / KIN_BENCH_CALLS override the sizes.
set -u
BUILD=${BUILD:-build}
bench="$BUILD/tests/bench/kin_bench"
[ -x "$bench" ] || { echo "45-kin: $bench is missing (run make tests)" >&2; exit 1; }
inputs=${KIN_BENCH_INPUTS:-100}
repeat=${KIN_BENCH_REPEAT:-101}
calls=${KIN_BENCH_CALLS:-2000}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-kin-bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

field() { # line key
	printf '%s\n' "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}

instr_per_call() { # function [class]
	command -v valgrind >/dev/null || { echo "n/a"; return; }
	local cls=${2:-all}
	local out="$tmp/cg.$1.$cls"
	local line
	local fn=$1
	[ "$fn" = kin_ik_noinfo ] && fn=kin_ik
	if ! line=$(valgrind --tool=callgrind --toggle-collect="$fn" --callgrind-out-file="$out" \
		"$bench" --inputs "$inputs" --only "$1" --count "$calls" --class "$cls" 2>"$tmp/vg.log"); then
		echo "error"
		return
	fi
	local n
	n=$(field "$line" counted_calls)
	[ -n "$n" ] || { echo "error"; return; }
	local ir
	ir=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] || ir=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] || { echo "error"; return; }
	echo $((ir / n))
}

out=$("$bench" --inputs "$inputs" --repeat "$repeat") || exit 1
echo "firmware/kin: $inputs random joint states, median (min) of $repeat passes; instr/call: valgrind callgrind over $calls calls"
echo "  (all inputs; regular: sigma_min >= 0.05, the common case; singular: sigma_min < 0.02, where the SVD runs)"
printf '%-13s %10s %10s %11s %11s %11s\n' function "median ns" "min ns" instr/call regular singular
for f in kin_fk kin_jacobian kin_ik kin_ik_noinfo kin_ik_step; do
	line=$(printf '%s\n' "$out" | grep "^fn=$f ")
	printf '%-13s %10s %10s %11s %11s %11s\n' "$f" "$(field "$line" median_ns)" "$(field "$line" min_ns)" \
		"$(instr_per_call "$f")" "$(instr_per_call "$f" regular)" "$(instr_per_call "$f" singular)"
done
