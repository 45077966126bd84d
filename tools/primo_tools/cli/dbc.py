"""``primo dbc``: the PDO layout as a cantools database (DBC or KCD).

One message per enabled PDO (``N1_TPDO1`` at 0x181, sender ``N1`` for a
TPDO, ``MASTER`` for an RPDO), one signal per mapped object
(``N1_PositionActualValue``), little-endian at its bit position, scaled to
the units of decode.py — the same numbers `primo monitor` prints. The
layout comes from the nodes over SDO, from the EDS defaults (--from-eds), or
from a log's SDO traffic over the EDS defaults (--from-log).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import CliError
from .decode import fd_frame_length


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("output", metavar="FILE", help="output .dbc or .kcd (- for a DBC on stdout)")
    p.add_argument("--from-eds", action="store_true",
                   help="the EDS default mapping of every known node, without a bus")
    p.add_argument("--from-log", metavar="LOG", default=None,
                   help="the layout a log shows, without a bus: the EDS defaults, then every PDO "
                        "parameter its SDO transfers read back or wrote (the master's "
                        "configuration), as primo monitor --input follows it")
    p.add_argument("--nodes", metavar="N,M,...", default=None,
                   help="only these node-IDs (default every node with an EDS)")
    p.add_argument("--sdo-timeout", type=float, default=0.3,
                   help="SDO timeout per read of the mapping, s (default 0.3)")


def build_database(layout, nodes=None):
    import cantools
    from cantools.database.can import Database, Message, Node, Signal
    from cantools.database.conversion import LinearConversion

    messages = []
    senders = set()
    for cob in sorted(layout.pdos):
        pdo = layout.pdos[cob]
        if nodes is not None and pdo.node not in nodes:
            continue
        sender = f"N{pdo.node}" if pdo.kind == "TPDO" else "MASTER"
        senders.add(sender)
        sigs = []
        for f in pdo.fields:
            conv = LinearConversion(scale=f.scale, offset=0.0, is_float=f.is_float)
            sigs.append(Signal(name=f.signal, start=f.start, length=f.bits, byte_order="little_endian",
                               is_signed=f.signed, conversion=conv, unit=f.unit or None,
                               comment=f"0x{f.index:04X}:{f.sub:02X} {f.name}"))
        # the frame's length: a PDO of 25 bytes travels in a 32-byte CAN FD frame
        messages.append(Message(frame_id=cob, name=pdo.name, length=max(fd_frame_length(pdo.length), 1),
                                signals=sigs, senders=[sender], is_fd=pdo.length > 8,
                                comment=f"node {pdo.node} {pdo.kind}{pdo.num}"))
    if not messages:
        raise CliError("no PDO to write (no enabled PDO in the layout)")
    db = Database(messages=messages, nodes=[Node(n) for n in sorted(senders)])
    db.refresh()
    return db


def cmd_dbc(ns: argparse.Namespace) -> int:
    import cantools

    from .monitor import build_layout

    nodes = None
    if ns.nodes:
        from .common import parse_node
        nodes = {parse_node(x) for x in ns.nodes.split(",") if x.strip()}
    out = ns.output
    if out != "-" and Path(out).suffix.lower() not in (".dbc", ".kcd"):
        raise CliError(f'"{out}": the output must end in .dbc or .kcd', 2)
    if ns.from_eds and ns.from_log:
        raise CliError("--from-eds and --from-log exclude each other", 2)
    if ns.from_eds:
        layout = build_layout(ns)
    elif ns.from_log:
        from .logfile import read_log
        from .monitor import Traffic

        layout = build_layout(ns)
        tr = Traffic(layout, 1_000_000, 5_000_000, 1.0)
        for msg in read_log(ns.from_log):  # the SDO transfers alone: the layout follows them
            if not msg.is_extended_id and not msg.is_error_frame and 0x581 <= msg.arbitration_id <= 0x67F:
                tr.feed(msg)
        for n in layout.written:
            layout.source[n] = "log"
    else:
        import canopen

        from .common import close_network, open_bus
        bus, _ = open_bus(ns)
        net = canopen.Network(bus)
        net.connect()
        try:
            layout = build_layout(ns, net)
        finally:
            close_network(net)
        if not any(s == "sdo" for s in layout.source.values()):
            raise CliError("no node answered over SDO: is the plant running? "
                           "(--from-eds writes the EDS default layout without a bus)")
    db = build_database(layout, nodes)
    if out == "-":
        sys.stdout.write(db.as_dbc_string())
        return 0
    if Path(out).suffix.lower() == ".kcd":
        Path(out).write_text(db.as_kcd_string())
    else:
        Path(out).write_text(db.as_dbc_string())
    srcs = ", ".join(f"{n}:{s}" for n, s in sorted(layout.source.items())
                     if nodes is None or n in nodes)
    print(f"primo dbc: {len(db.messages)} messages, "
          f"{sum(len(m.signals) for m in db.messages)} signals -> {out} (layout {srcs})",
          file=sys.stderr)
    return 0
