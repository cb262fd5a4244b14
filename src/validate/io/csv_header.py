"""The header of a CSV file: its separator, cells, channel names and units, and which column
holds the time."""

from __future__ import annotations

import os
import re
from pathlib import Path

from validate.errors import FormatError
from validate.io.raw_bytes import open_binary
from validate.io.raw_bytes import size as raw_size

__all__ = [
    "HEADER_CELL",
    "column_index",
    "column_names",
    "header",
    "is_time_name",
    "separator",
    "time_index",
]

HEADER_CELL = re.compile(r"\s*(?P<name>.*?)\s*(?:[\[(](?P<unit>[^\])]*)[\])])?\s*")
"""A header cell: the channel's name, then its unit in brackets or parentheses."""
_TIME_NAMES = {"t", "time", "zeit", "temps", "tiempo", "x"}


def is_time_name(name: str) -> bool:
    """A header name that says "time": ``t``, ``time``, ``zeit``, ..., or one that holds
    ``time`` or ``stamp`` (``timestamp``, ``loggingTime``, ``Time_ms``)."""
    low = name.strip().strip('"').lower()
    return low in _TIME_NAMES or "time" in low or "stamp" in low


def separator(line: str) -> str | None:
    """The separator of a header line: ``;``, tab or ``,`` (the first of them found)."""
    for sep in (";", "\t", ","):
        if sep in line:
            return sep
    return None


def _read_header(path: Path) -> tuple[str, str]:
    with open_binary(path) as fh:
        raw = fh.readline()
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(encoding).rstrip("\r\n"), encoding
        except UnicodeDecodeError:
            continue
    msg = f"{path}: line 1: the header is neither UTF-8 nor cp1252 text"  # pragma: no cover
    raise FormatError(msg)


def _names_and_units(path: Path, header: str, sep: str) -> tuple[list[str], list[str], list[str]]:
    cells = [c.strip().strip('"') for c in header.split(sep)]
    if len(cells) < 2:
        msg = f"{path}: line 1: expected a time column and at least one channel"
        raise FormatError(msg)
    parsed = [HEADER_CELL.fullmatch(c) for c in cells]
    names = [m.group("name").strip() if m else c for m, c in zip(parsed, cells, strict=True)]
    units = [(m.group("unit") or "").strip() if m else "" for m in parsed]
    return cells, names, units


def column_index(path: Path, what: str, wanted: str, cells: list[str], names: list[str]) -> int:
    """The index of the column named ``wanted`` (its name or its whole header cell); an
    error naming ``what`` asked for it when there is none, or several."""
    for candidates in (names, cells):
        if candidates.count(wanted) > 1:
            msg = f"{path}: line 1: {what} {wanted!r} names {candidates.count(wanted)} columns"
            raise FormatError(msg)
        if wanted in candidates:
            return candidates.index(wanted)
    msg = f"{path}: line 1: no column {wanted!r} ({what}); the header holds " + ", ".join(
        map(repr, names)
    )
    raise FormatError(msg)


def header(path: Path) -> tuple[str, list[str], list[str], list[str]]:
    """The separator, the header cells, their names and their units.

    Raises
    ------
    FormatError
        For an empty file or a first line that is not a header of separated cells.
    """
    if raw_size(path) == 0:
        msg = f"{path}: the file is empty"
        raise FormatError(msg)
    line, _ = _read_header(path)
    sep = separator(line)
    if sep is None:
        msg = f"{path}: line 1: expected a header of cells separated by ',', ';' or tab"
        raise FormatError(msg)
    return (sep, *_names_and_units(path, line, sep))


def column_names(path: str | os.PathLike[str], time_column: str | None = None) -> list[str]:
    """The names of the data columns in a CSV file's header (the time column left out).

    Raises
    ------
    FormatError
        For a header that is not one (the first checks of
        :func:`validate.io.csv_timed.read_table`).
    """
    path = Path(path)
    _, cells, names, _ = header(path)
    it = time_index(path, time_column, cells, names)
    return [name for j, name in enumerate(names) if j != it]


def time_index(path: Path, time_column: str | None, cells: list[str], names: list[str]) -> int:
    """The time column: ``time_column``, else the first column -- which must then be a time
    when another column is one (``sample;timestamp;...`` is not read as samples per second)."""
    if time_column is not None:
        return column_index(path, "time_column", time_column, cells, names)
    others = [n for n in names[1:] if is_time_name(n)]
    if not is_time_name(names[0]) and others:
        msg = (
            f"{path}: line 1: the first column {names[0]!r} is not a time but {others[0]!r} "
            f"is: set time_column = {others[0]!r}"
        )
        raise FormatError(msg)
    return 0
