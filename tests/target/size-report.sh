#!/usr/bin/env bash
# Size report of Cortex-M7 programs against the budgets:
#
#   tests/target/size-report.sh [--stack BYTES] ELF...
#
# Prints .text (with .rodata, vector table, exidx), .data, .bss per ELF, then
# flash = .text + .data (its load image) and RAM = .data + .bss + the stack
# (BYTES: the worst-case depth; default the whole stack region the linker
# script leaves), each with its budget (flash 256 KiB, RAM 64 KiB). Exit
# status 1 when a budget is exceeded.
# SIZE overrides the tool (default arm-none-eabi-size).
set -euo pipefail
SIZE=${SIZE:-arm-none-eabi-size}
FLASH_BUDGET=$((256 * 1024)) RAM_BUDGET=$((64 * 1024))
stack=
if [ "${1:-}" = --stack ]; then stack=$2; shift 2; fi
[ $# -ge 1 ] || { echo "usage: size-report.sh [--stack BYTES] ELF..." >&2; exit 2; }
rc=0
printf '%-24s %8s %7s %7s %8s %14s %14s\n' program .text .data .bss stack "flash/256K" "RAM/64K"
for elf in "$@"; do
	read -r text data bss _ < <("$SIZE" -B "$elf" | awk 'NR == 2 {print $1, $2, $3}')
	s=${stack:-$((64 * 1024 - data - bss))}
	flash=$((text + data)) ram=$((data + bss + s))
	printf '%-24s %8d %7d %7d %8d %7d (%3d%%) %7d (%3d%%)\n' "$(basename "$elf" .elf)" "$text" "$data" "$bss" "$s" \
		"$flash" $((100 * flash / FLASH_BUDGET)) "$ram" $((100 * ram / RAM_BUDGET))
	if [ "$flash" -gt "$FLASH_BUDGET" ] || [ "$ram" -gt "$RAM_BUDGET" ]; then
		echo "size: $elf exceeds a budget"
		rc=1
	fi
done
exit $rc
