"""CSV: a time column and one column per channel, units in the header or given by the caller.

Header cells name the channel and its unit: ``acc [m/s^2]``, ``acc (g)``; a cell without a
unit (``gFx``) needs ``unit=`` (every such channel) or ``units={"gFx": "g"}`` (per column).
Separators: comma, semicolon or tab; with a semicolon or tab, numbers may use a decimal comma.
The time is the first column unless ``time_column`` names another; it holds seconds (``time
[s]``, ``t``), milliseconds (``Time (ms)``), Unix time or clock times (``time_format``, see
:mod:`validate.io.timestamps`). :func:`read` returns uniformly sampled signals;
:func:`read_table` the time stamps and columns as they are, for irregular logs
(:mod:`validate.campaign.recording` resamples them).
"""

from __future__ import annotations

import os
from collections.abc import Mapping

from validate.io.csv_header import HEADER_CELL, is_time_name, separator, separator_line
from validate.io.csv_timed import (
    STEP_TOLERANCE,
    TimedColumn,
    TimedTable,
    read_table,
    uniform_rate,
)
from validate.signal import Signal

__all__ = [
    "NAME",
    "OPTIONS",
    "STEP_TOLERANCE",
    "VERSION",
    "TimedColumn",
    "TimedTable",
    "read",
    "read_table",
    "sniff",
]

NAME = "csv"
VERSION = "1.1"
"""1.1: a run's ``unit`` that no column takes and none is in is refused (was: dropped for
the header's); a speed of 0 between moving readings is a dropout (:func:`validate.
speed_track.zero_dropouts`); the pauses that resampling fills in are kept (``filled_gaps``)."""
OPTIONS: frozenset[str] = frozenset({"unit"})
"""Keyword options :func:`validate.io.read` passes (``unit`` of channels whose header names
none) and refuses others; the other reader keys (``units``, ``time_column``,
``time_format``, resampling, windows, axes) are :func:`validate.campaign.recording.
read_recording`'s, which calls :func:`read_table`."""


def sniff(head: bytes) -> bool:
    """Return True when the first line is Excel's separator line (``sep=;``), or a header of
    two or more cells, one of them a time (``time``, ``t``, ``timestamp``, ``loggingTime``,
    ...; the first unless a run names another with ``time_column``)."""
    try:
        text = head.decode("utf-8-sig", errors="strict")
    except UnicodeDecodeError:
        try:
            text = head.decode("cp1252")
        except UnicodeDecodeError:
            return False
    lines = text.splitlines()
    given = separator_line(lines[0]) if lines else None
    if given is not None:  # Excel's separator line (sep=;): a CSV file, whatever follows it,
        return True  # which the reader then checks (and names what is wrong)
    if len(lines) < 2:
        return False
    sep = separator(lines[0])
    if sep is None:
        return False
    for cell in lines[0].split(sep):
        match = HEADER_CELL.fullmatch(cell)
        if match is not None and is_time_name(match.group("name")):
            return True
    return False


def read(
    path: str | os.PathLike[str],
    *,
    unit: str | None = None,
    units: Mapping[str, str] | None = None,
    time_column: str | None = None,
    time_format: str | None = None,
    **options: object,
) -> list[Signal]:
    """Read every channel of a CSV export sampled at even time steps.

    Parameters
    ----------
    path : path-like
        The file.
    unit, units, time_column, time_format
        As :func:`read_table`.

    Returns
    -------
    list of Signal
        One signal per channel column, in SI units, ``t0`` the first time (the first value
        for ``s`` and ``ms``, 0 for Unix and clock times, whose first stamp is in ``meta``),
        ``fs = (n - 1) / (t[-1] - t[0])`` rounded to the shortest decimal within the time
        column's precision.

    Raises
    ------
    FormatError
        As :func:`read_table`; and for time not increasing, or a time step that deviates by
        more than :data:`STEP_TOLERANCE` of the mean step (the line is named, and
        ``resample`` suggested).
    """
    del options  # validate.io.read refuses every option OPTIONS does not list
    table = read_table(
        path, unit=unit, units=units, time_column=time_column, time_format=time_format
    )
    fs, t0 = uniform_rate(table)
    signals = []
    for column in table.columns:
        meta = {**column.meta, **table.meta}
        signals.append(
            Signal(
                data=column.data,
                fs=fs,
                t0=t0,
                name=column.name,
                unit=column.unit,
                quantity=column.quantity,
                source=str(table.path),
                meta=meta,
            )
        )
    return signals
