"""Irregular time stamps: the resampler against exact answers (straight lines, slow sines, a
tone that must not alias), step statistics and gaps against numpy on the same stamps."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validate.errors import ProcessingError
from validate.irregular import (
    find_gaps,
    grid_size,
    oversampling,
    resample_irregular,
    step_statistics,
)


@st.composite
def _stamps(draw, min_size=2, max_size=400):
    """Non-decreasing stamps: steps from 0 (a repeated stamp) to 50 ms, any offset."""
    steps = draw(
        st.lists(
            st.one_of(st.just(0.0), st.floats(1e-4, 0.05)), min_size=min_size, max_size=max_size
        )
    )
    start = draw(st.floats(-1e4, 1e4))
    t = start + np.concatenate([[0.0], np.cumsum(steps)])
    if t[-1] <= t[0]:
        t[-1] = t[0] + 0.01
    return t


@settings(max_examples=80, deadline=None)
@given(_stamps(), st.floats(1.0, 2000.0), st.floats(-10, 10), st.floats(-10, 10))
def test_a_straight_line_is_reproduced_on_any_grid(t, fs, a, b):
    y = resample_irregular(t, a + b * (t - t[0]), fs)
    grid = np.arange(grid_size(t, fs)) / fs
    assert y.size == grid.size == int(np.floor((t[-1] - t[0]) * fs * (1 + 1e-12))) + 1
    np.testing.assert_allclose(y, a + b * grid, atol=1e-8 * (1 + abs(a) + abs(b) * grid[-1]))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([50.0, 100.0, 200.0]))
def test_a_slow_sine_on_jittered_stamps(seed, fs):
    """Stamps at ~200 Hz (4-6 ms, bursts of 1 ms): a 2 Hz sine comes back within 1 % of its
    amplitude away from the ends. (A pause loses what happened in it: a 158 ms pause is a
    straight chord across a third of this sine's period.)"""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.004, 0.006, 3000)
    steps[rng.random(steps.size) < 0.02] = 0.001
    t = np.concatenate([[0.0], np.cumsum(steps)])
    y = resample_irregular(t, np.sin(2 * np.pi * 2.0 * t), fs)
    grid = np.arange(y.size) / fs
    inner = slice(int(fs), -int(fs))
    np.testing.assert_allclose(y[inner], np.sin(2 * np.pi * 2.0 * grid[inner]), atol=0.01)


def test_a_tone_above_the_new_nyquist_does_not_alias():
    """A 260 Hz tone logged at ~1 kHz and resampled to 100 Hz would fold to 40 Hz if the
    samples were simply interpolated; the anti-aliasing removes it."""
    rng = np.random.default_rng(4)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.0008, 0.0012, 20_000))])
    x = np.sin(2 * np.pi * 5.0 * t) + np.sin(2 * np.pi * 260.0 * t)
    grid = np.arange(grid_size(t, 100.0)) / 100.0
    wanted = np.sin(2 * np.pi * 5.0 * grid)
    inner = slice(100, -100)

    def rms(v):
        return float(np.sqrt(np.mean(v[inner] ** 2)))

    assert rms(np.interp(grid, t, x) - wanted) > 0.3  # what plain interpolation does
    assert rms(resample_irregular(t, x, 100.0) - wanted) < 0.02
    assert oversampling(step_statistics(t), 100.0) == 4  # dense stamps: the finest grid


def test_step_statistics_and_gaps():
    t = np.array([0.0, 0.005, 0.005, 0.011, 0.015, 5.015, 5.02, 5.025])
    stats = step_statistics(t)
    steps = np.diff(t)
    assert (stats.count, stats.repeated) == (7, 1)
    assert (stats.min, stats.max) == (0.0, pytest.approx(5.0))
    assert stats.median == pytest.approx(np.median(steps[steps > 0]))
    assert stats.longest_at == pytest.approx(0.015)
    assert stats.median_rate == pytest.approx(1 / stats.median)
    np.testing.assert_array_equal(find_gaps(t, 1.0), [4])
    assert find_gaps(t, 6.0).size == 0
    slow = np.arange(10) * 2.0  # 0.5 Hz, evenly: no pause however long the step
    assert find_gaps(slow, 1.0).size == 0


