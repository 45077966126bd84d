#!/bin/sh
# Checks, inside the VM, what run-in-vm.sh promises: cwd is the repository
# root, the host root is read-only, $BUILD and /tmp are writable, vcan0 is up
# with the CAN FD MTU, PRIMO_VM=1. Prints one line per check; exits 1 if any fails.
rc=0
check() { # description, command...
	d=$1
	shift
	if "$@" >/dev/null 2>&1; then echo "env-check: ok: $d"; else echo "env-check: FAILED: $d"; rc=1; fi
}
check "cwd is ROOT ($ROOT)" test "$(pwd)" = "${ROOT:-unset}"
check "PRIMO_VM=1" test "${PRIMO_VM:-}" = 1
check "kernel has CAN (can_raw loaded)" grep -q '^can_raw ' /proc/modules
check "kernel has the CAN broadcast manager (can_bcm loaded)" grep -q '^can_bcm ' /proc/modules
check "host root is read-only" sh -c 'p=$ROOT/.primo-vm-rw-probe.$$; if touch "$p" 2>/dev/null; then rm -f "$p"; exit 1; fi'
probe=$BUILD/vm/.primo-vm-rw-probe.$$
check "BUILD ($BUILD) is writable" sh -c "echo x >'$probe' && rm '$probe'"
check "/tmp is writable" sh -c 'd=$(mktemp -d) && rmdir "$d"'
check "vcan0 is up (IFF_UP)" sh -c 'f=$(cat /sys/class/net/vcan0/flags) && [ $((f & 1)) -eq 1 ]'
check "vcan0 has the CAN FD MTU (72)" test "$(cat /sys/class/net/vcan0/mtu 2>/dev/null)" = 72
check "vcan0 is a CAN link (type 280)" test "$(cat /sys/class/net/vcan0/type 2>/dev/null)" = 280
exit $rc
