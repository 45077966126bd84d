#!/usr/bin/env bash
# The CAN HAL (hal/): the contract suite against every backend available on
# this host (loopback:0, and simbus with a primo-bus hub started here), and
# the primo-can CLI over the hub. SocketCAN runs in the VM (suite 40-vm).
# Fails, never skips, when a binary is missing.
set -u
BUILD=${BUILD:-build}
contract="$BUILD/tests/contract/test_can_contract"
hub="$BUILD/bin/primo-bus"
cli="$BUILD/bin/primo-can"
for f in "$contract" "$hub" "$cli"; do
	if [ ! -x "$f" ]; then
		echo "20-hal: $f is missing (run make tests)" >&2
		exit 1
	fi
done
rc=0
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-hal-test.XXXXXX")
hub_pid= hub2_pid=
cleanup() {
	for p in $hub_pid $hub2_pid; do
		kill "$p" 2>/dev/null
		wait "$p" 2>/dev/null
	done
	rm -rf "$tmp"
}
trap cleanup EXIT

echo "--- contract: loopback:0"
"$contract" loopback:0 || rc=1

SOCK="$tmp/bus.sock"
"$hub" --socket "$SOCK" --quiet 2>"$tmp/hub.err" &
hub_pid=$!
for _ in $(seq 1 100); do
	[ -S "$SOCK" ] && break
	kill -0 "$hub_pid" 2>/dev/null || break
	sleep 0.1
done
if [ ! -S "$SOCK" ]; then
	echo "20-hal: primo-bus did not create $SOCK:" >&2
	cat "$tmp/hub.err" >&2
	exit 1
fi

echo "--- contract: simbus:$SOCK"
"$contract" "simbus:$SOCK" || rc=1
echo "--- contract: simbus:$SOCK without BATCH messages (PRIMO_SIMBUS_BATCH=0, a client before them)"
PRIMO_SIMBUS_BATCH=0 "$contract" "simbus:$SOCK" || rc=1

# primo-can over the hub: dump in the background, send, compare.
cli_fail() {
	echo "20-hal: primo-can: $*" >&2
	rc=1
}
echo "--- primo-can send/dump over simbus"
"$cli" dump --can "simbus:$SOCK" --count 4 --timeout-ms 20000 >"$tmp/dump.out" 2>"$tmp/dump.err" &
dump_pid=$!
frames=(7EE#5A 123#1122 1F334455##1AABBCCDDEEFF0011 456#R3)
got=0
for _ in $(seq 1 100); do # until the dumper is connected and sees the marker
	"$cli" send --can "simbus:$SOCK" 7EE#5A || { cli_fail "send failed"; break; }
	if grep -q ' 7EE#5A$' "$tmp/dump.out"; then got=1; break; fi
	sleep 0.1
done
if [ "$got" = 1 ]; then
	"$cli" send --can "simbus:$SOCK" --gap-us 1000 "${frames[@]:1}" || cli_fail "send of frames failed"
fi
wait "$dump_pid" || cli_fail "dump exited $? ($(cat "$tmp/dump.err"))"
sed -E 's/^\([0-9]+\.[0-9]{6}\) simbus //' "$tmp/dump.out" | grep -v '^7EE#5A$' | sort >"$tmp/got"
printf '%s\n' "${frames[@]:1}" | sort >"$tmp/want"
n_marker=$(grep -c ' 7EE#5A$' "$tmp/dump.out")
if ! grep -qvE '^\([0-9]+\.[0-9]{6}\) simbus [0-9A-F#R]+$' "$tmp/dump.out" &&
	[ "$(wc -l <"$tmp/got")" -eq $((4 - n_marker)) ] &&
	[ -z "$(comm -23 "$tmp/got" "$tmp/want")" ]; then
	echo "ok: dump printed candump -L lines of the frames sent"
else
	cli_fail "dump output differs: $(cat "$tmp/dump.out")"
fi

echo "--- primo-can status and bad arguments"
st=$("$cli" status --can "simbus:$SOCK")
case $st in
*"state=error-active"*) echo "ok: status: $st" ;;
*) cli_fail "status: $st" ;;
esac
# a client the hub puts bus-off: STATE reaches get_status
SOCK2="$tmp/busoff.sock"
"$hub" --socket "$SOCK2" --quiet --bus-off primo-can 2>"$tmp/hub2.err" &
hub2_pid=$!
for _ in $(seq 1 100); do
	[ -S "$SOCK2" ] && break
	sleep 0.1
