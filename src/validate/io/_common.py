"""Pieces the readers share: sample-rate rounding, numeric-table loading, clipping checks."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator
from typing import Literal, TypedDict

import numpy as np
import pandas as pd

from validate.errors import FormatError
from validate.limits import MAX_TABLE_EXPANSION, MIN_BYTES_PER_VALUE, check_samples

__all__ = [
    "check_last_line",
    "clipping_meta",
    "convert_to_si",
    "load_numeric_table",
    "parse_number",
    "round_sample_rate",
]

CLIP_FRACTION = 0.995
"""Samples whose magnitude reaches this fraction of the input range are counted as clipped."""


_NUMBER = re.compile(
    r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)", re.IGNORECASE
)


def parse_number(text: str, *, decimal_comma: bool = False) -> float:
    """Parse one number as written in a header (``4.09600e+003`` or ``4,09600e+003``).

    Only the decimal syntax of the exports is accepted (and ``nan``/``inf``, which the callers
    refuse as non-finite): not Python's extras such as ``2_048``.

    Raises ``ValueError`` when ``text`` is not a number.
    """
    text = text.strip()
    if decimal_comma:
        text = text.replace(",", ".")
    if not _NUMBER.fullmatch(text):
        msg = f"not a number: {text[:40]!r}"
        raise ValueError(msg)
    return float(text)


def convert_to_si(
    values: np.ndarray, scale: float, offset: float, where: str, *, inplace: bool = False
) -> np.ndarray:
    """``values * scale + offset``, refusing a result that is not finite.

    With ``inplace`` (the caller owns a writable ``values``, e.g. a freshly parsed column)
    the conversion overwrites ``values`` instead of allocating a second array.

    Raises
    ------
    FormatError
        ``"<where>: sample i (v) is out of range after the conversion to SI ..."`` when a
        finite value overflows (a huge value, or a tiny ``Coef_A``).
    """
    inplace = inplace and values.flags.writeable
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.multiply(values, scale, out=values if inplace else None)
        if offset != 0.0:
            out += offset
    if not np.all(np.isfinite(out)):
        bad = int(np.flatnonzero(~np.isfinite(out))[0])
        shown = "" if inplace else f" ({float(values[bad]):g})"
        msg = (
            f"{where}: sample {bad}{shown} is out of range after the "
            f"conversion to SI (x {scale:g} + {offset:g})"
        )
        raise FormatError(msg)
    return out


def check_last_line(path: os.PathLike[str] | str) -> None:
    """Refuse a text export whose last line has no line end: it was cut mid-line.

    A file cut in the middle of its last number still has the declared number of values
    (``0.8880885`` cut to ``0.88``), so only the missing line end shows the truncation.

    Raises
    ------
    FormatError
        Naming the last line.
    """
    with open(path, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        if fh.tell() == 0:
            return
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) in (b"\n", b"\r"):
            return
        fh.seek(0)
        lines = 1 + sum(chunk.count(b"\n") for chunk in iter(lambda: fh.read(1 << 20), b""))
    msg = (
        f"{path}: line {lines}: the file ends without a line end after the last value "
        "(truncated mid-line?)"
    )
    raise FormatError(msg)


def round_sample_rate(fs: float, rel_tol: float = 5e-6) -> float:
    """Return the shortest decimal sample rate consistent with a rounded increment.

    Parameters
    ----------
    fs : float
        ``1 / dx`` where the increment ``dx`` was stored with limited precision.
    rel_tol : float
        Relative precision of the stored increment: ``5e-6`` for the six significant digits
        of a Fortran ``E13.5`` field (half a unit in the last digit).

    Returns
    -------
    float
        ``round(fs, d)`` for the smallest ``d`` in 0..3 with
        ``|round(fs, d) - fs| <= rel_tol * fs``; ``fs`` itself when none is close enough.

    Notes
    -----
    An increment of 1/65536 s written as ``1.52588E-05`` reads back as 65535.95 Hz; the
    written value is within 3.4e-6 (relative) of 1/65536, so this returns 65536.0. A true rate
    of 2560.5 Hz stays 2560.5: the nearest integers are 2e-4 away.
    """
    if not math.isfinite(fs) or fs <= 0:
        return fs
    for digits in range(4):
        candidate = round(fs, digits)
        if candidate > 0 and abs(candidate - fs) <= rel_tol * fs:
            return float(candidate)
    return float(fs)


def clipping_meta(values: np.ndarray, range_peak: float | None) -> dict[str, object]:
    """Count samples at or near the input range.

    Parameters
    ----------
    values : numpy.ndarray
        Samples in the same unit as ``range_peak`` (SI).
    range_peak : float or None
        The analyzer's input range; None or non-positive when unknown.

    Returns
    -------
    dict
        ``{"clipped_samples": n, "clipped": bool, "clip_level": level}`` where a sample counts
        when ``|x| >= 0.995 * range_peak``; empty when the range is unknown.
    """
    if range_peak is None or not math.isfinite(range_peak) or range_peak <= 0:
        return {}
    level = CLIP_FRACTION * range_peak
    n = int(np.count_nonzero(values >= level) + np.count_nonzero(values <= -level))
    return {"clipped_samples": n, "clipped": n > 0, "clip_level": level}


def _iter_lines(path: os.PathLike[str] | str, skip: int) -> Iterator[tuple[int, str]]:
    with open(path, encoding="latin-1", newline=None) as fh:
        for number, line in enumerate(fh, start=1):
            if number > skip:
                yield number, line


def _diagnose(
    path: os.PathLike[str] | str,
    *,
    skip: int,
    ncols: int,
    sep: str | None,
    decimal_comma: bool,
    allow_short: bool,
) -> str:
    """Find the first data line that does not hold ``ncols`` finite numbers; describe it."""
    for number, line in _iter_lines(path, skip):
        text = line.strip()
        if not text:
            continue
        tokens = text.split(sep) if sep else text.split()
        if len(tokens) > ncols or (len(tokens) < ncols and not allow_short):
            return f"line {number}: expected {ncols} values, found {len(tokens)}"
        for token in tokens:
            if decimal_comma and "." in token:
                return (
                    f"line {number}: {token.strip()[:40]!r} has a decimal point; the file "
                    "uses decimal commas"
                )
            try:
                value = parse_number(token, decimal_comma=decimal_comma)
            except ValueError:
                return f"line {number}: {token.strip()[:40]!r} is not a number"
            if not math.isfinite(value):
                return f"line {number}: {token.strip()[:40]!r} is not a finite sample"
    return _NOTHING_FOUND


_NOTHING_FOUND = "a data line could not be parsed"


def count_lines(path: os.PathLike[str] | str) -> int:
    """Number of line ends in a file (LF, CRLF or CR alone), read in 1 MiB chunks."""
    lf = cr = 0
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            lf += chunk.count(b"\n")
            cr += chunk.count(b"\r")
    return max(lf, cr)


def _find_bad_line(
    path: os.PathLike[str] | str,
    *,
    skip: int,
    ncols: int,
    sep: str | None,
    decimal_comma: bool,
) -> str | None:
    """:func:`_diagnose` without its fallback: None when every data line is well formed."""
    where = _diagnose(
        path, skip=skip, ncols=ncols, sep=sep, decimal_comma=decimal_comma, allow_short=False
    )
    return None if where == _NOTHING_FOUND else where


def _guess_separator(path: os.PathLike[str] | str, skip: int, ncols: int) -> str:
    """The single character that separates the values of the first data line."""
    with open(path, encoding="latin-1") as fh:
        for number, line in enumerate(fh, start=1):
            if number > skip and line.strip():
                text = line.strip()
                break
        else:
            return r"\s+"
    if ncols == 1:
        return "\t" if "," in text else ","  # any character absent from the numbers
    if "\t" in text and " " not in text:
        return "\t"
    if " " in text and "\t" not in text and "  " not in text:
        return " "
    return r"\s+"


CHUNK_ROWS = 1 << 20
"""Rows parsed per chunk in the bounded-memory mode."""

CHUNKED_ABOVE_BYTES = 256 * 1024 * 1024
"""Files larger than this are parsed in chunks: peak memory about 1.6x the float64 result
instead of about 3.6x, at about twice the parse time (pandas' chunked mode is slower)."""


def load_numeric_table(
    path: os.PathLike[str] | str,
    *,
    skip: int,
    ncols: int,
    sep: str | None = None,
    decimal_comma: bool = False,
    allow_short: bool = False,
    expected_rows: int | None = None,
    chunked: bool | None = None,
) -> np.ndarray:
    """Load the numeric block of a text export into a ``(rows, ncols)`` float64 array.

    Parameters
    ----------
    path : path-like
        The file.
    skip : int
        Number of lines before the first data line.
    ncols : int
        Values per line.
    sep : str, optional
        Column separator; None for whitespace (tabs or spaces; the single separator
        character of the first data line is tried first, a run of whitespace second).
    decimal_comma : bool
        Numbers use a decimal comma.
    allow_short : bool
        Lines may hold fewer values (trailing columns end earlier: tracks at a lower
        sampling frequency); missing values come back as NaN.
    expected_rows : int, optional
        The row count the header declares: in chunked mode the result is allocated once at
        that size.
    chunked : bool, optional
        Parse in chunks of :data:`CHUNK_ROWS` rows copied into one array (bounded memory);
        by default only for files above :data:`CHUNKED_ABOVE_BYTES`.

    Returns
    -------
    numpy.ndarray
        The values, Fortran order (each column contiguous), float64.

    Raises
    ------
    FormatError
        Naming the first offending line: wrong number of values, a token that is not a
        number, NaN or inf; or the last line when the file ends without a line end. Before
        parsing: when the table (data lines x ``ncols``) would exceed
        :data:`validate.limits.MAX_SAMPLES`, or :data:`validate.limits.MAX_TABLE_EXPANSION`
        times the values the file can hold (lines much shorter than ``ncols``, which the
        parser would pad).

    Notes
    -----
    The parse is pandas' C tokenizer (the fastest text parser at hand, measured against
    numpy.loadtxt, numpy.fromfile and pyarrow.csv in ``benchmarks/bench_read.py``'s setting).
    Only when it fails or finds a non-finite value is the file walked line by line to name
    the culprit.
    """
    check_last_line(path)
    size = os.path.getsize(path)
    lines = max(0, count_lines(path) - skip)
    cells = lines * ncols
    check_samples(
        cells, f"the data table ({lines} lines x {ncols} columns)", str(path), error=FormatError
    )
    if cells * MIN_BYTES_PER_VALUE > MAX_TABLE_EXPANSION * size:
        # most lines are shorter than the column count: refuse (naming the first short line
        # where short lines are errors) instead of letting the parser pad them all
        where = None
        if not allow_short:
            where = _find_bad_line(
                path, skip=skip, ncols=ncols, sep=sep, decimal_comma=decimal_comma
            )
        if where is None:
            where = (
                f"{lines} data lines for {ncols} columns in {size} bytes: most lines are short "
                f"or blank, and the table would be padded to {cells} values, "
                f"{MAX_TABLE_EXPANSION}x what the file can hold"
            )
        msg = f"{path}: {where}"
        raise FormatError(msg)
    if expected_rows is not None:
        expected_rows = min(expected_rows, lines)
    if chunked is None:
        chunked = size > CHUNKED_ABOVE_BYTES
    tries = [sep] if sep is not None else [_guess_separator(path, skip, ncols), r"\s+"]
    values = None
    for separator in dict.fromkeys(tries):
        values = _parse(
            path,
            skip=skip,
            ncols=ncols,
            sep=separator,
            decimal_comma=decimal_comma,
            expected_rows=expected_rows,
            chunked=chunked,
        )
        if values is not None:
            break
    if values is None or not _finite_or_padding(values, allow_short):
        where = _diagnose(
            path,
            skip=skip,
            ncols=ncols,
            sep=sep,
            decimal_comma=decimal_comma,
            allow_short=allow_short,
        )
        msg = f"{path}: {where}"
        raise FormatError(msg)
    return values


class _CsvOptions(TypedDict):
    """The keywords of :func:`pandas.read_csv` that :func:`_parse` passes."""

    sep: str
    header: None
    skiprows: int
    dtype: type[np.float64]
    engine: Literal["c"]
    decimal: str
    skip_blank_lines: bool


def _parse(
    path: os.PathLike[str] | str,
    *,
    skip: int,
    ncols: int,
    sep: str,
    decimal_comma: bool,
    expected_rows: int | None,
    chunked: bool,
) -> np.ndarray | None:
    """Parse the data block; None when the tokenizer fails or the column count is wrong."""
    options: _CsvOptions = {
        "sep": sep,
        "header": None,
        "skiprows": skip,
        "dtype": np.float64,
        "engine": "c",
        "decimal": "," if decimal_comma else ".",
        "skip_blank_lines": True,
    }
    if not chunked:
        try:
            values = pd.read_csv(path, **options).to_numpy(dtype=np.float64)
        except pd.errors.EmptyDataError:
            return np.empty((0, ncols), order="F")
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
            return None
        return np.asfortranarray(values) if values.shape[1] == ncols else None
    out = np.empty((max(expected_rows or 0, 0), ncols), order="F")
    extra: list[np.ndarray] = []
    filled = 0
    try:
        reader = pd.read_csv(path, chunksize=CHUNK_ROWS, **options)
        with reader:
            for frame in reader:
                chunk = frame.to_numpy(dtype=np.float64)
                if chunk.shape[1] != ncols:
                    return None
                room = min(out.shape[0] - filled, chunk.shape[0])
                out[filled : filled + room] = chunk[:room]
                filled += room
                if room < chunk.shape[0]:
                    extra.append(chunk[room:])
    except pd.errors.EmptyDataError:
        return np.empty((0, ncols), order="F")
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return None
    if extra:
        return np.asfortranarray(np.concatenate([out, *extra]))
    return out[:filled]


def _finite_or_padding(values: np.ndarray, allow_short: bool) -> bool:
    """True when every value is finite, or (``allow_short``) NaN only below a column's end."""
    for j in range(values.shape[1]):
        column = values[:, j]
        finite = np.isfinite(column)
        if finite.all():
            continue
        if not allow_short or np.isinf(column).any():
            return False
        n = int(finite.sum())
        if not finite[:n].all():
            return False
    return True
