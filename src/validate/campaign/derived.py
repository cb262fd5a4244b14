"""The channels a recording's reader keys derive: the vertical of a tilted 3-axis sensor, the
speed track of a speed channel, and the saturation (flat top) check; for
:mod:`validate.campaign.recording`."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from validate.campaign.run_keys import VERTICAL
from validate.errors import FormatError, ValidateError
from validate.io._clipping import clipping_meta, flat_top_meta
from validate.io.reader_keys import ReaderKeys
from validate.irregular import find_gaps
from validate.orientation import gravity_direction, project, remove_gravity
from validate.signal import Signal, Step
from validate.speed_track import SpeedTrack, speed_track
from validate.units import a_quantity, to_si

__all__ = [
    "FILLED_GAPS_LISTED",
    "extras",
    "filled_gaps",
    "input_range",
    "saturation",
    "speed",
    "vertical",
]


def saturation(channels: dict[str, np.ndarray], times: np.ndarray) -> dict[str, Any]:
    """``{"runs", "samples", "channels": {name: flat top}}`` of the channels (samples at
    ``times``, s in the record's time) with a flat top
    (:func:`validate.io._clipping.flat_top_meta`), each located by ``"times"``: the first
    and last sample time of each flat top; empty when none has one."""
    found = {name: flat_top_meta(values) for name, values in channels.items()}
    found = {name: top for name, top in found.items() if top}
    for top in found.values():
        top["times"] = [[float(times[i]), float(times[j])] for i, j in top.pop("at")]
    if not found:
        return {}
    return {
        "runs": sum(int(t["runs"]) for t in found.values()),
        "samples": sum(int(t["samples"]) for t in found.values()),
        "channels": found,
    }


FILLED_GAPS_LISTED = 1000
"""At most this many pauses in resampled time stamps are kept (the longest): those that
matter are the long ones (:func:`filled_gaps`)."""


def filled_gaps(times: np.ndarray) -> dict[str, Any]:
    """``{"filled_gaps": [[t_a, t_b], ...]}``: the pauses of irregular time stamps that the
    resampling fills in (steps over :data:`~validate.irregular.GAP_OVER_MEDIAN` times the
    median, the longest :data:`FILLED_GAPS_LISTED`, in time order), at ``times`` (s in the
    record's time); empty when none. One inside the bump event that may hide its peak makes
    the run ``outside_validity`` (:func:`validate.campaign.record_checks.record_limits`)."""
    found = find_gaps(times, 0.0)
    if found.size == 0:
        return {}
    steps = times[found + 1] - times[found]
    kept = np.sort(found[np.argsort(-steps, kind="stable")[:FILLED_GAPS_LISTED]])
    return {"filled_gaps": [[float(times[i]), float(times[i + 1])] for i in kept]}


def input_range(path: Path, keys: ReaderKeys, signal: Signal) -> dict[str, Any]:
    """The clipping metadata of ``signal`` at the run's declared ``input_range``
    (:func:`validate.io._clipping.clipping_meta`: ``clip_level``, ``clipped_samples``,
    ``range_peak``), which replaces a range the file declares; empty without one.

    Raises
    ------
    FormatError
        When the range is not of the channel's quantity (``"2 g"`` for a channel in m).
    """
    declared = keys.input_range_si
    if declared is None:
        return {}
    value, quantity = declared
    if signal.quantity != quantity:
        msg = (
            f"{path}: input_range {keys.input_range!r} is {a_quantity(quantity)}, and channel "
            f"{signal.name[:40]!r} is in {signal.unit!r}"
        )
        raise FormatError(msg)
    return {"range_peak": value, **clipping_meta(np.asarray(signal.data), value)}


def extras(saturation: dict[str, Any], speed: SpeedTrack | None) -> dict[str, Any]:
    """The metadata a read signal gains: ``saturation`` and ``speed_channel`` (when found)."""
    extra: dict[str, Any] = {}
    if saturation:
        extra["saturation"] = saturation
    if speed is not None:
        extra["speed_channel"] = speed.to_dict()
    return extra


def speed(
    path: Path,
    name: str,
    unit: str,
    original: str,
    times: np.ndarray,
    values: np.ndarray,
    conversion: str = "",
) -> SpeedTrack:
    """The speed channel ``name`` (``values`` in ``unit`` at ``times``) as a track, with the
    reader's ``conversion`` doubt (:attr:`SpeedTrack.conversion`).

    Raises
    ------
    FormatError
        When its unit is not a speed, or its times are unusable.
    """
    if to_si(unit).quantity != "velocity":
        msg = (
            f"{path}: speed_channel {name!r} is in {original or unit!r}, not a speed: set "
            "speed_unit (m/s, km/h)"
        )
        raise FormatError(msg)
    try:
        track = speed_track(times, values, name=name, original_unit=original or unit)
    except ValidateError as exc:
        raise FormatError(f"{path}: {exc}") from None
    return replace(track, conversion=conversion) if conversion else track


def vertical(
    path: Path,
    axes: Sequence[Signal],
    times: np.ndarray,
    sampled: Callable[[np.ndarray], np.ndarray],
    speed: SpeedTrack | None,
    *,
    origin: float,
) -> Signal:
    """The channel ``vertical`` from the three axes' window samples (``axes``: samples at
    ``times``, possibly irregular; ``sampled`` puts a series on the output grid, whose rate,
    start and history the first axis carries); ``origin`` is the record's first time, from
    which ``start`` and ``end`` count.

    Raises
    ------
    FormatError
        When the axes are not accelerations, or the sensor's mount moved within the samples
        (:attr:`~validate.orientation.GravityEstimate.moved`: the projection would be wrong
        there), naming where and suggesting a window.
    """
    units = sorted({a.unit for a in axes})
    if units != ["m/s^2"]:
        msg = f"{path}: axes must be accelerations (m/s^2 after conversion), found {units}"
        raise FormatError(msg)
    x, y, z = (a.data for a in axes)
    estimate = gravity_direction(times, x, y, z)
    if estimate.moved is not None:
        a, b = (t - origin for t in estimate.moved)
        msg = (
            f"{path}: the sensor's mount is not fixed: from {a:.1f} to {b:.1f} s (from the first "
            f"sample) its axes point {estimate.moved_deg:.0f} degrees away from the gravity "
            "direction of the rest, so no one projection gives the vertical; give the run a "
            "window (start, end) in which the sensor did not move"
        )
        raise FormatError(msg)
    vertical, g = remove_gravity(sampled(project(x, y, z, estimate)))
    first = axes[0]
    meta = {
        **{k: v for k, v in first.meta.items() if k not in ("column", "track", "saturation")},
        **extras(saturation({a.name: a.data for a in axes}, times), speed),
        "axes": [a.name for a in axes],
        "original_unit": "/".join(sorted({str(a.meta.get("original_unit")) for a in axes})),
    }
    step = Step(name="vertical", params={**estimate.to_dict(), "gravity_removed": g})
    return Signal(
        data=vertical,
        fs=first.fs,
        t0=first.t0,
        name=VERTICAL,
        unit="m/s^2",
        quantity="acceleration",
        source=str(path),
        meta=meta,
        history=(*first.history, step),
    )
