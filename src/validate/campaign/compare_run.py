"""One run against its simulation, stage by stage: detect, speed and align, metrics, extras.

Measured and simulated signals go through the very same chain (:func:`condition`); the
simulation starts at the bump instant and is preceded by ``window_pre`` seconds at rest
(zero dynamic response), so both windows span ``[-window_pre, window_post)`` around the bump.
Each stage returns a frozen result (:mod:`validate.campaign.results`); a run that cannot pass a
stage stops there with a warning that says why, and its verdict is ``not compared``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from validate.axle import AxleDelay
from validate.campaign.compared_model import (
    eigen_model,
    lift_off,
    model_name,
    model_tire,
    rest_model,
)
from validate.campaign.manifest import Manifest, RunSpec
from validate.campaign.record_checks import (
    QUARTER_CAR_COMPARED,
    channel_speed_kmh,
    channel_speed_u_kmh,
    pair_quantity,
    record_limits,
    record_warnings,
)
from validate.campaign.results import (
    AlignedWindows,
    ComparedRun,
    Detected,
    ModelExtras,
    RawFileInfo,
    RunComparison,
    SpeedEstimate,
)
from validate.campaign.simulated import condition, simulated_signal, simulation_duration
from validate.campaign.speed import full_car_speed, rear_axle_delay
from validate.errors import ProcessingError, ValidateError
from validate.events import Event, detect_events, event_peaks, passes
from validate.metric_table import MetricInput, MetricResults, evaluate_metrics, failed_criteria
from validate.metrics import Alignment, align
from validate.modes import model_modes
from validate.signal import Signal, Step

__all__ = [
    "CHANNEL_RATIO",
    "SNR_MIN",
    "TRIGGER_TOLERANCE_S",
    "compare_run",
    "compared_quantity",
    "detect",
    "free_decay_start",
    "measure",
    "model_extras",
]

SNR_MIN = 5.0
"""Event peak over the noise floor below this: a 'low signal-to-noise' warning."""


class _NotCompared(Exception):
    """A stage could not be done: ``why`` becomes the run's last warning."""

    def __init__(self, why: str) -> None:
        super().__init__(why)
        self.why = why


def _record_warnings(raw: Signal, rate_model: Any, compared: tuple[str, str | None]) -> list[str]:
    warnings = []
    if raw.meta.get("clipped_samples"):
        warnings.append(
            f"{raw.meta['clipped_samples']} samples at the input range "
            f"({raw.meta.get('range_peak', 0):.4g} m/s^2): clipped"
        )
    if compared[1] is None and raw.unit != "m/s^2":  # a known quantity: record_limits checks it
        warnings.append(f"channel unit is {raw.unit!r}, not m/s^2")
    warnings.extend(record_warnings(raw, rate_model))
    return warnings


CHANNEL_RATIO = 1.5
"""A speed channel whose mean over the event is more than this factor from the nominal speed
(or 0) is not used: the unit slips it catches are 3.6 (km/h read as m/s), 1.85 (knots) and
1.61 (mph, when the driver was within about 7 % of nominal); a driver who missed the nominal
speed by a third is still measured, one at 20 km/h on a nominal 12 is not (give the nominal
speed as driven)."""


TRIGGER_TOLERANCE_S = 0.25
"""A trigger (``bump_time``) farther than this from every detected hit's onset meets no hit of
the record: a detected onset lies 15-65 ms from the bump in clean records at 10-30 km/h, and
a trigger in another time base is off by where the time stamps start (seconds)."""


