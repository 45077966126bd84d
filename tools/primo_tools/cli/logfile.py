"""Reading log files with precise errors: candump -L (.log) line by line with
our own parser (a bad or cut-off line is named with its number), the other
formats through python-can's readers."""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import can

from ..cantext import parse_log_line
from .common import CliError


class LogTruncated(CliError):
    """The log ends in the middle of a line: everything before it was read."""


def read_log(path: str | Path) -> Iterator[can.Message]:
    """The messages of a log; CliError for a missing file, a file that is not
    a log, or (LogTruncated, after the complete lines) a cut-off last line."""
    p = Path(path)
    if not p.exists():
        raise CliError(f"no such log file: {p}")
    if p.is_dir():
        raise CliError(f"{p} is a directory, not a log file")
    suffix = p.suffix.lower()
    if suffix in (".log", ".candump", "") or suffix not in _PY_CAN_SUFFIXES:
        yield from _read_candump(p)
        return
    try:
        reader = can.LogReader(str(p))
    except Exception as exc:
        raise CliError(f"{p}: cannot read as {suffix} log: {exc}") from None
    n = 0
    try:
        for msg in reader:
            n += 1
            yield msg
    except CliError:
        raise
    except Exception as exc:
        raise CliError(f"{p}: not a valid {suffix} log after {n} frames: "
                       f"{type(exc).__name__}: {exc}") from None
    finally:
        stop = getattr(reader, "stop", None)
        if stop:
            stop()


_PY_CAN_SUFFIXES = {".asc", ".blf", ".csv", ".db", ".trc", ".mf4"}


def _read_candump(p: Path) -> Iterator[can.Message]:
    try:
        f = open(p, "rb")
    except OSError as exc:
        raise CliError(f"cannot open {p}: {exc.strerror}") from None
    with f:
        n = 0
        for lineno, raw in enumerate(f, 1):
            try:
                line = raw.decode("ascii")
            except UnicodeDecodeError:
                raise CliError(f"{p}:{lineno}: not a candump -L log (binary data)") from None
            if not line.strip():
                continue
            if not line.endswith("\n"):  # every writer ends its lines; a cut-off one may parse
                raise LogTruncated(f"{p}: truncated: line {lineno} is cut off "
                                   f"({len(raw)} bytes, no newline) after {n} frames")
            try:
                _, _, msg = parse_log_line(line)
            except ValueError as exc:
                if n == 0:
                    raise CliError(f"{p}:{lineno}: not a candump -L log: {exc}") from None
                raise CliError(f"{p}:{lineno}: {exc}") from None
            n += 1
            yield msg
        if n == 0:
            raise CliError(f"{p}: empty log (no frames)")
