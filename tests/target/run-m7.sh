#!/usr/bin/env bash
# Runs a Cortex-M7 program under qemu's MPS2+ AN500 model with semihosting:
#
#   tests/target/run-m7.sh [--icount] [--uart-socket PATH] [--timeout S] ELF [ARG...]
#
# ARGs are the program's command line (semihosting SYS_GET_CMDLINE; the first
# word is the program's name), files it opens are relative to the current
# directory. The semihosting console is qemu's stderr.
#   --icount           one instruction = 1 ns of virtual time (-icount shift=0):
#                      the cycle timer then counts instructions (40 per tick
#                      at the AN500's 25 MHz), reproducibly
#   --uart-socket PATH UART0 on a Unix socket PATH that qemu serves; qemu
#                      waits for the client (primo-slcan) before it starts
#   --timeout S        kill qemu after S seconds (default 600): exit 124
# Exit status: the program's (0, or 1 for a failure), 124 on the timeout.
set -euo pipefail
icount=() serial=(-serial none) timeout_s=600
while [ $# -gt 0 ]; do
	case $1 in
	--icount) icount=(-icount shift=0); shift ;;
	--uart-socket) serial=(-chardev "socket,id=uart0,path=${2//,/,,},server=on,wait=on" -serial chardev:uart0); shift 2 ;;
	--timeout) timeout_s=$2; shift 2 ;;
	--) shift; break ;;
	-*) echo "run-m7.sh: unknown option $1" >&2; exit 2 ;;
	*) break ;;
	esac
done
[ $# -ge 1 ] || { echo "usage: run-m7.sh [--icount] [--uart-socket PATH] [--timeout S] ELF [ARG...]" >&2; exit 2; }
elf=$1
shift
[ -f "$elf" ] || { echo "run-m7.sh: no such program: $elf" >&2; exit 2; }
sh_cfg="enable=on,target=native,arg=$(basename "$elf" .elf)"
for a in "$@"; do
	sh_cfg+=",arg=${a//,/,,}"
done
exec timeout -k 5 "$timeout_s" qemu-system-arm -M mps2-an500 -display none -monitor none \
	"${serial[@]}" "${icount[@]}" -semihosting-config "$sh_cfg" -kernel "$elf"