def _check_trigger(bump_time: float, detected: Detected) -> None:
    """A trigger (``bump_time``, in the record's own time) must fall within
    :data:`TRIGGER_TOLERANCE_S` of a detected hit's onset (any hit of any event: a joint
    before the bump starts the event, the bump is its later hit): else it names no bump of
    this record, or is given in another time base (``validate events`` and ``start``/``end``
    count from the first sample).

    Raises
    ------
    _NotCompared
        Naming the nearest hit and where the record's time starts. Was: the window was placed
        at the trigger whatever it met, so a trigger given from the first sample of a record
        whose time starts at 1.5 s failed ISO 18571 (0.395 for 0.927) silently."""
    onsets = [h.onset for e in detected.detection.events for h in e.hits]
    if not onsets:
        return
    nearest = min(onsets, key=lambda t: abs(t - bump_time))
    if abs(nearest - bump_time) > TRIGGER_TOLERANCE_S:
        t0 = detected.conditioned.t0
        raise _NotCompared(
            f"not compared: bump_time = {bump_time:g} s is {bump_time - nearest:+.3f} s from "
            f"the nearest detected hit ({nearest:.3f} s), more than {TRIGGER_TOLERANCE_S:g} s: "
            f"give it in the file's own time stamps (this record starts at {t0:.6g} s of them; "
            "validate events, start and end count from the first sample)"
        )


def _rate_model(manifest: Manifest) -> Any:
    """The model whose wheel hop a record's rate must resolve: the compared model, a
    nonlinear graph's about rest (:func:`rest_model`). Was: the ``[vehicle]`` quarter car, or
    none, for a nonlinear graph: a 32 Hz record passed against a 31.6 Hz wheel hop."""
    return rest_model(manifest)


def detect(raw: Signal, manifest: Manifest, warnings: list[str]) -> tuple[Detected, Event]:
    """Stage 1: condition the record and find its bump events; the largest is compared.

    Raises
    ------
    _NotCompared
        When the chain cannot be applied to this record or no event stands above the noise.
    """
    proc = manifest.processing
    try:
        conditioned = condition(raw, proc["chain"])
        detection = detect_events(
            conditioned.data, conditioned.fs, t0=conditioned.t0, **proc["detection"]
        )
    except ValidateError as exc:  # e.g. a cutoff above this record's Nyquist frequency
        raise _NotCompared(f"not compared: the processing of this record failed ({exc})") from exc
    if not detection.detected:
        raise _NotCompared(
            f"no event found above the noise floor (threshold "
            f"{detection.threshold:.3g} m/s^2, noise floor "
            f"{detection.noise_floor:.3g} m/s^2): nothing compared"
        )
    found = len(passes(detection.events))  # an event's ringing tail is no pass of its own
    if found > 1:
        warnings.append(f"{found} passes over the bump found, the largest is compared")
    event = max(detection.events, key=lambda e: e.peak)
    if detection.noise_floor > 0 and event.peak / detection.noise_floor < SNR_MIN:
        warnings.append(
            f"low signal-to-noise: event peak {event.peak:.3g} m/s^2 is "
            f"{event.peak / detection.noise_floor:.1f}x the noise floor"
        )
    return Detected(conditioned=conditioned, detection=detection), event


