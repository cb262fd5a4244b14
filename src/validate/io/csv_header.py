"""The header of a CSV file: its separator, cells, channel names and units, and which column
holds the time.

The header is the first line, or the second after a separator line ``sep=;`` (``sep=,``,
``sep=<tab>``), which Excel writes first in a CSV it saves for another locale and reads back
as the file's separator; the separator is then the one that line names.
"""

from __future__ import annotations

import csv
import dataclasses
import os
import re
from pathlib import Path

from validate.errors import FormatError
from validate.io.raw_bytes import open_binary
from validate.io.raw_bytes import size as raw_size

__all__ = [
    "HEADER_CELL",
    "SEPARATORS",
    "CsvHeader",
    "column_index",
    "column_names",
    "header",
    "is_time_name",
    "separator",
    "separator_line",
    "time_index",
    "unit_in_time_name",
]

SEPARATORS = (";", "\t", ",")
"""The separators a header may use, in the order :func:`separator` looks for them."""

HEADER_CELL = re.compile(r"\s*(?P<name>.*?)\s*(?:[\[(](?P<unit>[^\])]*)[\])])?\s*")
"""A header cell: the channel's name, then its unit in brackets or parentheses."""
_TIME_NAMES = {"t", "time", "zeit", "temps", "tiempo", "x"}


def is_time_name(name: str) -> bool:
    """A header name that says "time": ``t``, ``time``, ``zeit``, ..., or one that holds
    ``time`` or ``stamp`` (``timestamp``, ``loggingTime``, ``Time_ms``)."""
    low = name.strip().strip('"').lower()
    return low in _TIME_NAMES or "time" in low or "stamp" in low


_SEPARATOR_LINE = re.compile(r'"?sep=(?P<sep>.?)"?(?P=sep)*\s*', re.IGNORECASE)
"""``sep=;``, quoted, in capitals, or padded with the separator by a spreadsheet (``sep=;;``)."""


@dataclasses.dataclass(frozen=True)
class CsvHeader:
    """The header line of a CSV file.

    Attributes
    ----------
    sep : str
        The separator: ``;``, tab or ``,``.
    cells : list of str
        The header's cells, stripped of blanks and quotes.
    names, units : list of str
        Each cell's channel name and unit (``""`` where the cell gives none).
    line : int
        The header's line in the file: 1, or 2 after a ``sep=`` line; the data begins on the
        next.
    """

    sep: str
    cells: list[str]
    names: list[str]
    units: list[str]
    line: int = 1


_NAME_UNIT = re.compile(
    r".*?[_\s.-](?P<unit>ms|msec|millis|milliseconds|s|sec|secs|seconds|us|usec|micros|ns|nanos)",
    re.IGNORECASE,
)
_NAME_UNITS = {"ms": "ms", "msec": "ms", "millis": "ms", "milliseconds": "ms", "s": "s",
               "sec": "s", "secs": "s", "seconds": "s", "us": "us", "usec": "us",
               "micros": "us", "ns": "ns", "nanos": "ns"}  # fmt: skip


def unit_in_time_name(name: str) -> str:
    """The unit a time column's name ends with after ``_``, ``-``, ``.`` or a blank
    (``Time_ms``, ``timestamp_ms``, ``time-s``, ``t_ns``: ``"ms"``, ``"ms"``, ``"s"``,
    ``"ns"``), ``""`` for none (``time``, ``loggingTime``)."""
    match = _NAME_UNIT.fullmatch(name.strip())
    return "" if match is None else _NAME_UNITS[match.group("unit").lower()]


def separator(line: str) -> str | None:
    """The separator of a header line: ``;``, tab or ``,`` (the first of them found)."""
    outside = _QUOTED.sub("", line)  # a separator inside a quoted cell does not count
    for sep in SEPARATORS:
        if sep in outside:
            return sep
    return None


_QUOTED = re.compile(r'"[^"]*"')
"""A quoted cell (``"acc, z [g]"``), whose separators are text."""


def separator_line(line: str) -> str | None:
    """The separator that an Excel separator line names (``sep=;`` gives ``";"``, also
    quoted or in capitals), None for any other line; ``""`` for a separator line whose
    separator is none of :data:`SEPARATORS`."""
    match = _SEPARATOR_LINE.fullmatch(line)
    if match is None:
        return None
    sep = match.group("sep")
    return sep if sep in SEPARATORS else ""


