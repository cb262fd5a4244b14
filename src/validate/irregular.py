"""Irregular time stamps: step statistics, gaps, and resampling onto a uniform grid.

Loggers on phones and data-logger boxes do not sample evenly: an Android logger at ~200 Hz
has steps from 1 to 158 ms, an iPhone logger at 5 Hz writes 0.1, 0.2 and 0.3 s steps, and
recordings pause. :func:`step_statistics` describes the steps, :func:`find_gaps` finds the
pauses, :func:`resample_irregular` puts the samples on a uniform grid with an anti-aliasing
filter suited to the local sampling rate. Pure functions on arrays; the reader keys of a run
(:mod:`validate.campaign.recording`) apply them and record them in the signal's history.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from validate.errors import ProcessingError
from validate.limits import MAX_RESAMPLED_VALUES, check_samples
from validate.processing import check_array, check_fs
from validate.threads import compiled, in_threads, ranges

__all__ = [
    "DENSE_QUANTILE",
    "GAP_OVER_MEDIAN",
    "MAX_OVERSAMPLING",
    "StepStatistics",
    "decimate",
    "decimation_taps",
    "find_gaps",
    "grid_size",
    "oversampling",
    "resample_irregular",
    "step_statistics",
]

FloatArray = NDArray[np.float64]

GAP_OVER_MEDIAN = 1.5
"""A step is a pause only when it is also this many times the median step."""

MAX_OVERSAMPLING = 4
"""Largest factor of the fine grid over the target rate (:func:`oversampling`)."""

DENSE_QUANTILE = 0.05
"""Steps shorter than this quantile of them (a burst, a few percent of the record) do not
raise the fine grid's factor: their cells average them (:func:`oversampling`)."""