@dataclass(frozen=True, kw_only=True, eq=False)
class _Aligner:
    """Simulates the compared model (the quarter car, or ``[model] bond_graph``) at a speed
    and aligns it with the measured event.

    The simulation is sampled like the raw record (``fs_sim``) and goes through the same
    chain, so both conditioned signals share the conditioned rate (a resample step changes it):
    every window length and index is in conditioned samples.
    """

    manifest: Manifest
    conditioned: Signal
    fs_sim: float
    pre: float
    duration: float
    n_window: int
    onset_index: int
    tire: str = "linear"
    """``linear`` or ``unilateral``: the quarter car's tire in every simulation."""
    triggered: bool = False
    """The bump instant is given (``[[runs]] bump_time``): the window is placed there, no lag
    is searched, and the phase of the simulation is left in the pair to be scored."""

    @classmethod
    def for_event(
        cls,
        manifest: Manifest,
        detected: Detected,
        event: Event,
        fs_sim: float,
        bump_time: float | None = None,
    ) -> _Aligner:
        proc = manifest.processing
        conditioned = detected.conditioned
        fs = conditioned.fs
        pre = proc["window_pre"]
        return cls(
            manifest=manifest,
            conditioned=conditioned,
            fs_sim=fs_sim,
            pre=pre,
            duration=simulation_duration(proc),
            n_window=round((pre + proc["window_post"]) * fs),
            onset_index=round(
                ((event.onset if bump_time is None else bump_time) - pre - conditioned.t0) * fs
            ),
            tire="unilateral" if manifest.tire == "unilateral" else "linear",
            triggered=bump_time is not None,
        )

    def __call__(
        self, speed: float, rear: AxleDelay | None = None
    ) -> tuple[Signal, Any, Alignment]:
        """Simulate at ``speed`` and align; with the rear hit known, align on front + rear copy
        so the second hit does not pull the lag (metrics use the model's own one-axle response
        either way). Returns the conditioned simulation, its DataFrame and the alignment."""
        proc = self.manifest.processing
        sim_raw, frame = simulated_signal(
            self.manifest.compared_model,
            self.manifest,
            speed,
            self.fs_sim,
            pre=self.pre,
            duration=self.duration,
            unilateral_tire=self.tire == "unilateral",
            output=self.manifest.model.output,
        )
        sim = condition(sim_raw, proc["chain"])
        if not np.isclose(sim.fs, self.conditioned.fs, rtol=1e-9, atol=0.0):
            msg = (
                f"the processing chain left the simulation at {sim.fs:g} Hz and the record "
                f"at {self.conditioned.fs:g} Hz; they must match"
            )
            raise ProcessingError(msg)
        plain = sim.data[: self.n_window]
        template = plain
        if rear is not None and rear.front_gain != 0:
            k = round(rear.delay_s * sim.fs)
            template = plain.copy()
            template[k:] += rear.rear_gain / rear.front_gain * plain[: plain.size - k]
        if not 0 <= self.onset_index < self.conditioned.npts:
            msg = "the given bump_time puts the window outside the record"
            if not self.triggered and self.onset_index < 0:  # was: align's own index words
                early = -self.onset_index / self.conditioned.fs
                msg = (
                    f"the compared window would start {early:.2f} s before the record: the "
                    f"event leaves less than window_pre = {self.pre:g} s of record before it "
                    "(lower window_pre, or record longer before the bump)"
                )
            raise ProcessingError(msg)
        alignment = align(
            self.conditioned.data,
            template,
            sim.fs,
            onset_index=self.onset_index,
            max_lag_s=0.0 if self.triggered else proc["max_lag_s"],
        )
        # with a trigger there is no search, so no search limit to be at
        at_limit = alignment.at_search_limit and not self.triggered
        return (
            sim,
            frame,
            replace(
                alignment, simulated=plain[: alignment.measured.size], at_search_limit=at_limit
            ),
        )


