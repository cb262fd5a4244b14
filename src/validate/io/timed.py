"""A record's time stamps and channels as logged, possibly irregular: what the CSV reader
(:func:`validate.io.csv_timed.read_table`) and the UFF reader for an uneven abscissa
(:func:`validate.io.uff.read_timed`) give :mod:`validate.campaign.recording`, which applies a
run's reader keys (window, gaps, resampling) to it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from validate.io.timestamps import TimeFormat, describe_stamp

__all__ = ["TimedColumn", "TimedTable"]


@dataclass(frozen=True, kw_only=True, eq=False)
class TimedColumn:
    """One channel of a record, in SI units.

    Attributes
    ----------
    name : str
        As in the file (a CSV header without its unit, a UFF dataset's ID line 1).
    number : int
        Column number in a CSV file, dataset number in a UFF file (1 is the first).
    data : numpy.ndarray
        Samples in SI; NaN where a cell is missing (only in the columns the caller allowed).
    unit, quantity : str
        SI unit and quantity (:func:`validate.units.to_si`).
    meta : dict
        Original unit, where it came from (``header``, ``units``, ``caller``, ``units label``),
        the conversion.
    """

    name: str
    number: int
    data: np.ndarray
    unit: str
    quantity: str
    meta: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True, eq=False)
class TimedTable:
    """A record's time stamps and channels, as logged (possibly irregular).

    Attributes
    ----------
    path : pathlib.Path
        The file.
    time : numpy.ndarray
        Each row's time in s, in the record's own time: as written for ``s`` and ``ms``,
        from the first stamp for Unix and clock times (whose first stamp is ``origin``).
    origin : float
        The first stamp in the format's own seconds (Unix time, seconds after midnight).
    time_format : TimeFormat
    time_name : str
        The time column's name.
    columns : tuple of TimedColumn
        Every other column.
    meta : dict
        ``separator``, ``decimal_comma``, ``time_format``, ``time_column``, ``midnight_wraps``,
        ``first_stamp`` (the first time stamp as a date or clock time, when it is one).
    first_line : int
        The file line of row 0 (the number of point 0 for a UFF abscissa).
    row_name : str
        What a row is in messages: ``"line"`` (CSV), ``"point"`` (a UFF abscissa).
    """

    path: Path
    time: np.ndarray
    origin: float
    time_format: TimeFormat
    time_name: str
    columns: tuple[TimedColumn, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    first_line: int = 2
    row_name: str = "line"

    def line(self, row: int) -> int:
        """The file line (or point number) of data row ``row`` (blank lines not counted)."""
        return self.first_line + row

    def place(self, row: int) -> str:
        """Row ``row`` for messages: ``"line 12"``, ``"point 11"``."""
        return f"{self.row_name} {self.line(row)}"

    def stamp(self, row: int, other: int | None = None) -> str:
        """Row ``row``'s time for messages: s from the first sample (three decimals, or as
        many more as tell it from row ``other``'s: was "from 1.465 s to 1.465 s"), and the
        clock or date."""
        relative = float(self.time[row] - self.time[0])
        decimals = 3
        if other is not None:
            there = float(self.time[other] - self.time[0])
            while decimals < 12 and f"{relative:.{decimals}f}" == f"{there:.{decimals}f}":
                decimals += 1
        text = f"{relative:.{decimals}f} s from the first sample"
        if self.time_format.kind in ("unix", "pattern"):
            text += f" ({describe_stamp(self.origin, self.time_format, relative)})"
        return text
