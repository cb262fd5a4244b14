"""The banded dynamic-time-warping scan of ISO/TS 18571's magnitude score, compiled.

:func:`dtw_path_sums` is the same recursion, tie rule and path sums as the vectorised
anti-diagonal scan of :func:`validate.iso18571.dtw_band` (kept there for the warping path),
written as two plain loops over the band and compiled by numba: a cell costs a few
nanoseconds instead of a numpy call per anti-diagonal, and memory is O(N) (two rows).

Both evaluate

.. math:: D_{i,j} = (x_i - y_j)^2 + \\min(D_{i-1,j-1}, D_{i-1,j}, D_{i,j-1}),
          \\quad |i - j| \\le r,

with ties going to the diagonal, then to (i-1, j), then to (i, j-1), and accumulate along
the chosen predecessors :math:`\\sum |x_i - y_j|` and :math:`\\sum |x_i|` with the same
floating-point operations in the same order, so the sums agree to the last bit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["dtw_path_sums"]

FloatArray = NDArray[np.float64]


def _path_sums(x: FloatArray, y: FloatArray, r: int) -> tuple[float, float]:
    n = x.size
    inf = np.inf
    # row i - 1 (read) and row i (written): cumulative cost and the two path sums
    prev_d = np.full(n, inf)
    prev_sd = np.zeros(n)
    prev_sx = np.zeros(n)
    cur_d = np.full(n, inf)
    cur_sd = np.zeros(n)
    cur_sx = np.zeros(n)
    for i in range(n):
        lo = max(0, i - r)
        hi = min(n - 1, i + r)
        xi = x[i]
        axi = abs(xi)
        # D[i-1, j-1] and D[i, j-1] with their sums, carried along the row; both lie outside
        # the band (infinite) at j = lo unless j - 1 is a cell of row i - 1
        if i > 0 and lo > 0:
            a, a_sd, a_sx = prev_d[lo - 1], prev_sd[lo - 1], prev_sx[lo - 1]
        else:
            a, a_sd, a_sx = inf, 0.0, 0.0
        c, c_sd, c_sx = inf, 0.0, 0.0
        for j in range(lo, hi + 1):
            diff = xi - y[j]
            ad = abs(diff)
            d = diff * diff
            if i == 0 and j == 0:
                cost, sd, sx = d, 0.0, 0.0
            else:
                # D[i-1, j]: row i - 1 never wrote beyond its band, so an unwritten cell is inf
                b = prev_d[j] if i > 0 else inf
                mn = b if b <= c else c
                if a <= mn:
                    cost, sd, sx = d + a, a_sd, a_sx
                elif c < b:
                    cost, sd, sx = d + c, c_sd, c_sx
                else:
                    cost, sd, sx = d + b, prev_sd[j], prev_sx[j]
                if i > 0:
                    a, a_sd, a_sx = b, prev_sd[j], prev_sx[j]
            c, c_sd, c_sx = cost, sd + ad, sx + axi
            cur_d[j], cur_sd[j], cur_sx[j] = c, c_sd, c_sx
        prev_d, cur_d = cur_d, prev_d
        prev_sd, cur_sd = cur_sd, prev_sd
        prev_sx, cur_sx = cur_sx, prev_sx
    return float(prev_sd[n - 1]), float(prev_sx[n - 1])


dtw_path_sums = cast(
    Callable[[FloatArray, FloatArray, int], tuple[float, float]],
    numba.njit(cache=True, nogil=True)(_path_sums),
)
"""``(sum |x_i - y_j|, sum |x_i|)`` along the optimal banded warping path of two float64
series of equal length N > 0, band half-width ``0 <= r <= N - 1`` (compiled on first use and
cached beside this module)."""

python_path_sums = _path_sums
"""The same function, interpreted (for tests on small inputs)."""
