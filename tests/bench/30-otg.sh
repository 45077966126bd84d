#!/usr/bin/env bash
# Benchmark of the OTG (firmware/otg) side by side with Ruckig 0.19.4.
#
# Ruckig is built from its PyPI source distribution (pip download
# --no-binary :all: ruckig==0.19.4, CMake Release, static) into
# $BUILD/ruckig as a benchmark reference only: it never enters the firmware
# or anything shipped. The harness tests/otg/bench_vs_ruckig.cpp links both
# (primo at the build's default -O2) and times them on the same generated
# inputs of every class (rest to rest, moving -> at rest, moving -> moving,
# starts beyond the limits, phase synchronization, the velocity interface,
# the states of a closed loop, an MP's plan with DOFs held at their
# targets), for 1, 3, 6 and 7 DOFs: per input the median of alternating
# calls, then mean, p99 and max over the inputs, in µs, and the ratios primo / Ruckig. Then instructions per call for both
# (valgrind callgrind over the calculation loop alone): on a shared, noisy
# machine the instruction counts are the figure to trust, the times only
# in the same run. Also: the durations compared (primo_longer must be 0;
# primo_shorter counts inputs where Ruckig brakes by its fixed rule, e.g.
# states at a limit within an ulp).
#
# OTG_BENCH_INPUTS (default 1000), OTG_BENCH_REPEAT (21), OTG_BENCH_CALLS
# (callgrind calls per row, 200), OTG_BENCH_CLASSES, OTG_BENCH_DOFS override.
# OTG_BENCH_WORST=W (default 0: none): per row also primo's W slowest inputs,
# each with its instructions per call for primo and Ruckig (callgrind on that
# input alone: the harness's --pick) and its otg-solve line.
set -u
BUILD=${BUILD:-build}
inputs=${OTG_BENCH_INPUTS:-1000}
repeat=${OTG_BENCH_REPEAT:-21}
calls=${OTG_BENCH_CALLS:-200}
classes=${OTG_BENCH_CLASSES:-"rest to_rest moving beyond phase velocity cycle mp"}
dofs_list=${OTG_BENCH_DOFS:-"1 3 6 7"}
rdir="$BUILD/ruckig"
ver=0.19.4
src="$rdir/ruckig-$ver"
lib="$rdir/build-rel/libruckig.a"
exe="$rdir/otg_vs_ruckig"
pip=.venv/bin/pip
[ -x "$pip" ] || pip="python3 -m pip"
mkdir -p "$rdir/obj"

if [ ! -f "$lib" ]; then
	echo "30-otg: building Ruckig $ver from its PyPI sdist into $rdir (reference only)"
	if [ ! -d "$src" ]; then
		$pip download --quiet --no-binary :all: --no-deps "ruckig==$ver" -d "$rdir" >"$rdir/download.log" 2>&1 &&
			tar -xzf "$rdir/ruckig-$ver.tar.gz" -C "$rdir" ||
			{ echo "30-otg: cannot download ruckig==$ver (see $rdir/download.log): no comparison"; }
	fi
	if [ -d "$src" ]; then
		cmake -S "$src" -B "$rdir/build-rel" -DCMAKE_BUILD_TYPE=Release -DBUILD_EXAMPLES=OFF -DBUILD_TESTS=OFF \
			-DBUILD_CLOUD_CLIENT=OFF -DBUILD_SHARED_LIBS=OFF >"$rdir/cmake.log" 2>&1 &&
			cmake --build "$rdir/build-rel" -j2 >"$rdir/build.log" 2>&1 ||
			echo "30-otg: the Ruckig build failed (see $rdir/cmake.log, $rdir/build.log)"
	fi
fi
[ -f "$lib" ] || { echo "30-otg: no Ruckig library: no comparison"; exit 1; }

