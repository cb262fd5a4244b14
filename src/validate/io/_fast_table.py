"""The fast path of :func:`validate.io._common.load_table`: a large table of plain numbers
(and one text column, the clock times) parsed in one compiled pass over the file's bytes.

A logger's CSV holds hundreds of megabytes of the simplest possible table: ``;``-separated
cells of digits with a decimal comma, a clock time in the first column, LF or CRLF line
ends. The general tokenizer (pandas' C engine) makes a string per cell; :func:`parse_table`
reads the bytes once into the float64 columns (and the text column into one Arrow string
array), split at line ends over the cores (the compiled loop releases the GIL).

It accepts a strict subset of what the general path reads, and gives the same values there:
a cell is ``[+-]digits[.digits][e[+-]digits]`` (the file's decimal mark; at most 15
significant digits, and a decimal exponent within +-22, so that the value is one correctly
rounded division or multiplication of two exact floats, Clinger's fast path), or empty in
a column that may miss values (NaN). Anything else -- a quote, a space, a blank line, a
lone CR, a short or long line, a non-ASCII byte, ``nan``, a text cell without a digit
(pandas would read ``NA`` as missing), a longer mantissa -- makes it return None, and the
caller takes the general path, whose checks name the culprit. So no error and no value
depends on which path ran.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from validate.threads import compiled, in_threads
from validate.threads import workers as cpu_workers

__all__ = ["FAST_ABOVE_BYTES", "Scan", "parse_table", "scan"]

FAST_ABOVE_BYTES = 8 * 1024 * 1024
"""Files at least this large take the fast path (below, loading the compiled kernel costs
more than it saves, and numba is never imported for them)."""

_PIECE_BYTES = 4 * 1024 * 1024
"""Smallest piece of the file one thread parses."""

_MAX_DIGITS = 15
"""Most significant digits in a number's mantissa: below 2**53, so exact in a float64."""

_NOT_SEPARATORS = '0123456789+-.eE"#\r\n'
"""Characters the fast path does not take as a separator (they belong to the cells)."""

_POW10 = np.array([10.0**k for k in range(23)])
"""The powers of ten that are exact in float64."""

_Kernel = Callable[..., int]


def _parse_rows(
    buf: NDArray[np.uint8],
    pos: int,
    end: int,
    out: NDArray[np.float64],
    row0: int,
    sep: int,
    dec: int,
    text_col: int,
    missing: NDArray[np.bool_],
    pow10: NDArray[np.float64],
    tstart: NDArray[np.int64],
    tlen: NDArray[np.int64],
    chars: NDArray[np.uint8],
    width: int,
    uneven: NDArray[np.int64],
) -> int:
    """Parse the lines of ``buf[pos:end]`` (the last byte an LF) into ``out[:, row0 + r]``.

    The text column's cells go to ``tstart``/``tlen`` and, when ``width`` bytes long, to
    ``chars[width * row:]``; ``uneven[0]`` counts the cells of another width. Returns the
    number of rows parsed, or -1 at the first cell the fast path does not take. Every scan
    stops at the LF that ends its line, so no index passes ``end``.
    """
    ncols = out.shape[0]
    row = row0
    i = pos
    while i < end:
        for j in range(ncols):
            a = i
            if j == text_col:
                digits = 0
                c = buf[i]
                while c != sep and c != 10 and c != 13:
                    if c == 34 or c == 35 or c >= 128 or c < 32:  # quote, '#', non-ASCII
                        return -1
                    if np.uint8(c - 48) <= 9:
                        digits += 1
                    if i - a < width:
                        chars[row * width + i - a] = c
                    i += 1
                    c = buf[i]
                if digits == 0:  # pandas reads NA, null, ... as missing
                    return -1
                tstart[row] = a
                tlen[row] = i - a
                if i - a != width:
                    uneven[0] += 1
                out[j, row] = np.nan
            else:
                c = buf[i]
                negative = c == 45
                if negative or c == 43:
                    i += 1
                mantissa = 0
                digits = 0
                significant = 0  # from the first non-zero digit
                fraction = 0
                d = np.uint8(buf[i] - 48)
                while d <= 9:
                    mantissa = mantissa * 10 + int(d)
                    digits += 1
                    if mantissa != 0:
                        significant += 1
                    i += 1
                    d = np.uint8(buf[i] - 48)
                if buf[i] == dec:
                    i += 1
                    d = np.uint8(buf[i] - 48)
                    while d <= 9:
                        mantissa = mantissa * 10 + int(d)
                        digits += 1
                        if mantissa != 0:
                            significant += 1
                        fraction += 1
                        i += 1
                        d = np.uint8(buf[i] - 48)
                if significant > _MAX_DIGITS:
                    return -1
                if digits == 0:
                    if i != a or not missing[j]:
                        return -1
                    out[j, row] = np.nan
                else:
                    exponent = 0
                    c = buf[i]
                    if c == 101 or c == 69:  # e, E
                        i += 1
                        c = buf[i]
                        negative_exponent = c == 45
                        if negative_exponent or c == 43:
                            i += 1
                        exponent_digits = 0
                        d = np.uint8(buf[i] - 48)
                        while d <= 9:
                            if exponent < 10_000:
                                exponent = exponent * 10 + int(d)
                            exponent_digits += 1
                            i += 1
                            d = np.uint8(buf[i] - 48)
                        if exponent_digits == 0:
                            return -1
                        if negative_exponent:
                            exponent = -exponent
                    e10 = exponent - fraction
                    if mantissa == 0:
                        value = 0.0
                    elif 0 <= e10 <= 22:
                        value = mantissa * pow10[e10]
                    elif -22 <= e10 < 0:
                        value = mantissa / pow10[-e10]
                    else:
                        return -1
                    out[j, row] = -value if negative else value
            c = buf[i]
            if j < ncols - 1:
                if c != sep:
                    return -1
                i += 1
            else:
                if c == 13:
                    i += 1
                    c = buf[i]
                if c != 10:
                    return -1
                i += 1
        row += 1
    return row - row0


