#!/usr/bin/env bash
# Benchmark of the Cortex-M7 build (mk/target.mk), counted under emulation:
# qemu -M mps2-an500 -icount shift=0 runs one instruction per ns of virtual
# time, so the board's cycle timer (SysTick, 25 MHz) counts instructions,
# 40 per tick (calibrated on a loop of known length each run). Printed:
#  - instructions of one otg_calculate() by DOF count (mean, max) on the
#    property test's random inputs (OTG_TARGET_BENCH_CASES, default 5000);
#  - the firmware image's worst control cycle (today the 6-axis OTG cycle,
#    tests/target/fw_main_m7.c) in instructions, its time at 480 MHz
#    assuming one instruction per clock, and the share of a 1 kHz cycle
#    left spare;
#  - .text/.data/.bss, flash and RAM (.data + .bss + the worst-case stack)
#    against the budgets (256 KiB, 64 KiB), the stack bound and its chain,
#    the measured high-water mark, the no-heap check; the same for the
#    controller image (ctrl_m7.elf: firmware/app over the SLCAN link), and
#    its worst and mean cycle in instructions while it drives primo-plant
#    through tests/target/m7.moves (tools/cell.sh; about 2.5 minutes);
#  - the MP controller (ctrl_m7_NET.elf, the net in flash) running
#    tools/mp/$M7_BENCH_NET.mp (default three_switches) against the plant:
#    its worst and mean cycle in instructions, µs at 480 MHz and the spare
#    share of a 1 kHz cycle; its stack bound, sizes and budgets.
# Instruction counts are exact and reproducible (not wall-clock time); a
# tick is 40 instructions, so a single call's count is +-40.
set -u
cd "${ROOT:-$(dirname "$0")/../..}"
BUILD=${BUILD:-build}
cases=${OTG_TARGET_BENCH_CASES:-5000}
make --no-print-directory -s BUILD="$BUILD" TARGET=cortex-m7 -j2 >/dev/null || { echo "60-target: make TARGET=cortex-m7 failed"; exit 1; }
tool="$BUILD/tests/target/otg_vectors"
[ -x "$tool" ] || { echo "60-target: $tool is missing (run make tests)"; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/primo-target-bench.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
root=$(pwd)
rc=0

"$tool" gen --cases "$cases" "$tmp/in.bin" >/dev/null || exit 1
(cd "$tmp" && "$root/tests/target/run-m7.sh" --icount "$root/$BUILD/cortex-m7/otg_vectors.elf" in.bin m7.bin) 2>"$tmp/m7.log" ||
	{ echo "60-target: the vectors failed on the M7:"; cat "$tmp/m7.log"; exit 1; }
read -r calib_insns calib_ticks < <(sed -n 's/^calibration: \([0-9]*\) instructions in \([0-9]*\) ticks.*/\1 \2/p' "$tmp/m7.log")
echo "otg_calculate on the Cortex-M7 (qemu mps2-an500 -icount shift=0; timer: $calib_insns instructions = $calib_ticks ticks),"
echo "$cases random inputs of test_otg_random's generator (seed 20260314):"
"$tool" ticks "$tmp/m7.bin" "$calib_insns" "$calib_ticks" >"$tmp/ticks.txt" || rc=1
cat "$tmp/ticks.txt"
awk '$1 == 6 { us = $4 / 480.0; printf "worst 6-DOF call of these: %d instructions = %.1f us at 480 MHz: %.1f %% of a 1 ms cycle spare for the OTG alone\n", $4, us, 100.0 * (1000.0 - us) / 1000.0 }' "$tmp/ticks.txt"
sed -n 's/^otg_vectors: .*stack used \([0-9]*\) bytes/measured stack high-water mark (vectors): \1 bytes/p' "$tmp/m7.log"

fw_log="$tmp/fw.log"
tests/target/run-m7.sh --icount "$BUILD/cortex-m7/primo-fw.elf" 2>"$fw_log" || { echo "60-target: primo-fw failed:"; cat "$fw_log"; rc=1; }
line=$(grep '^primo-fw:' "$fw_log")
worst=$(sed -n 's/.*worst cycle ticks \([0-9]*\).*/\1/p' <<<"$line")
ci=$(sed -n 's/.*calibration insns \([0-9]*\) ticks \([0-9]*\).*/\1 \2/p' <<<"$line")
cycles=$(sed -n 's/.*cycles \([0-9]*\).*/\1/p' <<<"$line")
if [ -n "$worst" ] && [ -n "$ci" ]; then
	read -r ci_i ci_t <<<"$ci"
	awk -v w="$worst" -v i="$ci_i" -v t="$ci_t" -v n="$cycles" 'BEGIN {
		ins = w * i / t; us = ins / 480.0;
		printf "control cycle (6-axis OTG, %d cycles with an abrupt target switch): worst %.0f instructions = %.1f us at 480 MHz (1 instr/clock): %.1f %% of 1 ms spare (goal >= 70 %%)\n", n, ins, us, 100.0 * (1000.0 - us) / 1000.0 }'
