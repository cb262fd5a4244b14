"""Pieces the readers share: numeric-table loading (and, re-exported, the number parsing of
:mod:`validate.io._numbers` and the clipping checks of :mod:`validate.io._clipping`)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from typing import Any, Literal, TypedDict

import numpy as np
import pandas as pd
import pyarrow as pa

from validate.errors import FormatError
from validate.io._clipping import CLIP_FRACTION, clipping_meta
from validate.io._fast_table import FAST_ABOVE_BYTES, parse_table, scan
from validate.io._numbers import check_last_line, convert_to_si, parse_number, round_sample_rate
from validate.io.raw_bytes import MAX_SNAPSHOT_BYTES, open_binary, open_text, read_whole, source
from validate.io.raw_bytes import size as raw_size
from validate.limits import MAX_TABLE_EXPANSION, MIN_BYTES_PER_VALUE, check_samples

__all__ = [
    "CLIP_FRACTION",
    "check_last_line",
    "clipping_meta",
    "convert_to_si",
    "load_numeric_table",
    "load_table",
    "parse_number",
    "round_sample_rate",
]


def _iter_lines(path: os.PathLike[str] | str, skip: int) -> Iterator[tuple[int, str]]:
    with open_text(path, encoding="latin-1") as fh:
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
    text_column: int | None = None,
    missing_ok: frozenset[int] = frozenset(),
    names: Sequence[str] = (),
) -> str:
    """Find the first data line that does not hold ``ncols`` finite numbers (text in
    ``text_column``, a missing value allowed in ``missing_ok``); describe it, naming the cell's
    column in a table of several (with its name from ``names``, the header's)."""

    def cell(j: int) -> str:
        if ncols < 2:
            return ""
        name = f" ({names[j][:40]!r})" if j < len(names) else ""
        return f", column {j + 1}{name}"

    for number, line in _iter_lines(path, skip):
        text = line.strip()
        if not text:
            continue
        tokens = text.split(sep) if sep else text.split()
        if len(tokens) > ncols or (len(tokens) < ncols and not allow_short):
            return f"line {number}: expected {ncols} values, found {len(tokens)}"
        for j, token in enumerate(tokens):
            if j == text_column:
                if not token.strip():
                    return f"line {number}: column {j + 1} (the time) is empty"
                continue
            if j in missing_ok and token.strip() in MISSING:
                continue
            if decimal_comma and "." in token:
                return (
                    f"line {number}{cell(j)}: {token.strip()[:40]!r} has a decimal point; the "
                    "file uses decimal commas"
                )
            try:
                value = parse_number(token, decimal_comma=decimal_comma)
            except ValueError:
                shown = _as_written(token.strip())
                why = " (a Unicode minus sign: write '-')" if "\u2212" in shown else ""
                return f"line {number}{cell(j)}: {shown[:40]!r} is not a number{why}"
            if not math.isfinite(value) and not (j in missing_ok and math.isnan(value)):
                return f"line {number}{cell(j)}: {token.strip()[:40]!r} is not a finite sample"
    return _NOTHING_FOUND


def _as_written(token: str) -> str:
    """A cell read as latin-1 as its UTF-8 text when it is that (``'â\x88\x920,06'`` is
    ``'−0,06'``), else as read."""
    try:
        return token.encode("latin-1").decode("utf-8")
    except (UnicodeEncodeError, UnicodeDecodeError):
        return token


MISSING = frozenset({"", "nan", "NaN", "NA", "N/A", "n/a", "null", "NULL", "None", "-nan"})
"""Cells that are a missing value in a column where one is allowed (pandas reads them so)."""


_NOTHING_FOUND = "a data line could not be parsed"


def count_lines(path: os.PathLike[str] | str) -> int:
    """Number of line ends in a file (LF, CRLF or CR alone), read in 1 MiB chunks."""
    lf = cr = 0
    with open_binary(path) as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            lf += chunk.count(b"\n")
            if b"\r" in chunk:  # a quick scan where there is none (LF files): count only then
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
    with open_text(path, encoding="latin-1") as fh:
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

CHUNKED_ABOVE_BYTES = MAX_SNAPSHOT_BYTES
"""Files larger than this are parsed in chunks: peak memory about 1.6x the float64 result
instead of about 3.6x, at about twice the parse time (pandas' chunked mode is slower); an
ingest does not hold them in memory whole either."""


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
    missing_ok: frozenset[int] = frozenset(),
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
    missing_ok : frozenset of int
        Columns where a cell may be missing (:data:`MISSING`: empty, ``nan``, ``NA``, ...):
        NaN there (a GPS speed that was not available).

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
    values, _ = load_table(
        path,
        skip=skip,
        ncols=ncols,
        sep=sep,
        decimal_comma=decimal_comma,
        allow_short=allow_short,
        expected_rows=expected_rows,
        chunked=chunked,
        missing_ok=missing_ok,
    )
    return values


def load_table(
    path: os.PathLike[str] | str,
    *,
    skip: int,
    ncols: int,
    sep: str | None = None,
    decimal_comma: bool = False,
    allow_short: bool = False,
    expected_rows: int | None = None,
    chunked: bool | None = None,
    missing_ok: frozenset[int] = frozenset(),
    text_column: int | None = None,
    names: Sequence[str] = (),
) -> tuple[np.ndarray, Any]:
    """:func:`load_numeric_table` with one column of text (clock times) besides the numbers;
    ``names`` (the header's) name a bad cell's column in the error.

    Returns
    -------
    values : numpy.ndarray
        As :func:`load_numeric_table`; NaN in ``text_column``.
    text : pyarrow.Array or None
        ``text_column`` as strings (None without one).
    """
    check_last_line(path)
    size = raw_size(path)
    if chunked is None:
        chunked = size > CHUNKED_ABOVE_BYTES
    fast_sep = sep if sep is not None else _guess_separator(path, skip, ncols)
    found = None
    if size >= FAST_ABOVE_BYTES and not chunked and not allow_short and len(fast_sep) == 1:
        found = scan(read_whole(path), skip)  # one read: the line count and the parse use it
    lines = max(0, (count_lines(path) if found is None else found.line_ends) - skip)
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
    values: np.ndarray | None = None
    text = None
    if found is not None:
        parsed = parse_table(
            found,
            ncols=ncols,
            sep=fast_sep,
            decimal_comma=decimal_comma,
            text_column=text_column,
            missing_ok=missing_ok,
        )
        del found  # the file's bytes
        if parsed is not None:
            values, text = parsed
    tries = [sep] if sep is not None else [fast_sep, r"\s+"]
    for separator in dict.fromkeys(tries) if values is None else ():
        parsed = _parse(
            path,
            skip=skip,
            ncols=ncols,
            sep=separator,
            decimal_comma=decimal_comma,
            expected_rows=expected_rows,
            chunked=chunked,
            text_column=text_column,
        )
        if parsed is not None:
            values, text = parsed
            break
    skipped = missing_ok | ({text_column} if text_column is not None else set())
    if values is None or not _finite_or_padding(values, allow_short, skipped):
        where = _diagnose(
            path,
            skip=skip,
            ncols=ncols,
            sep=sep,
            decimal_comma=decimal_comma,
            allow_short=allow_short,
            text_column=text_column,
            missing_ok=missing_ok,
            names=names,
        )
        msg = f"{path}: {where}"
        raise FormatError(msg)
    return values, text


class _CsvOptions(TypedDict):
    """The keywords of :func:`pandas.read_csv` that :func:`_parse` passes."""

    sep: str
    header: None
    skiprows: int
    dtype: type[np.float64] | dict[int, type[np.float64]]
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
    text_column: int | None = None,
) -> tuple[np.ndarray, Any] | None:
    """Parse the data block (and the text column); None when the tokenizer fails or the
    column count is wrong."""
    options: _CsvOptions = {
        "sep": sep,
        "header": None,
        "skiprows": skip,
        "dtype": np.float64,
        "engine": "c",
        "decimal": "," if decimal_comma else ".",
        "skip_blank_lines": True,
    }
    if text_column is not None:
        options["dtype"] = {j: np.float64 for j in range(ncols) if j != text_column}
    texts: list[Any] = []

    def numbers(frame: pd.DataFrame) -> np.ndarray | None:
        if frame.shape[1] != ncols:
            return None
        if text_column is None:
            return frame.to_numpy(dtype=np.float64)
        texts.append(_text(frame.iloc[:, text_column]))
        values = np.empty(frame.shape, order="F")
        for j in range(ncols):
            values[:, j] = np.nan if j == text_column else frame.iloc[:, j].to_numpy(np.float64)
        return values

    def joined() -> Any:
        if not texts:
            return None
        if any(t is None for t in texts):
            assert text_column is not None
            return _reread_text(path, options, text_column)
        chunks = [c for t in texts for c in (t.chunks if isinstance(t, pa.ChunkedArray) else [t])]
        return pa.chunked_array(chunks, type=pa.large_string()).combine_chunks()

    if not chunked:
        try:
            values = numbers(pd.read_csv(source(path), **options))
        except pd.errors.EmptyDataError:
            return np.empty((0, ncols), order="F"), pa.array([], pa.large_string())
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
            return None
        return None if values is None else (np.asfortranarray(values), joined())
    out = np.empty((max(expected_rows or 0, 0), ncols), order="F")
    extra: list[np.ndarray] = []
    filled = 0
    try:
        reader = pd.read_csv(source(path), chunksize=CHUNK_ROWS, **options)
        with reader:
            for frame in reader:
                chunk = numbers(frame)
                if chunk is None:
                    return None
                room = min(out.shape[0] - filled, chunk.shape[0])
                out[filled : filled + room] = chunk[:room]
                filled += room
                if room < chunk.shape[0]:
                    extra.append(chunk[room:])
    except pd.errors.EmptyDataError:
        return np.empty((0, ncols), order="F"), pa.array([], pa.large_string())
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return None
    if extra:
        return np.asfortranarray(np.concatenate([out, *extra])), joined()
    return out[:filled], joined()


