#!/usr/bin/env python3
"""Compares two streams of the firmware vectors (tests/target/fw_vec.h):

    fw_vec_cmp.py [--tol R] [--show N] REF.bin TARGET.bin

Per suite (kin, mp, co) one line

    cmp kin: N cases: S bit-identical, R differ in rounding only, X structurally; worst relative difference W (case K)

A case is bit-identical when every item is: integers and byte strings
equal, doubles equal bit for bit (any NaN equals any NaN: the targets' default
NaNs differ in sign). It differs structurally when the items' kinds or count
differ, an integer or a byte string differs, or a double differs in class
(NaN, infinite, finite); otherwise in rounding only, by the relative
difference |x - y| / max(|x|, |y|, 1) (absolute below 1). Exit status 0 when
the case lists match, nothing differs structurally and every difference is
<= R (default 0: bit-identical), 1 otherwise, 2 on bad use or a malformed
stream.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys

SUITES = {1: "kin", 2: "mp", 3: "co"}


class Malformed(Exception):
    pass


def cases(data: bytes):
    """(suite, index, items) per case; an item is (kind, value)."""
    i, n = 0, len(data)
    cur = None
    while i < n:
        t = data[i]
        if t == 0x43:  # 'C'
            if i + 6 > n:
                raise Malformed(f"truncated case header at byte {i}")
            if cur is not None:
                yield cur
            cur = (data[i + 1], struct.unpack_from("<I", data, i + 2)[0], [])
            i += 6
            continue
        if cur is None:
            raise Malformed(f"item before the first case at byte {i}")
        if t == 0x69:  # 'i'
            if i + 5 > n:
                raise Malformed(f"truncated integer at byte {i}")
            cur[2].append(("i", struct.unpack_from("<i", data, i + 1)[0]))
            i += 5
        elif t == 0x64:  # 'd'
            if i + 9 > n:
                raise Malformed(f"truncated double at byte {i}")
            cur[2].append(("d", data[i + 1:i + 9]))
            i += 9
        elif t == 0x73:  # 's'
            if i + 3 > n:
                raise Malformed(f"truncated string at byte {i}")
            m = struct.unpack_from("<H", data, i + 1)[0]
            if i + 3 + m > n:
                raise Malformed(f"truncated string at byte {i}")
            cur[2].append(("s", data[i + 3:i + 3 + m]))
            i += 3 + m
        else:
            raise Malformed(f"unknown item tag 0x{t:02x} at byte {i}")
    if cur is not None:
        yield cur


def compare_case(a, b):
    """None (identical), ('struct', what) or ('round', worst relative, where)."""
    if len(a) != len(b):
        return ("struct", f"{len(a)} items against {len(b)}")
    worst, where = 0.0, -1
    for k, ((ka, va), (kb, vb)) in enumerate(zip(a, b)):
        if ka != kb:
            return ("struct", f"item {k}: {ka} against {kb}")
        if va == vb:
            continue
        if ka != "d":
            return ("struct", f"item {k} ({ka}): {va!r} against {vb!r}")
        x, y = struct.unpack("<d", va)[0], struct.unpack("<d", vb)[0]
        if math.isnan(x) and math.isnan(y):
            continue
        if math.isnan(x) or math.isnan(y) or math.isinf(x) or math.isinf(y):
            return ("struct", f"item {k}: {x!r} against {y!r}")
        rel = abs(x - y) / max(abs(x), abs(y), 1.0)
        if rel > worst or where < 0:
            worst, where = rel, k
    if where < 0:
        return None
    return ("round", worst, where)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tol", type=float, default=0.0)
    ap.add_argument("--show", type=int, default=5, help="differing cases listed per suite")
    ap.add_argument("ref")
    ap.add_argument("target")
    args = ap.parse_args(argv)
    try:
        with open(args.ref, "rb") as f:
            ref = list(cases(f.read()))
        with open(args.target, "rb") as f:
            got = list(cases(f.read()))
    except (OSError, Malformed) as e:
        print(f"fw_vec_cmp: {e}", file=sys.stderr)
        return 2
    ok = True
    if [(s, i) for s, i, _ in ref] != [(s, i) for s, i, _ in got]:
        print(f"fw_vec_cmp: the case lists differ ({len(ref)} cases against {len(got)})", file=sys.stderr)
        ok = False
    by = {s: [] for s in SUITES}
    for (s, i, a), (_, _, b) in zip(ref, got):
        by.setdefault(s, []).append((i, compare_case(a, b)))
    for s, name in SUITES.items():
        res = by.get(s, [])
        same = sum(1 for _, r in res if r is None)
        rnd = [(i, r) for i, r in res if r is not None and r[0] == "round"]
        st = [(i, r) for i, r in res if r is not None and r[0] == "struct"]
        worst = max(rnd, key=lambda x: x[1][1], default=None)
        for i, r in (st + sorted(rnd, key=lambda x: -x[1][1]))[: args.show]:
            if r[0] == "struct":
                print(f"{name} case {i}: differs structurally: {r[1]}")
            else:
                print(f"{name} case {i}: relative difference {r[1]:.3g} (item {r[2]})")
        w = f"{worst[1][1]:.3g} (case {worst[0]})" if worst else "0"
        print(f"cmp {name}: {len(res)} cases: {same} bit-identical, {len(rnd)} differ in rounding only, "
              f"{len(st)} structurally; worst relative difference {w}")
        if st or (worst and worst[1][1] > args.tol):
            ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