fi
sed -n 's/.*stack used \([0-9]*\).*/measured stack high-water mark (firmware image): \1 bytes/p' <<<"$line"

echo "worst-case stack (call graph, -fstack-usage):"
bound=$(.venv/bin/python tests/target/stack_depth.py --path "$BUILD/cortex-m7/obj" tests/target/fw_main_m7.c:main) || rc=1
printf '%s\n' "$bound" | sed 's/^/  /'
stack=$(printf '%s\n' "$bound" | awk 'NR == 1 {print $2}')
echo "size and budgets (RAM = .data + .bss + the worst-case stack of the image):"
tests/target/size-report.sh --stack "${stack:-0}" "$BUILD/cortex-m7/primo-fw.elf" || rc=1
tests/target/check-no-heap.sh "$BUILD/cortex-m7/primo-fw.elf" "$BUILD/cortex-m7/libprimo-fw.a" || rc=1
if [ -f "$BUILD/cortex-m7/ctrl_m7.elf" ] && [ -x "$BUILD/bin/primo-plant" ]; then
	# the controller's cycle on the M7, driving the plant (instruction-counted)
	mkdir -p "$tmp/m7/bin"
	for b in primo-bus primo-plant primo-can; do ln -s "$root/$BUILD/bin/$b" "$tmp/m7/bin/$b"; done
	ln -s "$root/tests/target/ctrl-m7.sh" "$tmp/m7/bin/primo-ctrl"
	tbuild="$root/$BUILD"
	if PRIMO_M7_ICOUNT=1 PRIMO_TARGET_BUILD="$tbuild" BUILD="$tmp/m7" tools/cell.sh --moves tests/target/m7.moves \
		--profile classic --out "$tmp/cell" >"$tmp/cell.log" 2>&1; then
		cl=$(grep '^ctrl_m7: worst cycle' "$tmp/cell.log")
		w=$(sed -n 's/.*worst cycle ticks \([0-9]*\).*/\1/p' <<<"$cl")
		m=$(sed -n 's/.*mean \([0-9]*\).*/\1/p' <<<"$cl")
		read -r ki kt < <(sed -n 's/.*calibration insns \([0-9]*\) ticks \([0-9]*\).*/\1 \2/p' <<<"$cl")
		n=$(sed -n 's/^ctrl_m7: program done, cycles \([0-9]*\).*/\1/p' "$tmp/cell.log")
		awk -v w="$w" -v m="$m" -v i="$ki" -v t="$kt" -v n="$n" 'BEGIN {
			wi = w * i / t; mi = m * i / t;
			printf "the controller on the M7 driving primo-plant (firmware/app over SLCAN, tests/target/m7.moves, %d cycles, 3 switches):\n", n
			printf "  cycle work (app_rx of its frames + app_step): worst %.0f, mean %.0f instructions\n", wi, mi
			printf "  worst at 480 MHz (1 instr/clock): %.1f us: %.1f %% of a 1 ms cycle spare (goal >= 70 %%), %.1f %% of the 4 ms classic cycle\n", wi / 480.0, 100.0 * (1000.0 - wi / 480.0) / 1000.0, 100.0 * (4000.0 - wi / 480.0) / 4000.0 }'
	else
		echo "60-target: the controller on the M7 did not complete its program:"
		tail -5 "$tmp/cell.log"
		rc=1
	fi
