#!/usr/bin/env bash
# make soak: the OTG's randomized property test (build/tests/test_otg_random)
# on fresh seeds for as long as it is given, on every core, and every
# failure as an otg-solve input line.
#
#   SOAK_S=3600 make soak      # seconds (default 60)
#   SOAK_JOBS=1                # parallel runs (default: the number of cores)
#   SOAK_CHUNK=200000          # random cases per run (one seed each); each run
#                              # also does SOAK_CHUNK/200 closed-loop cases per
#                              # mode and SOAK_CHUNK/40 invariance cases
#   SOAK_SEED=N                # first seed (default: from /dev/urandom); run k
#                              # uses N + k, printed, so a soak is repeatable
#   SOAK_NICE=19               # nice level of the runs (default 10)
#
# Half of the runs use the -m32 build where it exists. A failure is printed
# as the JSON line the test prints (otg-solve input; "seed", "case" and
# "reason" are extra keys otg-solve ignores) and collected in
# $BUILD/soak/failures.jsonl; replay them with
#   OTG_RANDOM_REPLAY=$BUILD/soak/failures.jsonl build/tests/test_otg_random
# and add each to the regression cases of make test. Exit status 1 if any
# run failed. Ctrl-C stops the runs and still prints the summary.
set -uo pipefail
BUILD=${BUILD:-build}
secs=${SOAK_S:-60}
jobs=${SOAK_JOBS:-$(nproc 2>/dev/null || echo 2)}
chunk=${SOAK_CHUNK:-200000}
nicelvl=${SOAK_NICE:-10}
case "$secs$jobs$chunk$nicelvl" in *[!0-9]*) echo "soak: SOAK_S, SOAK_JOBS, SOAK_CHUNK and SOAK_NICE are whole numbers" >&2; exit 2;; esac
[ "$jobs" -ge 1 ] && [ "$chunk" -ge 1 ] || { echo "soak: SOAK_JOBS and SOAK_CHUNK must be >= 1" >&2; exit 2; }
if [ -n "${SOAK_SEED:-}" ]; then
	case "$SOAK_SEED" in *[!0-9]*|'') echo "soak: SOAK_SEED is a whole number" >&2; exit 2;; esac
	seed0=$SOAK_SEED
else
	seed0=$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')
fi
bin="$BUILD/tests/test_otg_random"
bin32="$BUILD/tests/m32/test_otg_random"
[ -x "$bin" ] || { echo "soak: $bin is missing (make soak builds it)" >&2; exit 1; }
out="$BUILD/soak"
mkdir -p "$out"
rm -f "$out"/run.*.log
: > "$out/failures.jsonl"

start=$(date +%s)
deadline=$((start + secs))
k=0
declare -A pid_run=()
stop=0
trap 'stop=1' INT TERM

launch() { # run index
	local r=$1
	local s=$((seed0 + r)) b="$bin"
	if [ $((r % 2)) -eq 1 ] && [ -x "$bin32" ]; then b="$bin32"; fi
	OTG_RANDOM_SEED=$s OTG_RANDOM_CASES=$chunk OTG_CYCLE_CASES=$(((chunk + 199) / 200)) \
		OTG_INVARIANCE_CASES=$(((chunk + 39) / 40)) OTG_RANDOM_PRINT=1000000 \
		nice -n "$nicelvl" "$b" > "$out/run.$r.log" 2>&1 &
	pid_run[$!]=$r
	echo "soak: run $r: seed $s, $(basename "$(dirname "$b")")/$(basename "$b")" >> "$out/runs.txt"
}

: > "$out/runs.txt"
echo "soak: ${secs} s, $jobs parallel runs of $chunk random cases each, seeds from $seed0 (SOAK_SEED=$seed0 repeats it)"
while [ $stop -eq 0 ]; do
	while [ $stop -eq 0 ] && [ ${#pid_run[@]} -lt "$jobs" ] && [ "$(date +%s)" -lt "$deadline" ]; do
		launch $k
		k=$((k + 1))
	done
	[ ${#pid_run[@]} -eq 0 ] && break
	wait -n 2>/dev/null
	for p in "${!pid_run[@]}"; do
		kill -0 "$p" 2>/dev/null || unset "pid_run[$p]"
	done
done
if [ ${#pid_run[@]} -gt 0 ]; then
	for p in "${!pid_run[@]}"; do kill "$p" 2>/dev/null; done
	wait 2>/dev/null
fi
end=$(date +%s)
el=$((end - start)); [ $el -ge 1 ] || el=1

cases=0 cycles=0 inv=0 failed=0 done_runs=0 bad_runs=0
for ((r = 0; r < k; r++)); do
	f="$out/run.$r.log"
	[ -f "$f" ] || continue
	line=$(grep -m1 '^otg random: seed' "$f")
	if ! grep -q '^\[  PASSED  \]\|FAILED TEST' "$f"; then
		continue # stopped before its end: not counted
	fi
	done_runs=$((done_runs + 1))
	n=$(printf '%s\n' "$line" | sed -n 's/^otg random: seed [0-9]*, \([0-9]*\) cases.*/\1/p')
	cases=$((cases + ${n:-0}))
	cl=$(grep -m1 '^otg cycle closed loop' "$f" | sed -n 's/.*, \([0-9]*\) cycles.*/\1/p')
	cycles=$((cycles + ${cl:-0}))
	iv=$(grep -m1 '^otg invariances' "$f" | sed -n 's/^otg invariances: \([0-9]*\) cases.*/\1/p')
	inv=$((inv + ${iv:-0}))
	if grep -q 'FAILED TEST' "$f"; then
		bad_runs=$((bad_runs + 1))
		grep '^{' "$f" >> "$out/failures.jsonl"
		echo "soak: run $r FAILED ($(sed -n "$((r + 1))p" "$out/runs.txt" | cut -d: -f3-)):"
		grep '^FAIL\|^{' "$f"
	fi
done
failed=$(wc -l < "$out/failures.jsonl")
echo "soak: $done_runs runs in $el s: $cases random cases ($((cases / el)) cases/s), $cycles closed-loop cycles, $inv x 5 invariance cases; $bad_runs runs failed, $failed failure lines in $out/failures.jsonl"
[ $bad_runs -eq 0 ]