@dataclass(frozen=True, kw_only=True)
class StepStatistics:
    """The time steps of a record (s).

    Attributes
    ----------
    count : int
        Number of steps (samples - 1).
    min, q01, q05, median, mean, max : float
        Smallest, 1st and 5th percentile, median, mean and largest step (the percentiles and
        the median of the steps longer than zero).
    repeated : int
        Steps of zero length (a stamp written twice).
    longest_at : float
        Where the longest step starts, s from the first stamp.
    median_rate : float
        ``1 / median`` (Hz): the record's typical sampling rate.
    """

    count: int
    min: float
    q01: float
    q05: float
    median: float
    mean: float
    max: float
    repeated: int
    longest_at: float
    median_rate: float

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict (for the processing history)."""
        return {k: (float(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def _times(t: Any, what: str = "time stamps") -> np.ndarray:
    arr = check_array(t, what, min_size=2)
    back = arr[1:] < arr[:-1]
    if back.any():
        k = int(np.flatnonzero(back)[0])
        msg = f"{what}: stamp {k + 1} ({arr[k + 1]:g} s) is before stamp {k} ({arr[k]:g} s)"
        raise ProcessingError(msg)
    if arr[-1] <= arr[0]:
        msg = f"{what}: the stamps span no time ({arr[0]:g} to {arr[-1]:g} s)"
        raise ProcessingError(msg)
    return arr


def step_statistics(t: Any) -> StepStatistics:
    """Describe the steps of non-decreasing time stamps ``t`` (s).

    Raises
    ------
    ProcessingError
        Fewer than two stamps, a stamp before the previous one, or no time spanned.
    """
    arr = _times(t)
    steps = np.diff(arr)
    longest = int(np.argmax(steps))
    smallest = float(steps.min())
    count, largest = int(steps.size), float(steps[longest])
    positive = steps if smallest > 0 else steps[steps > 0]
    repeated = count - positive.size
    quantiles = np.quantile(positive, [0.01, DENSE_QUANTILE, 0.5], overwrite_input=True)
    q01, q05, median = (float(q) for q in quantiles)  # (the steps are reordered now)
    return StepStatistics(
        count=count,
        min=smallest,
        q01=q01,
        q05=q05,
        median=median,
        mean=float((arr[-1] - arr[0]) / count),
        max=largest,
        repeated=repeated,
        longest_at=float(arr[longest] - arr[0]),
        median_rate=1.0 / median,
    )


def find_gaps(t: Any, max_gap: float) -> np.ndarray:
    """Indices ``i`` where the step ``t[i+1] - t[i]`` is a pause: longer than ``max_gap``
    (s) and than :data:`GAP_OVER_MEDIAN` times the median step (an evenly sampled record,
    however slow, has no pause)."""
    steps = np.diff(np.asarray(t, dtype=np.float64))
    long = np.flatnonzero(steps > max_gap)
    if long.size == 0:
        return long
    return long[steps[long] > GAP_OVER_MEDIAN * float(np.median(steps))]


def grid_size(t: Any, fs: float) -> int:
    """Samples of the uniform grid ``t[0] + k / fs`` that lie within ``[t[0], t[-1]]``."""
    arr = np.asarray(t, dtype=np.float64)
    return math.floor((arr[-1] - arr[0]) * fs * (1 + 1e-12)) + 1


def oversampling(stats: StepStatistics, fs: float) -> int:
    """The fine grid's factor ``M`` over the target rate ``fs``.

    ``M = ceil(1 / (fs q))`` clipped to 1 .. :data:`MAX_OVERSAMPLING`, ``q`` the
    :data:`DENSE_QUANTILE` quantile of the positive steps (``stats.q05``): 1 where (nearly)
    every step is at least the target step (the record is nowhere denser than the grid),
    more where a sizeable part of it is denser.
    """
    return int(min(MAX_OVERSAMPLING, max(1, math.ceil(1.0 / (fs * stats.q05) - 1e-9))))


def _means(
    t: FloatArray,
    x: FloatArray,
    origin: float,
    offset: float,
    h: float,
    j0: int,
    out: FloatArray,
) -> None:
    """Mean of the piecewise-linear interpolant of ``(t - origin, x - offset)`` over the cells
    ``[(j - 1/2) h, (j + 1/2) h)``, ``j = j0 .. j0 + out.size - 1``, into ``out``: the
    differences of its integral at the cell edges (the end segments extended as straight
    lines), in one pass over edges and segments together (``t`` non-decreasing, from
    ``origin``). The integral is taken from the segment holding the first edge, so that
    disjoint ranges of cells can be computed apart (in threads)."""
    n = t.size
    first = (j0 - 0.5) * h
    lo, hi = 0, n - 2  # the segment of the first edge: the last i <= n - 2 with t[i] <= edge
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if t[mid] - origin <= first:
            lo = mid
        else:
            hi = mid - 1
    i = lo
    cumulative = 0.0  # the integral from the first edge's segment start to t[i]
    previous = 0.0  # at the previous edge
    for j in range(out.size + 1):
        e = (j0 + j - 0.5) * h
        while i < n - 2 and t[i + 1] - origin <= e:
            step = (t[i + 1] - origin) - (t[i] - origin)
            cumulative += 0.5 * ((x[i] - offset) + (x[i + 1] - offset)) * step
            i += 1
        left, right = x[i] - offset, x[i + 1] - offset
        step = (t[i + 1] - origin) - (t[i] - origin)
        slope = (right - left) / step if step > 0 else 0.0
        u = e - (t[i] - origin)
        integral = cumulative + u * (left + 0.5 * slope * u)
        if j > 0:
            out[j - 1] = (integral - previous) / h
        previous = integral


_BLOCK = 256
"""Outputs of :func:`_decimate` accumulated together (the taps' inner loop runs over them)."""


def _decimate(x: FloatArray, taps: FloatArray, factor: int, q0: int, out: FloatArray) -> None:
    """``out[q - q0] = sum_k taps[k] x[q factor + half - k]``, ``q = q0 .. q0 + out.size - 1``
    (``half = (taps.size - 1) / 2``), ``x`` extended beyond its ends along the straight line
    through its first and last samples (``scipy.signal.upfirdn``'s ``mode="line"``)."""
    n = x.size
    k_count = taps.size
    half = (k_count - 1) // 2
    slope = (x[n - 1] - x[0]) / (n - 1)
    acc = np.zeros(_BLOCK)
    for b0 in range(q0, q0 + out.size, _BLOCK):
        b1 = min(b0 + _BLOCK, q0 + out.size)
        m = b1 - b0
        acc[:m] = 0.0
        inside = b0 * factor - half >= 0 and (b1 - 1) * factor + half <= n - 1
        for k in range(k_count):
            tap = taps[k]
            if inside:
                base = b0 * factor + half - k
                for r in range(m):
                    acc[r] += tap * x[base + r * factor]
            else:
                for r in range(m):
                    i = (b0 + r) * factor + half - k
                    if i < 0:
                        v = x[0] + i * slope
                    elif i >= n:
                        v = x[n - 1] + (i - n + 1) * slope
                    else:
                        v = x[i]
                    acc[r] += tap * v
        out[b0 - q0 : b1 - q0] = acc[:m]


_Means = Callable[[FloatArray, FloatArray, float, float, float, int, FloatArray], None]
_Decimate = Callable[[FloatArray, FloatArray, int, int, FloatArray], None]


@functools.cache
def _kernels() -> tuple[_Means, _Decimate]:
    """:func:`_means` and :func:`_decimate` compiled by numba (imported and compiled on first
    use, :func:`validate.threads.compiled`: an ingest of evenly sampled files never loads
    numba)."""
    return cast(_Means, compiled(_means)), cast(_Decimate, compiled(_decimate))


_THREAD_MIN = 1 << 18
"""Fewest cells or outputs worth a thread of their own."""


_MEANS_BLOCK = 1 << 16
"""Cells whose integral starts afresh at their first edge (:func:`_means`): fixed blocks,
whatever the number of threads that share them, so the rounding and the stored samples are
the same on every machine."""


def _cell_means(
    t: np.ndarray, x: np.ndarray, h: float, cells: int, *, origin: float = 0.0, offset: float = 0.0
) -> np.ndarray:
    """Mean of the piecewise-linear interpolant of ``(t - origin, x - offset)`` over the cells
    ``[(j - 1/2) h, (j + 1/2) h)``, ``j = 0 .. cells - 1``, exactly: the cumulative
    trapezoid integral is a quadratic in each segment (compiled by numba: one pass, no
    temporaries; blocks of :data:`_MEANS_BLOCK` cells, shared out among threads)."""
    means, _ = _kernels()
    out = np.empty(int(cells))
    blocks = -(-out.size // _MEANS_BLOCK)

    def task(k: int) -> None:
        first, last = parts[k]
        for j0 in range(first * _MEANS_BLOCK, min(last * _MEANS_BLOCK, out.size), _MEANS_BLOCK):
            block = out[j0 : j0 + _MEANS_BLOCK]
            means(t, x, float(origin), float(offset), float(h), j0, block)

    parts = ranges(blocks, _THREAD_MIN // _MEANS_BLOCK)
    in_threads(task, len(parts))
    return out


def decimation_taps(factor: int) -> FloatArray:
    """The low-pass FIR of ``scipy.signal.resample_poly(x, 1, factor)``: ``2 L + 1`` taps,
    ``L = 10 factor``, a Kaiser window (beta 5) on the ideal low-pass at ``1 / factor`` of
    the Nyquist frequency, scaled to unit gain at 0 Hz,

    .. math:: h_k \\propto \\frac{1}{M}\\operatorname{sinc}\\frac{k - L}{M}\\,w_k,
       \\qquad \\sum_k h_k = 1.
    """
    half = 10 * factor
    k = np.arange(2 * half + 1) - half
    taps = np.sinc(k / factor) / factor * np.kaiser(2 * half + 1, 5.0)
    return np.asarray(taps / taps.sum(), dtype=np.float64)


def decimate(x: Any, factor: int) -> np.ndarray:
    """Low-pass and keep every ``factor``-th sample: ``scipy.signal.resample_poly(x, 1, factor,
    padtype="line")`` (the taps of :func:`decimation_taps`, centred: no delay; the ends
    extended along the line through the first and last samples), compiled by numba and run
    in threads. ``ceil(len(x) / factor)`` samples."""
    arr = check_array(x, "samples", min_size=2)
    _, kernel = _kernels()
    out = np.empty(-(-arr.size // factor))
    taps = decimation_taps(int(factor))

    def task(k: int) -> None:
        a, b = parts[k]
        kernel(arr, taps, int(factor), a, out[a:b])

    parts = ranges(out.size, _THREAD_MIN)
    in_threads(task, len(parts))
    return out


def resample_irregular(
    t: Any, x: Any, fs: float, *, stats: StepStatistics | None = None
) -> np.ndarray:
    """Resample samples at irregular times onto the uniform grid ``t[0] + k / fs``.

    Parameters
    ----------
    t : array_like
        Time stamps in s, non-decreasing (a repeated stamp counts once, with the mean of
        its samples).
    x : array_like
        Samples at those times.
    fs : float
        The grid's rate (Hz).
    stats : StepStatistics, optional
        :func:`step_statistics` of ``t``, when the caller has it already.

    Returns
    -------
    numpy.ndarray
        :func:`grid_size` samples, ``y[k]`` at ``t[0] + k / fs``.

    Raises
    ------
    ProcessingError
        Non-finite input, sizes that differ, a stamp before the previous one, or a grid
        larger than :data:`validate.limits.MAX_SAMPLES`.

    Notes
    -----
    Let ``x(t)`` be the piecewise-linear interpolant of the samples and ``M`` the
    :func:`oversampling` factor. With ``M = 1`` (no stretch of the record is denser than
    the grid) the result is ``x(t_k)``: nothing above the local Nyquist frequency exists to
    alias. Otherwise ``x(t)`` is first averaged over cells of ``h = 1 / (M fs)`` centred on
    the fine grid ``t_0 + j h``,

    .. math:: \\bar x_j = \\frac1h \\int_{t_j - h/2}^{t_j + h/2} x(t)\\,dt,

    evaluated exactly from the cumulative trapezoid integral (a quadratic within each
    segment). Where samples are denser than the cells this averages them (a boxcar of width
    ``h``: the anti-aliasing of the dense stretch, -0.2 dB at ``fs/2`` for ``M = 4``, a
    zero at ``M fs``); where they are sparser it is the interpolation itself. The fine signal
    is then low-passed at ``fs/2`` and decimated by ``M`` with the linear-phase Kaiser FIR of
    :func:`validate.processing.resample` (:func:`decimate`: the same taps, no delay, and no
    import of ``scipy.signal``). A straight line ``a + b t`` is reproduced exactly on any
    grid, since every stage is exact on it.
    """
    times = _times(t)
    values = check_array(x, "samples", min_size=2)
    if values.size != times.size:
        msg = f"resample: {values.size} samples for {times.size} time stamps"
        raise ProcessingError(msg)
    fs = check_fs(fs, "resample fs")
    stats = stats or step_statistics(times)
    if stats.repeated:  # a stamp written twice counts once, with the mean of its values
        times, index = np.unique(times, return_inverse=True)
        values = np.bincount(index, weights=values) / np.bincount(index)
    n = grid_size(times, fs)
    factor = oversampling(stats, fs)
    check_samples(
        n * factor,
        f"resample to {fs:g} Hz: the grid",
        error=ProcessingError,
        limit=MAX_RESAMPLED_VALUES,
    )
    origin = float(times[0])
    offset = float(values.mean())
    if factor == 1 or n < 2:
        return np.interp(np.arange(n) / fs, times - origin, values - offset) + offset
    fine = (n - 1) * factor + 1
    means = _cell_means(times, values, 1.0 / (factor * fs), fine, origin=origin, offset=offset)
    out = decimate(means, factor)[:n]
    out += offset
    return out
