#!/usr/bin/env bash
# Runs a command inside a small qemu VM that has real SocketCAN (vcan0), for
# hosts whose kernel has no CAN support (see DESIGN.md, "Hosts without kernel CAN").
#
#   tests/vm/run-in-vm.sh [--timeout S] [--] COMMAND [ARG...]
#   tests/vm/run-in-vm.sh [--timeout S] --selftest
#   tests/vm/run-in-vm.sh --prepare        (only fetch the kernel, build the initramfs)
#
# The VM (qemu-system-x86_64 -accel tcg, Debian's kernel, a busybox initramfs)
# sees the host's root read-only over virtio-9p and chroots into it, so the
# repository and every absolute host path look the same inside; $BUILD is
# writable (a second 9p share), /tmp is a tmpfs. vcan0 exists, is up, and has
# the CAN FD MTU. COMMAND runs with the repository root as its working
# directory; its stdout/stderr stream to this script's stdout, and this
# script exits with COMMAND's exit status.
#
# Exit status: COMMAND's status; 124 on timeout (default 600 s); 125 when
# the VM cannot be prepared or does not boot, or COMMAND never finished.
#
# The kernel and initramfs are cached in $BUILD/vm/ (BUILD defaults to
# "build") and rebuilt when missing or when this script or guest-init.sh
# change (delete $BUILD/vm to pick up a newer kernel). The kernel is the
# package that linux-image-amd64 depends on, or linux-image-$PRIMO_VM_KERNEL.
# qemu runs as "-name primo-vm-<pid of this script>". Inside, PRIMO_VM=1,
# TERM=dumb, stdin is /dev/null, and the host's /tmp is not visible (the
# repository and BUILD are, wherever they live).
# Code under TCG runs several times slower than on the host: tests run here
# check behaviour, not timing.
set -euo pipefail

HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BUILD=${BUILD:-build}
case $BUILD in
/*) BUILD_ABS=$BUILD ;;
*) BUILD_ABS=$ROOT/$BUILD ;;
esac
VM=$BUILD_ABS/vm
TIMEOUT=600
MEM=1024

me=run-in-vm
say() { printf '%s: %s\n' "$me" "$*" >&2; }
die() { say "error: $*"; exit 125; }

usage() {
	sed -n '2,/^set -euo/p' "$0" | sed -e '/^set -euo/d' -e 's/^# \{0,1\}//' >&2
	exit "${1:-2}"
}

mode=run
while [ $# -gt 0 ]; do
	case $1 in
	--timeout)
		[ $# -ge 2 ] || die "--timeout needs a value (seconds)"
		TIMEOUT=$2
		shift 2
		;;
	--timeout=*) TIMEOUT=${1#--timeout=}; shift ;;
	--selftest) mode=selftest; shift ;;
	--prepare) mode=prepare; shift ;;
	-h | --help) usage 0 ;;
	--) shift; break ;;
	-*) say "unknown option '$1' (the command goes after --)"; usage 2 ;;
	*) break ;;
	esac
done
case $TIMEOUT in
'' | *[!0-9]* | 0) die "--timeout must be a positive whole number of seconds, got '$TIMEOUT'" ;;
esac
if [ "$mode" = run ] && [ $# -eq 0 ]; then
	say "no command given"
	usage 2
fi
case $ROOT$BUILD_ABS in
*[[:space:]]*) die "the repository path and BUILD must not contain white space ($BUILD_ABS)" ;;
esac

# ---------------------------------------------------------------- host tools
need() { # command, Debian package
	command -v "$1" >/dev/null 2>&1 || die "'$1' not found; install the Debian package $2 (tools/bootstrap.sh does)"
}
need qemu-system-x86_64 qemu-system-x86
need cpio cpio
need gzip gzip
need flock util-linux

find_busybox() {
	local b
	for b in /bin/busybox /usr/bin/busybox /usr/sbin/busybox; do
		[ -x "$b" ] || continue
		# The initramfs has no libc: only a static busybox will do.
		case $(LC_ALL=C ldd "$b" 2>&1 || true) in
		*'not a dynamic executable'* | *'statically linked'*) echo "$b"; return 0 ;;
		esac
	done
	return 1
}

# ------------------------------------------------------- kernel + initramfs
kernel_version() { # the one package linux-image-amd64 depends on
	LC_ALL=C apt-cache depends linux-image-amd64 2>/dev/null |
		sed -n 's/^ *Depends: linux-image-\(.*\)$/\1/p' | grep -v '^amd64$' | head -n 1
}

# Prints the modules (paths relative to lib/modules/<ver>) for the given
# module names, each after the modules it depends on, from modules.dep.
module_order() { # moddir name...
	local dir=$1
	shift
	awk -v want="$*" '
		function base(p) { sub(/.*\//, "", p); sub(/\.ko(\.[a-z]+)?$/, "", p); gsub(/-/, "_", p); return p }
		function visit(m,   i, n, d) {
			if (m in done) return
			if (!(m in path)) { print "missing module " m > "/dev/stderr"; bad = 1; return }
			done[m] = 1
			n = split(deps[m], d, " ")
			for (i = 1; i <= n; i++) visit(base(d[i]))
			print path[m]
		}
		{ p = $1; sub(/:$/, "", p); m = base(p); path[m] = p; $1 = ""; deps[m] = $0 }
		END { n = split(want, w, " "); for (i = 1; i <= n; i++) { x = w[i]; gsub(/-/, "_", x); visit(x) }
		      exit bad }
	' "$dir/modules.dep"
}

MODULES="virtio_pci 9pnet_virtio 9p can can_raw can_bcm can_dev vcan"

prepare() {
	mkdir -p "$VM"
	local stamp_want stamp_have=
	stamp_want=$(cat "$0" "$HERE/guest-init.sh" | sha256sum | cut -d' ' -f1)
	[ -r "$VM/stamp" ] && stamp_have=$(cat "$VM/stamp")
	if [ -s "$VM/kernel" ] && [ -s "$VM/initramfs.cpio.gz" ] && [ "$stamp_want" = "$stamp_have" ]; then
		return 0
	fi
	local bb ver deb tmp
	bb=$(find_busybox) || die "no static busybox found; install the Debian package busybox-static"
	need apt-get apt
	need dpkg dpkg
	ver=${PRIMO_VM_KERNEL:-$(kernel_version || true)}
	[ -n "$ver" ] || die "cannot tell the kernel version: 'apt-cache depends linux-image-amd64' lists no linux-image-<ver> (stale or missing apt lists? run 'apt-get update' as root)"
	say "preparing the VM: kernel linux-image-$ver, busybox $bb"
	tmp=$(mktemp -d "$VM/prep.XXXXXX")
	# shellcheck disable=SC2064
	trap "rm -rf '$tmp'" EXIT
	deb=$(ls "$VM"/linux-image-"$ver"_*.deb 2>/dev/null | head -n 1 || true)
	if [ -z "$deb" ]; then
		if ! (cd "$tmp" && apt-get download -q "linux-image-$ver" >"$tmp/apt.log" 2>&1); then
			cat "$tmp/apt.log" >&2
			die "'apt-get download linux-image-$ver' failed (no network, or stale apt lists: run 'apt-get update' as root)"
		fi
		rm -f "$VM"/linux-image-*.deb # an older kernel's package
		mv "$tmp"/linux-image-"$ver"_*.deb "$VM"/
		deb=$(ls "$VM"/linux-image-"$ver"_*.deb | head -n 1)
	fi
	dpkg -x "$deb" "$tmp/pkg" || die "cannot unpack $deb"
	local kdir=$tmp/pkg/lib/modules/$ver
	[ -s "$tmp/pkg/boot/vmlinuz-$ver" ] && [ -d "$kdir" ] || die "$deb holds no kernel/modules for $ver"
	# The package ships no modules.dep (its postinst runs depmod).
	[ -s "$kdir/modules.dep" ] || "$bb" depmod -b "$tmp/pkg" "$ver" || die "depmod failed"
	local order
	order=$(module_order "$kdir" $MODULES) || die "kernel $ver lacks a needed module (want: $MODULES)"

	local ird=$tmp/initrd m
	mkdir -p "$ird"/{bin,dev,proc,sys,host,etc,lib/modules}
	cp "$bb" "$ird/bin/busybox"
	for m in $("$bb" --list); do
		[ "$m" = busybox ] || ln -s busybox "$ird/bin/$m"
	done
	for m in $order; do
		mkdir -p "$ird/lib/modules/$(dirname "$m")"
		cp "$kdir/$m" "$ird/lib/modules/$m"
	done
	printf '%s\n' $order >"$ird/etc/primo-modules"
	cp "$HERE/guest-init.sh" "$ird/init"
	chmod 755 "$ird/init"
	(cd "$ird" && find . | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet) | gzip -6 >"$tmp/initramfs.cpio.gz"
	cp "$tmp/pkg/boot/vmlinuz-$ver" "$tmp/kernel"
	mv "$tmp/kernel" "$VM/kernel"
	mv "$tmp/initramfs.cpio.gz" "$VM/initramfs.cpio.gz"
	echo "$stamp_want" >"$VM/stamp"
	rm -rf "$tmp"
	trap - EXIT
	say "VM ready in $VM (modules: $(printf '%s ' $order | sed 's#[^ ]*/##g'))"
}

