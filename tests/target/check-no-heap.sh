#!/usr/bin/env bash
# The no-heap proof of the Cortex-M7 build, from symbols:
#
#   tests/target/check-no-heap.sh FILE...     (ELF programs, archives, objects)
#
# An ELF must neither define nor reference an allocator (malloc, free,
# calloc, realloc, their newlib reentrant forms _malloc_r ..., memalign,
# aligned_alloc, posix_memalign, sbrk/_sbrk); an object or an archive member
# must not reference one. Prints one line per file; exit status 1 with the
# offending symbols when one is found, 2 on bad usage.
# NM overrides the tool (default arm-none-eabi-nm).
set -uo pipefail
NM=${NM:-arm-none-eabi-nm}
[ $# -ge 1 ] || { echo "usage: check-no-heap.sh FILE..." >&2; exit 2; }
forbidden='^_*(malloc|free|calloc|realloc|reallocf|memalign|aligned_alloc|posix_memalign|valloc|pvalloc|sbrk|_sbrk|malloc_r|free_r|calloc_r|realloc_r|memalign_r|sbrk_r|malloc_trim|mallinfo)(_r)?$'
rc=0
for f in "$@"; do
	if [ ! -f "$f" ]; then
		echo "no-heap: $f: missing"
		rc=1
		continue
	fi
	syms=$("$NM" -A "$f" 2>/dev/null) || { echo "no-heap: $f: $NM cannot read it"; rc=1; continue; }
	n=$(printf '%s\n' "$syms" | grep -c . || true)
	bad=$(printf '%s\n' "$syms" | awk '{print $(NF)}' | grep -E "$forbidden" | sort -u | tr '\n' ' ')
	if [ -n "$bad" ]; then
		echo "no-heap: $f: FAILED, allocator symbols: $bad"
		rc=1
	else
		echo "no-heap: $f: ok ($n symbols, no allocator)"
	fi
done
exit $rc
