#!/usr/bin/env bash
# The whole cell over the userspace bus, virtual clock: primo-bus (--log),
# primo-plant (lockstep, --log) and a stand-in lockstep master
# (build/tests/soak_master: SYNC + RPDO1 per cycle) for 30 000 cycles at
# 1 kHz (30 simulated seconds) with a burst of 500 SYNCs, and a slow reader
# (primo-can dump into a reader that pauses). Nothing may be lost: every
# drive answers every SYNC, the reader gets every frame the hub carried,
# the logs hold every frame, no client is dropped, no frame missed.
# Then the crash test: the same cell, bus and plant SIGKILLed mid-run; both
# logs must hold every frame up to the kill, whole lines that can.LogReader
# reads. SOAK_CYCLES overrides the cycle count.
set -u
BUILD=${BUILD:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
hub="$BUILD/bin/primo-bus"
plant="$BUILD/bin/primo-plant"
cli="$BUILD/bin/primo-can"
master="$BUILD/tests/soak_master"
PY=.venv/bin/python
for f in "$hub" "$plant" "$cli" "$master" "$PY"; do
	if [ ! -x "$f" ]; then
		echo "37-soak: $f is missing (run make tests)" >&2
		exit 1
	fi
done
CYCLES=${SOAK_CYCLES:-30000}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-soak.XXXXXX")
pids=()
cleanup() {
	for p in "${pids[@]}"; do
		kill "$p" 2>/dev/null
	done
	wait 2>/dev/null
	rm -rf "$tmp"
}
trap cleanup EXIT
rc=0
bad() {
	echo "37-soak: $*" >&2
	rc=1
}
wait_sock() {
	for _ in $(seq 1 100); do
		[ -S "$1" ] && return 0
		sleep 0.05
	done
	return 1
}

# the slow reader: reads every line, pauses 0.2 s every 100 000 lines
cat >"$tmp/slow.py" <<'EOF'
import sys, time
n = 0
for line in sys.stdin:
    n += 1
    if n % 100000 == 0:
        time.sleep(0.2)
print(n)
EOF

echo "--- soak: $CYCLES cycles, a burst of 500 SYNCs, a slow reader"
S="$tmp/bus.sock"
"$hub" --socket "$S" --log "$tmp/bus.log" --epoch 0 --stats 2>"$tmp/bus.err" &
hub_pid=$!
pids+=("$hub_pid")
wait_sock "$S" || { cat "$tmp/bus.err" >&2; exit 1; }
"$cli" dump --can "simbus:$S" 2>"$tmp/dump.err" | "$PY" "$tmp/slow.py" >"$tmp/reader.count" &
reader_pid=$!
pids+=("$reader_pid")
"$plant" --can "simbus:$S" --log "$tmp/plant.log" --stats --quiet 2>"$tmp/plant.err" &
plant_pid=$!
pids+=("$plant_pid")
t0=$(date +%s)
if "$master" --can "simbus:$S" --cycles "$CYCLES" --burst-at $((CYCLES / 3)) --burst 500 >"$tmp/master.out" 2>"$tmp/master.err"; then
	echo "ok: $(cat "$tmp/master.out") in $(($(date +%s) - t0)) s"
else
	bad "the master failed: $(cat "$tmp/master.err")"
fi
kill -TERM "$plant_pid"
wait "$plant_pid"
prc=$?
[ "$prc" -eq 0 ] || bad "primo-plant exited $prc: $(cat "$tmp/plant.err")"
grep -q "send errors 0)" "$tmp/plant.err" || bad "primo-plant lost frames: $(cat "$tmp/plant.err")"
grep -q "EMCY 0," "$tmp/plant.err" || bad "primo-plant sent EMCY: $(cat "$tmp/plant.err")"
kill -TERM "$hub_pid"
wait "$hub_pid" || bad "primo-bus exited $?"
wait "$reader_pid"
frames=$(sed -n 's/^primo-bus stats: bus time [0-9.]* s, \([0-9]*\) frames.*/\1/p' "$tmp/bus.err")
errors=$(sed -n 's/.* \([0-9]*\) error frames$/\1/p' "$tmp/bus.err" | head -n 1)
read_n=$(cat "$tmp/reader.count")
bus_n=$(wc -l <"$tmp/bus.log")
plant_n=$(wc -l <"$tmp/plant.log")
want_syncs=$((CYCLES + 499))
syncs=$(grep -c ' 080#$' "$tmp/bus.log")
echo "hub: $frames frames, $errors error frames; reader $read_n lines; bus log $bus_n, plant log $plant_n lines; $syncs SYNCs"
[ "$syncs" -eq "$want_syncs" ] || bad "$syncs SYNCs on the bus, want $want_syncs"
[ "$errors" = 0 ] || bad "error frames on the bus"
[ "$read_n" = "$frames" ] || bad "the slow reader got $read_n of $frames frames"
[ "$bus_n" = "$frames" ] || bad "the bus log has $bus_n of $frames frames"
[ "$plant_n" = "$frames" ] || bad "the plant log has $plant_n of $frames frames (rx + tx)"
grep -q "clients dropped 0, lost 0, queue overflows 0" "$tmp/bus.err" || bad "a client was dropped: $(cat "$tmp/bus.err")"
grep -q "frames missed by slow readers 0" "$tmp/bus.err" || bad "frames missed: $(cat "$tmp/bus.err")"
grep -q "flow: stalls 0," "$tmp/bus.err" && echo "note: the reader never held the bus (it kept up)"
# same time base: the plant's rx lines carry the hub's timestamps (--epoch 0)
if cmp -s <(grep ' rx 080#$' "$tmp/plant.log" | cut -d' ' -f1 | head -n 1000) \
	<(grep ' 080#$' "$tmp/bus.log" | cut -d' ' -f1 | head -n 1000); then
	echo "ok: the plant's log and the hub's log share one time base (SYNC timestamps equal)"
else
	bad "the SYNC timestamps of the plant's log and the hub's log differ"
fi

echo "--- crash: bus and plant SIGKILLed mid-run"
S="$tmp/crash.sock"
"$hub" --socket "$S" --log "$tmp/cbus.log" 2>"$tmp/cbus.err" &
hub_pid=$!
pids+=("$hub_pid")
wait_sock "$S" || { cat "$tmp/cbus.err" >&2; exit 1; }
"$cli" dump --can "simbus:$S" >"$tmp/cdump.log" 2>/dev/null &
pids+=($!)
"$plant" --can "simbus:$S" --log "$tmp/cplant.log" --quiet 2>"$tmp/cplant.err" &
plant_pid=$!
pids+=("$plant_pid")
sleep 0.3
coproc M { "$master" --can "simbus:$S" --cycles 100000 --mark 2000 2>&1; }
# bash unsets M_PID (and M) when the coprocess ends: keep copies now
m_pid=$M_PID
exec {m_out}<&"${M[0]}"
read -r -t 60 line <&"$m_out"
[ "$line" = "cycle 2000" ] || bad "the master did not reach cycle 2000: $line"
sleep 0.1
kill -KILL "$plant_pid" "$hub_pid"
wait "$plant_pid" "$hub_pid" 2>/dev/null
wait "$m_pid" 2>/dev/null
exec {m_out}<&-
sleep 0.2
"$PY" - "$tmp/cbus.log" "$tmp/cplant.log" "$tmp/cdump.log" <<'EOF' || rc=1
import sys
import can
bus_log, plant_log, dump_log = sys.argv[1:4]
def frames(path):
    text = open(path).read()
    assert text.endswith("\n"), f"{path}: the last line is cut"
    msgs = list(can.LogReader(path))
    assert len(msgs) == text.count("\n"), f"{path}: LogReader read {len(msgs)} of {text.count(chr(10))} lines"
    return msgs
bus, plant, seen = frames(bus_log), frames(plant_log), frames(dump_log)
key = lambda m: (round(m.timestamp, 6), m.arbitration_id, bytes(m.data))
bus_k = {key(m) for m in bus}
missing = [m for m in seen if key(m) not in bus_k]
assert not missing, f"{len(missing)} frames a client received are not in the bus log: {missing[:3]}"
plant_tx = sum(1 for m in plant if 0x181 <= m.arbitration_id <= 0x186)
seen_tx = sum(1 for m in seen if 0x181 <= m.arbitration_id <= 0x186)
assert plant_tx >= seen_tx, f"the plant logged {plant_tx} TPDO1, a client received {seen_tx}"
assert len(seen) > 2000 * 20, len(seen)
print(f"ok: after SIGKILL: bus log {len(bus)} frames, plant log {len(plant)}, a client saw {len(seen)}: "
      "every frame received is logged, LogReader reads both logs whole")
EOF
# can-utils read the logs as one recording with a real date (log2asc printed a
# date header per frame of a plant log stamped 0.000000)
if command -v log2asc >/dev/null 2>&1; then
	for l in "cplant.log rx tx" "cbus.log simbus"; do
		set -- $l
		n=$(log2asc -I "$tmp/$1" "${@:2}" 2>/dev/null | grep -c '^date')
		d=$(log2asc -I "$tmp/$1" "${@:2}" 2>/dev/null | sed -n '1s/^date .* \([0-9]\{4\}\)$/\1/p')
		if [ "$n" = 1 ] && [ "$d" = "$(date +%Y)" ]; then
			echo "ok: log2asc reads $1 with one date header ($d)"
		else
			bad "log2asc on $1: $n date headers, year '$d'"
		fi
	done
fi
# counts for tests/run-tests.sh (cmocka's summary lines): the soak, the crash test
if [ "$rc" -eq 0 ]; then
	echo "[  PASSED  ] 2 test(s)."
else
	echo "[  FAILED  ] 1 test(s), listed below:"
fi
exit $rc