def _count(buf: NDArray[np.uint8], pos: int, end: int, counts: NDArray[np.int64]) -> None:
    """``counts = (LF, CR)`` in ``buf[pos:end]``."""
    lf = 0
    cr = 0
    for i in range(pos, end):
        c = buf[i]
        lf += c == 10
        cr += c == 13
    counts[0] = lf
    counts[1] = cr


def _gather(
    buf: NDArray[np.uint8],
    starts: NDArray[np.int64],
    offsets: NDArray[np.int64],
    out: NDArray[np.uint8],
) -> None:
    """Copy cell ``r`` (``buf[starts[r]:...]``, ``offsets[r + 1] - offsets[r]`` bytes) to
    ``out[offsets[r]:offsets[r + 1]]``: the text cells as one contiguous string buffer."""
    for r in range(starts.size):
        a = starts[r]
        for k in range(offsets[r + 1] - offsets[r]):
            out[offsets[r] + k] = buf[a + k]


@functools.cache
def _kernels() -> tuple[_Kernel, Callable[..., None], Callable[..., None]]:
    """The loops compiled by numba (:func:`validate.threads.compiled`, on first use)."""
    return compiled(_parse_rows), compiled(_count), compiled(_gather)


def _data_start(data: bytes, skip: int) -> int | None:
    """The byte offset of line ``skip + 1``; None when a lone CR might end a line before it
    (the general path counts lines as the tokenizer does)."""
    pos = 0
    for _ in range(skip):
        nl = data.find(b"\n", pos)
        if nl < 0:
            return None
        pos = nl + 1
    head = data[:pos]
    if head.count(b"\r") != head.count(b"\r\n"):
        return None
    return pos


@dataclass(frozen=True, kw_only=True, eq=False)
class Scan:
    """A file's bytes cut into pieces at line ends, with their line-end counts.

    Attributes
    ----------
    data : bytes
        The whole file.
    pieces : tuple of (int, int)
        Byte ranges of the data lines (after the ``skip`` lines), each ending in an LF.
    rows : numpy.ndarray
        Lines (LF) in each piece.
    line_ends : int
        Line ends in the whole file as :func:`validate.io._common.count_lines` counts them
        (the larger of the LF and the CR counts).
    """

    data: bytes
    pieces: tuple[tuple[int, int], ...]
    rows: NDArray[np.int64]
    line_ends: int


