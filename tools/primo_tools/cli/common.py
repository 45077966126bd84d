"""What every ``primo`` subcommand shares: the bus options, opening the bus,
the node's object dictionary, the one error type.

The bus is chosen the way python-can's own tools choose it
(``-i/--interface``, ``-c/--channel``, ``-b/--bitrate``; left out, they come
from ``CAN_INTERFACE``/``CAN_CHANNEL``/``CAN_BITRATE`` or ``~/.canrc``) or as
our C tools do it, ``--can SPEC`` (``simbus:PATH`` = interface ``primo``,
``socketcan:IFNAME``).
"""

from __future__ import annotations

import argparse
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import can
import can.cli


#: the repository's shipped EDS files (tools/primo_tools/cli -> repo root)
REPO = Path(__file__).resolve().parents[3]
EDS_DIR = REPO / "plant" / "eds"

#: default node layout of primo-plant (plant/main/README.md)
DEFAULT_EDS = {
    **{n: "primo-drive.eds" for n in range(1, 7)},
    16: "primo-ft.eds",
    17: "primo-dist.eds",
    18: "primo-io.eds",    # CiA 401 I/O: the gripper, the conveyor's signals
    19: "primo-enc.eds",   # CiA 406 encoder of the conveyor
}


class CliError(Exception):
    """A failure the user gets as one line ``primo CMD: message`` and exit 1."""

    def __init__(self, message: str, status: int = 1) -> None:
        super().__init__(message)
        self.status = status


def add_bus_options(p: argparse.ArgumentParser) -> None:
    """python-can's bus arguments plus ``--can SPEC``."""
    can.cli.add_bus_arguments(p)
    g = p.add_argument_group("primo")
    g.add_argument("--can", metavar="SPEC", dest="can_spec", default=None,
                   help="the bus as the C tools name it: simbus:PATH (interface primo, a "
                        "primo-bus socket) or socketcan:IFNAME; overrides -i/-c")


def add_eds_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--eds", metavar="[NODE=]FILE", action="append", default=[],
                   help="object dictionary of NODE (or of every node given) from FILE; "
                        f"default: primo-plant's nodes 1-6, 16-19 from {EDS_DIR}")


@dataclass
class BusConfig:
    interface: str
    channel: Any
    bitrate: Optional[int]
    extra: dict

    def describe(self) -> str:
        return f"{self.interface} channel {self.channel}"


def parse_can_spec(spec: str) -> tuple[str, str]:
    m = re.fullmatch(r"(simbus|socketcan|loopback):(.+)", spec)
    if not m:
        raise CliError(f'bad --can "{spec}" (expected simbus:PATH or socketcan:IFNAME)', 2)
    kind, rest = m.groups()
    if kind == "loopback":
        raise CliError(f'--can {spec}: the loopback bus lives inside one process; '
                       'use simbus:PATH or socketcan:IFNAME', 2)
    return ("primo" if kind == "simbus" else "socketcan"), rest


NO_INTERFACE = ("no CAN interface given: use --can SPEC or -i INTERFACE -c CHANNEL "
                "(or set CAN_INTERFACE/CAN_CHANNEL, or ~/.canrc)")


def bus_config(ns: argparse.Namespace) -> BusConfig:
    """The interface, channel and bit rate asked for, with python-can's
    fallbacks (environment, ~/.canrc) for what was left out."""
    given: dict[str, Any] = {}
    if getattr(ns, "can_spec", None):
        given["interface"], given["channel"] = parse_can_spec(ns.can_spec)
    else:
        for k in ("interface", "channel"):
            if k in ns:
                given[k] = getattr(ns, k)
    for k in ("bitrate", "fd", "data_bitrate", "timing"):
        if k in ns:
            given[k] = getattr(ns, k)
    if "bus_kwargs" in ns:
        given.update(ns.bus_kwargs)
    try:
        cfg = can.util.load_config(config=given)
    except can.CanInterfaceNotImplementedError as exc:
        if '"None"' in str(exc) or "''" in str(exc):
            raise CliError(NO_INTERFACE, 2) from None
        raise CliError(f"unknown CAN interface: {exc}", 2) from None
    except (ValueError, KeyError) as exc:
        raise CliError(f"bad CAN configuration: {exc}", 2) from None
    if not cfg.get("interface"):
        raise CliError(NO_INTERFACE, 2)
    cfg = dict(cfg)
    interface = cfg.pop("interface")
    channel = cfg.pop("channel", None)
    bitrate = cfg.pop("bitrate", None)
    return BusConfig(interface, channel, bitrate, cfg)