mkdir -p "$VM"
exec 9>"$VM/.lock"
flock 9
prepare
flock -u 9
[ "$mode" != prepare ] || exit 0

# ---------------------------------------------------------------- the run
if [ "$mode" = selftest ]; then
	# can-utils alone: candump must see a classic and an FD frame sent by cansend.
	set -- sh "$HERE/selftest.sh" vcan0
fi

# Run folders left behind by a killed run (SIGKILL skips the trap): their
# owner's pid is gone.
for d in "$VM"/run.*; do
	[ -d "$d" ] || continue
	p=$(cat "$d/owner" 2>/dev/null || true)
	if [ -z "$p" ] || ! kill -0 "$p" 2>/dev/null; then
		# no owner file yet: only when old (a run may be starting right now)
		[ -n "$p" ] || [ -n "$(find "$d" -maxdepth 0 -mmin +10)" ] || continue
		rm -rf "$d"
	fi
done
run=$(mktemp -d "$VM/run.XXXXXX")
echo $$ >"$run/owner"
qpid=
cleanup() {
	if [ -n "$qpid" ] && kill -0 "$qpid" 2>/dev/null; then
		kill "$qpid" 2>/dev/null || true
		wait "$qpid" 2>/dev/null || true
	fi
	rm -rf "$run"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

{
	echo '# generated by tests/vm/run-in-vm.sh (run by bash: %q quoting)'
	for v in PATH HOME LANG LC_ALL USER ROOT BUILD $(compgen -e | grep -E '^(PRIMO_|PYTHON|VIRTUAL_ENV$|PYENV)' || true); do
		[ -n "${!v+x}" ] || continue
		[ "$v" = ROOT ] || [ "$v" = BUILD ] && continue
		printf 'export %s=%q\n' "$v" "${!v}"
	done
	printf 'export ROOT=%q BUILD=%q\n' "$ROOT" "$BUILD"
	# PRIMO_VM=1 tells tests they run under TCG (slow: scale waits, not asserts).
	echo 'export PRIMO_VM=1 XDG_CACHE_HOME=/tmp/.cache PYTHONDONTWRITEBYTECODE=1'
	# The serial console is a tty: no colours (run-tests.sh parses the output).
	echo 'export TERM=dumb NO_COLOR=1 PY_COLORS=0'
	printf 'cd %q || exit 125\n' "$ROOT"
	printf 'exec'
	printf ' %q' "$@"
	printf '\n'
} >"$run/cmd.sh"

t0=$(date +%s.%N)
# -accel tcg: no KVM (it hangs at boot on these hosts). The serial console is
# the guest's stdout; the kernel stays quiet so only the command speaks.
# --foreground keeps qemu in our process group: a signal to the group (^C,
# a killed test runner) reaches qemu even when this script gets SIGKILL.
timeout --foreground -k 10 "$TIMEOUT" qemu-system-x86_64 -name "primo-vm-$$" \
	-accel tcg -m "$MEM" -smp 1 -nodefaults -no-user-config \
	-display none -no-reboot -nic none \
	-kernel "$VM/kernel" -initrd "$VM/initramfs.cpio.gz" \
	-append "console=ttyS0 quiet loglevel=0 panic=-1 primo_root=$ROOT primo_build=$BUILD_ABS primo_run=${run##*/}" \
	-chardev stdio,id=con,signal=off -serial chardev:con \
	-fsdev local,id=root,path=/,security_model=none,readonly=on,multidevs=remap \
	-device virtio-9p-pci,fsdev=root,mount_tag=hostroot \
	-fsdev local,id=build,path="$BUILD_ABS",security_model=none,multidevs=remap \
	-device virtio-9p-pci,fsdev=build,mount_tag=build \
	</dev/null &
qpid=$!
qrc=0
wait "$qpid" || qrc=$?
qpid=
t1=$(date +%s.%N)

if [ "$qrc" -eq 124 ] || [ "$qrc" -eq 137 ]; then
	say "error: timeout after $TIMEOUT s: qemu killed"
	exit 124
fi
if [ ! -e "$run/booted" ]; then
	say "error: the VM did not boot (qemu exit $qrc)"
	exit 125
fi
if [ ! -s "$run/status" ]; then
	say "error: the command did not finish in the VM (qemu exit $qrc)"
	exit 125
fi
rc=$(cat "$run/status")
say "VM: $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s in all, guest booted at $(cat "$run/booted") s uptime; command exit $rc"
exit "$rc"
