"""The checks every simulation of a run makes first: its output grid, its speeds, and whether
the road is resolved at that rate (:func:`validate.model.simulate`, the unilateral tire and the
peak tables share them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from validate.errors import ModelError
from validate.limits import (
    MAX_DURATION_S,
    MAX_SIMULATION_VALUES,
    SAMPLE_RATE_HZ,
    SPEED_KMH,
    check_range,
    check_samples,
)
from validate.model.road import Road

__all__ = ["MIN_BUMP_SAMPLES", "check_run", "speeds_ms", "substeps"]

MIN_BUMP_SAMPLES = 10
"""Fewest output samples over a bump that ``simulate`` accepts."""


def check_run(fs: float, duration: float, outputs: int = 1) -> int:
    """Check the output rate and run length; return the sample count ``round(duration·fs)``.

    ``fs`` must lie in :data:`validate.limits.SAMPLE_RATE_HZ`, ``duration`` be at most
    :data:`validate.limits.MAX_DURATION_S`, and ``outputs`` series of that many samples at
    most :data:`validate.limits.MAX_SIMULATION_VALUES` values -- all before anything is
    allocated.
    """
    try:
        fs_f, dur_f = float(fs), float(duration)
    except (TypeError, ValueError, OverflowError):
        msg = f"fs and duration must be numbers, got fs={fs!r}, duration={duration!r}"
        raise ModelError(msg) from None
    if not (math.isfinite(fs_f) and fs_f > 0):
        msg = f"fs must be a finite sampling frequency > 0 Hz, got {fs!r} (e.g. fs=10000)"
        raise ModelError(msg)
    if not (math.isfinite(dur_f) and dur_f > 0):
        msg = f"duration must be finite and > 0 s, got {duration!r} (e.g. duration=3.0)"
        raise ModelError(msg)
    check_range(fs_f, SAMPLE_RATE_HZ, "simulation fs", error=ModelError)
    if dur_f > MAX_DURATION_S:
        msg = f"duration must be at most {MAX_DURATION_S:g} s, got {dur_f:g} s"
        raise ModelError(msg)
    samples = dur_f * fs_f
    check_samples(
        samples * outputs,
        f"a simulation of {dur_f:g} s at {fs_f:g} Hz ({samples:.4g} samples x {outputs} output(s))",
        error=ModelError,
        limit=MAX_SIMULATION_VALUES,
    )
    n = round(samples)
    if n < 2:
        msg = f"duration {duration!r} s at fs {fs!r} Hz gives {n} sample(s); give at least 2"
        raise ModelError(msg)
    return n


def speeds_ms(speeds_kmh: float | Sequence[float] | np.ndarray) -> np.ndarray:
    """Speeds in km/h (a number or a 1-D list) as m/s, each checked finite, > 0 and within
    :data:`validate.limits.SPEED_KMH`."""
    try:
        v = np.atleast_1d(np.asarray(speeds_kmh, dtype=float))
    except (TypeError, ValueError, OverflowError):
        msg = f"speeds must be numbers in km/h, got {speeds_kmh!r}"
        raise ModelError(msg) from None
    if v.ndim != 1 or v.size == 0:
        msg = f"speeds must be a number or a 1-D list of km/h values, got {speeds_kmh!r}"
        raise ModelError(msg)
    bad = ~np.isfinite(v) | (v <= 0)
    if bad.any():
        msg = (
            f"speed must be finite and > 0 km/h, got {float(v[bad][0]):g} km/h; "
            "give the vehicle speed, e.g. 30"
        )
        raise ModelError(msg)
    for speed in v:
        check_range(float(speed), SPEED_KMH, "speed", error=ModelError)
    return v / 3.6


def substeps(road: Road, speed: float, fs: float, duration: float) -> int:
    """Check that ``fs`` resolves the road at ``speed`` (m/s); return the sub-step count."""
    kmh = speed * 3.6
    if road.resolve_length is not None:
        lasts = road.resolve_length / speed
        if lasts * fs < MIN_BUMP_SAMPLES:
            need = math.ceil(MIN_BUMP_SAMPLES / lasts)
            msg = (
                f"fs = {fs:g} Hz is too low for a {road.resolve_length:g} m bump at "
                f"{kmh:g} km/h: it lasts {lasts:.4g} s, only {lasts * fs:.3g} samples; "
                f"use fs >= {need} Hz"
            )
            raise ModelError(msg)
    travelled = speed * duration
    if travelled > road.max_distance:
        msg = (
            f"the road is {road.max_distance:g} m long but {duration:g} s at {kmh:g} km/h "
            f"covers {travelled:g} m; make the road longer or the run shorter"
        )
        raise ModelError(msg)
    return max(1, math.ceil(speed / (fs * road.max_step_length) - 1e-9))