def _decoded(path: Path, raw: bytes, number: int) -> str:
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(encoding).rstrip("\r\n")
        except UnicodeDecodeError:
            continue
    msg = f"{path}: line {number}: the header is neither UTF-8 nor cp1252 text"  # pragma: no cover
    raise FormatError(msg)


def _names_and_units(
    path: Path, header: str, sep: str, number: int
) -> tuple[list[str], list[str], list[str]]:
    # quoted cells may hold the separator (was: split there, "expected 3 values, found 2")
    split = next(csv.reader([header], delimiter=sep)) if '"' in header else header.split(sep)
    cells = [c.strip().strip('"') for c in split]
    if len(cells) < 2:
        msg = f"{path}: line {number}: expected a time column and at least one channel"
        raise FormatError(msg)
    parsed = [HEADER_CELL.fullmatch(c) for c in cells]
    names = [m.group("name").strip() if m else c for m, c in zip(parsed, cells, strict=True)]
    units = [(m.group("unit") or "").strip() if m else "" for m in parsed]
    return cells, names, units


def column_index(path: Path, what: str, wanted: str, head: CsvHeader) -> int:
    """The index of the column named ``wanted`` (its name or its whole header cell); an
    error naming ``what`` asked for it when there is none, or several."""
    for candidates in (head.names, head.cells):
        if candidates.count(wanted) > 1:
            msg = (
                f"{path}: line {head.line}: {what} {wanted!r} names "
                f"{candidates.count(wanted)} columns"
            )
            raise FormatError(msg)
        if wanted in candidates:
            return candidates.index(wanted)
    msg = f"{path}: line {head.line}: no column {wanted!r} ({what}); the header holds " + (
        ", ".join(map(repr, head.names))
    )
    raise FormatError(msg)


def header(path: Path) -> CsvHeader:
    """The header: its separator, cells, their names and units, and its line.

    Raises
    ------
    FormatError
        For an empty file, a separator line naming another separator, or a header line that
        is not one of separated cells.
    """
    if raw_size(path) == 0:
        msg = f"{path}: the file is empty"
        raise FormatError(msg)
    with open_binary(path) as fh:
        line = _decoded(path, fh.readline(), 1)
        if "\r" in line:  # readline splits at LF only
            msg = (
                f"{path}: line 1: the lines end in CR alone (an old Mac export): save the file "
                "with LF or CRLF line ends"
            )
            raise FormatError(msg)
        given = separator_line(line)
        if given == "":
            msg = f"{path}: line 1: {line[:40]!r} names a separator other than ',', ';' or tab"
            raise FormatError(msg)
        if given is not None:
            line = _decoded(path, fh.readline(), 2)
    number = 1 if given is None else 2
    sep = given or separator(line)
    if sep is None:
        msg = f"{path}: line {number}: expected a header of cells separated by ',', ';' or tab"
        raise FormatError(msg)
    return CsvHeader(sep, *_names_and_units(path, line, sep, number), line=number)


def column_names(path: str | os.PathLike[str], time_column: str | None = None) -> list[str]:
    """The names of the data columns in a CSV file's header (the time column left out).

    Raises
    ------
    FormatError
        For a header that is not one (the first checks of
        :func:`validate.io.csv_timed.read_table`).
    """
    path = Path(path)
    head = header(path)
    it = time_index(path, time_column, head)
    return [name for j, name in enumerate(head.names) if j != it]


def time_index(path: Path, time_column: str | None, head: CsvHeader) -> int:
    """The time column: ``time_column``, else the first column -- which must then be a time
    when another column is one (``sample;timestamp;...`` is not read as samples per second)."""
    if time_column is not None:
        return column_index(path, "time_column", time_column, head)
    names = head.names
    others = [n for n in names[1:] if is_time_name(n)]
    if not is_time_name(names[0]) and others:
        msg = (
            f"{path}: line {head.line}: the first column {names[0]!r} is not a time but "
            f"{others[0]!r} is: set time_column = {others[0]!r}"
        )
        raise FormatError(msg)
    return 0