def speed_and_align(
    manifest: Manifest,
    run: RunSpec,
    aligner: _Aligner,
    warnings: list[str],
    event: Event | None = None,
) -> tuple[SpeedEstimate, Signal, Any, Alignment]:
    """Stage 2 and 3: the run's speed (the speed channel's mean over ``event``, the full-car
    fit, or the rear-axle hit's delay), and the simulation at the speed used, aligned with the
    record. A speed channel's speed is used like ``speed_source = "measured"``."""
    proc = manifest.processing
    sim, frame, alignment = aligner(run.speed_kmh)
    delay = None
    method = "none"
    speed_measured: float | None = None
    speed_u: float | None = None
    channel = (
        None
        if event is None
        else channel_speed_kmh(aligner.conditioned, event.onset, event.end, warnings)
    )
    ratio = None if channel is None else channel / run.speed_kmh
    if ratio is not None and not 1 / CHANNEL_RATIO <= ratio <= CHANNEL_RATIO:
        warnings.append(  # a wrong unit or channel, or 0 (was: used, however far from nominal)
            f"speed channel: {channel:.1f} km/h over the event, {ratio:.2f} times the nominal "
            f"{run.speed_kmh:g} km/h (more than {CHANNEL_RATIO:g} times off): ignored; check "
            "its unit"
        )
        channel = None
    if channel is not None:
        speed_measured, method = channel, "speed channel"
        assert event is not None  # a channel speed needs the event
        speed_u = channel_speed_u_kmh(aligner.conditioned, event.onset, event.end)
    elif manifest.full_car is not None:
        fitted = full_car_speed(
            run.speed_kmh,
            manifest,
            manifest.full_car,
            aligner.conditioned,
            aligner.fs_sim,
            pre=aligner.pre,
            n_window=aligner.n_window,
            onset_index=aligner.onset_index,
            duration=aligner.duration,
        )
        speed_measured, speed_u = fitted.speed_kmh, _finite_or_none(fitted.std_kmh)
        method = "full-car fit"
    else:
        delay = rear_axle_delay(run.speed_kmh, manifest, alignment, warnings)
    if delay is not None:
        for _ in range(2):  # refine: lag with both hits, delay with the closer template
            template_speed = (
                delay.speed_kmh if proc["speed_source"] == "measured" else run.speed_kmh
            )
            sim, frame, alignment = aligner(template_speed, delay)
            delay = rear_axle_delay(run.speed_kmh, manifest, alignment, []) or delay
        speed_measured, method = delay.speed_kmh, "axle hits"
    speed_used = run.speed_kmh
    if proc["speed_source"] == "measured" or method == "speed channel":
        if speed_measured is None:
            warnings.append(
                "speed_source = 'measured' but the rear-axle hit is not seen "
                "(or no wheelbase): the nominal speed is used"
            )
        else:
            speed_used = speed_measured
            sim, frame, alignment = aligner(speed_used, delay)
    speed = SpeedEstimate(
        nominal_kmh=run.speed_kmh,
        measured_kmh=speed_measured,
        used_kmh=speed_used,
        method=method,
        measured_u_kmh=_finite_or_none(delay.speed_std_kmh) if delay is not None else speed_u,
        axle_delay=delay,
    )
    if manifest.tire == "auto" and _lifts_off(frame, manifest, manifest.processing["window_post"]):
        unilateral = replace(aligner, tire="unilateral")
        sim, frame, alignment = unilateral(speed_used, delay)
        warnings.append(
            "tire = 'auto': the linear tire would leave the road in the compared window at "
            f"{speed_used:.1f} km/h, so the unilateral tire (contact loss) was simulated"
        )
    return speed, sim, frame, alignment


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _lifts_off(frame: Any, manifest: Manifest, window_end: float) -> bool:
    """Whether the quarter car's tire leaves the road before ``window_end`` s after the bump."""
    return any(start < window_end for start, _ in lift_off(manifest, frame).intervals)


def _windows(
    manifest: Manifest,
    aligner: _Aligner,
    speed: SpeedEstimate,
    sim: Signal,
    alignment: Alignment,
    warnings: list[str],
) -> tuple[AlignedWindows, Step]:
    """The aligned pair as Signals on the bump's time base, and the ``align`` step; with
    ``window_end = "rear_axle"`` the window ends when the rear wheel reaches the bump
    (wheelbase/V after the front, V measured where known)."""
    proc = manifest.processing
    pre, post = proc["window_pre"], proc["window_post"]
    conditioned = aligner.conditioned
    fs = conditioned.fs
    if alignment.at_search_limit:
        warnings.append(
            f"alignment lag at the search limit ±{proc['max_lag_s']:g} s: the "
            "event onset may be wrong"
        )
    n = alignment.measured.size
    if n < aligner.n_window:
        warnings.append(
            f"the record ends {n / fs - pre:.2f} s after the bump: window shortened from {post:g} s"
        )
    if proc["window_end"] == "rear_axle" and manifest.wheelbase is not None:
        v = (speed.measured_kmh or speed.used_kmh) / 3.6
        n = min(n, round((pre + manifest.wheelbase / v) * fs))
    bump_time = conditioned.t0 + alignment.start_time_s + pre
    step = Step(
        name="align",
        params={
            "lag_s": alignment.lag_s,
            "bump_time_s": bump_time,
            "window": [-pre, n / fs - pre],
            "window_end": proc["window_end"],
            "max_lag_s": proc["max_lag_s"],
        },
    )
    windows = AlignedWindows(
        measured=conditioned.with_step(alignment.measured[:n], step, t0=-pre),
        simulated=sim.with_step(alignment.simulated[:n], step, t0=-pre),
        alignment=alignment,
        bump_time_s=bump_time,
    )
    return windows, step


