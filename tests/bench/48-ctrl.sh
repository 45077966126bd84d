#!/usr/bin/env bash
# Benchmark of the controller (primo-ctrl): the whole cell's real-time factor
# in lockstep (bus + plant + controller, the demo moves), the compute time of
# one 6-axis control cycle (app_step, replayed from the run's log: wall
# time per cycle mean/p99/max, and instructions per cycle from callgrind),
# the controller's static RAM, and the board's wake-up latency over 10 s.
set -u
BUILD=${BUILD:-build}
ROOT=${ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
cd "$ROOT"
case $BUILD in /*) ;; *) BUILD=$ROOT/$BUILD ;; esac
export BUILD
ctrl=$BUILD/bin/primo-ctrl
[ -x "$ctrl" ] || { echo "48-ctrl: $ctrl is missing (run make)" >&2; exit 1; }
moves=tools/moves/demo.moves
out=$(mktemp -d /tmp/primo-bench-ctrl.XXXXXX)
trap 'rm -rf "$out"' EXIT

# nb: the simbus clients without BATCH messages (PRIMO_SIMBUS_BATCH=0: one
# datagram per frame, as before them), for the comparison
for run in fd:1000 classic:4000 fd:1000:nb classic:4000:nb; do
	IFS=: read -r p c nb <<<"$run"
	t0=$(date +%s.%N)
	PRIMO_SIMBUS_BATCH=${nb:+0} tools/cell.sh --moves "$moves" --profile "$p" --cycle-us "$c" \
		--out "$out/$p$nb" >/dev/null 2>&1 ||
		{ echo "48-ctrl: the $p cell run failed"; cat "$out/$p$nb/ctrl.out"; exit 1; }
	t1=$(date +%s.%N)
	cycles=$(sed -n 's/^primo-ctrl: \([0-9]*\) cycles,.*/\1/p' "$out/$p$nb/ctrl.out" | tail -1)
	awk -v a="$t0" -v b="$t1" -v n="$cycles" -v c="$c" -v p="$p" -v nb="${nb:+, without BATCH messages}" 'BEGIN {
		s = n * c * 1e-6; w = b - a
		printf "cell in lockstep, %s profile, %d us cycle%s (bus + plant at 2 kHz physics + controller, start-up included): %.2f s simulated in %.2f s wall = %.1fx real time\n", p, c, nb, s, w, s / w }'
	[ -z "$nb" ] && grep "bus load" "$out/$p/ctrl.out"
	[ -n "$nb" ] && { cmp -s "$out/$p/ctrl.log" "$out/$p$nb/ctrl.log" &&
		echo "  the controller's log is byte-identical with and without batches" ||
		echo "  the controller's log DIFFERS with and without batches"; }
done

echo "cycle compute, replayed from the fd run's log (best of 3):"
for k in 1 2 3; do
	"$ctrl" --replay "$out/fd/ctrl.log" --moves "$moves" --profile fd --stats | grep "cycle compute"
done | sort -t'n' -k2 | head -3
if command -v valgrind >/dev/null; then
	cg=$out/cg.out
	valgrind --tool=callgrind --toggle-collect=app_step --callgrind-out-file="$cg" \
		"$ctrl" --replay "$out/fd/ctrl.log" --moves "$moves" --profile fd >"$out/cg.txt" 2>&1
	ir=$(sed -n 's/^summary: \([0-9]*\).*/\1/p' "$cg" | head -1)
	[ -n "$ir" ] || ir=$(sed -n 's/^totals: \([0-9]*\).*/\1/p' "$cg" | head -1)
	steps=$(sed -n 's/.*: \([0-9]*\) steps,.*/\1/p' "$out/cg.txt")
	[ -n "$ir" ] && [ -n "$steps" ] && awk -v i="$ir" -v s="$steps" 'BEGIN {
		printf "instructions per app_step (callgrind, every step of the fd run incl. boot): %.0f mean over %d steps\n", i / s, s }'
fi

echo "static RAM of the controller (the board's instances in primo-ctrl, nm -S):"
total=0
while read -r _ size _ name; do
	case $name in g_app|g_prog|g_km) ;; *) continue ;; esac
	bytes=$((16#$size))
	printf '  %-8s %7d bytes\n' "$name" "$bytes"
	total=$((total + bytes))
done < <(nm -S --size-sort "$ctrl")
echo "  total    $(printf '%7d' "$total") bytes (app_t holds the master, the OTG plan and the state)"
fwdata=0
for o in $(find "$BUILD/obj/firmware" -name '*.o'); do
	s=$(size -A "$o" | awk '$1 ~ /^\.(data|bss)/ && $1 !~ /rel\.ro/ { t += $2 } END { print t + 0 }')
	fwdata=$((fwdata + s))
done
echo "  mutable .data + .bss of every firmware/ object: $fwdata bytes (state lives in the caller's objects)"

"$BUILD/tests/bench/ctrl_wakeup_bench" "${CTRL_WAKEUP_SECONDS:-10}" 1000