done
st=$("$cli" status --can "simbus:$SOCK2" --wait-ms 500)
case $st in
*"state=bus-off"*) echo "ok: status on a bus-off client: $st" ;;
*) cli_fail "status on a bus-off client: $st" ;;
esac
kill "$hub2_pid" 2>/dev/null
wait "$hub2_pid" 2>/dev/null
hub2_pid=

expect_rc() { # expect_rc WANT STDERR-PATTERN ARGS...
	local want=$1 pat=$2
	shift 2
	"$cli" "$@" >/dev/null 2>"$tmp/err"
	local got=$?
	if [ "$got" -eq "$want" ] && grep -q -- "$pat" "$tmp/err"; then
		echo "ok: primo-can $* -> exit $got"
	else
		cli_fail "$* -> exit $got (want $want, \"$pat\"): $(cat "$tmp/err")"
	fi
}
expect_rc 2 'missing command'
expect_rc 2 'unknown command' frobnicate
expect_rc 2 'missing --can' dump
expect_rc 2 'unknown CAN backend "foo"' dump --can foo:bar
expect_rc 2 'out of range 0..3' status --can loopback:9
expect_rc 2 'interface name too long' status --can socketcan:averyveryverylongname
expect_rc 2 'invalid frame "12#00"' send --can "simbus:$SOCK" 12#00
expect_rc 2 'no FRAME given' send --can "simbus:$SOCK"
expect_rc 2 'not a positive number' dump --can "simbus:$SOCK" --count 0
expect_rc 2 'is not ID:MASK' dump --can "simbus:$SOCK" --filter 123
expect_rc 2 'needs a value' dump --can "simbus:$SOCK" --timeout-ms
expect_rc 2 'unknown option' dump --can "simbus:$SOCK" --bogus 1
expect_rc 1 'no bus hub' status --can "simbus:$tmp/none.sock"
expect_rc 1 'socketcan:primo-nx0: ' status --can socketcan:primo-nx0
expect_rc 1 'timeout: 0 of 1 frames' dump --can "simbus:$SOCK" --count 1 --timeout-ms 50 --filter 7FF:7FF
expect_rc 2 '9 data bytes in a classic frame' send --can "simbus:$SOCK" 123#1122334455667788AA
expect_rc 2 'an odd number of hex digits' send --can "simbus:$SOCK" 123#112
expect_rc 2 'at most 7FF' send --can "simbus:$SOCK" 923#11

# A realtime hub: every frame primo-can send accepted reaches the bus
# before it exits (it waits for FLUSHED; the hub drains a client's queue
# on BYE), 20 runs of two frames each.
echo "--- primo-can send on a --clock realtime hub"
SOCK3="$tmp/rt.sock"
"$hub" --socket "$SOCK3" --quiet --clock realtime 2>"$tmp/hub3.err" &
hub2_pid=$!
for _ in $(seq 1 100); do
	[ -S "$SOCK3" ] && break
	sleep 0.1
done
"$cli" dump --can "simbus:$SOCK3" --count 40 --timeout-ms 20000 >"$tmp/rt.out" 2>"$tmp/rt.err" &
dump_pid=$!
sleep 0.5 # the dumper joins (a frame sent before it joins is not for it)
for _ in $(seq 1 20); do
	"$cli" send --can "simbus:$SOCK3" 000#0100 080# || cli_fail "send on the realtime hub failed"
done
if wait "$dump_pid" && [ "$(wc -l <"$tmp/rt.out")" -eq 40 ]; then
	echo "ok: 40 of 40 frames of 20 primo-can send runs reached a realtime bus"
else
	cli_fail "realtime hub: $(wc -l <"$tmp/rt.out") of 40 frames: $(cat "$tmp/rt.err")"
fi
# the dump's timestamps are real dates (the hub's epoch + bus time)
now=$(date +%s)
first=$(sed -E -n '1s/^\(([0-9]+)\..*/\1/p' "$tmp/rt.out")
if [ -n "$first" ] && [ "$first" -le "$now" ] && [ "$first" -gt $((now - 120)) ]; then
	echo "ok: dump timestamps are wall-clock dates ($first)"
else
	cli_fail "dump timestamp $first is not near now ($now)"
fi
kill "$hub2_pid" 2>/dev/null
wait "$hub2_pid" 2>/dev/null
hub2_pid=

exit $rc