def open_bus(ns: argparse.Namespace, **kwargs: Any) -> tuple[can.BusABC, BusConfig]:
    """Opens the bus; a CliError naming the interface and the cause if it cannot."""
    bc = bus_config(ns)
    if bc.channel is None:
        raise CliError(f"interface {bc.interface} needs a channel: -c CHANNEL or --can SPEC", 2)
    if bc.interface == "primo" and not os.path.exists(str(bc.channel).removeprefix("simbus:")):
        raise CliError(f"bus not running: no primo-bus socket at {bc.channel} "
                       "(start build/bin/primo-bus --socket PATH)")
    args = dict(bc.extra)
    args.update(kwargs)
    if bc.bitrate is not None:
        args["bitrate"] = bc.bitrate
    try:
        bus = can.Bus(interface=bc.interface, channel=bc.channel, **args)
    except can.CanInterfaceNotImplementedError as exc:
        raise CliError(f"interface {bc.interface} not available: {exc}") from None
    except (can.CanError, OSError, ValueError, TypeError) as exc:
        msg = str(exc) or type(exc).__name__
        if bc.interface == "socketcan" and isinstance(exc, OSError) and exc.errno == 19:
            msg = f"no such network interface {bc.channel!r}"
        elif bc.interface == "socketcan" and "No such device" in msg:
            msg = f"no such network interface {bc.channel!r}"
        elif bc.interface == "socketcan" and ("Address family not supported" in msg or
                                              "[Errno 97]" in msg):
            msg = "this kernel has no SocketCAN (use the primo bus: --can simbus:PATH)"
        raise CliError(f"cannot open {bc.describe()}: {msg}") from None
    return bus, bc


def close_network(net) -> None:
    """canopen's disconnect re-raises what the receive thread met; that is
    reported where it happened, so here it is only a closed bus."""
    try:
        net.disconnect()
    except Exception:
        try:
            if net.bus is not None:
                net.bus.shutdown()
        except Exception:
            pass


def bus_bitrate(bus: can.BusABC, bc: BusConfig) -> int:
    """Nominal bit rate of the bus: the primo hub's own, the one asked for,
    or 1 Mbit/s (the classic profile's)."""
    return int(getattr(bus, "hub_bitrate", 0) or bc.bitrate or 1_000_000)


def bus_data_bitrate(bus: can.BusABC, bc: BusConfig) -> int:
    return int(getattr(bus, "hub_data_bitrate", 0) or bc.extra.get("data_bitrate") or 5_000_000)


def parse_node(text: str, allow_all: bool = False) -> int:
    """A CANopen node-ID 1..127 (decimal or 0x hex); 0 for ``all``."""
    if allow_all and text.lower() == "all":
        return 0
    try:
        n = int(text, 0)
    except ValueError:
        raise CliError(f'bad node "{text}" (expected a node-ID 1..127'
                       + (' or "all")' if allow_all else ")"), 2) from None
    if not 1 <= n <= 127:
        raise CliError(f"node-ID {n} out of range 1..127", 2)
    return n


def eds_map(ns: argparse.Namespace) -> dict[int, Path]:
    """Node-ID -> EDS path, the defaults overridden by --eds."""
    out = {n: EDS_DIR / f for n, f in DEFAULT_EDS.items()}
    for item in getattr(ns, "eds", []) or []:
        if "=" in item:
            node_s, path = item.split("=", 1)
            out[parse_node(node_s)] = Path(path)
        else:
            out = {n: Path(item) for n in out}
            out["*"] = Path(item)  # type: ignore[index]
    return out


def eds_for(ns: argparse.Namespace, node: int) -> Path:
    m = eds_map(ns)
    p = m.get(node) or m.get("*")  # type: ignore[call-overload]
    if p is None:
        raise CliError(f"unknown node {node}: primo-plant has nodes 1-6, 16-19; "
                       f"give its EDS with --eds {node}=FILE")
    if not p.is_file():
        raise CliError(f"EDS of node {node} missing: {p}")
    return p


_OD_CACHE: dict[tuple[str, int], Any] = {}


def load_od(path: Path, node: int):
    """The canopen ObjectDictionary of an EDS for one node ($NODEID resolved)."""
    import canopen

    key = (str(path), node)
    if key not in _OD_CACHE:
        try:
            _OD_CACHE[key] = canopen.import_od(str(path), node)
        except Exception as exc:  # canopen raises what configparser and int() raise
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise CliError(f"cannot read EDS {path}: {first}") from None
    return _OD_CACHE[key]
