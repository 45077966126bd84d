#!/usr/bin/env python3
"""Compares two streams of the firmware vectors (tests/target/fw_vec.h):

    fw_vec_cmp.py [--tol R] [--tol-abs A] [--show N] REF.bin TARGET.bin

Per suite (kin, mp, co) one line

    cmp kin: N cases: S bit-identical, R differ in rounding only, X structurally; worst relative difference W (case K); worst absolute difference of ill-conditioned values V (case K)

A case is bit-identical when every item is: integers and byte strings
equal, doubles equal bit for bit (any NaN equals any NaN: the targets' default
NaNs differ in sign). It differs structurally when the items' kinds or count
differ, an integer or a byte string differs, or a double differs in class
(NaN, infinite, finite); otherwise in rounding only, by the relative
difference |x - y| / max(|x|, |y|, 1) (absolute below 1) of its doubles
('d' items) and the absolute difference of its ill-conditioned doubles ('a'
items, e.g. a smallest singular value that is zero up to rounding). Exit
status 0 when the case lists match, nothing differs structurally, every
relative difference is <= R and every absolute one <= A (defaults 0:
bit-identical), 1 otherwise, 2 on bad use or a malformed stream.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys

SUITES = {1: "kin", 2: "mp", 3: "co"}


class Malformed(Exception):
    pass


def items(data: bytes):
    """(offset, tag, value) of every item of a stream: 'C' (suite, case),
    'i' int, 'd' / 'a' the double's 8 bytes, 's' bytes."""
    i, n = 0, len(data)
    while i < n:
        t = chr(data[i])
        size = {"C": 6, "i": 5, "d": 9, "a": 9, "s": 3}.get(t)
        if size is None:
            raise Malformed(f"unknown item tag 0x{data[i]:02x} at byte {i}")
        if t == "s" and i + 3 <= n:
            size += struct.unpack_from("<H", data, i + 1)[0]
        if i + size > n:
            raise Malformed(f"truncated item '{t}' at byte {i}")
        if t == "C":
            v = (data[i + 1], struct.unpack_from("<I", data, i + 2)[0])
        elif t == "i":
            v = struct.unpack_from("<i", data, i + 1)[0]
        elif t == "s":
            v = data[i + 3:i + size]
        else:
            v = data[i + 1:i + 9]
        yield i, t, v
        i += size


def cases(data: bytes):
    """(suite, index, items) per case; an item is (kind, value)."""
    cur = None
    for off, t, v in items(data):
        if t == "C":
            if cur is not None:
                yield cur
            cur = (v[0], v[1], [])
        elif cur is None:
            raise Malformed(f"item before the first case at byte {off}")
        else:
            cur[2].append((t, v))
    if cur is not None:
        yield cur


def compare_case(a, b):
    """None (identical), ('struct', what) or ('round', worst relative, its
    item, worst absolute of the 'a' items)."""
    if len(a) != len(b):
        return ("struct", f"{len(a)} items against {len(b)}")
    worst, where, worst_abs, differ = 0.0, -1, 0.0, False
    for k, ((ka, va), (kb, vb)) in enumerate(zip(a, b)):
        if ka != kb:
            return ("struct", f"item {k}: {ka} against {kb}")
        if va == vb:
            continue
        if ka not in ("d", "a"):
            return ("struct", f"item {k} ({ka}): {va!r} against {vb!r}")
        x, y = struct.unpack("<d", va)[0], struct.unpack("<d", vb)[0]
        if math.isnan(x) and math.isnan(y):
            continue
        if math.isnan(x) or math.isnan(y) or math.isinf(x) or math.isinf(y):
            return ("struct", f"item {k}: {x!r} against {y!r}")
        differ = True
        if ka == "a":
            worst_abs = max(worst_abs, abs(x - y))
            continue
        rel = abs(x - y) / max(abs(x), abs(y), 1.0)
        if rel > worst or where < 0:
            worst, where = rel, k
    if not differ:
        return None
    return ("round", worst, where, worst_abs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tol", type=float, default=0.0, help="relative, of the doubles")
    ap.add_argument("--tol-abs", type=float, default=0.0, help="absolute, of the ill-conditioned doubles")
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
        worst_abs = max(rnd, key=lambda x: x[1][3], default=None)
        for i, r in (st + sorted(rnd, key=lambda x: -x[1][1]))[: args.show]:
            if r[0] == "struct":
                print(f"{name} case {i}: differs structurally: {r[1]}")
            elif r[2] >= 0:
                print(f"{name} case {i}: relative difference {r[1]:.3g} (item {r[2]}), "
                      f"absolute of ill-conditioned values {r[3]:.3g}")
            else:
                print(f"{name} case {i}: absolute difference of ill-conditioned values {r[3]:.3g}")
        w = f"{worst[1][1]:.3g} (case {worst[0]})" if worst and worst[1][1] > 0 else "0"
        wa = f"{worst_abs[1][3]:.3g} (case {worst_abs[0]})" if worst_abs and worst_abs[1][3] > 0 else "0"
        print(f"cmp {name}: {len(res)} cases: {same} bit-identical, {len(rnd)} differ in rounding only, "
              f"{len(st)} structurally; worst relative difference {w}; "
              f"worst absolute difference of ill-conditioned values {wa}")
        if st or (worst and worst[1][1] > args.tol) or (worst_abs and worst_abs[1][3] > args.tol_abs):
            ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