@pytest.mark.parametrize(
    ("t", "x", "why"),
    [
        ([0.0, 0.2, 0.1], [1, 2, 3], r"stamp 2 \(0.1 s\) is before stamp 1"),
        ([0.0, 0.0], [1, 2], "span no time"),
        ([0.0, 0.1, 0.2], [1, 2], "2 samples for 3 time stamps"),
        ([0.0, 0.1], [1, np.nan], "samples: sample 1 is nan"),
    ],
)
def test_bad_input(t, x, why):
    with pytest.raises(ProcessingError, match=why):
        resample_irregular(t, x, 10.0)


def _exact_cell_means(t, x, h, cells):
    """The mean of the piecewise-linear interpolant over each cell, by the trapezoid rule on
    the merged breakpoints (the stamps and the cell edges): exact for a piecewise-linear
    function. The end segments are extended as straight lines, as the resampler does."""
    edges = (np.arange(cells + 1) - 0.5) * h
    left = (x[1] - x[0]) / (t[1] - t[0])
    right = (x[-1] - x[-2]) / (t[-1] - t[-2])
    lo, hi = min(edges[0], t[0]) - 1.0, max(edges[-1], t[-1]) + 1.0
    knots_t = np.concatenate([[lo], t, [hi]])
    knots_x = np.concatenate([[x[0] + left * (lo - t[0])], x, [x[-1] + right * (hi - t[-1])]])
    out = np.empty(cells)
    for j in range(cells):
        a, b = edges[j], edges[j + 1]
        inner = knots_t[(knots_t > a) & (knots_t < b)]
        u = np.concatenate([[a], inner, [b]])
        v = np.interp(u, knots_t, knots_x)
        out[j] = np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(u)) / h
    return out


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 300), st.sampled_from([1, 2, 3, 7]))
def test_cell_means_are_exact_and_independent_of_the_threads(seed, n, pieces):
    from validate import irregular

    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 0.02, n - 1))])
    x = rng.normal(size=n)
    h = float(rng.uniform(0.002, 0.03))
    cells = int(t[-1] / h) + 1
    wanted = _exact_cell_means(t, x, h, cells)
    means, _ = irregular._kernels()
    bounds = np.linspace(0, cells, pieces + 1).astype(int)
    got = np.empty(cells)
    for a, b in itertools.pairwise(bounds):  # the ranges the threads take
        means(t, x, 0.0, 0.0, h, int(a), got[a:b])
    np.testing.assert_allclose(got, wanted, rtol=0, atol=1e-12 * (1 + np.abs(x).max()))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 3000), st.integers(2, 4))
def test_decimate_is_scipys_resample_poly(seed, n, factor):
    from scipy.signal import firwin, resample_poly

    from validate.irregular import decimate, decimation_taps

    np.testing.assert_allclose(
        decimation_taps(factor),
        firwin(20 * factor + 1, 1 / factor, window=("kaiser", 5.0)),
        rtol=0,
        atol=1e-15,
    )
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n) + np.linspace(0.0, rng.uniform(-5, 5), n) ** 2
    wanted = resample_poly(x, 1, factor, padtype="line")
    got = decimate(x, factor)
    assert got.shape == wanted.shape
    np.testing.assert_allclose(got, wanted, rtol=0, atol=1e-12 * (1 + np.abs(x).max()))


def test_decimate_in_threads_equals_one_range(monkeypatch):
    from validate import irregular, threads

    x = np.random.default_rng(3).normal(size=200_001)
    monkeypatch.setattr(irregular, "_THREAD_MIN", 10**9)  # one range
    whole = irregular.decimate(x, 3)
    monkeypatch.setattr(irregular, "_THREAD_MIN", 1000)
    monkeypatch.setattr(threads, "workers", lambda: 4)
    assert np.array_equal(irregular.decimate(x, 3), whole)  # the same sums per output


def test_the_resampled_samples_do_not_depend_on_the_number_of_threads(monkeypatch):
    """Was: each thread's range of cells started its integral afresh where the range began,
    so the last bits of the stored samples depended on the machine's CPU count."""
    from validate import irregular, threads

    rng = np.random.default_rng(7)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.001, 0.006, 300_000))])
    x = rng.normal(size=t.size)
    monkeypatch.setattr(irregular, "_MEANS_BLOCK", 1 << 12)
    runs = []
    for workers, least in ((1, 10**9), (2, 1), (3, 1), (8, 1)):
        monkeypatch.setattr(threads, "workers", lambda w=workers: w)
        monkeypatch.setattr(irregular, "_THREAD_MIN", least)
        runs.append(resample_irregular(t, x, 400.0))
    assert all(np.array_equal(r, runs[0]) for r in runs[1:])
