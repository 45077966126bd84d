#!/usr/bin/env bash
# The Cortex-M7 controller (build/cortex-m7/ctrl_m7.elf) in place of
# primo-ctrl: takes primo-ctrl's options, runs the firmware under qemu
# (tests/target/run-m7.sh) with UART0 on a socket, and joins that SLCAN link
# to the bus with primo-slcan. Lets tools/cell.sh run the cell with the M7 as
# its controller (a bin/ folder whose primo-ctrl is this script):
#
#   ctrl-m7.sh --can simbus:PATH (--moves FILE | --mp NET.mp) [--profile classic] [--cycle-us N] [other primo-ctrl options]
#
# --mp runs the image with that net in its flash, ctrl_m7_NET.elf (built by
# make TARGET=cortex-m7 for each file of CM7_MP_NETS; the image checks that
# the file is the one it was built from).
# Only the classic profile (SLCAN carries classic CAN); lockstep only; the
# options --mode lockstep, --log, --trace, --rx-timeout-ms are accepted and
# ignored (the bus's own log has every frame). Exit status: the firmware's
# (0 program done), 1 when the link fails, 2 on bad arguments.
# ROOT and PRIMO_TARGET_BUILD (default: this repository, build) locate the
# programs; PRIMO_M7_ICOUNT=1 runs qemu with -icount (the firmware's cycle
# timer then counts instructions).
set -uo pipefail
ROOT=${ROOT:-$(cd "$(dirname "$(readlink -f "$0")")/../.." && pwd)}
BUILD=${PRIMO_TARGET_BUILD:-$ROOT/build}
can= moves= mp= cycle_us=4000
while [ $# -gt 0 ]; do
	case $1 in
	--can) can=$2; shift 2 ;;
	--moves) moves=$2; shift 2 ;;
	--mp) mp=$2; shift 2 ;;
	--cycle-us) cycle_us=$2; shift 2 ;;
	--profile) [ "$2" = classic ] || { echo "ctrl-m7: only the classic profile goes over SLCAN (got $2)" >&2; exit 2; }; shift 2 ;;
	--mode) [ "$2" = lockstep ] || { echo "ctrl-m7: only lockstep (got $2)" >&2; exit 2; }; shift 2 ;;
	--log|--trace|--rx-timeout-ms) shift 2 ;;
	--stats|--quiet) shift ;;
	*) echo "ctrl-m7: unknown argument $1" >&2; exit 2 ;;
	esac
done
case $can in simbus:*) ;; *) echo "ctrl-m7: --can simbus:PATH is required" >&2; exit 2 ;; esac
elf=$BUILD/cortex-m7/ctrl_m7.elf
if [ -n "$mp" ]; then
	[ -z "$moves" ] || { echo "ctrl-m7: --moves and --mp exclude each other" >&2; exit 2; }
	moves=$mp
	elf=$BUILD/cortex-m7/ctrl_m7_$(basename "$mp" .mp).elf
	[ -f "$elf" ] || { echo "ctrl-m7: no image for the net $mp: $elf (make TARGET=cortex-m7 CM7_MP_NETS=... builds one per file)" >&2; exit 2; }
fi
[ -r "$moves" ] || { echo "ctrl-m7: cannot read the program file '$moves'" >&2; exit 2; }
moves=$(cd "$(dirname "$moves")" && pwd)/$(basename "$moves")
tmp=$(mktemp -d /tmp/primo-ctrl-m7.XXXXXX)
qemu= bridge=
cleanup() {
	for p in $bridge $qemu; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
	rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
icount=()
[ "${PRIMO_M7_ICOUNT:-0}" = 1 ] && icount=(--icount)
"$ROOT/tests/target/run-m7.sh" "${icount[@]}" --timeout 1800 --uart-socket "$tmp/uart.sock" "$elf" \
	"$moves" "$cycle_us" 2>&1 &
qemu=$!
for _ in $(seq 1 200); do [ -S "$tmp/uart.sock" ] && break; sleep 0.05; done
"$BUILD/bin/primo-slcan" --serial "$tmp/uart.sock" --can "$can" --name primo-ctrl-m7 &
bridge=$!
wait "$qemu"
rc=$?
qemu=
wait "$bridge" || { [ $rc -eq 0 ] && rc=1; }
bridge=
exit $rc