def _text(column: pd.Series) -> Any:
    """A parsed column as an Arrow string array; None when the parser took it for numbers
    (``190025``: digits only), which may have dropped leading zeros: then it is read again."""
    if pd.api.types.is_string_dtype(column.dtype) or column.isna().all():
        return pa.array(column, type=pa.large_string(), from_pandas=True)
    return None


def _reread_text(path: os.PathLike[str] | str, options: _CsvOptions, column: int) -> Any:
    """``column`` alone, read as text (the parser inferred numbers from its cells)."""
    frame = pd.read_csv(
        source(path),
        sep=options["sep"],
        header=None,
        skiprows=options["skiprows"],
        usecols=[column],
        dtype=str,
        engine="c",
        skip_blank_lines=True,
        keep_default_na=False,
    )
    return pa.array(frame.iloc[:, 0], type=pa.large_string())


def _finite_or_padding(
    values: np.ndarray, allow_short: bool, skipped: frozenset[int] | set[int] = frozenset()
) -> bool:
    """True when every value is finite, or (``allow_short``) NaN only below a column's end;
    columns in ``skipped`` (text, or missing values allowed) may hold NaN but not inf."""
    for j in range(values.shape[1]):
        column = values[:, j]
        finite = np.isfinite(column)
        if finite.all():
            continue
        if j in skipped:
            if np.isinf(column).any():
                return False
            continue
        if not allow_short or np.isinf(column).any():
            return False
        n = int(finite.sum())
        if not finite[:n].all():
            return False
    return True
