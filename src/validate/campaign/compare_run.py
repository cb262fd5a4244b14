"""One run against its simulation: condition, detect, align, measure, grade.

Measured and simulated signals go through the very same chain (:func:`apply_chain`); the
simulation starts at the bump instant and is preceded by ``window_pre`` seconds at rest
(zero dynamic response), so both windows span ``[-window_pre, window_post)`` around the bump.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from validate.axle import AxleDelay, two_hit_delay
from validate.campaign.manifest import Manifest, RunSpec
from validate.campaign.results import RawFileInfo, RunComparison
from validate.campaign.sections import FullCarSpec
from validate.chain import apply_chain
from validate.comfort import ComfortResult, evaluate
from validate.errors import ProcessingError, ValidateError
from validate.events import Event, detect_events, event_peaks
from validate.metrics import (
    align,
    error_metrics,
    iso18571,
    peak_error,
    russell,
    sprague_geers,
)
from validate.model import simulate, tire_lift_off
from validate.model.simulate import Track
from validate.processing import resample
from validate.signal import Signal, Step

__all__ = [
    "ANALYSIS_FS_MIN",
    "SNR_MIN",
    "SPEED_TOLERANCE",
    "analysis_rate",
    "compare_run",
    "condition",
    "rear_axle_delay",
    "simulated_signal",
]

SPEED_TOLERANCE = 0.25
"""A speed from the axle hits further than this fraction from nominal is not trusted."""

SNR_MIN = 5.0
"""Event peak over the noise floor below this: a 'low signal-to-noise' warning."""


def simulated_signal(
    params: Any,
    manifest: Manifest,
    speed_kmh: float,
    fs: float,
    *,
    pre: float,
    duration: float,
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
) -> tuple[Signal, Any]:
    """Simulate a run and return the sensor acceleration as a Signal starting ``pre`` s before
    the bump (at rest), plus the full simulation DataFrame (for the tire-contact check)."""
    frame = simulate(
        params, manifest.road_model, speed_kmh, fs=fs, duration=duration, sensor=sensor, track=track
    )
    n_pre = round(pre * fs)
    data = np.concatenate([np.zeros(n_pre), frame["sprung_acceleration"].to_numpy()])
    kind = type(params).__name__
    signal = Signal(
        data=data,
        fs=fs,
        t0=-n_pre / fs,
        name=f"simulated ({kind})",
        unit="m/s^2",
        quantity="acceleration",
        source="simulation",
        meta={"model": kind, "speed_kmh": speed_kmh},
    )
    step = Step(
        name="simulate",
        params={
            "model": kind,
            "speed_kmh": speed_kmh,
            "fs": fs,
            "duration": duration,
            "pre_rest_s": n_pre / fs,
        },
    )
    return signal.with_step(signal.data, step), frame


ANALYSIS_FS_MIN = 1000.0
"""Every comparison stage works at this rate or faster (Hz): a conditioned signal at ``fs``
below it is upsampled by the integer ``k = ceil(ANALYSIS_FS_MIN / fs)`` (:func:`analysis_rate`,
applied by :func:`condition`)."""


def analysis_rate(signal: Signal) -> Signal:
    """``signal`` upsampled to at least :data:`ANALYSIS_FS_MIN` (unchanged when it already is).

    Notes
    -----
    A peak read off samples at ``fs`` misses the continuous peak between them by up to
    ``1 - cos(pi f / fs)`` for a component at ``f`` (3.8 % at ``fs = 4 f``), so a chain that
    resamples to a low rate would move every peak. The conditioned window is band-limited by
    the chain, so a polyphase anti-imaging FIR (:func:`validate.processing.resample`,
    integer factor ``k``) restores the samples between: the alignment and speed fits (whose
    correlation peaks are read between samples too), peaks, the ISO 2631-1 weighting (which
    needs fs > 160 Hz) and every other metric then see the same waveform whatever the chain's
    rate. The step is recorded in the history.
    """
    factor = math.ceil(ANALYSIS_FS_MIN / signal.fs)
    if factor <= 1:
        return signal
    fs_new = signal.fs * factor
    step = Step(
        name="upsample_for_analysis",
        params={"factor": factor, "fs_from": signal.fs, "fs": fs_new},
    )
    return signal.with_step(resample(signal.data, signal.fs, fs_new), step, fs=fs_new)


def condition(signal: Signal, chain: list[dict[str, Any]]) -> Signal:
    """The campaign's chain, then :func:`analysis_rate`: what every comparison stage (event
    detection, alignment, the speed fits, the metrics) works on, measured and simulated alike."""
    return analysis_rate(apply_chain(signal, chain))


def _check_same_rate(simulated: Signal, measured: Signal) -> None:
    """Both sides of a comparison must leave the chain at one rate (the chain is the same and
    the simulation is sampled like the record, so only a defect can break this)."""
    if not np.isclose(simulated.fs, measured.fs, rtol=1e-9, atol=0.0):
        msg = (
            f"the processing chain left the simulation at {simulated.fs:g} Hz and the record "
            f"at {measured.fs:g} Hz; they must match"
        )
        raise ProcessingError(msg)


def _main_event(events: tuple[Event, ...]) -> Event:
    return max(events, key=lambda e: e.peak)


def rear_axle_delay(
    nominal_kmh: float, manifest: Manifest, alignment: Any, warnings: list[str]
) -> AxleDelay | None:
    """The rear-axle hit's delay and implied speed, from an aligned window (None when the
    wheelbase is unknown, the rear hit is not seen, or its speed is implausible)."""
    if manifest.wheelbase is None or alignment is None:
        return None
    try:
        delay = two_hit_delay(
            alignment.measured,
            alignment.simulated,
            alignment.fs,
            wheelbase=manifest.wheelbase,
            expected_delay=manifest.wheelbase / (nominal_kmh / 3.6),
        )
    except ValidateError as exc:
        warnings.append(f"speed from the axle hits not estimated ({exc})")
        return None
    if not delay.rear_seen or delay.front_gain == 0:
        return None
    if abs(delay.speed_kmh / nominal_kmh - 1) > SPEED_TOLERANCE:
        warnings.append(
            f"axle hits {delay.delay_s:.3f} s apart imply {delay.speed_kmh:.1f} "
            f"km/h, too far from the nominal {nominal_kmh:g} km/h: ignored"
        )
        return None
    return delay


SPEED_GRID = np.linspace(1 - SPEED_TOLERANCE / 2, 1 + SPEED_TOLERANCE / 2, 26)
"""Relative speeds tried (around nominal) by the full-car speed fit before refining."""


def _full_car_speed(
    run: RunSpec,
    manifest: Manifest,
    spec: FullCarSpec,
    conditioned: Signal,
    fs_sim: float,
    *,
    pre: float,
    n_window: int,
    onset_index: int,
    duration: float,
) -> float:
    """The speed at which the full car's sensor response (both axle hits, (a + b)/V apart)
    correlates best with the measured event: a grid over ±12.5 % of nominal, then a bounded
    scalar search between the grid neighbours of the best point."""
    chain = manifest.processing["chain"]

    def cost(speed: float) -> float:
        sim, _ = simulated_signal(
            spec.params,
            manifest,
            speed,
            fs_sim,
            pre=pre,
            duration=duration,
            sensor=spec.sensor,
            track=spec.bump_track,
        )
        window = condition(sim, chain).data[:n_window]
        fit = align(
            conditioned.data,
            window,
            conditioned.fs,
            onset_index=onset_index,
            max_lag_s=manifest.processing["max_lag_s"],
        )
        return -fit.correlation

    grid = SPEED_GRID * run.speed_kmh
    costs = [cost(float(v)) for v in grid]
    k = int(np.argmin(costs))
    low, high = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(
        cost, bounds=(low, high), method="bounded", options={"xatol": 1e-3 * run.speed_kmh}
    )
    return float(best.x)


def _fail_criteria(row: dict[str, Any], acceptance: dict[str, float]) -> tuple[str, ...]:
    checks = {
        "peak_error_max": (abs(row["peak_error_rel"]), "<=", "|peak error|"),
        "iso18571_min": (row["iso18571"], ">=", "ISO 18571 rating"),
        "sprague_geers_max": (row["sprague_geers_c"], "<=", "Sprague-Geers C"),
        "russell_max": (row["russell_c"], "<=", "Russell C"),
        "correlation_min": (row["correlation"], ">=", "correlation"),
    }
    failures = []
    for key, limit in acceptance.items():
        value, op, label = checks[key]
        ok = value <= limit if op == "<=" else value >= limit
        if not ok:
            failures.append(f"{label} {value:.3f} not {op} {limit:g}")
    return tuple(failures)


def compare_run(
    manifest: Manifest,
    run: RunSpec,
    raw: Signal,
    raw_file: RawFileInfo,
) -> RunComparison:
    """Compare one ingested run with the quarter car (and the full car when configured).

    Never raises for a run that cannot be compared (no event, window outside the record):
    the result then has no metrics and a warning that says why.
    """
    proc = manifest.processing
    chain = proc["chain"]
    pre, post = proc["window_pre"], proc["window_post"]
    warnings: list[str] = []
    if raw.meta.get("clipped_samples"):
        warnings.append(
            f"{raw.meta['clipped_samples']} samples at the input range "
            f"({raw.meta.get('range_peak', 0):.4g} m/s^2): clipped"
        )
    if raw.unit != "m/s^2":
        warnings.append(f"channel unit is {raw.unit!r}, not m/s^2")
    empty: dict[str, Any] = {
        "run_id": run.id,
        "speed_kmh": run.speed_kmh,
        "raw": raw,
        "raw_file": raw_file,
        "detection": None,
        "measured_conditioned": None,
        "measured": None,
        "simulated": None,
        "simulated_full_car": None,
        "alignment": None,
        "peaks_measured": None,
        "peaks_simulated": None,
        "peak": None,
        "errors": None,
        "sprague_geers": None,
        "russell": None,
        "iso18571": None,
        "comfort_measured": None,
        "comfort_simulated": None,
        "lift_off": None,
        "speed_measured_kmh": None,
        "speed_used_kmh": run.speed_kmh,
    }

    def not_compared(why: str) -> RunComparison:
        """The result of a run stopped before its metrics: what is known so far and why."""
        return RunComparison(**empty, warnings=(*warnings, why), row={})

    try:
        conditioned = condition(raw, chain)
        detection = detect_events(
            conditioned.data, conditioned.fs, t0=conditioned.t0, **proc["detection"]
        )
    except ValidateError as exc:  # e.g. a cutoff above this record's Nyquist frequency
        return not_compared(f"not compared: the processing of this record failed ({exc})")
    empty.update(detection=detection, measured_conditioned=conditioned)
    if not detection.detected:
        return not_compared(
            f"no event found above the noise floor (threshold "
            f"{detection.threshold:.3g} m/s^2, noise floor "
            f"{detection.noise_floor:.3g} m/s^2): nothing compared"
        )
    if len(detection.events) > 1:
        warnings.append(f"{len(detection.events)} events found; the largest is compared")
    event = _main_event(detection.events)
    if detection.noise_floor > 0 and event.peak / detection.noise_floor < SNR_MIN:
        warnings.append(
            f"low signal-to-noise: event peak {event.peak:.3g} m/s^2 is "
            f"{event.peak / detection.noise_floor:.1f}x the noise floor"
        )
    # The simulation is sampled like the raw record and goes through the same chain, so both
    # conditioned signals share the conditioned rate (a resample step changes it): every
    # window length and index below is in conditioned samples.
    fs_sim = raw.fs
    fs = conditioned.fs
    duration = post + proc["max_lag_s"] + 0.5
    n_window = round((pre + post) * fs)
    onset_index = round((event.onset - pre - conditioned.t0) * fs)

    def simulate_and_align(speed: float, rear: Any = None) -> tuple[Signal, Any, Any]:
        """Simulate at ``speed`` and align; with the rear hit known (an AxleDelay), align on
        front + rear copy so the second hit does not pull the lag (metrics use the model's
        own one-axle response either way)."""
        sim_raw, frame = simulated_signal(
            manifest.quarter_car, manifest, speed, fs_sim, pre=pre, duration=duration
        )
        sim_conditioned = condition(sim_raw, chain)
        _check_same_rate(sim_conditioned, conditioned)
        plain = sim_conditioned.data[:n_window]
        template = plain
        if rear is not None and rear.front_gain != 0:
            k = round(rear.delay_s * fs)
            template = plain.copy()
            template[k:] += rear.rear_gain / rear.front_gain * plain[: plain.size - k]
        alignment = align(
            conditioned.data, template, fs, onset_index=onset_index, max_lag_s=proc["max_lag_s"]
        )
        alignment = replace(alignment, simulated=plain[: alignment.measured.size])
        return sim_conditioned, frame, alignment

    try:
        sim_conditioned, frame, alignment = simulate_and_align(run.speed_kmh)
        delay = None
        speed_used = run.speed_kmh
        if manifest.full_car is not None:
            speed_measured = _full_car_speed(
                run,
                manifest,
                manifest.full_car,
                conditioned,
                fs_sim,
                pre=pre,
                n_window=n_window,
                onset_index=onset_index,
                duration=duration,
            )
        else:
            delay = rear_axle_delay(run.speed_kmh, manifest, alignment, warnings)
            speed_measured = None
        if delay is not None:
            for _ in range(2):  # refine: lag with both hits, delay with the closer template
                template_speed = (
                    delay.speed_kmh if proc["speed_source"] == "measured" else (run.speed_kmh)
                )
                sim_conditioned, frame, alignment = simulate_and_align(template_speed, delay)
                delay = rear_axle_delay(run.speed_kmh, manifest, alignment, []) or delay
        if delay is not None:
            speed_measured = delay.speed_kmh
        if proc["speed_source"] == "measured":
            if speed_measured is None:
                warnings.append(
                    "speed_source = 'measured' but the rear-axle hit is not seen "
                    "(or no wheelbase): the nominal speed is used"
                )
            else:
                speed_used = speed_measured
                sim_conditioned, frame, alignment = simulate_and_align(speed_used, delay)
    except ValidateError as exc:
        return not_compared(f"not compared: {exc}")
    empty.update(speed_measured_kmh=speed_measured, speed_used_kmh=speed_used)
    if alignment.at_search_limit:
        warnings.append(
            f"alignment lag at the search limit ±{proc['max_lag_s']:g} s: the "
            "event onset may be wrong"
        )
    if alignment.measured.size < n_window:
        warnings.append(
            f"the record ends {alignment.measured.size / fs - pre:.2f} s after "
            f"the bump: window shortened from {post:g} s"
        )
    n = alignment.measured.size
    bump_time = conditioned.t0 + alignment.start_time_s + pre
    align_step = Step(
        name="align",
        params={
            "lag_s": alignment.lag_s,
            "bump_time_s": bump_time,
            "window": [-pre, n / fs - pre],
            "max_lag_s": proc["max_lag_s"],
        },
    )
    measured = conditioned.with_step(alignment.measured, align_step, t0=-pre)
    simulated = sim_conditioned.with_step(alignment.simulated, align_step, t0=-pre)
    m, s = measured.data, simulated.data
    try:
        peak = peak_error(m, s, fs)
        errors = error_metrics(m, s)
        sg, rus = sprague_geers(m, s), russell(m, s)
        rating = iso18571(m, s, fs)
    except ValidateError as exc:  # degenerate windows (a constant signal, ...)
        return not_compared(f"not compared: {exc}")
    weighting = proc["comfort_weighting"]
    comfort_m: ComfortResult | None
    comfort_s: ComfortResult | None
    try:
        comfort_m = evaluate(m, fs, weighting)
        comfort_s = evaluate(s, fs, weighting)
    except ValidateError as exc:  # e.g. a rate too low for the weighting up to 80 Hz
        warnings.append(f"ride comfort not evaluated: {exc}")
        comfort_m = comfort_s = None
    lift = tire_lift_off(frame, manifest.quarter_car)
    if lift.lifted:
        warnings.append(
            f"tire lift-off in the quarter car at {speed_used:.1f} km/h (dynamic "
            f"unloading {lift.peak_force:.0f} N > static load {lift.static_load:.0f}"
            " N): the linear model is outside its assumptions"
        )
    window = (-pre, n / fs - pre)
    peaks_m = event_peaks(m, fs, t0=-pre, window=window, onset=0.0)
    peaks_s = event_peaks(s, fs, t0=-pre, window=window, onset=0.0)
    full = None
    full_peak = None
    if manifest.full_car is not None:
        spec = manifest.full_car
        full_raw, _ = simulated_signal(
            spec.params,
            manifest,
            speed_used,
            fs_sim,
            pre=pre,
            duration=duration,
            sensor=spec.sensor,
            track=spec.bump_track,
        )
        full_conditioned = condition(full_raw, chain)
        full = full_conditioned.with_step(full_conditioned.data[:n], align_step, t0=-pre)
        full_peak = float(np.max(np.abs(full.data)))
    row = {
        "run_id": run.id,
        "speed_kmh": run.speed_kmh,
        "speed_measured_kmh": speed_measured,
        "speed_used_kmh": speed_used,
        "measured_peak": peak.measured_peak,
        "simulated_peak": peak.simulated_peak,
        "peak_error_rel": peak.relative_error,
        "peak_time_diff_s": peak.time_difference_s,
        "rmse": errors.rmse,
        "nrmse": errors.nrmse,
        "correlation": errors.correlation,
        "theil_u": errors.theil_u,
        "sprague_geers_m": sg.magnitude,
        "sprague_geers_p": sg.phase,
        "sprague_geers_c": sg.comprehensive,
        "russell_m": rus.magnitude,
        "russell_p": rus.phase,
        "russell_c": rus.comprehensive,
        "iso18571": rating.overall,
        "iso18571_corridor": rating.corridor,
        "iso18571_phase": rating.phase,
        "iso18571_magnitude": rating.magnitude,
        "iso18571_slope": rating.slope,
        "iso18571_grade": rating.grade,
        "lag_s": alignment.lag_s,
        "bump_time_s": bump_time,
        "a_w_measured": comfort_m.a_w if comfort_m else None,
        "a_w_simulated": comfort_s.a_w if comfort_s else None,
        "vdv_measured": comfort_m.vdv if comfort_m else None,
        "vdv_simulated": comfort_s.vdv if comfort_s else None,
        "full_car_peak": full_peak,
    }
    failures = _fail_criteria(row, manifest.acceptance)
    passed = (not failures) if manifest.acceptance else None
    empty.update(
        measured=measured,
        simulated=simulated,
        simulated_full_car=full,
        alignment=alignment,
        peaks_measured=peaks_m,
        peaks_simulated=peaks_s,
        peak=peak,
        errors=errors,
        sprague_geers=sg,
        russell=rus,
        iso18571=rating,
        comfort_measured=comfort_m,
        comfort_simulated=comfort_s,
        lift_off=lift,
    )
    return RunComparison(
        **empty, warnings=tuple(warnings), passed=passed, failures=failures, row=row
    )
