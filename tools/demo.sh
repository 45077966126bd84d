#!/usr/bin/env bash
# make demo — the controller firmware drives the cell: for each bus profile
# (fd at 1 kHz, classic at the 4 ms the 1 Mbit/s bus can carry) tools/cell.sh
# starts the userspace bus, the plant (six CiA 402 drives moving the RX60-like
# arm in ODE, F/T and distance sensors; lockstep) and primo-ctrl running
# tools/moves/demo.moves: joint and Cartesian moves, each kind also
# re-targeted mid-motion, and a switch from task space to joint space
# mid-motion. Then primo_tools.demo checks and plots the runs. Outputs in
# $BUILD/demo/: fd/ and classic/ (ctrl.log, bus.log, plant.log, trace.csv,
# ...), demo-fd.png, demo-classic.png, path-fd.png, path-classic.png.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-build}
case $BUILD in /*) ;; *) BUILD=$ROOT/$BUILD ;; esac
export BUILD
cd "$ROOT"
PY=.venv/bin/python
MOVES=${MOVES:-tools/moves/demo.moves}
out=$BUILD/demo
mkdir -p "$out"
trap 'echo; echo "demo: interrupted"; exit 130' INT TERM

rc=0
for run in fd:1000 classic:4000; do
	profile=${run%%:*} cycle=${run##*:}
	echo "=== $profile profile, ${cycle} us cycle: tools/cell.sh --moves $MOVES"
	tools/cell.sh --moves "$MOVES" --profile "$profile" --cycle-us "$cycle" --out "$out/$profile" || rc=1
done
"$PY" -m primo_tools.demo --moves "$MOVES" --out "$out" "$out/fd" "$out/classic" || rc=1
echo
echo "demo: files in $out/ (fd/ and classic/: ctrl.log = the controller's candump -L log, replay with"
echo "      build/bin/primo-ctrl --replay $out/fd/ctrl.log --moves $MOVES --profile fd)"
exit $rc
