"""The fast path of :func:`validate.io.timestamps.parse_clock`: clock times of one fixed layout
(``19:00:25:0160`` on every row) turned into seconds in one compiled pass over their bytes.

The vectorised path makes a copy of the characters, an integer array per field and a few
float temporaries, each as long as the column (a 100 MB phone log holds 2.3 million stamps:
0.08-0.16 s and ~150 MB); :func:`clock_seconds` reads each stamp's bytes once and writes its
seconds. It does exactly the arithmetic of the vectorised path, in the same order, so the two
agree to the last bit (tested): ``H·3600.0 + M·60.0 + S`` (exact: small integers), then
``+= f / 10.0**w`` (one correctly rounded division by an exact power of ten).

It takes the time-of-day patterns (``%H %M %S %f``); a pattern with a date goes the
vectorised way. Imported, like numba, only for a column of at least :data:`FAST_ROWS` stamps.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import cast

import numpy as np
from numpy.typing import NDArray

from validate.threads import compiled, in_threads
from validate.threads import ranges as thread_ranges

__all__ = ["FAST_ROWS", "FIELDS", "clock_seconds"]

FAST_ROWS = 200_000
"""Columns at least this long take the compiled path (below, loading the kernel costs more than
it saves)."""

FIELDS = "HMSf"
"""The directives the compiled path takes, in the order of its ``spans`` rows."""

_POW10 = np.array([10.0**k for k in range(10)])
"""Exact powers of ten for ``%f`` of up to nine digits."""

LAYOUT_DIFFERS = -2
"""What the kernel returns when a stamp's literals or digit places differ from the first's."""


def _clock_rows(
    data: NDArray[np.uint8],
    start: int,
    stop: int,
    width: int,
    first: NDArray[np.uint8],
    digit: NDArray[np.bool_],
    spans: NDArray[np.int64],
    lows: NDArray[np.int64],
    highs: NDArray[np.int64],
    pow10: NDArray[np.float64],
    out: NDArray[np.float64],
) -> int:
    """Seconds of stamps ``start`` to ``stop - 1`` (``width`` bytes each in ``data``, row after
    row) into ``out``: NaN where a field is out of range. Returns the first such row, -1 when
    none, or :data:`LAYOUT_DIFFERS` at the first stamp whose layout is not the first one's.

    ``spans[k] = (start, end)`` of field ``FIELDS[k]`` (start -1: not in the pattern),
    ``lows``/``highs`` their ranges; ``digit`` marks the bytes of the fields, ``first`` the
    first stamp (whose literals every stamp repeats).
    """
    bad = -1
    has_f = spans[3, 0] >= 0
    scale = pow10[spans[3, 1] - spans[3, 0]] if has_f else 1.0
    for row in range(start, stop):
        base = row * width
        for c in range(width):
            b = data[base + c]
            if digit[c]:
                if np.uint8(b - 48) > 9:
                    return LAYOUT_DIFFERS
            elif b != first[c]:
                return LAYOUT_DIFFERS
        hours = minutes = secs = frac = 0
        ok = True
        for k in range(4):
            a = spans[k, 0]
            if a < 0:
                continue
            value = 0
            for c in range(a, spans[k, 1]):
                value = value * 10 + int(data[base + c] - 48)
            if value < lows[k] or value > highs[k]:
                ok = False
            if k == 0:
                hours = value
            elif k == 1:
                minutes = value
            elif k == 2:
                secs = value
            else:
                frac = value
        if not (hours < 24 or (minutes == 0 and secs == 0)):  # 24:00:00 is the next midnight
            ok = False
        if not ok:
            out[row] = np.nan
            if bad < 0:
                bad = row
            continue
        seconds = hours * 3600.0 + minutes * 60.0 + float(secs)
        if has_f:
            seconds += frac / scale
        out[row] = seconds
    return bad


@functools.cache
def _kernel() -> Callable[..., int]:
    """The loop compiled by numba (:func:`validate.threads.compiled`, on first use)."""
    return cast(Callable[..., int], compiled(_clock_rows))


def clock_seconds(
    data: NDArray[np.uint8],
    n: int,
    width: int,
    spans: dict[str, tuple[int, int]],
    ranges: dict[str, tuple[int, int]],
) -> tuple[NDArray[np.float64], int | None] | None:
    """Seconds after midnight of ``n`` stamps of one layout, or None when a stamp's layout
    differs from the first's (the caller takes the general path).

    Parameters
    ----------
    data : numpy.ndarray of uint8
        The stamps' bytes, ``n * width`` of them, row after row.
    n, width : int
        Stamps, and bytes in each.
    spans : dict of str to (int, int)
        The byte range of each directive of the pattern in a stamp (keys from
        :data:`FIELDS`).
    ranges : dict of str to (int, int)
        Smallest and largest value of each directive.

    Returns
    -------
    (seconds, bad) or None
        ``seconds`` NaN where a value is out of range; ``bad`` the first such row (None when
        all are in range).
    """
    table = np.full((4, 2), -1, dtype=np.int64)
    lows = np.zeros(4, dtype=np.int64)
    highs = np.zeros(4, dtype=np.int64)
    digit = np.zeros(width, dtype=np.bool_)
    for k, code in enumerate(FIELDS):
        if code in spans:
            a, b = spans[code]
            table[k] = (a, b)
            lows[k], highs[k] = ranges[code]
            digit[a:b] = True
    out = np.empty(n)
    first = np.ascontiguousarray(data[:width])
    kernel = _kernel()
    pieces = thread_ranges(n, FAST_ROWS // 2)

    def piece(k: int) -> int:
        start, stop = pieces[k]
        return int(kernel(data, start, stop, width, first, digit, table, lows, highs, _POW10, out))

    found = in_threads(piece, len(pieces))  # the loop releases the GIL
    if LAYOUT_DIFFERS in found:
        return None
    bad = [row for row in found if row >= 0]
    return out, min(bad) if bad else None