def free_decay_start(
    manifest: Manifest, speed: SpeedEstimate, frame: Any, window_end: float
) -> float:
    """When the response is a free decay on the bump's time base (s): after the front wheel
    has left the road's varying part (``extent / V`` at the simulated speed), after the rear
    wheel has too where its hit falls inside the window (``(wheelbase + extent) / V`` at the
    speed driven, which the measured record holds and the quarter car does not), and after
    the simulated tire is back on the road (lift-off, whichever tire model)."""
    extent = manifest.road_model.extent
    start = extent / (speed.used_kmh / 3.6)
    driven = (speed.measured_kmh or speed.used_kmh) / 3.6
    if manifest.wheelbase is not None and manifest.wheelbase / driven < window_end:
        start = max(start, (manifest.wheelbase + extent) / driven)
    return max([start, *(end for _, end in lift_off(manifest, frame).intervals)])


def measure(
    manifest: Manifest,
    run: RunSpec,
    windows: AlignedWindows,
    warnings: list[str],
    *,
    record: Signal | None = None,
    decay_start: float | None = None,
    compared: tuple[str, str | None] = QUARTER_CAR_COMPARED,
) -> MetricResults:
    """Stage 4: every metric of :data:`~validate.metric_table.METRICS` on the aligned pair of
    the ``compared`` output (:func:`compared_quantity`; its quantity decides whether ISO
    2631-1 applies) (the whole-exposure comfort on the conditioned ``record``, the modes from
    the free decay
    after ``decay_start``, s from the bump, against the quarter car's eigenvalues).

    Raises
    ------
    _NotCompared
        When a required metric cannot be computed (a degenerate window: a constant signal).
    """
    pair = MetricInput(
        measured=windows.measured.data,
        simulated=windows.simulated.data,
        fs=windows.measured.fs,
        comfort_weighting=manifest.processing["comfort_weighting"],
        location=run.location,
        axis=run.axis,
        # the time origin fit by cross-correlation removes the phase error before it is scored
        phase_assessed=run.bump_time is not None,
        t0=windows.measured.t0,
        free_decay_start=decay_start,
        model_modes=() if (eigen := eigen_model(manifest)) is None else model_modes(eigen),
        record=None if record is None else record.data,
        exposure_s=run.exposure_s,
        quantity=pair_quantity(compared, windows.measured.unit),
    )
    try:
        metrics, notes = evaluate_metrics(pair)
    except ValidateError as exc:
        raise _NotCompared(f"not compared: {exc}") from exc
    warnings.extend(notes)
    return metrics


def model_extras(
    manifest: Manifest,
    aligner: _Aligner,
    speed: SpeedEstimate,
    windows: AlignedWindows,
    frame: Any,
    align_step: Step,
    warnings: list[str],
) -> ModelExtras:
    """Stage 5: the quarter car's tire contact, the event peaks of both windows and, when
    configured, the full car's response on the same window."""
    tire = model_tire(manifest, frame)
    lift = lift_off(manifest, frame, warnings)
    window_end = windows.measured.t0 + windows.measured.npts / windows.measured.fs
    assumptions: tuple[str, ...] = ()
    if tire == "linear" and lift.lifted:
        inside = [a for a, _ in lift.intervals if a < window_end]
        where = "inside" if inside else "after"
        warnings.append(
            f"tire lift-off in the {model_name(manifest)} at {speed.used_kmh:.1f} km/h (dynamic "
            f"unloading {lift.peak_force:.0f} N > static load {lift.static_load:.0f}"
            f" N) {where} the compared window: the linear model is outside its assumptions"
        )
        if inside:
            remedy = (
                "give the graph's tire C unilateral = true"
                if manifest.model.graph is not None  # [model] tire is refused with a graph
                else "choose [model] tire = 'unilateral' or 'auto'"
            )
            assumptions = (
                f"linear tire: the wheel would leave the road at {inside[0]:.3f} s, inside "
                f"the compared window ({remedy})",
            )
    elif lift.lifted:
        warnings.append(
            f"the wheel leaves the road at {lift.intervals[0][0]:.3f} s "
            f"({speed.used_kmh:.1f} km/h): contact loss simulated by the unilateral tire"
        )
    m, s = windows.measured, windows.simulated
    window = (m.t0, m.t0 + m.npts / m.fs)
    peaks_m = event_peaks(m.data, m.fs, t0=m.t0, window=window, onset=0.0)
    peaks_s = event_peaks(s.data, s.fs, t0=s.t0, window=window, onset=0.0)
    full = None
    if manifest.full_car is not None:
        spec = manifest.full_car
        full_raw, _ = simulated_signal(
            spec.params,
            manifest,
            speed.used_kmh,
            aligner.fs_sim,
            pre=aligner.pre,
            duration=aligner.duration,
            sensor=spec.sensor,
            track=spec.bump_track,
            unilateral_tire=False,  # the full car's tires are linear
        )
        conditioned = condition(full_raw, manifest.processing["chain"])
        full = conditioned.with_step(conditioned.data[: m.npts], align_step, t0=m.t0)
    return ModelExtras(
        lift_off=lift,
        peaks_measured=peaks_m,
        peaks_simulated=peaks_s,
        simulated_full_car=full,
        tire=tire,
        assumptions=assumptions,
    )


