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
# summary.csv, NAME-task.png, NAME-joint.png, NAME-force.png, NAME-path.png,
# NAME-switches.png (each switch up close), NAME-events.csv (the switch
# instants) and NAME-bus.png (primo plot of the run's ctrl.log with those
# instants, as a user draws a log). MP_CELL_TIMEOUT_S (default 120)
# bounds each MP cell's wall-clock time.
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
"" | continuous) naive=0 ;;
naive) naive=1 ;;
*) echo "demo: SWITCHING: expected naive or continuous (the default), got '$SWITCHING'" >&2; exit 2 ;;
esac
MOVES=${MOVES:-tools/moves/demo.moves}
out=$BUILD/demo
mkdir -p "$out"
# Ctrl-C: the cells running in the background get a SIGTERM (a background job
# of a script ignores SIGINT; cell.sh takes TERM as Ctrl-C: each brings its
# arm to rest and stops), then the demo ends
on_int() {
	local p
	for p in ${jobs_wd[@]+"${jobs_wd[@]}"}; do kill -TERM "$p" 2>/dev/null; done
	for p in ${jobs_pid[@]+"${jobs_pid[@]}"}; do kill -TERM "$p" 2>/dev/null; done
	for p in ${jobs_pid[@]+"${jobs_pid[@]}"} ${jobs_wd[@]+"${jobs_wd[@]}"}; do wait "$p" 2>/dev/null; done
	echo; echo "demo: interrupted"; exit 130
}
jobs_pid=() jobs_wd=()
trap on_int INT TERM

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

