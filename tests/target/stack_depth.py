#!/usr/bin/env python3
"""Worst-case stack depth from GCC's call graph (-fcallgraph-info=su).

    stack_depth.py [--path] OBJDIR ROOT...

Reads every .ci file under OBJDIR (one per object, VCG text: a node per
function with its own frame in bytes, an edge per call site) and prints, for
each ROOT (a function name, or FILE:NAME where names repeat, e.g.
tests/target/fw_main_m7.c:main), the deepest chain of frames below it:

    ROOT  BYTES  [root > callee > ...]

Calls to functions without a graph (the C library's memset, cos, ...) are
listed as not covered: their frames are not counted (the target's measured
high-water mark covers them). Exit status 1 when a root is unknown, or its
depth is unbounded: recursion or a dynamic frame (alloca, VLA) anywhere
below it; 2 on bad usage.
An indirect call counts as a call of the deepest function of the caller's
file whose address is taken there (read from the object's relocations); a
cycle that only exists through such calls (a root finder whose residual
calls the root finder again with another residual) is counted once and
listed, since the graph cannot tell which pointer is passed.
"""
import os
import re
import shutil
import subprocess
import sys

CALL_RELOCS = {"R_ARM_THM_CALL", "R_ARM_THM_JUMP24", "R_ARM_CALL", "R_ARM_JUMP24", "R_ARM_THM_JUMP19",
               "R_ARM_PREL31", "R_ARM_NONE", "R_ARM_V4BX"}


def address_taken(obj):
    """Functions of an object whose address is taken: relocations in code or
    data (not debug info) that are not calls and name a function's section
    (.text.NAME with -ffunction-sections) or a symbol."""
    readelf = os.environ.get("READELF") or shutil.which("arm-none-eabi-readelf") or "readelf"
    try:
        out = subprocess.run([readelf, "-rW", obj], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    taken, section = set(), ""
    for line in out.splitlines():
        m = re.match(r"Relocation section '([^']+)'", line)
        if m:
            section = m.group(1)
            continue
        if ".debug" in section or "exidx" in section:
            continue
        f = line.split()
        if len(f) >= 5 and f[2].startswith("R_") and f[2] not in CALL_RELOCS:
            sym = f[4]
            taken.add(sym[len(".text."):] if sym.startswith(".text.") else sym)
    return taken

GRAPH = re.compile(r'graph: \{ title: "([^"]+)"')
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
FRAME = re.compile(r'\\n(\d+) bytes \(([a-z,]+)\)')


def load(objdir):
    frames, kinds, edges, byname, files, pointed = {}, {}, {}, {}, {}, set()
    for d, _, names in os.walk(objdir):
        for f in sorted(names):
            if not f.endswith(".ci"):
                continue
            with open(os.path.join(d, f), encoding="utf-8", errors="replace") as fh:
                text = fh.read()
            taken = address_taken(os.path.join(d, f[:-3] + ".o"))
            g = GRAPH.search(text)
            unit = g.group(1) if g else f
            local = {}
            for title, label in NODE.findall(text):
                m = FRAME.search(label)
                if m is None:
                    continue  # a declaration: resolved by name below
                if ":" not in title:  # a global: made unique by its file
                    local[title] = f"{unit}:{title}"
                    title = local[title]
                frames[title] = int(m.group(1))
                files[title] = unit
                fname = title.rsplit(":", 1)[-1]
                if taken is None or fname in taken:
                    pointed.add(title)
                kinds[title] = m.group(2)
                name = title.rsplit(":", 1)[-1]
                byname.setdefault(name, []).append(title)
                base = name.split(".")[0]  # otg_calculate.part.0 -> otg_calculate
                if base != name:
                    byname.setdefault(base + "#clone", []).append(title)
            for src, dst in EDGE.findall(text):
                edges.setdefault(local.get(src, src), []).append(local.get(dst, dst))
    return frames, kinds, edges, byname, files, pointed


def resolve(name, frames, byname):
    if name in frames:
        return name
    cands = byname.get(name, [])
    # an extern declaration names the global definition: the one defined
    # without a file-local prefix clash; take the unique one
    return cands[0] if len(cands) == 1 else None


def main(argv):
    show_path = "--path" in argv
    args = [a for a in argv if a != "--path"]
    if len(args) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    frames, kinds, edges, byname, files, pointed = load(args[0])
    if not frames:
        print(f"stack_depth: no .ci files under {args[0]} (build with -fcallgraph-info=su)", file=sys.stderr)
        return 1
    status = 0
    for root in args[1:]:
        start = resolve(root, frames, byname) if ":" not in root else (root if root in frames else None)
        if start is None:
            print(f"stack_depth: unknown or ambiguous root {root}", file=sys.stderr)
            status = 1
            continue
        memo, problems, uncovered, indirect = {}, [], set(), set()

        cut = set()

        def depth(node, stack, kinds_in):
            # stack: the chain above node; kinds_in: per link of stack+[node],
            # True where the call into it was through a function pointer
            if node in memo:
                return memo[node]
            if node in stack:
                i = stack.index(node)
                chain = " > ".join(n.rsplit(":", 1)[-1] for n in stack[i:] + [node])
                if any(kinds_in[i + 1:]):
                    cut.add(chain)
                else:
                    problems.append("recursion: " + chain)
                return (0, [])
            if kinds.get(node, "static") != "static":
                problems.append(f"{node}: {kinds[node]} frame")
            best = (0, [])
            for callee in edges.get(node, []):
                if callee == "__indirect_call":
                    # assumed: a function of the caller's own file whose
                    # address is taken there (the OTG passes its static
                    # residual functions); the deepest of them
                    for t in sorted(pointed):
                        if files[t] == files[node]:
                            d = depth(t, stack + [node], kinds_in + [True])
                            if d[0] > best[0]:
                                best = d
                    indirect.add(node)
                    continue
                target = resolve(callee, frames, byname)
                if target is None:
                    uncovered.add(callee)
                    continue
                d = depth(target, stack + [node], kinds_in + [False])
                if d[0] > best[0]:
                    best = d
            memo[node] = (frames[node] + best[0], [node] + best[1])
            return memo[node]

        total, path = depth(start, [], [False])
        pretty = " > ".join(p.rsplit(":", 1)[-1] + f"({frames[p]})" for p in path)
        line = f"{root}  {total}"
        if show_path:
            line += f"  [{pretty}]"
        print(line)
        if uncovered:
            print(f"  not covered (no call graph: library): {' '.join(sorted(uncovered))}")
        if indirect:
            print(f"  indirect calls (counted as the deepest address-taken function of their file): "
                  f"{' '.join(sorted(n.rsplit(':', 1)[-1] for n in indirect))}")
        for c in sorted(cut):
            print(f"  cycle through a function pointer, counted once: {c}")
        for p in sorted(set(problems)):
            print(f"  unbounded: {p}")
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