def compared_quantity(manifest: Manifest) -> tuple[str, str | None]:
    """The compared model output's name and quantity (the quarter car's sprung acceleration, or
    a graph's output: :meth:`~validate.bondgraph.BondGraph.output_quantity`)."""
    graph = manifest.model.graph
    if graph is None:
        return QUARTER_CAR_COMPARED
    return manifest.model.output, graph.output_quantity(manifest.model.output)


def compare_run(
    manifest: Manifest,
    run: RunSpec,
    raw: Signal,
    raw_file: RawFileInfo,
) -> RunComparison:
    """Compare one ingested run with the quarter car (and the full car when configured).

    Never raises for a run that cannot be compared (no event, window outside the record):
    the result then holds the stages it passed and a warning that says why.
    """
    rate_model = _rate_model(manifest)  # once: a graph's state space is built for it
    compared = compared_quantity(manifest)  # once: the warnings, the metrics, the limits
    warnings = _record_warnings(raw, rate_model, compared)
    detected: Detected | None = None
    speed: SpeedEstimate | None = None

    def result(**stages: Any) -> RunComparison:
        return RunComparison(
            run_id=run.id,
            speed_kmh=run.speed_kmh,
            raw=raw,
            raw_file=raw_file,
            location=run.location,
            detected=detected,
            speed=speed,
            **stages,
        )

    try:
        detected, event = detect(raw, manifest, warnings)
        if run.bump_time is not None:
            _check_trigger(run.bump_time, detected)
        aligner = _Aligner.for_event(
            manifest, detected, event, fs_sim=raw.fs, bump_time=run.bump_time
        )
        try:
            speed, sim, frame, alignment = speed_and_align(manifest, run, aligner, warnings, event)
        except ValidateError as exc:
            raise _NotCompared(f"not compared: {exc}") from exc
        windows, align_step = _windows(manifest, aligner, speed, sim, alignment, warnings)
        m = windows.measured
        metrics = measure(
            manifest,
            run,
            windows,
            warnings,
            record=detected.conditioned,
            decay_start=free_decay_start(manifest, speed, frame, m.t0 + m.npts / m.fs),
            compared=compared,
        )
    except _NotCompared as stop:
        return result(warnings=(*warnings, stop.why))
    extras = model_extras(manifest, aligner, speed, windows, frame, align_step, warnings)
    failures = failed_criteria(metrics.values, manifest.acceptance, metrics.notes)
    start = windows.bump_time_s + m.t0  # the compared window in the record's time
    limits = record_limits(
        raw,
        rate_model,
        start,
        start + (m.npts - 1) / m.fs,
        compared=compared,
        event=(event.onset, event.end),
    )
    return result(
        compared=ComparedRun(windows=windows, metrics=metrics, extras=extras, record_limits=limits),
        warnings=tuple(warnings),
        passed=(not failures) if manifest.acceptance else None,
        failures=failures,
    )