fi
mp_net=${M7_BENCH_NET:-three_switches}
mp_elf="$BUILD/cortex-m7/ctrl_m7_$mp_net.elf"
if [ -f "$mp_elf" ] && [ -x "$BUILD/bin/primo-plant" ]; then
	# the MP controller on the M7 running the net against the plant
	# (instruction-counted): the cycle's work with mpc_step, and the budgets
	mkdir -p "$tmp/m7mp/bin"
	for b in primo-bus primo-plant primo-can; do ln -s "$root/$BUILD/bin/$b" "$tmp/m7mp/bin/$b"; done
	ln -s "$root/tests/target/ctrl-m7.sh" "$tmp/m7mp/bin/primo-ctrl"
	if PRIMO_M7_ICOUNT=1 PRIMO_TARGET_BUILD="$root/$BUILD" BUILD="$tmp/m7mp" tools/cell.sh --mp "tools/mp/$mp_net.mp" \
		--profile classic --out "$tmp/cellmp" >"$tmp/cellmp.log" 2>&1; then
		cl=$(grep '^ctrl_m7: worst cycle' "$tmp/cellmp.log")
		w=$(sed -n 's/.*worst cycle ticks \([0-9]*\).*/\1/p' <<<"$cl")
		wc_=$(sed -n 's/.*(cycle \([0-9]*\)).*/\1/p' <<<"$cl")
		m=$(sed -n 's/.*mean \([0-9]*\).*/\1/p' <<<"$cl")
		read -r ki kt < <(sed -n 's/.*calibration insns \([0-9]*\) ticks \([0-9]*\).*/\1 \2/p' <<<"$cl")
		n=$(sed -n 's/^ctrl_m7: program done, cycles \([0-9]*\).*/\1/p' "$tmp/cellmp.log")
		su=$(sed -n 's/^ctrl_m7: program done.*stack used \([0-9]*\).*/\1/p' "$tmp/cellmp.log")
		awk -v w="$w" -v wc="$wc_" -v m="$m" -v i="$ki" -v t="$kt" -v n="$n" -v net="$mp_net" 'BEGIN {
			wi = w * i / t; mi = m * i / t;
			printf "the MP controller on the M7 running tools/mp/%s.mp against primo-plant (firmware/app + mpc over SLCAN, %d cycles, to success):\n", net, n
			printf "  cycle work (app_rx of its frames + app_step with mpc_step): worst %.0f (cycle %d), mean %.0f instructions\n", wi, wc, mi
			printf "  worst at 480 MHz (1 instr/clock): %.1f us: %.1f %% of a 1 ms cycle spare (goal >= 70 %%); mean %.1f us: %.1f %% spare\n", wi / 480.0, 100.0 * (1000.0 - wi / 480.0) / 1000.0, mi / 480.0, 100.0 * (1000.0 - mi / 480.0) / 1000.0 }'
		sl=$(grep '^ctrl_m7: start and switch cycles' "$tmp/cellmp.log")
		ns=$(sed -n 's/.*controller) \([0-9]*\).*/\1/p' <<<"$sl")
		ws=$(sed -n 's/.*without one ticks \([0-9]*\).*/\1/p' <<<"$sl")
		wsc=$(sed -n 's/.*(cycle \([0-9]*\)).*/\1/p' <<<"$sl")
		[ -n "$ws" ] && awk -v w="$ws" -v c="$wsc" -v ns="$ns" -v i="$ki" -v t="$kt" 'BEGIN {
			wi = w * i / t;
			printf "  worst of the cycles that sample their plans (%d cycles of the start or a switch of MP or controller left out): %.0f instructions (cycle %d) = %.1f us: %.1f %% of 1 ms spare\n", ns, wi, c, wi / 480.0, 100.0 * (1000.0 - wi / 480.0) / 1000.0 }'
		wo=$(sed -n "s/.*the worst cycle's OTG ticks \([0-9]*\).*/\1/p" <<<"$sl")
		[ -n "$wo" ] && awk -v o="$wo" -v w="$w" -v i="$ki" -v t="$kt" 'BEGIN {
			oi = o * i / t; wi = w * i / t;
			printf "  of the worst cycle: the OTG (otg_calculate, otg_cycle) %.0f instructions, the rest %.0f\n", oi, wi - oi }'
		echo "  measured stack high-water mark: $su bytes"
	else
		echo "60-target: the MP controller on the M7 did not complete the net:"
		tail -5 "$tmp/cellmp.log"
		rc=1
	fi
fi
if [ -f "$mp_elf" ]; then
	mbound=$(.venv/bin/python tests/target/stack_depth.py --path "$BUILD/cortex-m7/obj-ctrl" tests/target/ctrl_m7.c:main) || rc=1
	mstack=$(printf '%s\n' "$mbound" | awk 'NR == 1 {print $2}')
	echo "the MP controller images (the net in flash, hal/cortex-m/mp_flash; objects of obj-ctrl: OTG_MAX_DOF 6, lambda's pools per mk/target.mk):"
	echo "  worst-case stack: $(printf '%s\n' "$mbound" | head -1)"
	tests/target/size-report.sh --stack "${mstack:-0}" "$BUILD"/cortex-m7/ctrl_m7_*.elf | sed 's/^/  /' || rc=1
	echo "  largest RAM objects:"
	arm-none-eabi-nm -S --size-sort "$mp_elf" | awk '$3 ~ /^[bBdD]$/' | tail -5 |
		while read -r _ size _ name; do printf '    %-16s %6d bytes\n' "$name" "$((16#$size))"; done
	tests/target/check-no-heap.sh "$BUILD"/cortex-m7/ctrl_m7_*.elf | sed 's/^/  /' || rc=1
fi
if [ -f "$BUILD/cortex-m7/ctrl_m7.elf" ]; then
	# the controller (firmware/app + kin + fieldbus + otg) with its board main:
	# printed against the budgets, not (yet) held to them
	cbound=$(.venv/bin/python tests/target/stack_depth.py "$BUILD/cortex-m7/obj" tests/target/ctrl_m7.c:main | awk 'NR == 1 {print $2}')
	echo "the controller image (firmware/app on the M7 board, tests/target/ctrl_m7.c; stack bound $cbound bytes):"
	tests/target/size-report.sh --stack "${cbound:-0}" "$BUILD/cortex-m7/ctrl_m7.elf" || echo "  (the controller does not fit the budgets yet)"
	echo "  largest RAM objects:"
	arm-none-eabi-nm -S --size-sort "$BUILD/cortex-m7/ctrl_m7.elf" | awk '$3 ~ /^[bBdD]$/' | tail -5 |
		while read -r _ size _ name; do printf '    %-16s %6d bytes\n' "$name" "$((16#$size))"; done
fi
exit $rc
