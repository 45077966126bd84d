"""``primo``: the cell on the command line (CANopen / CiA 402 over any python-can bus).

Exit status: 0 ok, 1 a run-time failure (bus, node, file), 2 bad arguments,
130 interrupted (Ctrl-C). Errors are one line ``primo CMD: message``.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys

from .common import CliError, add_bus_options, add_eds_options

EPILOG_BUS = ("The bus: --can simbus:PATH | socketcan:IFNAME, or python-can's -i/-c/-b "
              "(left out: CAN_INTERFACE, CAN_CHANNEL, CAN_BITRATE or ~/.canrc).")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="primo",
        description="Inspect and operate the primo cell over CAN: CANopen SDO/NMT, CiA 402 "
                    "drives, a live bus monitor, logs, plots, replay and a DBC of the PDOs.",
        epilog=EPILOG_BUS)
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND", required=True)

    def cmd(name, help_, desc=None):
        sp = sub.add_parser(name, help=help_, description=desc or help_, epilog=EPILOG_BUS)
        return sp

    s = cmd("sdo", "read or write an object of a node over SDO, typed by the node's EDS",
            "Read or write one object of NODE over SDO (expedited or segmented, as the size "
            "needs). OBJECT is INDEX[:SUB] in hex (6041, 0x1018:2) or a name from the EDS "
            "(\"Statusword\", \"Identity object:Product code\"). VALUE is parsed by the object's "
            "type: integers (decimal or 0x), floats, strings, hex bytes for domains. An abort "
            "prints its code and meaning.")
    s.add_argument("action", choices=["read", "write"])
    s.add_argument("node", metavar="NODE", help="node-ID 1..127")
    s.add_argument("object", metavar="INDEX[:SUB]|NAME")
    s.add_argument("value", metavar="VALUE", nargs="?")
    s.add_argument("--segmented", action="store_true", help="write segmented even if 4 bytes fit")
    s.add_argument("--timeout", type=float, default=1.0, help="SDO response timeout, s (default 1)")
    add_eds_options(s)
    add_bus_options(s)

    s = cmd("nmt", "send an NMT command to a node or to all, and wait for its heartbeat",
            "Send the NMT command to NODE (or all) and wait until the node's heartbeat "
            "(boot-up after a reset) shows the new state.")
    s.add_argument("command", choices=["start", "stop", "preop", "reset", "reset-comm"])
    s.add_argument("node", metavar="NODE|all")
    s.add_argument("--timeout", type=float, default=2.0,
                   help="how long to wait for the confirming heartbeat, s (default 2)")
    s.add_argument("--no-wait", action="store_true", help="send only")
    add_bus_options(s)

    s = cmd("scan", "which nodes answer, with their identity and device type",
            "Send an SDO read of 0x1000 to every node-ID (as canopen's NodeScanner does), "
            "then read the identity 0x1018 and the device name 0x1008 of each node that answered.")
    s.add_argument("--nodes", metavar="N[-M]", help="node-IDs to try (default 1-127)")
    s.add_argument("--timeout", type=float, default=0.5,
                   help="how long to collect answers, and the SDO timeout, s (default 0.5)")
    add_bus_options(s)

    s = cmd("drive", "CiA 402 operations of one drive: status, enable, disable, quick-stop, "
                     "fault-reset, mode MODE",
            "CiA 402 operations over SDO. status: the power state, the statusword bits, the "
            "mode, the error code and the last EMCY (0x1003), the following error. enable / "
            "disable / quick-stop walk the state machine (canopen's transition table) to "
            "OPERATION ENABLED / SWITCH ON DISABLED / QUICK STOP ACTIVE (and shutdown / switch-on "
            "to READY TO SWITCH ON / SWITCHED ON); fault-reset gives the "
            "rising edge of controlword bit 7; mode MODE writes 0x6060 (csp, csv, cst, ... or "
            "a number) and waits for 0x6061. A master that streams controlwords in RPDOs "
            "overrides what this writes.")
    s.add_argument("node", metavar="NODE")
    s.add_argument("operation", choices=["status", "enable", "disable", "quick-stop",
                                         "fault-reset", "mode", "shutdown", "switch-on"])
    s.add_argument("mode", metavar="MODE", nargs="?", help="for `mode`: csp, csv, cst, ... or a number")
    s.add_argument("--timeout", type=float, default=1.0, help="SDO response timeout, s (default 1)")
    s.add_argument("--wait", type=float, default=3.0,
                   help="how long the drive may take to reach the state or mode, s (default 3)")
    add_eds_options(s)
    add_bus_options(s)

    s = cmd("monitor", "live view of the bus: nodes, SYNC, PDOs in units, SDO, EMCY, 402, load",
            "A live, full-screen view of the bus (a plain line per event when the output is no "
            "terminal, or with --plain): NMT state and heartbeat age per node, the SYNC rate "
            "and jitter, PDOs decoded through the EDS and the active mapping to rad, rad/s, "
            "N m, N, mm, SDO transfers, EMCY with their meaning, the CiA 402 state and mode per "
            "drive, and the bus load (total and per ID) over a sliding window. Attaches to a "
            "running bus at any time; --input reads a log file instead.")
    from . import monitor
    monitor.add_arguments(s)
    add_eds_options(s)
    add_bus_options(s)

    s = cmd("log", "record the bus to a log file (.log candump, .asc, .blf, .trc, .csv, ...)",
            "Record every frame to FILE, in the format its extension names (python-can's "
            "writers: .log candump -L, .asc, .blf, .trc, .csv, .db, .mf4 where asammdf is "
            "installed, .txt). A progress line on stderr shows frames, duration and rate; "
            "Ctrl-C stops and closes the file cleanly. Timestamps are the bus's: a primo hub's bus "
            "clock (virtual or realtime), SocketCAN's kernel time; a primo bus is logged as interface "
            "simbus.")
    from . import logcmd
    logcmd.add_log_arguments(s)
    add_bus_options(s)

    s = cmd("replay", "play a log back onto a bus with its original timing",
            "Play LOG (any format python-can reads) back onto the bus, with the original gaps "
            "between frames (scaled by --speed). Frames are sent on the bus given; --map "
            "NAME=SPEC sends the frames logged on interface NAME to another bus, NAME=- drops "
            "them (e.g. --map tx=- replays only what the plant received).")
    logcmd.add_replay_arguments(s)
    add_bus_options(s)

    s = cmd("plot", "PNG plots of a candump log: per-axis set-points and actuals, states, EMCY",
            "From a candump log (primo-plant --log, primo log, candump -L): per axis the "
            "set-point (RPDO target position) and actual position, velocity, acceleration and "
            "jerk over time, the NMT and CiA 402 states and EMCY events on a timeline, and the "
            "MP switch instants from --events. Writes PNG files.")
    from . import plot
    plot.add_arguments(s)
    add_eds_options(s)

    s = cmd("dbc", "write a DBC (or KCD) of the active PDO layout, scaled to engineering units",
            "Write the PDO layout of the nodes as a DBC (.dbc) or KCD (.kcd) database, each "
            "mapped object a signal scaled to engineering units (rad, rad/s, N m, N, mm), for "
            "`cantools decode`, `cantools monitor`, `cantools plot`. The layout is read from "
            "the nodes over SDO (the active mapping) or, with --from-eds, taken from the EDS "
            "defaults (no bus needed).")
    from . import dbc
    dbc.add_arguments(s)
    add_eds_options(s)
    add_bus_options(s)
    return p


def _dispatch(ns: argparse.Namespace) -> int:
    if ns.cmd == "sdo":
        from .nodes import cmd_sdo
        return cmd_sdo(ns)
    if ns.cmd == "nmt":
        from .nodes import cmd_nmt
        return cmd_nmt(ns)
    if ns.cmd == "scan":
        from .nodes import cmd_scan
        return cmd_scan(ns)
    if ns.cmd == "drive":
        from .nodes import cmd_drive
        return cmd_drive(ns)
    if ns.cmd == "monitor":
        from .monitor import cmd_monitor
        return cmd_monitor(ns)
    if ns.cmd == "log":
        from .logcmd import cmd_log
        return cmd_log(ns)
    if ns.cmd == "replay":
        from .logcmd import cmd_replay
        return cmd_replay(ns)
    if ns.cmd == "plot":
        from .plot import cmd_plot
        return cmd_plot(ns)
    if ns.cmd == "dbc":
        from .dbc import cmd_dbc
        return cmd_dbc(ns)
    raise CliError(f"unknown command {ns.cmd}", 2)


def _sigterm(*_):
    raise KeyboardInterrupt()


def main(argv: list[str] | None = None) -> int:
    """The console script: signals as a command line tool wants them, then run()."""
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `primo monitor | head` ends quietly
    signal.signal(signal.SIGTERM, _sigterm)         # SIGTERM ends as Ctrl-C does
    signal.signal(signal.SIGINT, signal.default_int_handler)  # even if started with it ignored
    return run(argv)


def run(argv: list[str] | None = None) -> int:
    """Parses argv and runs the subcommand; the exit status (argparse exits 2 itself)."""
    import can  # here, not at the top: main() has its signal handlers before the slow imports

    # python-can and canopen log their own complaints; ours are the one error line
    logging.basicConfig(level=logging.CRITICAL)
    p = _parser()
    ns = p.parse_args(argv)
    try:
        return _dispatch(ns)
    except CliError as exc:
        print(f"primo {ns.cmd}: {exc}", file=sys.stderr)
        return exc.status
    except KeyboardInterrupt:
        print(f"primo {ns.cmd}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except can.CanError as exc:  # the bus went away or refused a frame mid-command
        print(f"primo {ns.cmd}: CAN error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"primo {ns.cmd}: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug of ours: still one line (PRIMO_DEBUG=1 shows the traceback)
        if os.environ.get("PRIMO_DEBUG"):
            raise
        print(f"primo {ns.cmd}: internal error: {type(exc).__name__}: {exc} "
              "(PRIMO_DEBUG=1 shows where)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
