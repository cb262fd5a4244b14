"""CSV: a time column, then one column per channel, units in the header.

Header cells name the channel and its unit: ``acc [m/s^2]``, ``acc (g)``, ``acc_g`` is not
understood (no unit) — give ``unit=`` to :func:`read` for such files. Separators: comma,
semicolon or tab; with a semicolon or tab, numbers may use a decimal comma. The first column
is the time in seconds (``time [s]``, ``t``, ``Time (ms)``).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from validate.errors import FormatError
from validate.io._common import convert_to_si, load_numeric_table, round_sample_rate
from validate.limits import check_duration, check_sample_rate, check_start_time
from validate.signal import Signal
from validate.units import to_si

__all__ = ["NAME", "OPTIONS", "STEP_TOLERANCE", "VERSION", "read", "sniff"]

NAME = "csv"
VERSION = "1.0"
OPTIONS: frozenset[str] = frozenset({"unit"})
"""Keyword options of :func:`read` (``unit`` of channels whose header names none);
:func:`validate.io.read` refuses others."""

STEP_TOLERANCE = 0.01
"""Largest allowed deviation of a time step from the mean step, as a fraction of the step."""

_HEADER_CELL = re.compile(r"\s*(?P<name>.*?)\s*(?:[\[(](?P<unit>[^\])]*)[\])])?\s*")
_TIME_NAMES = {"t", "time", "zeit", "temps", "tiempo", "x"}


def _separator(line: str) -> str | None:
    for sep in (";", "\t", ","):
        if sep in line:
            return sep
    return None


def sniff(head: bytes) -> bool:
    """Return True when the first line is a header of two or more cells, the first a time."""
    try:
        text = head.decode("utf-8-sig", errors="strict")
    except UnicodeDecodeError:
        try:
            text = head.decode("cp1252")
        except UnicodeDecodeError:
            return False
    lines = text.splitlines()
    if len(lines) < 2:
        return False
    sep = _separator(lines[0])
    if sep is None:
        return False
    first = _HEADER_CELL.fullmatch(lines[0].split(sep)[0])
    return first is not None and first.group("name").strip().strip('"').lower() in _TIME_NAMES


def _read_header(path: Path) -> tuple[str, str]:
    with open(path, "rb") as fh:
        raw = fh.readline()
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(encoding).rstrip("\r\n"), encoding
        except UnicodeDecodeError:
            continue
    msg = f"{path}: line 1: the header is neither UTF-8 nor cp1252 text"  # pragma: no cover
    raise FormatError(msg)


def read(
    path: str | os.PathLike[str], *, unit: str | None = None, **options: object
) -> list[Signal]:
    """Read every channel of a CSV export.

    Parameters
    ----------
    path : path-like
        The file.
    unit : str, optional
        Unit of the channels whose header cell names none (``"g"``, ``"m/s^2"``).

    Returns
    -------
    list of Signal
        One signal per channel column, in SI units, ``t0`` the first time value and
        ``fs = (n - 1) / (t[-1] - t[0])`` rounded to the shortest decimal within the time
        column's precision.

    Raises
    ------
    FormatError
        On a missing or malformed header, a channel without a unit (and no ``unit=``), a data
        line with the wrong number of values or a non-number (the line is named), fewer than
        two rows, time not increasing, or a time step that deviates by more than
        :data:`STEP_TOLERANCE` of the mean step (the row is named).
    """
    path = Path(path)
    if path.stat().st_size == 0:
        msg = f"{path}: the file is empty"
        raise FormatError(msg)
    header, _ = _read_header(path)
    sep = _separator(header)
    if sep is None:
        msg = f"{path}: line 1: expected a header of cells separated by ',', ';' or tab"
        raise FormatError(msg)
    cells = [c.strip().strip('"') for c in header.split(sep)]
    if len(cells) < 2:
        msg = f"{path}: line 1: expected a time column and at least one channel"
        raise FormatError(msg)
    parsed = [_HEADER_CELL.fullmatch(c) for c in cells]
    names = [m.group("name").strip() if m else c for m, c in zip(parsed, cells, strict=True)]
    units = [(m.group("unit") or "").strip() if m else "" for m in parsed]
    decimal_comma = sep != "," and _first_data_has_comma(path)
    values = load_numeric_table(
        path, skip=1, ncols=len(cells), sep=sep, decimal_comma=decimal_comma
    )
    if values.shape[0] < 2:
        msg = f"{path}: needs at least two data rows, found {values.shape[0]}"
        raise FormatError(msg)
    time_unit = to_si(units[0] or "s")
    if time_unit.quantity != "time":
        msg = f"{path}: line 1: column 1 must be the time in s or ms, found unit {units[0]!r}"
        raise FormatError(msg)
    time = convert_to_si(values[:, 0], time_unit.scale, 0.0, f"{path}: column 1 (time)")
    fs, t0 = _sample_rate(path, time)
    signals = []
    for j in range(1, len(cells)):
        channel_unit = units[j] or (unit or "")
        if not channel_unit:
            msg = (
                f"{path}: line 1: column {j + 1} ({names[j]!r}) has no unit; write it as "
                f"'{names[j]} [m/s^2]' or give the unit to the reader"
            )
            raise FormatError(msg)
        conversion = to_si(channel_unit)
        data = convert_to_si(
            values[:, j], conversion.scale, 0.0, f"{path}: column {j + 1} ({names[j][:40]!r})"
        )
        meta = {
            "format": NAME,
            "column": j + 1,
            "original_unit": channel_unit,
            "unit_source": "header" if units[j] else "caller",
            "conversion": {"scale": conversion.scale, "offset": 0.0},
            "separator": sep,
            "decimal_comma": decimal_comma,
        }
        signals.append(
            Signal(
                data=data,
                fs=fs,
                t0=t0,
                name=names[j],
                unit=conversion.si,
                quantity=conversion.quantity,
                source=str(path),
                meta=meta,
            )
        )
    return signals


def _first_data_has_comma(path: Path, lines: int = 200) -> bool:
    """True when a comma appears in the first data lines (the separator is not a comma)."""
    with open(path, encoding="latin-1") as fh:
        fh.readline()
        for _, line in zip(range(lines), fh, strict=False):
            if "," in line:
                return True
    return False


def _sample_rate(path: Path, time: np.ndarray) -> tuple[float, float]:
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.diff(time)
        mean = (time[-1] - time[0]) / (time.size - 1)
        fs = 1.0 / mean if mean > 0 else math.inf
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 3  # header is line 1, data starts on line 2
        msg = (
            f"{path}: line {row}: time does not increase "
            f"({time[row - 3]:g} then {time[row - 2]:g} s)"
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
            f"{path}: line {worst + 3}: uneven time step {steps[worst]:.6g} s, the mean step "
            f"is {mean:.6g} s (tolerance {STEP_TOLERANCE:.0%})"
        )
        raise FormatError(msg)
    fs = round_sample_rate(fs)
    check_sample_rate(fs, "the sampling rate of the time column", str(path), error=FormatError)
    check_start_time(float(time[0]), "the first time", str(path), error=FormatError)
    span = float(time[-1] - time[0])
    check_duration(span, "the time column", str(path), error=FormatError)
    return fs, float(time[0])