def scan(data: bytes, skip: int, *, workers: int | None = None) -> Scan | None:
    """Cut ``data`` after its first ``skip`` lines into pieces (one per worker, at least
    4 MiB each) and count their line ends, in threads; None when the file does not end with
    an LF, has no data line, or a lone CR might end a line among the first ``skip``."""
    if not data.endswith(b"\n"):
        return None
    start = _data_start(data, skip)
    if start is None or start >= len(data):
        return None
    pieces = _pieces(data, start, workers or cpu_workers())
    _, count, _ = _kernels()
    buf = np.frombuffer(data, dtype=np.uint8)
    counts = np.zeros((len(pieces), 2), dtype=np.int64)

    def task(k: int) -> None:
        count(buf, pieces[k][0], pieces[k][1], counts[k])

    in_threads(task, len(pieces))
    head_cr = data.count(b"\r", 0, start)
    line_ends = max(skip + int(counts[:, 0].sum()), head_cr + int(counts[:, 1].sum()))
    return Scan(data=data, pieces=tuple(pieces), rows=counts[:, 0], line_ends=line_ends)


def _pieces(data: bytes, start: int, workers: int) -> list[tuple[int, int]]:
    """``data[start:]`` cut into up to ``workers`` pieces at line ends."""
    size = len(data) - start
    count = max(1, min(workers, size // _PIECE_BYTES))
    bounds = [start]
    for k in range(1, count):
        nl = data.find(b"\n", start + size * k // count)
        if nl < 0 or nl + 1 <= bounds[-1] or nl + 1 >= len(data):
            continue
        bounds.append(nl + 1)
    bounds.append(len(data))
    return list(itertools.pairwise(bounds))


def _text_width(data: bytes, start: int, sep: str, column: int) -> int:
    """The width in bytes of the first data line's cell in ``column`` (0 when it has none)."""
    line = data[start : data.find(b"\n", start)].rstrip(b"\r")
    cells = line.split(sep.encode("latin-1"))
    return len(cells[column]) if column < len(cells) else 0


def parse_table(
    found: Scan,
    *,
    ncols: int,
    sep: str,
    decimal_comma: bool,
    text_column: int | None = None,
    missing_ok: frozenset[int] = frozenset(),
) -> tuple[np.ndarray, Any] | None:
    """Parse the data lines of a scanned file, or return None when the fast path does not
    take them.

    Parameters
    ----------
    found : Scan
        :func:`scan` of the file.
    ncols : int
        Cells per line.
    sep : str
        The separator, one ASCII character.
    decimal_comma : bool
        Numbers use a decimal comma.
    text_column : int, optional
        A column kept as text (the clock times).
    missing_ok : frozenset of int
        Columns where an empty cell is a missing value (NaN).

    Returns
    -------
    (values, text) or None
        ``values`` of shape ``(rows, ncols)``, Fortran order, NaN in ``text_column``;
        ``text`` the text column as an Arrow ``large_string`` array (None without one). None
        when a cell or a line is not of the simple form the fast path takes (see the module).
    """
    if len(sep) != 1 or not sep.isascii() or sep in _NOT_SEPARATORS or ncols < 1:
        return None
    if sep == "," and decimal_comma:
        return None
    parse, _, gather = _kernels()
    data, pieces = found.data, found.pieces
    n = int(found.rows.sum())
    first = np.concatenate([[0], np.cumsum(found.rows)])
    buf = np.frombuffer(data, dtype=np.uint8)
    out = np.empty((ncols, n))
    has_text = text_column is not None
    text_col = -1 if text_column is None else text_column
    width = _text_width(data, pieces[0][0], sep, text_col) if has_text else 0
    tstart = np.empty(n if has_text else 0, dtype=np.int64)
    tlen = np.empty_like(tstart)
    chars = np.empty(n * width, dtype=np.uint8)
    uneven = np.zeros((len(pieces), 1), dtype=np.int64)
    missing = np.zeros(ncols, dtype=bool)
    missing[[j for j in missing_ok if 0 <= j < ncols]] = True
    dec = ord("," if decimal_comma else ".")

    def task(k: int) -> bool:
        a, b = pieces[k]
        rows = parse(
            buf, a, b, out, int(first[k]), ord(sep), dec, text_col, missing, _POW10,
            tstart, tlen, chars, width, uneven[k],
        )  # fmt: skip
        return bool(rows == found.rows[k])

    if not all(in_threads(task, len(pieces))):
        return None
    values = out.T
    if not has_text:
        return values, None
    if uneven.any():  # cells of several widths: copy them one by one
        offsets = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(tlen, out=offsets[1:])
        chars = np.empty(int(offsets[-1]), dtype=np.uint8)
        gather(buf, tstart, offsets, chars)
    else:
        offsets = np.arange(n + 1, dtype=np.int64)
        offsets *= width  # in place: no second array of n + 1
    text = pa.Array.from_buffers(
        pa.large_string(), n, [None, pa.py_buffer(offsets), pa.py_buffer(chars)]
    )
    return values, text
