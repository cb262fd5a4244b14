"""The time stamps and columns of a CSV file as logged: :func:`read_table` reads them (possibly
irregular, clock times unwrapped), :func:`uniform_rate` checks that they are evenly spaced.
:mod:`validate.io.csv_table` is the format's reader; :mod:`validate.campaign.recording` applies
a run's reader keys (window, gaps, resampling) to the table.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from validate.errors import FormatError
from validate.io._common import convert_to_si, load_table, round_sample_rate
from validate.io.csv_header import column_index, header, time_index, unit_in_time_name
from validate.io.raw_bytes import open_binary, open_text
from validate.io.timed import TimedColumn, TimedTable
from validate.io.timestamps import (
    TimeFormat,
    describe_stamp,
    numeric_seconds,
    parse_clock,
    time_format,
    unwrap_midnight,
)
from validate.limits import check_duration, check_sample_rate, check_start_time
from validate.units import normalise_unit, to_si

__all__ = ["STEP_TOLERANCE", "TimedColumn", "TimedTable", "read_table", "uniform_rate"]

STEP_TOLERANCE = 0.01
"""Largest allowed deviation of a time step from the mean step, as a fraction of the step."""

_RESAMPLE_HINT = "; irregular time stamps need resample = FS (Hz) in the run (--resample FS)"


def _time_format(
    path: Path, given: str | None, header_unit: str, column: int, line: int
) -> TimeFormat:
    if given is None:
        conversion = to_si(header_unit or "s")
        if conversion.quantity != "time":
            msg = (
                f"{path}: line {line}: column {column} must be the time in s or ms, found unit "
                f"{header_unit!r} (or set time_format)"
            )
            raise FormatError(msg)
        return time_format("ms" if conversion.scale == 1e-3 else "s")
    try:
        fmt = time_format(given)
    except FormatError as exc:
        raise FormatError(f"{path}: {exc}") from None
    if header_unit and fmt.kind in ("s", "ms") and to_si(header_unit).si == "s":
        written = "ms" if to_si(header_unit).scale == 1e-3 else "s"
        if written != fmt.kind:
            msg = (
                f"{path}: line {line}: the time column's header says {header_unit!r} but "
                f"time_format is {given!r}"
            )
            raise FormatError(msg)
    return fmt


def read_table(
    path: str | os.PathLike[str],
    *,
    unit: str | None = None,
    units: Mapping[str, str] | None = None,
    time_column: str | None = None,
    time_format: str | None = None,
    missing_ok: frozenset[str] = frozenset(),
) -> TimedTable:
    """Read a CSV file's time stamps and data columns as logged.

    Parameters
    ----------
    path : path-like
        The file.
    unit : str, optional
        Unit of the channels whose header cell names none and ``units`` does not list.
    units : mapping of str to str, optional
        Unit per column name (``{"gFx": "g", "speed": "m/s"}``); a column whose header gives
        another unit is an error.
    time_column : str, optional
        Name of the time column (default: the first column).
    time_format : str, optional
        ``"s"``, ``"ms"``, ``"unix"`` or a strptime pattern (:func:`validate.io.timestamps.
        time_format`); default: the header's unit (s or ms), else seconds.
    missing_ok : frozenset of str
        Columns where a cell may be missing (NaN there): a speed that was not available.

    Returns
    -------
    TimedTable
        Time in s (clock times unwrapped past midnight), columns in SI. The time is not
        checked for order or evenness here.

    Raises
    ------
    FormatError
        Naming the file and the line: a malformed header, an unknown column in
        ``time_column`` or ``units``, a channel without a unit, a data line with the wrong
        number of values or a non-number, a time stamp that does not match ``time_format``,
        fewer than two rows.
    """
    path = Path(path)
    head = header(path)
    sep, cells, names, header_units = head.sep, head.cells, head.names, head.units
    first = head.line + 1  # the first data line
    it = time_index(path, time_column, head)
    # a time column's unit in brackets, else in its name ("Time_ms"; was: read as seconds)
    time_unit = header_units[it] or unit_in_time_name(names[it])
    fmt = _time_format(path, time_format, time_unit, it + 1, head.line)
    given = dict(units or {})
    for name in given:
        index = column_index(path, "units", name, head)
        if index == it:
            msg = f"{path}: line {head.line}: units names the time column {name!r}; set time_format"
            raise FormatError(msg)
    unnamed = _trailing_unnamed(cells)
    missing = frozenset(
        column_index(path, "a column with missing values", n, head) for n in missing_ok
    )
    missing |= unnamed
    decimal_comma = sep != "," and _first_data_has_comma(
        path, sep, it if not fmt.numeric else -1, skip=head.line
    )
    values, text = load_table(
        path,
        skip=head.line,
        ncols=len(cells),
        sep=sep,
        decimal_comma=decimal_comma,
        missing_ok=missing,
        text_column=None if fmt.numeric else it,
        names=names,
    )
    if values.shape[0] < 2:
        msg = f"{path}: needs at least two data rows, found {values.shape[0]}"
        raise FormatError(msg)
    for j in sorted(unnamed):
        filled = np.flatnonzero(~np.isnan(values[:, j]))
        if filled.size:
            msg = (
                f"{path}: line {int(filled[0]) + first}: a value in column {j + 1}, which the "
                "header leaves unnamed"
            )
            raise FormatError(msg)
    time, origin, meta = _time(path, fmt, values[:, it], text, it, first)
    meta["time_column"] = names[it]
    columns = [
        _column(path, head.line, j, names[j], header_units[j], given, unit, values[:, j])
        for j in range(len(cells))
        if j != it and j not in unnamed
    ]
    _check_unit_used(path, head.line, unit, columns)
    meta.update(separator=sep, decimal_comma=decimal_comma)
    if head.line > 1:
        meta["separator_line"] = True
    return TimedTable(
        path=path,
        time=time,
        origin=origin,
        time_format=fmt,
        time_name=names[it],
        columns=tuple(columns),
        meta=meta,
        first_line=first,
    )


def _check_unit_used(path: Path, line: int, unit: str | None, columns: list[TimedColumn]) -> None:
    """Refuse a ``unit`` that no column takes (each has its own in the header or ``units``)
    and that none of them is in: the engineer's word on the channel's unit would be dropped
    for the header's (was: a channel in g that the header called m/s2, ``unit = "g"``, read as
    m/s^2 without a word, the peak 9.8x low)."""
    if not unit or any(c.meta["unit_source"] == "caller" for c in columns):
        return
    own = [str(c.meta["original_unit"]) for c in columns]
    if normalise_unit(unit) in {normalise_unit(u) for u in own}:
        return
    stated = ", ".join(f"{c.name[:40]!r} in {u!r}" for c, u in zip(columns, own, strict=True))
    msg = (
        f"{path}: line {line}: unit {unit!r} applies to no column: the header gives each its "
        f"own ({stated[:200]}); correct the header or drop unit"
    )
    raise FormatError(msg)


def _time(
    path: Path, fmt: TimeFormat, numbers: np.ndarray, text: Any, index: int, first: int
) -> tuple[np.ndarray, float, dict[str, Any]]:
    """Each row's time in the record's own seconds, the first stamp, and what to record."""
    meta: dict[str, Any] = {"time_format": fmt.text}
    if fmt.numeric:
        where = f"{path}: column {index + 1} (time)"
        scale = 1e-3 if fmt.kind == "ms" else 1.0
        seconds = convert_to_si(numbers, scale, 0.0, where)
        if fmt.kind == "unix":
            try:
                numeric_seconds(seconds, fmt, first_line=first)
            except FormatError as exc:
                raise FormatError(f"{where}: {exc}") from None
        if fmt.kind != "unix":
            return seconds, 0.0, meta
        origin = float(seconds[0])
        meta["first_stamp"] = describe_stamp(origin, fmt, 0.0)
        return seconds - origin, origin, meta
    parsed = parse_clock(text, fmt)
    if parsed.bad is not None:
        shown = text[parsed.bad].as_py()
        msg = (
            f"{path}: line {parsed.bad + first}: time {str(shown)[:40]!r} does not match "
            f"time_format {fmt.text!r}"
        )
        raise FormatError(msg)
    seconds, wraps = (parsed.seconds, 0) if fmt.has_date else unwrap_midnight(parsed.seconds)
    origin = float(seconds[0])
    meta.update(first_stamp=str(text[0].as_py()), midnight_wraps=wraps)
    return seconds - origin, origin, meta


def _trailing_unnamed(cells: list[str]) -> frozenset[int]:
    """The empty cells that end the header: a separator after the last name (``time;az;``),
    as many exports write on every line. Their columns must be empty in every data line."""
    count = len(cells) - len(list(itertools.dropwhile(lambda c: not c, reversed(cells))))
    return frozenset(range(len(cells) - count, len(cells)))


def _column(
    path: Path,
    line: int,
    j: int,
    name: str,
    header_unit: str,
    given: dict[str, str],
    unit: str | None,
    values: np.ndarray,
) -> TimedColumn:
    listed = given.get(name)
    if header_unit and listed is not None and normalise_unit(listed) != normalise_unit(header_unit):
        msg = (
            f"{path}: line {line}: column {j + 1} ({name!r}) says {header_unit!r} in the header "
            f"but units gives {listed!r}"
        )
        raise FormatError(msg)
    channel_unit = header_unit or (listed if listed is not None else (unit or ""))
    source = "header" if header_unit else ("units" if listed is not None else "caller")
    if not channel_unit and listed is None:  # units = { count = "" }: no unit, knowingly
        msg = (
            f"{path}: line {line}: column {j + 1} ({name!r}) has no unit; write it in the "
            f"header as '{name} [g]' (or m/s^2, km/h, ...) or give it to the reader: unit, "
            f'units = {{ {name} = "g" }}, or speed_unit for the speed channel'
        )
        raise FormatError(msg)
    conversion = to_si(channel_unit)
    where = f"{path}: column {j + 1} ({name[:40]!r})"
    data = values
    if conversion.scale != 1.0:
        finite = np.isfinite(values)
        if finite.all():  # in place: the column is this read's own, freshly parsed
            data = convert_to_si(values, conversion.scale, 0.0, where, inplace=True)
        else:
            data[finite] = convert_to_si(values[finite], conversion.scale, 0.0, where)
    return TimedColumn(
        name=name,
        number=j + 1,
        data=data,
        unit=conversion.si,
        quantity=conversion.quantity,
        meta={
            "format": "csv",
            "column": j + 1,
            "original_unit": channel_unit,
            "unit_source": source,
            "conversion": {"scale": conversion.scale, "offset": 0.0},
        },
    )


def _first_data_has_comma(path: Path, sep: str, text_column: int, *, skip: int) -> bool:
    """Whether the numbers of the data lines (after the ``skip`` lines of the header) write a
    decimal comma: the first comma or point in a numeric cell decides (the separator is not a
    comma; a clock-time column, ``text_column``, is not looked at). Was: a comma in the first
    200 lines, so a record starting with 300 lines of ``0`` read ``0,013`` as not a number."""

    def decided(line: str) -> bool | None:
        for j, cell in enumerate(line.split(sep)):
            if j != text_column and ("," in cell or "." in cell):
                return "," in cell
        return None

    with open_text(path, encoding="latin-1") as fh:
        for _ in range(skip):
            fh.readline()
        for _ in range(200):
            found = decided(fh.readline())
            if found is not None:
                return found
    with open_binary(path) as raw:  # a search in C for the common case: no comma at all
        if not any(b"," in chunk for chunk in iter(lambda: raw.read(1 << 24), b"")):
            return False
    with open_text(path, encoding="latin-1") as fh:
        for _ in range(skip):
            fh.readline()
        for line in fh:
            found = decided(line)
            if found is not None:
                return found
    return False


def uniform_rate(table: TimedTable, rows: slice = slice(None)) -> tuple[float, float]:
    """The sampling rate and start time of evenly spaced time stamps (``rows`` of them).

    Raises
    ------
    FormatError
        For time not increasing, no finite rate, or a step that deviates by more than
        :data:`STEP_TOLERANCE` from the mean step (naming the line and suggesting resample).
    """
    path = table.path
    time = table.time[rows]
    first = rows.start or 0
    if time.size < 2:
        msg = f"{path}: needs at least two data rows, found {time.size}"
        raise FormatError(msg)
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.diff(time)
        mean = (time[-1] - time[0]) / (time.size - 1)
        fs = 1.0 / mean if mean > 0 else math.inf
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        msg = (
            f"{path}: line {table.line(first + k + 1)}: time does not increase "
            f"({time[k]:g} then {time[k + 1]:g} s)"
        )
        raise FormatError(msg)
    if not (np.all(np.isfinite(steps)) and math.isfinite(mean) and math.isfinite(fs)):
        msg = (
            f"{path}: the time column runs from {time[0]:g} to {time[-1]:g} s: "
            "no finite sampling frequency"
        )
        raise FormatError(msg)
    deviation = np.abs(steps - mean)
    worst = int(np.argmax(deviation))
    if deviation[worst] > STEP_TOLERANCE * mean:
        msg = (
            f"{path}: line {table.line(first + worst + 1)}: uneven time step "
            f"{steps[worst]:.6g} s, the mean step is {mean:.6g} s (tolerance "
            f"{STEP_TOLERANCE:.0%}){_RESAMPLE_HINT}"
        )
        raise FormatError(msg)
    fs = round_sample_rate(fs)
    check_sample_rate(fs, "the sampling rate of the time column", str(path), error=FormatError)
    check_start_time(float(time[0]), "the first time", str(path), error=FormatError)
    span = float(time[-1] - time[0])
    check_duration(span, "the time column", str(path), error=FormatError)
    return fs, float(time[0])
