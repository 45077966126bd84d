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
#
# Then the MP nets (fd, 1 kHz): tools/mp/three_switches.mp (the paper's three
# switches: a DOF handed to force control and back inside one MP, a switch to
# an MP with another task frame, task space to joint space) and
# tools/mp/conveyor.mp (an MP whose task frame rides on the conveyor touches
# the workpiece and follows it), checked and plotted by primo_tools.mpdemo
# into $BUILD/demo/: three_switches/, conveyor/ (the runs), summary.md,
# summary.csv, NAME-task.png, NAME-joint.png, NAME-force.png, NAME-path.png.
#
# SWITCHING=naive (make demo SWITCHING=naive): the MP nets run twice, with
# primo's switching and with the naive switcher (primo-ctrl --switching naive:
# each new controller restarts from the measured state with zero
# acceleration) into $BUILD/demo/naive/; the naive runs' violations are
# listed as expected, and NAME-switches.png draws both at the switches. The
# moves demo is left out then.
# Exit status: non-zero when a check of a (non-naive) run fails.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-build}
case $BUILD in /*) ;; *) BUILD=$ROOT/$BUILD ;; esac
export BUILD
cd "$ROOT"
PY=.venv/bin/python
case ${SWITCHING:-} in
"" | primo) naive=0 ;;
naive) naive=1 ;;
*) echo "demo: SWITCHING: expected naive (or nothing), got '$SWITCHING'" >&2; exit 2 ;;
esac
MOVES=${MOVES:-tools/moves/demo.moves}
out=$BUILD/demo
mkdir -p "$out"
trap 'echo; echo "demo: interrupted"; exit 130' INT TERM

# the MP nets and what each run must show (primo_tools.mpdemo --expect)
MP_NETS=(tools/mp/three_switches.mp tools/mp/conveyor.mp)
declare -A MP_EXPECT=([three_switches]=ctrl,new_frame,to_joint,force [conveyor]=track,force)
MP_CELL=(--profile fd --cycle-us 1000)

rc=0
if [ "$naive" = 0 ]; then
	for run in fd:1000 classic:4000; do
		profile=${run%%:*} cycle=${run##*:}
		echo "=== $profile profile, ${cycle} us cycle: tools/cell.sh --moves $MOVES"
		tools/cell.sh --moves "$MOVES" --profile "$profile" --cycle-us "$cycle" --out "$out/$profile" || rc=1
	done
	"$PY" -m primo_tools.demo --moves "$MOVES" --out "$out" "$out/fd" "$out/classic" || rc=1
fi

mp_runs=() naive_runs=() expect=()
for net in "${MP_NETS[@]}"; do
	if [ ! -r "$net" ]; then
		echo "demo: $net not found: that MP net is left out"
		continue
	fi
	name=$(basename "$net" .mp)
	echo "=== MP net $net: tools/cell.sh --mp $net ${MP_CELL[*]}"
	tools/cell.sh --mp "$net" "${MP_CELL[@]}" --out "$out/$name" || rc=1
	mp_runs+=("$out/$name")
	[ -n "${MP_EXPECT[$name]:-}" ] && expect+=(--expect "$name=${MP_EXPECT[$name]}")
	if [ "$naive" = 1 ]; then
		echo "=== MP net $net, naive switching"
		tools/cell.sh --mp "$net" "${MP_CELL[@]}" --ctrl-arg=--switching --ctrl-arg=naive \
			--out "$out/naive/$name" || echo "demo: the naive run of $net failed (not counted)"
		naive_runs+=("$out/naive/$name")
	fi
done
if [ ${#mp_runs[@]} -gt 0 ]; then
	"$PY" -m primo_tools.mpdemo --out "$out" "${expect[@]}" "${mp_runs[@]}" || rc=1
fi
if [ ${#naive_runs[@]} -gt 0 ]; then
	"$PY" -m primo_tools.mpdemo --naive --out "$out/naive" "${expect[@]}" "${naive_runs[@]}" \
		|| echo "demo: the naive runs' analysis failed (not counted)"
fi
echo
if [ "$naive" = 0 ]; then
	echo "demo: files in $out/ (fd/ and classic/: ctrl.log = the controller's candump -L log, replay with"
	echo "      build/bin/primo-ctrl --replay $out/fd/ctrl.log --moves $MOVES --profile fd)"
fi
if [ ${#mp_runs[@]} -gt 0 ]; then
	echo "demo: MP nets in $out/: ${mp_runs[*]##*/} (runs), summary.md, summary.csv, *-task.png, *-joint.png,"
	echo "      *-force.png, *-path.png, *-switches.png${naive_runs:+; naive switching in $out/naive/ (*-switches.png: both at the switches)}"
fi
exit $rc
