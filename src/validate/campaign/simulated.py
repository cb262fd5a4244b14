"""The simulated side of a comparison, built one way for compare and calibrate alike.

A simulation starts at the bump instant; :func:`simulated_record` puts ``pre`` seconds at rest
(zero dynamic response) in front of it, so that measured and simulated windows both span
``[-window_pre, window_post)`` around the bump, and wraps it in a :class:`Signal` whose history
records the simulation. :func:`condition` is what every comparison stage works on, measured
and simulated alike: the campaign's chain, then :func:`analysis_rate`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from validate.campaign.manifest import Manifest
from validate.campaign.sections import DEFAULT_OUTPUT
from validate.chain import apply_chain
from validate.model import simulate
from validate.model.simulation import Track
from validate.processing import resample
from validate.sensor import SensorSpec, sensor_design, sensor_filter
from validate.signal import Signal, Step
from validate.units import quantity_of, si_unit

__all__ = [
    "ANALYSIS_FS_MIN",
    "SIMULATION_MARGIN_S",
    "analysis_rate",
    "condition",
    "conditioned_peak",
    "model_id",
    "simulated_record",
    "simulated_signal",
    "simulation_duration",
]

SIMULATION_MARGIN_S = 0.5
"""Seconds simulated beyond ``window_post + max_lag_s`` (room for the chain's edge effects)."""

ANALYSIS_FS_MIN = 1000.0
"""Every comparison stage works at this rate or faster (Hz): a conditioned signal at ``fs``
below it is upsampled by the integer ``k = ceil(ANALYSIS_FS_MIN / fs)`` (:func:`analysis_rate`,
applied by :func:`condition`)."""


def simulation_duration(processing: Mapping[str, Any]) -> float:
    """Seconds simulated after the bump for a campaign's ``[processing]``:
    ``window_post + max_lag_s + SIMULATION_MARGIN_S``."""
    return float(processing["window_post"] + processing["max_lag_s"] + SIMULATION_MARGIN_S)


def model_id(model: Any) -> str:
    """The name a simulated record gives its model (``meta["model"]``, the ``simulate`` step):
    a bond graph's own name, else the parameter class (``QuarterCarParams``,
    ``FullCarParams``)."""
    return str(getattr(model, "name", type(model).__name__))


def simulated_record(
    acceleration: ArrayLike,
    fs: float,
    *,
    pre: float,
    model: str,
    speed_kmh: float,
    duration: float,
    sensor: SensorSpec | None = None,
    unit: str = "m/s^2",
) -> Signal:
    """The sensor acceleration of a simulation (from the bump instant on) as a Signal that
    starts ``round(pre * fs)`` samples earlier, at rest (``unit``: a bond graph's output of
    another quantity is in its own SI unit; ``""`` where the graph does not tell it).

    Parameters
    ----------
    acceleration : array_like
        Dynamic acceleration (m/s²) sampled at ``fs`` from t = 0, the bump instant.
    fs : float
        Sampling frequency (Hz): the raw record's, so that both go through the same chain.
    pre : float
        Seconds at rest put in front (``window_pre``).
    model, speed_kmh, duration
        Recorded in the history step ``simulate`` and the metadata.
    sensor : SensorSpec, optional
        The recorded channel's analogue chain (``[sensor]``): the padded record goes through
        it from rest (:func:`validate.sensor.sensor_filter`, causal), recorded as the step
        ``sensor`` with the design's largest deviation from the analogue response up to fs/4.
    """
    n_pre = round(pre * fs)
    data = np.concatenate([np.zeros(n_pre), np.asarray(acceleration, dtype=np.float64)])
    signal = Signal(
        data=data,
        fs=fs,
        t0=-n_pre / fs,
        name=f"simulated ({model})",
        unit=unit,
        quantity=quantity_of(unit) if unit else "unknown",
        source="simulation",
        meta={"model": model, "speed_kmh": speed_kmh},
    )
    step = Step(
        name="simulate",
        params={
            "model": model,
            "speed_kmh": speed_kmh,
            "fs": fs,
            "duration": duration,
            "pre_rest_s": n_pre / fs,
        },
    )
    signal = signal.with_step(signal.data, step)
    if sensor is None or (sensor.is_identity and sensor.sensitivity == 1.0):
        return signal
    design = sensor_design(fs, sensor)
    sensed = Step(
        name="sensor",
        params={**sensor.to_dict(), "method": design.method, "max_error": design.max_error},
    )
    return signal.with_step(sensor_filter(signal.data, fs, sensor), sensed)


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
    unilateral_tire: bool = False,
    output: str = DEFAULT_OUTPUT,
) -> tuple[Signal, Any]:
    """Simulate a run over the campaign's road and return the model's ``output`` as a
    :func:`simulated_record` (through the campaign's ``[sensor]`` chain), plus the full
    simulation DataFrame (for the tire-contact check). ``params`` is a vehicle parameter object
    or a bond graph (``manifest.compared_model``).
    ``unilateral_tire``: the quarter car's tire may leave the road
    (:func:`validate.model.simulate_unilateral`)."""
    frame = simulate(
        params,
        manifest.road_model,
        speed_kmh,
        fs=fs,
        duration=duration,
        sensor=sensor,
        track=track,
        unilateral_tire=unilateral_tire,
    )
    signal = simulated_record(
        frame[output].to_numpy(),
        fs,
        pre=pre,
        model=model_id(params),
        speed_kmh=speed_kmh,
        duration=duration,
        sensor=manifest.sensor,
        unit=_output_unit(params, output),
    )
    return signal, frame


def _output_unit(params: Any, output: str) -> str:
    """The SI unit of a model's ``output``: a bond graph's from its quantity (``""`` when the
    graph does not tell it), the vehicle models' m/s^2 (their sensor accelerations)."""
    quantity_of_output = getattr(params, "output_quantity", None)
    if quantity_of_output is None:
        return "m/s^2"
    quantity = quantity_of_output(output)
    return "" if quantity is None else si_unit(quantity)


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


def conditioned_peak(
    acceleration: ArrayLike,
    manifest: Manifest,
    fs: float,
    *,
    speed_kmh: float,
    model: str,
    duration: float,
    samples: int | None = None,
) -> float:
    """max |a| of a simulated acceleration (from the bump instant on, sampled at ``fs``)
    conditioned as a run's simulation is: :func:`simulated_record` (``window_pre`` at rest
    in front, the ``[sensor]`` chain), then the processing chain (:func:`condition`), over
    its first ``samples`` samples (all by default)."""
    proc = manifest.processing
    record = simulated_record(
        acceleration,
        fs,
        pre=proc["window_pre"],
        model=model,
        speed_kmh=speed_kmh,
        duration=duration,
        sensor=manifest.sensor,
    )
    data = condition(record, proc["chain"]).data
    return float(np.max(np.abs(data if samples is None else data[:samples])))
