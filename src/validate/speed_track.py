"""A speed channel (GPS, a wheel-speed sensor) kept beside a record: binned means of its valid
samples, and the mean over an interval.

A GPS speed written into an accelerometer log repeats its value between fixes and marks a
missing fix with ``-1`` (or leaves the cell empty). :func:`speed_track` keeps, for bins of
:data:`SPEED_BIN_S` or more, the mean and the count of the valid samples (finite, >= 0); the
track is small enough to travel in a stored signal's metadata, and :meth:`SpeedTrack.mean`
gives the mean speed over an event. Pure functions on arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from validate.errors import ProcessingError

__all__ = [
    "MAX_SPEED_BINS",
    "SPEED_BIN_S",
    "STOP_DECELERATION",
    "SpeedTrack",
    "speed_track",
    "zero_dropouts",
]

SPEED_BIN_S = 0.1
"""Shortest bin of a speed track (s); a slower channel gets its mean step."""

MAX_SPEED_BINS = 20_000
"""Most bins a track holds (about 200 kB of metadata); a longer record gets longer bins."""


@dataclass(frozen=True, kw_only=True)
class SpeedTrack:
    """Binned valid samples of a speed channel.

    Attributes
    ----------
    name : str
        The channel's name.
    original_unit : str
        Its unit in the file (the values here are m/s).
    start : float
        Start of the first bin, s in the record's own time.
    bin_s : float
        Bin length (s).
    means : tuple of float
        Mean of the valid samples in each bin (m/s); NaN where there is none.
    counts : tuple of int
        Valid samples in each bin.
    samples, invalid : int
        Samples in all, and those skipped (negative, NaN, a 0 the car cannot have read).
    conversion : str
        The reader's doubt about the channel's conversion (an NVGate ``Coef_A`` off its
        unit), said with the run's warnings; empty when none.
    """

    name: str
    original_unit: str
    start: float
    bin_s: float
    means: tuple[float, ...]
    counts: tuple[int, ...]
    samples: int
    invalid: int
    conversion: str = ""

    def mean(self, start: float, end: float) -> float | None:
        """Mean speed (m/s) of the valid samples in the bins whose centre lies in
        ``[start, end]`` (at least the bin holding the interval's middle); None when they
        hold no valid sample.

        .. math:: \\bar v = \\sum_b n_b \\bar v_b \\Big/ \\sum_b n_b
        """
        centres = self.start + (np.arange(len(self.means)) + 0.5) * self.bin_s
        inside = (centres >= start) & (centres <= end)
        centre = 0.5 * (start + end)
        if math.isfinite(centre):
            middle = math.floor((centre - self.start) / self.bin_s)
            if 0 <= middle < len(self.means):
                inside[middle] = True
        counts = np.asarray(self.counts, dtype=np.float64)[inside]
        if counts.sum() == 0:
            return None
        means = np.nan_to_num(np.asarray(self.means, dtype=np.float64)[inside])
        return float((means * counts).sum() / counts.sum())

    def spread(self, start: float, end: float) -> float | None:
        r"""The spread (m/s) of the speed over ``[start, end]``: the count-weighted standard
        deviation of the bin means there, a standard uncertainty of the mean speed that holds
        when the car speeds up or slows down during the event; None with fewer than two bins
        holding valid samples.

        .. math:: s = \sqrt{\frac{\sum_b n_b (\bar v_b - \bar v)^2}{\sum_b n_b}
                  \cdot \frac{B}{B - 1}}
        """
        centres = self.start + (np.arange(len(self.means)) + 0.5) * self.bin_s
        inside = (centres >= start) & (centres <= end)
        counts = np.asarray(self.counts, dtype=np.float64)[inside]
        means = np.asarray(self.means, dtype=np.float64)[inside]
        valid = (counts > 0) & np.isfinite(means)
        b = int(valid.sum())
        if b < 2:
            return None
        counts, means = counts[valid], means[valid]
        mean = float((means * counts).sum() / counts.sum())
        variance = float((counts * (means - mean) ** 2).sum() / counts.sum()) * b / (b - 1)
        return math.sqrt(variance)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN bins as None), for a signal's metadata."""
        return {
            "name": self.name,
            "original_unit": self.original_unit,
            "start": self.start,
            "bin_s": self.bin_s,
            "means": _rounded(self.means),
            "counts": list(self.counts),
            "samples": self.samples,
            "invalid": self.invalid,
            **({"conversion": self.conversion} if self.conversion else {}),
        }

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> SpeedTrack:
        """The track of :meth:`to_dict`."""
        return cls(
            name=str(doc["name"]),
            original_unit=str(doc["original_unit"]),
            start=float(doc["start"]),
            bin_s=float(doc["bin_s"]),
            means=tuple(math.nan if m is None else float(m) for m in doc["means"]),
            counts=tuple(int(c) for c in doc["counts"]),
            samples=int(doc["samples"]),
            invalid=int(doc["invalid"]),
            conversion=str(doc.get("conversion", "")),
        )


def _rounded(means: tuple[float, ...]) -> list[float | None]:
    """The bin means to 0.1 mm/s, NaN as None (vectorised: a track may hold 20 000 bins)."""
    values = np.round(np.asarray(means, dtype=np.float64), 4)
    out: list[float | None] = values.tolist()
    for k in np.flatnonzero(np.isnan(values)):
        out[int(k)] = None
    return out


STOP_DECELERATION = 9.80665
"""Hardest a car brakes to a stop or pulls away from one, m/s² (1 g): a speed of 0 between
two moving readings closer in time than stopping and starting again at this rate allows is a
logger's "no fix" written as 0 (:func:`zero_dropouts`)."""


def zero_dropouts(times: np.ndarray, speeds: np.ndarray, valid: np.ndarray) -> np.ndarray:
    r"""The samples of ``speeds`` (m/s) that read 0 where the car cannot have stopped: each run
    of zeros whose valid readings just before (``v_b``, at ``t_b``: when that value was first
    read, a logger holding a fix until the next) and just after (``v_a``, at ``t_a``) are
    too close in time for a stop,

    .. math:: t_a - t_b < (v_b + v_a) / a_{max}, \quad a_{max} = 1\,g

    (:data:`STOP_DECELERATION`; a missing side, at the record's ends or an invalid reading,
    counts as 0). Was: a logger that writes 0 for "no fix" moved the mean speed of the event
    from 30 to 21 km/h, and the model's own record failed at +9 % peak error, silently."""
    zero = valid & (speeds == 0.0)
    if not zero.any():
        return zero
    edges = np.diff(np.concatenate([[0], zero.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    n = speeds.size
    before = np.maximum(starts - 1, 0)
    after = np.minimum(stops, n - 1)
    v_b = np.where((starts > 0) & valid[before], speeds[before], 0.0)
    v_a = np.where((stops < n) & valid[after], speeds[after], 0.0)
    # the reading before counts from its fix: the first sample of the value a logger holds
    # between fixes (was: its last, so a real stop between 1 Hz fixes was dropped)
    firsts = np.concatenate([[0], np.flatnonzero(np.diff(speeds) != 0) + 1])
    fix = firsts[np.searchsorted(firsts, before, side="right") - 1]
    t_b = np.where(starts > 0, times[fix], times[starts])
    t_a = np.where(stops < n, times[after], times[stops - 1])
    dropped = (t_a - t_b) < (v_b + v_a) / STOP_DECELERATION
    out = np.zeros(n, dtype=bool)
    for first, stop in zip(starts[dropped], stops[dropped], strict=True):
        out[first:stop] = True
    return out


def speed_track(t: Any, v: Any, *, name: str, original_unit: str) -> SpeedTrack:
    """Bin a speed channel's valid samples.

    Parameters
    ----------
    t : array_like
        Sample times (s, the record's own time), non-decreasing.
    v : array_like
        Speeds in m/s; negative values and NaN are invalid (``-1`` is a GPS logger's
        "no fix"), and so are zeros where the car cannot have stopped
        (:func:`zero_dropouts`: another logger's "no fix").
    name, original_unit : str
        Recorded with the track.

    Returns
    -------
    SpeedTrack
        Bins of ``max(SPEED_BIN_S, mean step, span / MAX_SPEED_BINS)`` from ``t[0]``.

    Raises
    ------
    ProcessingError
        Sizes that differ, no sample, or non-finite or decreasing times.
    """
    times = np.asarray(t, dtype=np.float64)
    speeds = np.asarray(v, dtype=np.float64)
    if times.size != speeds.size or times.size == 0:
        msg = f"speed channel {name!r}: {speeds.size} values for {times.size} time stamps"
        raise ProcessingError(msg)
    if not np.all(np.isfinite(times)) or np.any(times[1:] < times[:-1]):
        msg = f"speed channel {name!r}: time stamps must be finite and non-decreasing"
        raise ProcessingError(msg)
    span = float(times[-1] - times[0])
    step = span / (times.size - 1) if times.size > 1 else 0.0
    bin_s = max(SPEED_BIN_S, step, span / MAX_SPEED_BINS)
    nbins = int(span // bin_s) + 1
    with np.errstate(invalid="ignore"):
        valid = speeds >= 0  # False for NaN too
    valid &= ~zero_dropouts(times, speeds, valid)
    # the bins are contiguous runs of the (sorted) samples: sums by reduceat
    starts = np.searchsorted(times, times[0] + bin_s * np.arange(nbins), side="left")
    starts[0] = 0
    filled = np.flatnonzero(np.diff(np.append(starts, times.size)) > 0)
    counts = np.zeros(nbins, dtype=np.int64)
    sums = np.zeros(nbins)
    counts[filled] = np.add.reduceat(valid.astype(np.int64), starts[filled])
    sums[filled] = np.add.reduceat(np.where(valid, speeds, 0.0), starts[filled])
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return SpeedTrack(
        name=name,
        original_unit=original_unit,
        start=float(times[0]),
        bin_s=bin_s,
        means=tuple(means.tolist()),
        counts=tuple(counts.tolist()),
        samples=int(speeds.size),
        invalid=int(speeds.size - np.count_nonzero(valid)),
    )
