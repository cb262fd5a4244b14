"""What a real record needs said before it is compared, and the speed from its speed channel.

:func:`record_warnings` reads what the reader keys recorded on a stored signal
(:mod:`validate.campaign.recording`): saturation at a range the file does not declare, a
sampling rate too low for the model's modes, resampling of irregular time stamps, a speed
channel with invalid values. :func:`channel_speed_kmh` is the mean of the speed channel over
the compared event.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from validate.campaign.sections import DEFAULT_OUTPUT
from validate.model import QuarterCarParams, StateSpace, state_space
from validate.signal import Signal
from validate.speed_track import SpeedTrack
from validate.units import STANDARD_GRAVITY, a_quantity, to_si

__all__ = [
    "QUARTER_CAR_COMPARED",
    "channel_speed_kmh",
    "content_rate",
    "highest_natural_frequency",
    "nyquist_shortfall",
    "pair_quantity",
    "record_limits",
    "record_warnings",
    "undeclared_flat_tops",
]


QUARTER_CAR_COMPARED: tuple[str, str | None] = (DEFAULT_OUTPUT, "acceleration")
"""The quarter car's compared output and its quantity (:func:`record_limits`' ``compared``)."""


def pair_quantity(compared: tuple[str, str | None], unit: str) -> str:
    """What a compared pair measures: the quantity of the channel's ``unit``
    (:func:`validate.units.quantity_of`) when the model output (``compared``, as
    :func:`record_limits` takes it) is of it or of a quantity not known; "a mix of ..." when
    the two differ (the run is then ``outside_validity``: :func:`record_limits`)."""
    output = compared[1]
    channel = to_si(unit).quantity if unit else "unknown"
    if output is None or output == channel:
        return channel
    return f"mix of the model's {output} and a measured {channel}"


def highest_natural_frequency(model: QuarterCarParams | StateSpace) -> float:
    """The model's highest undamped natural frequency (Hz): the wheel-hop mode. ``model`` is
    the quarter car or the compared model's state space (a linear bond graph's).

    .. math:: f_{max} = \\max_k |λ_k| / 2π

    over the oscillating eigenvalues ``λ_k`` of its state matrix
    (:func:`validate.model.state_space`); all eigenvalues when none oscillates.
    """
    a = model.A if isinstance(model, StateSpace) else state_space(model).A
    lam = np.linalg.eigvals(a)
    scale = max(1.0, float(np.max(np.abs(lam))))
    oscillating = lam[np.abs(lam.imag) > 1e-9 * scale]
    chosen = oscillating if oscillating.size else lam
    return float(np.max(np.abs(chosen)) / (2.0 * math.pi))


def content_rate(raw: Signal) -> tuple[float, bool]:
    """The rate the record's content was sampled at (Hz), and whether that is the median
    rate of irregular stamps resampled onto a faster grid (then the grid's rate adds nothing
    above the original Nyquist frequency)."""
    for step in raw.history:
        if step.name == "resample_irregular":
            original = float(step.params["original_steps"]["median_rate"])
            if original < raw.fs:
                return original, True
    return raw.fs, False


def nyquist_shortfall(
    raw: Signal, params: QuarterCarParams | StateSpace | None
) -> tuple[float, bool, float] | None:
    """``(content rate, resampled, f_max)`` when the record's Nyquist frequency (of its content
    rate, :func:`content_rate`) is below the model's highest natural frequency ``f_max``
    (:func:`highest_natural_frequency`), which it then cannot resolve; None when it is not,
    or when ``params`` is None (no model given). The one test behind
    the warning of :func:`record_warnings` and the limit of :func:`record_limits`."""
    if params is None:
        return None
    rate, resampled = content_rate(raw)
    f_max = highest_natural_frequency(params)
    return (rate, resampled, f_max) if rate / 2.0 < f_max else None


UNIT_SLIPS = (STANDARD_GRAVITY, 1000.0)
"""Factors by which a conversion coefficient off its unit is a slip, not a calibration (a
channel in g written as m/s^2, mm as m): within 1 % of one, or of its inverse."""


def _unit_slip(ratio: Any) -> str | None:
    """``"9.807 times"`` or ``"1/1000 of"`` when ``ratio`` (the file's coefficient over the
    one its unit implies) is a unit slip (:data:`UNIT_SLIPS`); None else (a coefficient a few
    % off can be the sensor's calibration: a warning only)."""
    if not isinstance(ratio, int | float) or not math.isfinite(ratio) or ratio <= 0:
        return None
    for factor in UNIT_SLIPS:
        if abs(ratio / factor - 1) < 0.01:
            return f"{factor:.4g} times"
        if abs(ratio * factor - 1) < 0.01:
            return f"1/{factor:.4g} of"
    return None


def _hiding_pause(
    raw: Signal, params: QuarterCarParams | StateSpace | None, event: tuple[float, float]
) -> str | None:
    """Why a pause the resampling filled in (``filled_gaps``) inside ``event`` may hide the
    record's peak, or None: longer than half a period ``T`` of the model's fastest mode
    (:func:`highest_natural_frequency`; 10 Hz without a model), a whole peak fits in it;
    longer than ``T/4`` where the record at either end of it is at half the event's largest
    excursion or more, the peak it is on may be cut (its interpolation across a quarter
    period loses up to 30 %). Shorter pauses, and ``T/4`` to ``T/2`` ones where the record
    is quiet, cannot hide it."""
    gaps = raw.meta.get("filled_gaps") or ()
    if not gaps:
        return None
    period = 1.0 / (highest_natural_frequency(params) if params is not None else 10.0)
    first, last = event
    inside = [(a, b) for a, b in gaps if b - a > period / 4 and a <= last and b >= first]
    if not inside:
        return None
    data = np.asarray(raw.data)
    lo = max(0, int(np.floor((first - raw.t0) * raw.fs)))
    hi = min(data.size, int(np.ceil((last - raw.t0) * raw.fs)) + 1)
    level = float(np.median(data[lo:hi])) if hi > lo else 0.0
    largest = float(np.max(np.abs(data[lo:hi] - level))) if hi > lo else 0.0
    for a, b in inside:
        ends = [min(data.size - 1, max(0, round((t - raw.t0) * raw.fs))) for t in (a, b)]
        near = max(abs(float(data[i]) - level) for i in ends)
        if b - a > period / 2 or near >= 0.5 * largest:
            return (
                f"a pause of {b - a:.3f} s in the time stamps at {a:.3f} s, inside the bump "
                f"event, filled in by the resampling (the model's fastest mode has a period "
                f"of {period:.3f} s): the record may not hold its peak"
            )
    return None


def undeclared_flat_tops(raw: Signal) -> dict[str, dict[str, Any]]:
    """The channels (or the axes they were projected from) with flat tops at the record's
    largest magnitude, by name, where the file declares no input range (``saturation`` in the
    metadata; samples at a declared range are ``clipped_samples`` instead)."""
    top = raw.meta.get("saturation")
    if not top or raw.meta.get("clipped_samples"):
        return {}
    return dict(top["channels"])


def record_warnings(raw: Signal, params: QuarterCarParams | StateSpace | None) -> list[str]:
    """The warnings a real record needs (in the results row and the report).

    - a flat top at the record's largest magnitude (``saturation`` in the metadata) where the
      file declares no input range: the sensor saturated, its peaks are cut;
    - a sampling rate whose Nyquist frequency ``fs/2`` is below the compared model's highest
      natural frequency (:func:`highest_natural_frequency`): that mode cannot be resolved and
      the peaks cannot be compared (not checked when ``params`` is None);
    - resampling of irregular time stamps (the original step statistics);
    - a conversion the reader doubts (``conversion_warning``: an NVGate ``Coef_A`` that is
      not the one its unit implies; was: kept in the metadata, said nowhere);
    - a UFF dataset measured along a negative axis, turned to the positive one (``sign``);
    - invalid values in the speed channel (skipped).
    """
    warnings = []
    tops = undeclared_flat_tops(raw)
    if tops:
        where = ", ".join(
            f"{name!r} at {float(t['level']):.4g} m/s^2 ({t['runs']} runs, {t['samples']} samples)"
            for name, t in tops.items()
        )
        warnings.append(
            f"saturation: flat tops at the largest magnitude in {where}; the sensor range is "
            "not declared in the file, and the peaks there are cut"
        )
    short = nyquist_shortfall(raw, params)
    if short is not None:
        rate, resampled, f_max = short
        how = " (the median rate of its irregular time stamps)" if resampled else ""
        warnings.append(
            f"sampled at {rate:.3g} Hz{how}: the Nyquist frequency {rate / 2:.3g} Hz is below "
            f"the model's highest natural frequency {f_max:.3g} Hz (the wheel-hop mode), which "
            "this rate cannot resolve: the peaks cannot be compared"
        )
    for step in raw.history:
        if step.name == "resample_irregular":
            s = step.params["original_steps"]
            warnings.append(
                f"resampled from irregular time stamps to {float(step.params['fs']):g} Hz "
                f"(steps {1e3 * s['min']:.3g} to {1e3 * s['max']:.4g} ms, median "
                f"{1e3 * s['median']:.3g} ms, {s['repeated']} repeated)"
            )
    conversion = raw.meta.get("conversion_warning")  # the reader's (an NVGate Coef_A off)
    if conversion:
        warnings.append(f"unit conversion: {conversion}")
    if raw.meta.get("sign") == -1.0:  # validate.io.uff: a negative response direction
        direction = int(raw.meta.get("rsp_dir", 0))
        warnings.append(
            f"UFF response direction {direction:+d} (the negative axis): the data are turned "
            f"to {-direction:+d} for the comparison"
        )
    track = raw.meta.get("speed_channel")
    if track and track.get("conversion"):
        warnings.append(f"speed channel {track['name']!r}: unit conversion: {track['conversion']}")
    if track and int(track["invalid"]):
        warnings.append(
            f"speed channel {track['name']!r}: {track['invalid']} of {track['samples']} values "
            "invalid (negative, missing, or 0 between moving readings), skipped"
        )
    return warnings


def record_limits(
    raw: Signal,
    params: QuarterCarParams | StateSpace | None,
    start: float,
    end: float,
    *,
    compared: tuple[str, str | None] = QUARTER_CAR_COMPARED,
    event: tuple[float, float] | None = None,
) -> tuple[str, ...]:
    """Why the record cannot give the compared quantity over the compared window ``[start,
    end]`` (s, the record's time), in words; empty when it can. A run with any is
    ``outside_validity``, as one whose model assumption fails there.

    - its content rate's Nyquist frequency is below the model's highest natural frequency
      (:func:`highest_natural_frequency`): the peaks cannot be compared;
    - samples at the declared input range (``clip_level``) inside the window: its peak is cut;
    - a flat top at the record's largest magnitude (``saturation``, of the channel or of the
      axes it was projected from) inside the window, or at a place the metadata does not give
      (a record stored before flat tops were located): its peak is cut;
    - a pause in irregular time stamps that the resampling filled in (``filled_gaps``), inside
      the bump ``event`` (its onset and end, s in the record's time; the window without
      one), that may hide its peak (:func:`_hiding_pause`; was: a 0.3 s dropout over the
      peak was interpolated, the model's own record failed at +183 %, with a warning on the
      step statistics only; a stall in the quiet part of the window does not count);
    - a conversion coefficient off its unit by a unit slip (``conversion_ratio``, an NVGate
      ``Coef_A`` 9.81 or 1000 times, or 1/that, the one its unit implies): its scale is not
      known (was: a warning, and a run 9.8x off failed as if the model were wrong);
    - its quantity (from its unit) is not that of the compared model output (``compared``:
      the output's name and quantity, the quarter car's sprung acceleration by default; a
      bond graph's from :meth:`~validate.bondgraph.BondGraph.output_quantity`, not checked
      where that is None). Was: checked for the quarter car only, so a graph's displacement
      in m was compared with an acceleration channel, and passed.
    """
    limits = []
    short = nyquist_shortfall(raw, params)
    if short is not None:
        rate, _, f_max = short
        limits.append(
            f"the record's Nyquist frequency {rate / 2:.3g} Hz is below the model's wheel-hop "
            f"frequency {f_max:.3g} Hz: its peaks cannot be compared"
        )
    level = raw.meta.get("clip_level")
    if level and raw.meta.get("clipped_samples"):
        i0 = max(0, int(np.floor((start - raw.t0) * raw.fs)))
        i1 = min(raw.npts, int(np.ceil((end - raw.t0) * raw.fs)) + 1)
        inside = int(np.count_nonzero(np.abs(raw.data[i0:i1]) >= float(level)))
        if inside:
            limits.append(
                f"{inside} sample{'s' if inside > 1 else ''} at the input range inside the "
                "compared window: the measured peak is cut"
            )
    for name, found in undeclared_flat_tops(raw).items():
        times = found.get("times")
        if times is None or any(a <= end and b >= start for a, b in times):
            where = "inside the compared window" if times is not None else "(where: not stored)"
            limits.append(
                f"{name!r} saturates at {float(found['level']):.4g} m/s^2 {where}: the "
                "measured peak is cut"
            )
    slip = _unit_slip(raw.meta.get("conversion_ratio"))
    if slip is not None:
        limits.append(
            f"the file's conversion coefficient is {slip} the one its unit implies (a unit "
            "slip): the record's scale, and so its peak, is not known"
        )
    pause = _hiding_pause(raw, params, event if event is not None else (start, end))
    if pause is not None:
        limits.append(pause)
    output, quantity = compared
    channel = to_si(raw.unit).quantity if raw.unit else "unknown"
    if quantity is not None and channel != quantity:
        limits.append(
            f"the channel is in {raw.unit!r} ({channel}), not {a_quantity(quantity)} as the "
            f"model's output {output!r} is"
        )
    return tuple(limits)


def channel_speed_kmh(
    signal: Signal, start: float, end: float, warnings: list[str]
) -> float | None:
    """The mean of the record's speed channel over ``[start, end]`` (s, the record's time) in
    km/h; None (with a warning) when it holds no valid value there, or when the record has
    no speed channel (then silently)."""
    doc = signal.meta.get("speed_channel")
    if not doc:
        return None
    track = SpeedTrack.from_dict(doc)
    mean = track.mean(start, end)
    if mean is None:
        warnings.append(
            f"speed channel {track.name!r} has no valid value over the event ({start:.2f} to "
            f"{end:.2f} s): its speed is not used"
        )
        return None
    return 3.6 * mean


def channel_speed_u_kmh(signal: Signal, start: float, end: float) -> float | None:
    """The standard uncertainty (km/h) of :func:`channel_speed_kmh`: the channel's spread over
    the event (:meth:`~validate.speed_track.SpeedTrack.spread`); None without a channel or with
    fewer than two of its bins there."""
    doc = signal.meta.get("speed_channel")
    if not doc:
        return None
    spread = SpeedTrack.from_dict(doc).spread(start, end)
    return None if spread is None else 3.6 * spread
