#!/usr/bin/env bash
# Benchmark of the CANopen master (firmware/fieldbus): the cost of one control
# cycle for the cell (6 drives, F/T, distance sensor) — SYNC, every TPDO
# received, working counter and decoding, the RPDOs of set-points — in the
# classic (16 TPDOs) and the fd profile (8 TPDOs), each without and with the
# cell's I/O node and conveyor encoder (+io: the encoder's TPDO in 1 cycle in
# 10, the I/O node's and the output RPDO every 100 ms; the figure is the
# mean over the cycles, which are not counted in tpdos). Wall time is the median of
# 21 runs (noisy on a shared host); instructions per cycle come from valgrind
# callgrind (collecting only inside bench_cycle), the stable figure.
# CO_BENCH_CYCLES / CO_BENCH_CALLS override the sizes.
set -u
BUILD=${BUILD:-build}
bench="$BUILD/tests/bench/co_master_bench"
[ -x "$bench" ] || { echo "46-fieldbus: $bench is missing (run make tests)" >&2; exit 1; }
cycles=${CO_BENCH_CYCLES:-20000}
calls=${CO_BENCH_CALLS:-2000}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-co-bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

field() { # line key
	printf '%s\n' "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}

instr_per_cycle() { # profile [--cell]
	command -v valgrind >/dev/null || { echo "n/a"; return; }
	local out="$tmp/cg.$1${2:-}"
	if ! valgrind --tool=callgrind --toggle-collect=bench_cycle --callgrind-out-file="$out" \
		"$bench" --profile "$1" ${2:-} --count "$calls" --quiet >/dev/null 2>"$tmp/vg.log"; then
		echo "error"
		return
	fi
	local ir
	ir=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] || ir=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] || { echo "error"; return; }
	echo $((ir / calls))
}

rc=0
echo "co_master per cycle (SYNC, TPDOs in, decode, RPDOs out): median of 21 runs x $cycles cycles; instr/cycle: callgrind over $calls cycles"
printf '%-11s %6s %12s %10s %12s\n' profile tpdos "median ns" "min ns" instr/cycle
for p in classic fd classic+io fd+io; do
	prof=${p%+io}
	cell=
	[ "$prof" = "$p" ] || cell=--cell
	line=$("$bench" --profile "$prof" $cell --cycles "$cycles") || { rc=1; continue; }
	printf '%-11s %6s %12s %10s %12s\n' "$p" "$(field "$line" tpdos)" "$(field "$line" ns_per_cycle)" \
		"$(field "$line" min_ns)" "$(instr_per_cycle "$prof" $cell)"
done
exit $rc