# Two cells at a time (lockstep runs are deterministic: running them side by
# side changes no figure, only the wall-clock time): the MP nets pairwise,
# and with SWITCHING=naive each net with primo's and with the naive switcher.
# A cell still running after MP_CELL_TIMEOUT_S seconds (wall clock; a
# controller that never ends) is stopped like a double Ctrl-C and its run is
# not analysed.
MP_CELL_TIMEOUT_S=${MP_CELL_TIMEOUT_S:-120}
jobs_pid=() jobs_wd=() jobs_dir=() jobs_what=() jobs_kind=()
start_cell() { # kind(normal|naive) what dir cell.sh-args...
	local kind=$1 what=$2 dir=$3
	shift 3
	mkdir -p "$dir"
	rm -f "$dir.timedout"
	tools/cell.sh "$@" --out "$dir" >"$dir.cell.txt" 2>&1 &
	local pid=$!
	# the watchdog: cell.sh takes a TERM as Ctrl-C, a second one as the second
	(
		sp=
		trap '[ -n "$sp" ] && kill "$sp" 2>/dev/null; exit 0' TERM
		sleep "$MP_CELL_TIMEOUT_S" & sp=$!
		wait "$sp"
		touch "$dir.timedout"
		kill -TERM "$pid" 2>/dev/null
		sleep 5 & sp=$!
		wait "$sp"
		kill -TERM "$pid" 2>/dev/null
	) &
	jobs_pid+=("$pid") jobs_wd+=($!) jobs_dir+=("$dir") jobs_what+=("$what") jobs_kind+=("$kind")
}
wait_cells() {
	local i
	for i in "${!jobs_pid[@]}"; do
		local st=0 dir=${jobs_dir[$i]}
		wait "${jobs_pid[$i]}" || st=$?
		kill -TERM "${jobs_wd[$i]}" 2>/dev/null
		wait "${jobs_wd[$i]}" 2>/dev/null
		echo "=== ${jobs_what[$i]}"
		cat "$dir.cell.txt"
		rm -f "$dir.cell.txt"
		if [ -e "$dir.timedout" ]; then
			rm -f "$dir.timedout"
			echo "demo: ${jobs_what[$i]}: still running after ${MP_CELL_TIMEOUT_S} s (MP_CELL_TIMEOUT_S): stopped, not analysed"
			if [ "${jobs_kind[$i]}" = normal ]; then rc=1; fi
			continue
		fi
		if [ "${jobs_kind[$i]}" = normal ]; then
			[ "$st" -ne 0 ] && rc=1
			mp_runs+=("$dir")
		else
			[ "$st" -ne 0 ] && echo "demo: that naive run failed (not counted)"
			naive_runs+=("$dir")
		fi
	done
	jobs_pid=() jobs_wd=() jobs_dir=() jobs_what=() jobs_kind=()
}
# --expect for the runs in the folders given
expect_for() {
	local d name
	for d in "$@"; do
		name=${d##*/}
		[ -n "${MP_EXPECT[$name]:-}" ] && printf '%s\n' --expect "$name=${MP_EXPECT[$name]}"
	done
	return 0
}
mp_runs=() naive_runs=()
for net in "${MP_NETS[@]}"; do
	if [ ! -r "$net" ]; then
		echo "demo: $net not found: that MP net is left out"
		continue
	fi
	name=$(basename "$net" .mp)
	start_cell normal "MP net $net: tools/cell.sh --mp $net ${MP_CELL[*]}" "$out/$name" --mp "$net" "${MP_CELL[@]}"
	if [ "$naive" = 1 ]; then
		start_cell naive "MP net $net, naive switching (--ctrl-arg=--switching --ctrl-arg=naive)" \
			"$out/naive/$name" --mp "$net" "${MP_CELL[@]}" --ctrl-arg=--switching --ctrl-arg=naive
	fi
	[ ${#jobs_pid[@]} -ge 2 ] && wait_cells
done
wait_cells
mapfile -t expect < <(expect_for ${mp_runs[@]+"${mp_runs[@]}"})
mapfile -t expect_naive < <(expect_for ${naive_runs[@]+"${naive_runs[@]}"})
# the naive runs' analysis beside the normal one's, printed after it
naive_pid=
if [ ${#naive_runs[@]} -gt 0 ]; then
	"$PY" -m primo_tools.mpdemo --naive --out "$out/naive" "${expect_naive[@]}" "${naive_runs[@]}" \
		>"$out/naive/mpdemo.txt" 2>&1 &
	naive_pid=$!
fi
if [ ${#mp_runs[@]} -gt 0 ]; then
	"$PY" -m primo_tools.mpdemo --out "$out" "${expect[@]}" "${mp_runs[@]}" || rc=1
	# the bus as an engineer's tool draws it: primo plot of each run's ctrl.log
	# (set-points and actuals per axis, NMT/402 states, EMCY) with the switch
	# instants mpdemo wrote (NAME-events.csv), side by side; derivatives over 5
	# frames: one count of quantization would show as up to 240 rad/s^3 of jerk
	plot_pids=()
	for run in "${mp_runs[@]}"; do
		name=$(basename "$run")
		.venv/bin/primo plot "$run/ctrl.log" -o "$out/$name-bus.png" --span 5 --events "$out/$name-events.csv" \
			>"$out/$name-bus.txt" 2>&1 &
		plot_pids+=("$!")
	done
	for k in "${!plot_pids[@]}"; do
		name=$(basename "${mp_runs[$k]}")
		wait "${plot_pids[$k]}" || { echo "demo: primo plot of $name failed:"; rc=1; }
		cat "$out/$name-bus.txt"
	done
fi
if [ -n "$naive_pid" ]; then
	st=0
	wait "$naive_pid" || st=$?
	echo
	echo "=== the naive runs"
	cat "$out/naive/mpdemo.txt"
	[ "$st" = 0 ] || echo "demo: the naive runs' analysis failed (not counted)"
fi
echo
if [ "$naive" = 0 ]; then
	echo "demo: files in $out/ (fd/ and classic/: ctrl.log = the controller's candump -L log, replay with"
	echo "      build/bin/primo-ctrl --replay $out/fd/ctrl.log --moves $MOVES --profile fd)"
fi
if [ ${#mp_runs[@]} -gt 0 ]; then
	echo "demo: MP nets in $out/: ${mp_runs[*]##*/} (runs), summary.md, summary.csv, *-task.png, *-joint.png,"
	echo "      *-force.png, *-path.png, *-switches.png, *-bus.png (primo plot of the run's ctrl.log with"
	echo "      *-events.csv)${naive_runs:+; naive switching in $out/naive/ (*-switches.png: both at the switches)}"
fi
exit $rc