# the harness: primo's sources with the build's flags, Ruckig's headers
rc=0
objs=()
for f in firmware/otg/*.c; do
	o="$rdir/obj/$(basename "$f" .c).o"
	objs+=("$o")
	if [ ! -f "$o" ] || [ "$f" -nt "$o" ] || [ -n "$(find firmware/otg firmware/include/otg -name "*.h" -newer "$o")" ]; then
		gcc -std=c99 -O2 -g -Ifirmware/include -c "$f" -o "$o" || rc=1
	fi
done
if [ $rc -eq 0 ] && { [ ! -x "$exe" ] || [ tests/otg/bench_vs_ruckig.cpp -nt "$exe" ] || [ -n "$(find "$rdir/obj" -newer "$exe" -name '*.o')" ]; }; then
	g++ -std=c++20 -O2 -g -Ifirmware/include -I"$src/include" tests/otg/bench_vs_ruckig.cpp "${objs[@]}" "$lib" \
		-o "$exe" || rc=1
fi
[ $rc -eq 0 ] && [ -x "$exe" ] || { echo "30-otg: cannot build $exe"; exit 1; }

field() { # line key
	printf '%s\n' "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "n/a" }'; }

instr() { # class dofs impl
	command -v valgrind >/dev/null || { echo "n/a"; return; }
	local out="$rdir/cg.out"
	valgrind --tool=callgrind --toggle-collect="loop_$3" --callgrind-out-file="$out" \
		"$exe" --class "$1" --dofs "$2" --count "$calls" --impl "$3" >/dev/null 2>&1 || { echo "error"; return; }
	local ir
	ir=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] && echo $((ir / calls)) || echo "error"
}

echo "primo otg_calculate (-O2) vs Ruckig $ver calculate (CMake Release -O3), same inputs, alternating,"
echo "pinned to one CPU: $inputs inputs per row, median of $repeat calls each; µs mean / p99 / max;"
echo "instructions per call: callgrind over $calls calls (the stable figure on a shared machine)"
printf '%-9s %4s | %-22s | %-22s | %-17s | %-16s | %s\n' class dofs "primo mean/p99/max" "ruckig mean/p99/max" \
	"ratio mean/p99/max" "instr primo/ruckig" "T: primo shorter/longer, fails"
nworst=${OTG_BENCH_WORST:-0}
pick_instr() { # class dofs impl input
	command -v valgrind >/dev/null || { echo "n/a"; return; }
	local out="$rdir/cg.out" ir
	valgrind --tool=callgrind --toggle-collect="loop_$3" --callgrind-out-file="$out" \
		"$exe" --class "$1" --dofs "$2" --count 5 --impl "$3" --pick "$4" >/dev/null 2>&1 || { echo "error"; return; }
	ir=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$out" | head -1)
	[ -n "$ir" ] && echo $((ir / 5)) || echo "error"
}
worst7=""
for c in $classes; do
	for d in $dofs_list; do
		all=$("$exe" --class "$c" --dofs "$d" --inputs "$inputs" --repeat "$repeat" --worst "$nworst") || { rc=1; continue; }
		line=$(printf '%s\n' "$all" | head -1)
		pm=$(field "$line" primo_mean) pp=$(field "$line" primo_p99) px=$(field "$line" primo_max)
		rm_=$(field "$line" ruckig_mean) rp=$(field "$line" ruckig_p99) rx=$(field "$line" ruckig_max)
		ip=$(instr "$c" "$d" primo) ir=$(instr "$c" "$d" ruckig)
		printf '%-9s %4s | %6s %7s %7s | %6s %7s %7s | %5s %5s %5s | %7s %8s | %s/%s, %s/%s\n' "$c" "$d" \
			"$pm" "$pp" "$px" "$rm_" "$rp" "$rx" "$(ratio "$pm" "$rm_")" "$(ratio "$pp" "$rp")" \
			"$(ratio "$px" "$rx")" "$ip" "$ir" "$(field "$line" primo_shorter)" "$(field "$line" primo_longer)" \
			"$(field "$line" primo_fail)" "$(field "$line" ruckig_fail)"
		[ "$d" = 7 ] && worst7="$worst7$c: $(field "$line" worst)
"
		[ "$(field "$line" primo_longer)" = 0 ] || rc=1
		printf '%s\n' "$all" | sed -n 's/^worst_input //p' | while read -r wl; do
			q=$(field "$wl" input)
			printf '    slow input=%s us primo/ruckig %s/%s instr primo/ruckig %s/%s %s\n' "$q" \
				"$(field "$wl" primo_us)" "$(field "$wl" ruckig_us)" "$(pick_instr "$c" "$d" primo "$q")" \
				"$(pick_instr "$c" "$d" ruckig "$q")" "$(printf '%s\n' "$wl" | sed -n 's/.* line=//p')"
		done
	done
done
echo "goal (issue 11): mean ratio <= 0.8, p99 and max ratios <= 1 on every row"
echo "primo's slowest 7-DOF input per class (replay: otg-solve --repeat 21 < line):"
printf '%s' "$worst7"
exit $rc
