"""Clipped samples: at a declared input range, or a flat top where no range is declared."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "CLIP_FRACTION",
    "FLAT_TOP_LISTED",
    "FLAT_TOP_RTOL",
    "FLAT_TOP_RUN",
    "clipping_meta",
    "flat_top_meta",
    "runs",
]

CLIP_FRACTION = 0.995
"""Samples whose magnitude reaches this fraction of the input range are counted as clipped."""

FLAT_TOP_RUN = 3
"""Consecutive samples at the record's largest magnitude that make a flat top (saturation):
a smooth peak sampled at 5x its frequency or more reaches its maximum at one sample."""

FLAT_TOP_LISTED = 1000
"""At most this many flat tops are located (sample indices) in the metadata."""

FLAT_TOP_RTOL = 1e-6
"""Samples within this fraction of the largest magnitude count as "at" it (the sensor's
full-scale code written with a few digits)."""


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


def flat_top_meta(values: np.ndarray, *, min_run: int = FLAT_TOP_RUN) -> dict[str, Any]:
    """Saturation at a range nobody declared: runs of samples held at the record's max |x|.

    Parameters
    ----------
    values : numpy.ndarray
        Samples (finite).
    min_run : int
        Fewest consecutive samples at the top that make a flat top.

    Returns
    -------
    dict
        ``{"level": L, "runs": r, "samples": n, "at": [[first, last], ...]}`` when ``r >= 1``
        runs of at least ``min_run`` consecutive samples have ``|x| >= L (1 - 1e-6)`` with
        ``L = max |x|`` (``n`` samples in those runs; ``at``: the first and last sample index
        of each, the first :data:`FLAT_TOP_LISTED`); empty otherwise.

    Notes
    -----
    A sensor driven beyond its range repeats its full-scale value; a peak of a signal sampled
    at ``fs`` stays within ``L (1 - ε)`` of its maximum for about ``fs sqrt(2ε) / (π f)``
    samples, far below one for ``ε = 1e-6``, so a smooth peak is never a flat top.
    """
    if values.size < min_run:
        return {}
    magnitude = np.abs(values)
    level = float(magnitude.max())
    if level == 0.0:
        return {}
    at_top = magnitude >= level * (1.0 - FLAT_TOP_RTOL)
    if np.count_nonzero(at_top) < min_run:
        return {}
    starts, ends = runs(at_top, min_run)
    if starts.size == 0:
        return {}
    at = np.column_stack([starts, ends - 1])[:FLAT_TOP_LISTED]
    return {
        "level": level,
        "runs": int(starts.size),
        "samples": int((ends - starts).sum()),
        "at": at.tolist(),
    }


def runs(mask: np.ndarray, least: int) -> tuple[np.ndarray, np.ndarray]:
    """``(starts, stops)`` of the runs of ``least`` or more consecutive True entries of the
    boolean ``mask`` (``mask[starts[k]:stops[k]]`` all True)."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    long = stops - starts >= least
    return starts[long], stops[long]
