#!/usr/bin/env bash
# Inside the VM (tests/vm/vm-suite.sh): primo-ctrl drives primo-plant over
# real SocketCAN (vcan0, CAN FD): a joint move, a Cartesian move re-targeted
# mid-motion; the program must finish with every TPDO of every cycle, the
# commanded joint set-points within their limits, and the log replay equal.
set -uo pipefail
cd "${ROOT:?}"
BUILD=${BUILD:-build}
BIN=$BUILD/bin
out=$BUILD/vm-ctrl
rm -rf "$out"
mkdir -p "$out"
printf 'joint 0 30 60 0 90 0\ncart 455 -100 350 180 0 180\ncart 455 80 330 180 0 170 after=0.3\n' >"$out/prog.moves"
"$BIN/primo-plant" --can socketcan:vcan0 --profile fd --physics-hz 1000 --quiet --stats >"$out/plant.out" 2>&1 &
plant=$!
sleep 1
rc=0
timeout 300 "$BIN/primo-ctrl" --can socketcan:vcan0 --profile fd --moves "$out/prog.moves" \
	--log "$out/ctrl.log" --trace "$out/trace.csv" >"$out/ctrl.out" 2>&1 || rc=$?
kill -INT "$plant" 2>/dev/null
wait "$plant" 2>/dev/null
cat "$out/ctrl.out"
if [ "$rc" -ne 0 ]; then
	echo "vm: primo-ctrl over vcan0 FAILED (exit $rc)"
	cat "$out/plant.out"
	exit 1
fi
grep -q "TPDOs missing 0" "$out/ctrl.out" || { echo "vm: TPDOs were missing over vcan0"; exit 1; }
py=${PRIMO_VM_PYTHON:-.venv/bin/python}
"$py" - "$out/trace.csv" <<'PYEOF' || exit 1
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
V = [1.0, 1.0, 1.2, 1.5, 1.5, 2.0]; A = [3, 3, 3, 4, 4, 4]
dt = 1e-3
for j in range(6):
    p = [float(r[f"q{j + 1}"]) for r in rows]
    v = [(p[k + 1] - p[k]) / dt for k in range(len(p) - 1)]
    a = [(v[k + 1] - v[k]) / dt for k in range(len(v) - 1)]
    assert max(map(abs, v)) <= V[j] * 1.01 and max(map(abs, a)) <= A[j] * 1.01, f"joint {j + 1} beyond its limits"
print(f"vm: primo-ctrl over vcan0: {len(rows)} cycles, joint set-points within v/a limits")
PYEOF
"$BIN/primo-ctrl" --replay "$out/ctrl.log" --moves "$out/prog.moves" --profile fd || { echo "vm: replay FAILED"; exit 1; }
echo "vm: primo-ctrl over vcan0 passed"
