#!/usr/bin/env bash
# primo host set-up, called by `make test`, `make demo` and `make bench`.
# Installs the Debian packages that are missing (as root, or with sudo) and
# creates the Python venv in .venv/ with the tools/ package installed
# editable. A second run finds everything in place and installs nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PKGS=(
	build-essential pkg-config cpio
	libcmocka-dev libode-dev libeigen3-dev libtinyxml2-dev
	can-utils valgrind
	qemu-system-x86 busybox-static
	python3-venv
	gcc-12-multilib
	gcc-arm-none-eabi libnewlib-arm-none-eabi gcc-aarch64-linux-gnu libc6-dev-arm64-cross
	qemu-system-arm qemu-user-static
	clang libclang-rt-14-dev
)
# clang with libFuzzer: the MP file parser's fuzzing (make fuzz; a short run
# in make test, tests/suites/12-fuzz.sh).
# -m32 builds: gcc-12-multilib with linux-libc-dev:i386 for <asm/*.h>, not
# the gcc-multilib package, which conflicts with every Debian cross gcc
# (gcc-aarch64-linux-gnu): installing it would remove the cross compiler.
APT_PKGS_I386=(libcmocka-dev:i386 linux-libc-dev:i386)

note() { printf 'bootstrap: %s\n' "$*"; }

as_root() {
	if [ "$(id -u)" -eq 0 ]; then "$@";
	elif command -v sudo >/dev/null 2>&1; then sudo "$@";
	else note "need root (or sudo) to run: $*" >&2; return 1; fi
}

installed() { # package name (with optional :arch)
	dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'
}

missing=()
for p in "${APT_PKGS[@]}"; do installed "$p" || missing+=("$p"); done
arch=$(dpkg --print-architecture)
if [ "$arch" = amd64 ]; then
	for p in "${APT_PKGS_I386[@]}"; do installed "$p" || missing+=("$p"); done
fi

if [ ${#missing[@]} -gt 0 ]; then
	note "installing Debian packages: ${missing[*]}"
	if [ "$arch" = amd64 ] && ! dpkg --print-foreign-architectures | grep -qx i386; then
		as_root dpkg --add-architecture i386
	fi
	as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
	as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Python venv with the tools/ package (editable) and the test dependencies.
VENV=.venv
stamp=$VENV/.primo-stamp
if [ ! -x "$VENV/bin/python" ] || [ tools/pyproject.toml -nt "$stamp" ]; then
	if [ ! -x "$VENV/bin/python" ]; then
		note "creating Python venv in $VENV"
		python3 -m venv "$VENV"
	fi
	note "installing tools/ (editable) and test dependencies into $VENV"
	"$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
	"$VENV/bin/python" -m pip install -q --disable-pip-version-check -e 'tools[test]'
	touch "$stamp"
fi
