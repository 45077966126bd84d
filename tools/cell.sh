#!/usr/bin/env bash
# tools/cell.sh — the whole cell with one command: the userspace bus
# (primo-bus), the plant (primo-plant: six CiA 402 drives, the arm in ODE,
# F/T and distance sensors) and the controller firmware (primo-ctrl), started
# in that order and stopped cleanly when the controller ends (or on Ctrl-C:
# the controller first brings the arm to rest, then everything stops).
#
#   tools/cell.sh (--moves FILE | --mp FILE) [--profile fd|classic] [--cycle-us N]
#                 [--mode lockstep|realtime] [--physics-hz N] [--out DIR]
#                 [--bus-arg ARG]... [--plant-arg ARG]... [--ctrl-arg ARG]...
#
# Writes into DIR (default build/cell): ctrl.log (the controller's candump -L
# log, the input of primo-ctrl --replay), trace.csv (commanded and measured
# joint state per cycle), bus.log (every frame on the bus, bus time),
# plant.log, bus-stats.txt, plant-stats.txt, ctrl.out. Prints the bus load.
# --mp FILE runs an MP net (primo-ctrl --mp) instead of a moves program.
# Exit status: the controller's (0 = program done), 2 for bad arguments.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
case $BUILD in /*) ;; *) BUILD=$ROOT/$BUILD ;; esac
BIN=$BUILD/bin

usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "cell: $*" >&2; exit 2; }

moves= mp= profile=fd cycle_us= mode=lockstep physics_hz=2000 out=$BUILD/cell
bus_args=() plant_args=() ctrl_args=()
while [ $# -gt 0 ]; do
	case $1 in
	--moves) moves=${2:?}; shift ;;
	--mp) mp=${2:?}; shift ;;
	--profile) profile=${2:?}; shift ;;
	--cycle-us) cycle_us=${2:?}; shift ;;
	--mode) mode=${2:?}; shift ;;
	--physics-hz) physics_hz=${2:?}; shift ;;
	--out) out=${2:?}; shift ;;
	--bus-arg) bus_args+=("${2?}"); shift ;;
	--plant-arg) plant_args+=("${2?}"); shift ;;
	--ctrl-arg) ctrl_args+=("${2?}"); shift ;;
	--bus-arg=*) bus_args+=("${1#--bus-arg=}") ;;
	--plant-arg=*) plant_args+=("${1#--plant-arg=}") ;;
	--ctrl-arg=*) ctrl_args+=("${1#--ctrl-arg=}") ;;
	-h|--help) usage; exit 0 ;;
	*) die "unknown argument '$1' (try --help)" ;;
	esac
	shift
done
[ -n "$moves" ] || [ -n "$mp" ] || die "--moves FILE or --mp FILE is required"
[ -n "$moves" ] && [ -n "$mp" ] && die "--moves and --mp exclude each other"
if [ -n "$moves" ]; then
	[ -r "$moves" ] || die "cannot read the moves file '$moves'"
	program=(--moves "$moves")
else
	[ -r "$mp" ] || die "cannot read the MP file '$mp'"
	program=(--mp "$mp")
fi
case $profile in fd|classic) ;; *) die "--profile: expected fd or classic, got '$profile'" ;; esac
case $mode in lockstep|realtime) ;; *) die "--mode: expected lockstep or realtime, got '$mode'" ;; esac
if [ -z "$cycle_us" ]; then
	# classic: 1 Mbit/s carries the six drives' and the sensors' PDOs in ~3.3 ms
	if [ "$profile" = classic ]; then cycle_us=4000; else cycle_us=1000; fi
fi
for b in primo-bus primo-plant primo-ctrl primo-can; do
	[ -x "$BIN/$b" ] || die "$BIN/$b is missing (run make)"
done
mkdir -p "$out" || die "cannot create '$out'"

tmp=$(mktemp -d /tmp/primo-cell.XXXXXX)
sock=$tmp/bus.sock
hub= plant= ctrl=
stop_all() {
	[ -n "$plant" ] && kill -INT "$plant" 2>/dev/null && wait "$plant" 2>/dev/null
	[ -n "$hub" ] && kill -INT "$hub" 2>/dev/null && wait "$hub" 2>/dev/null
	plant= hub=
	rm -rf "$tmp"
}
trap stop_all EXIT
# Ctrl-C / SIGTERM: the controller brings the arm to rest and exits; the
# wait below then returns and the rest is stopped by stop_all. Every program
# runs in a session of its own (setsid), so that the terminal's SIGINT
# reaches only this script, which passes it on to the controller once.
interrupted=0
on_int() { interrupted=1; [ -n "$ctrl" ] && kill -INT "$ctrl" 2>/dev/null; }
trap on_int INT TERM

clock=virtual
[ "$mode" = realtime ] && clock=realtime
setsid "$BIN/primo-bus" --socket "$sock" --clock "$clock" --stats --quiet --log "$out/bus.log" \
	"${bus_args[@]}" 2>"$out/bus-stats.txt" &
hub=$!
for _ in $(seq 200); do [ -S "$sock" ] && break; sleep 0.02; done
[ -S "$sock" ] || { echo "cell: primo-bus did not start:" >&2; cat "$out/bus-stats.txt" >&2; exit 1; }

# the plant is up when its boot-ups are on the bus (the controller then
# resets the nodes' communication and waits for the boot-ups again)
"$BIN/primo-can" dump --can "simbus:$sock" --count 10 --timeout-ms 10000 --filter 700:780 \
	>"$tmp/bootups.txt" 2>&1 &
watch=$!
setsid "$BIN/primo-plant" --can "simbus:$sock" --mode "$mode" --profile "$profile" --cycle-us "$cycle_us" \
	--physics-hz "$physics_hz" --log "$out/plant.log" --stats --quiet "${plant_args[@]}" \
	>"$out/plant-stats.txt" 2>&1 &
plant=$!
if ! wait "$watch"; then
	echo "cell: primo-plant did not boot within 10 s:" >&2
	cat "$out/plant-stats.txt" >&2
	exit 1
fi

setsid "$BIN/primo-ctrl" --can "simbus:$sock" "${program[@]}" --profile "$profile" --cycle-us "$cycle_us" \
	--mode "$mode" --log "$out/ctrl.log" --trace "$out/trace.csv" "${ctrl_args[@]}" \
	> >(trap '' INT TERM; tee "$out/ctrl.out") 2>&1 &
ctrl=$!
rc=0
wait "$ctrl" || rc=$?
# a signal interrupts wait: the controller is still bringing the arm to rest
while kill -0 "$ctrl" 2>/dev/null; do rc=0; wait "$ctrl" || rc=$?; done
ctrl=
stop_all
trap - EXIT

bus_s=$(sed -n 's/.*bus time \([0-9.]*\) s.*/\1/p' "$out/bus-stats.txt" | head -1)
cycles=$(sed -n 's/^primo-ctrl: \([0-9]*\) cycles,.*/\1/p' "$out/ctrl.out" | tail -1)
if [ -n "$bus_s" ] && [ -n "$cycles" ] && [ "$cycles" -gt 0 ]; then
	awk -v b="$bus_s" -v n="$cycles" -v c="$cycle_us" -v p="$profile" 'BEGIN {
		s = n * c * 1e-6
		printf "cell: bus load %.1f %% (%s profile, %d us cycle: %.3f s of frames in %.3f s of cycles)\n", 100 * b / s, p, c, b, s }' \
		| tee -a "$out/ctrl.out"
fi
[ "$interrupted" = 1 ] && echo "cell: interrupted; the arm was brought to rest" >&2
exit "$rc"
