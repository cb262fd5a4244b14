"""The compiled DTW scan of ISO 18571 gives the same sums as the vectorised anti-diagonal scan
(bit for bit) and as a plain full-matrix dynamic programme written here."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from validate.dtw_kernel import dtw_path_sums, python_path_sums
from validate.iso18571 import _dtw_scan


def _full_matrix(x: np.ndarray, y: np.ndarray, r: int) -> tuple[float, float]:
    """The textbook recursion on the whole N x N matrix, then the path backtracked from the
    end with the tie rule (diagonal, then (i-1, j), then (i, j-1)) and the sums added up."""
    n = x.size
    d = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(n):
            if abs(i - j) > r:
                continue
            cost = (x[i] - y[j]) ** 2
            if i == 0 and j == 0:
                d[i, j] = cost
                continue
            a = d[i - 1, j - 1] if i and j else np.inf
            b = d[i - 1, j] if i else np.inf
            c = d[i, j - 1] if j else np.inf
            d[i, j] = cost + min(a, b, c)
    path = [(n - 1, n - 1)]
    i = j = n - 1
    while i or j:
        a = d[i - 1, j - 1] if i and j else np.inf
        b = d[i - 1, j] if i else np.inf
        c = d[i, j - 1] if j else np.inf
        if a <= min(b, c):
            i, j = i - 1, j - 1
        elif c < b:
            j -= 1
        else:
            i -= 1
        path.append((i, j))
    path.reverse()
    return (
        sum(abs(x[p] - y[q]) for p, q in path),
        sum(abs(x[p]) for p, _ in path),
    )


series = st.integers(1, 40).flatmap(
    lambda n: st.tuples(
        arrays(np.float64, n, elements=st.floats(-5, 5, width=16)),
        arrays(np.float64, n, elements=st.floats(-5, 5, width=16)),
        st.integers(0, n - 1),
    )
)


@settings(max_examples=200, deadline=None)
@given(series)
def test_compiled_scan_equals_both_references(case):
    """Coarse float16 values make ties frequent, so the tie rule is exercised."""
    x, y, r = case
    compiled = dtw_path_sums(x, y, r)
    _, sum_diff, sum_x = _dtw_scan(x, y, r, keep_path=False)
    assert compiled == (sum_diff, sum_x)  # same operations in the same order: bit for bit
    assert python_path_sums(x, y, r) == compiled
    np.testing.assert_allclose(compiled, _full_matrix(x, y, r), rtol=1e-12, atol=1e-12)


def test_long_pair_equal_bit_for_bit():
    """A 2.75 s window at 10 kHz with the 10 % band of ISO 18571."""
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.standard_normal(27_500))
    c = 1.1 * t + rng.standard_normal(t.size)
    _, sum_diff, sum_x = _dtw_scan(t, c, 2750, keep_path=False)
    assert dtw_path_sums(t, c, 2750) == (sum_diff, sum_x)
