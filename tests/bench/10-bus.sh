#!/usr/bin/env bash
# Benchmark of the userspace CAN bus hub (fieldbus_sim/primo-bus):
#  - throughput: frames/s through the hub with 8 clients each sending 8-byte
#    frames (at most 16 of its own in flight), and the fan-out deliveries/s;
#  - round-trip latency between two clients (A sends, B echoes): median, p99.
# Virtual clock: bus timing does not throttle, this measures the hub itself.
# Realtime clock at 1 Mbit/s: the bus is the limit (~8200 frames/s for these
# 8-byte frames of ~121 bits with their stuff bits; 7400 at the 135-bit worst case).
set -u
BUILD=${BUILD:-build}
bus="$BUILD/bin/primo-bus"
bench="$BUILD/bin/primo-bus-bench"
for f in "$bus" "$bench"; do
	[ -x "$f" ] || { echo "10-bus: $f is missing (run make)" >&2; exit 1; }
done
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-bus-bench.XXXXXX")
hub_pid=
stop_hub() {
	if [ -n "$hub_pid" ]; then
		kill -TERM "$hub_pid" 2>/dev/null
		wait "$hub_pid" 2>/dev/null
		hub_pid=
	fi
}
trap 'stop_hub; rm -rf "$tmp"' EXIT

start_hub() { # clock [extra options]
	rm -f "$tmp/bus.sock"
	local clock=$1
	shift
	"$bus" --socket "$tmp/bus.sock" --clock "$clock" --quiet "$@" &
	hub_pid=$!
	for _ in $(seq 1 200); do
		[ -S "$tmp/bus.sock" ] && return 0
		sleep 0.01
	done
	echo "10-bus: primo-bus did not start" >&2
	return 1
}

field() { # line key
	printf '%s\n' "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}

rc=0
run() { # clock frames round-trips [label extra options]
	local label=${4:-$1}
	start_hub "$1" "${@:5}" || return 1
	local t l
	t=$("$bench" --socket "$tmp/bus.sock" throughput --clients 8 --frames "$2") || rc=1
	l=$("$bench" --socket "$tmp/bus.sock" latency --round-trips "$3") || rc=1
	stop_hub
	printf '%-9s %9s %12s %14s %8s %11s %8s\n' "$label" "$(field "$t" frames)" \
		"$(field "$t" frames_per_s)" "$(field "$t" deliveries_per_s)" "$3" \
		"$(field "$l" median_us)" "$(field "$l" p99_us)"
}

echo "primo-bus: 8 clients, 8-byte frames; latency = A -> hub -> B -> hub -> A"
printf '%-9s %9s %12s %14s %8s %11s %8s\n' clock frames frames/s deliveries/s trips median_us p99_us
run virtual 20000 20000
run virtual 20000 20000 virt+log --log "$tmp/bus.log"
run realtime 1000 2000
echo "(virtual: hub throughput, not throttled by bus timing; virt+log: with --log, line-buffered:"
echo " one write per frame, every line on disk at once; realtime: 1 Mbit/s bus time)"
# The log's cost as a stable figure: the hub's instructions per frame under
# callgrind, with and without --log (the line-buffered write is one syscall
# per frame on top, not counted here).
if command -v valgrind >/dev/null 2>&1; then
	ipf() { # extra hub options...
		rm -f "$tmp/bus.sock" "$tmp/cg.out"
		valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bus" --socket "$tmp/bus.sock" \
			--quiet "$@" 2>/dev/null &
		hub_pid=$!
		for _ in $(seq 1 300); do
			[ -S "$tmp/bus.sock" ] && break
			sleep 0.05
		done
		sleep 0.3
		"$bench" --socket "$tmp/bus.sock" throughput --clients 2 --frames 5000 >/dev/null || rc=1
		stop_hub
		awk '/^summary:/ {printf "%.0f", $2 / 10000}' "$tmp/cg.out"
	}
	a=$(ipf)
	b=$(ipf --log "$tmp/bus.log")
	echo "primo-bus instructions per frame (callgrind, 10 000 frames, 2 clients): $a without --log, $b with --log"
fi
exit $rc
