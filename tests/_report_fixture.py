"""Build a synthetic :class:`CampaignComparison` with the real metric functions.

Shared by ``tests/test_report.py``, ``tests/test_report_browser.py`` and
``benchmarks/bench_report.py`` (which puts ``tests/`` on ``sys.path``). Nothing here reads or
writes files: the "measured" records are the quarter-car simulation, scaled, delayed, with
noise and an engine tone added, so every number in the report comes from the same functions
the campaign comparison uses.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from validate import metrics
from validate.campaign.results import (
    RESULT_COLUMNS,
    AlignedWindows,
    CampaignComparison,
    ComparedRun,
    Detected,
    ModelExtras,
    RawFileInfo,
    Reference,
    RunComparison,
    SpeedEstimate,
    SpeedGroup,
)
from validate.chain import apply_chain
from validate.events import detect_events, event_peaks
from validate.metric_table import MetricInput, evaluate_metrics, failed_criteria
from validate.model import FullCarParams, HalfSineBump, QuarterCarParams, simulate, tire_lift_off
from validate.signal import Signal, Step

HOSTILE = "<script>alert(1)</script>"
"""A string that must never appear raw in the report."""

FS = 1000.0
SIM_DURATION = 1.0
RECORD_DURATION = 5.0
ONSET_S = 2.0
BUMP = HalfSineBump(height=0.03, length=0.4)
CHAIN: tuple[dict[str, Any], ...] = (
    {"step": "offset"},
    {"step": "lowpass", "cutoff": 30.0, "order": 4},
)
ACCEPTANCE = {"peak_error_max": 0.15, "iso18571_min": 0.58}


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """What one synthetic run looks like."""

    run_id: str
    speed_kmh: float
    scale: float = 1.08
    delay_s: float = 0.012
    noise: float = 0.05
    event: bool = True
    channel: str = "Input 1"


def default_specs() -> tuple[RunSpec, ...]:
    """Four runs: 60 km/h, two at 40 km/h (a group), one without an event (hostile id)."""
    return (
        RunSpec(run_id="v60", speed_kmh=60.0, scale=0.95),
        RunSpec(run_id="v40a", speed_kmh=40.0, scale=1.08, channel=f"acc {HOSTILE}"),
        RunSpec(run_id="v40 'b' \"two\"", speed_kmh=40.0, scale=1.12, delay_s=-0.006),
        RunSpec(run_id=f"v30 {HOSTILE}", speed_kmh=30.0, event=False),
    )


def many_specs(n: int) -> tuple[RunSpec, ...]:
    """``n`` runs at four speeds (groups of repeats), every tenth without an event."""
    speeds = (20.0, 30.0, 40.0, 60.0)
    return tuple(
        RunSpec(
            run_id=f"r{i:03d}",
            speed_kmh=speeds[i % len(speeds)],
            scale=1.0 + 0.03 * ((i * 7) % 5 - 2),
            delay_s=0.002 * ((i * 3) % 7 - 3),
            event=i % 10 != 9,
        )
        for i in range(n)
    )


def _raw_info(spec: RunSpec, i: int) -> RawFileInfo:
    return RawFileInfo(
        path=f"raw/{spec.run_id}.txt",
        sha256=f"{i:02x}" * 32,
        size=123_456 + i,
        format="nvgate",
        reader_version="nvgate 1",
        channel=spec.channel,
        ingested_at="2024-05-01T10:00:00+00:00",
        version=1,
    )


def _measured_record(sim: np.ndarray, spec: RunSpec, rng: np.random.Generator) -> np.ndarray:
    n = round(RECORD_DURATION * FS)
    t = np.arange(n) / FS
    x = spec.noise * rng.standard_normal(n) + 0.02 * np.sin(2 * np.pi * 23.0 * t) + 0.3
    if spec.event:
        start = round((ONSET_S + spec.delay_s) * FS)
        x[start : start + sim.size] += spec.scale * sim
    return x


def _sim_signal(data: np.ndarray, name: str) -> Signal:
    sig = Signal(data=data, fs=FS, name=name, unit="m/s^2", quantity="acceleration")
    return apply_chain(sig, CHAIN)


def _failed_run(spec: RunSpec, raw: Signal, cond: Signal, det: Any, i: int) -> RunComparison:
    warning = (
        f"{spec.run_id}: no bump event found in channel {spec.channel!r} "
        f"(threshold {det.threshold:.3g} m/s^2)"
    )
    return RunComparison(
        run_id=spec.run_id,
        speed_kmh=spec.speed_kmh,
        raw=raw,
        detected=Detected(conditioned=cond, detection=det),
        raw_file=_raw_info(spec, i),
        warnings=(warning,),
    )


def make_run(
    spec: RunSpec,
    i: int,
    params: QuarterCarParams,
    full_car: FullCarParams | None,
    rng: np.random.Generator,
) -> RunComparison:
    """Simulate, fake a measurement, condition, detect, align and compute every metric."""
    df = simulate(params, BUMP, spec.speed_kmh, fs=FS, duration=SIM_DURATION)
    sim_raw = df["sprung_acceleration"].to_numpy()
    raw = Signal(
        data=_measured_record(sim_raw, spec, rng),
        fs=FS,
        name=spec.channel,
        unit="m/s^2",
        quantity="acceleration",
        source=f"raw/{spec.run_id}.txt",
    )
    cond = apply_chain(raw, CHAIN)
    det = detect_events(cond.data, cond.fs, t0=cond.t0)
    if not det.detected:
        return _failed_run(spec, raw, cond, det, i)
    event = det.events[0]
    simulated = _sim_signal(sim_raw, "quarter car")
    onset_index = round((event.onset - cond.t0) * FS)
    al = metrics.align(cond.data, simulated.data, FS, onset_index=onset_index, max_lag_s=0.1)
    align_step = Step(name="align", params={"lag_s": al.lag_s, "start_s": al.start_time_s})
    measured = Signal(
        data=al.measured,
        fs=FS,
        name=spec.channel,
        unit="m/s^2",
        quantity="acceleration",
        history=(*cond.history, align_step),
    )
    n = al.simulated.size
    simulated = Signal(
        data=al.simulated,
        fs=FS,
        name="quarter car",
        unit="m/s^2",
        history=(*simulated.history, Step(name="window", params={"n": n})),
    )
    full = None
    if full_car is not None:
        dff = simulate(full_car, BUMP, spec.speed_kmh, fs=FS, duration=SIM_DURATION)
        full = _sim_signal(dff["sensor_acceleration"].to_numpy()[:n], "full car")
    values, notes = evaluate_metrics(
        MetricInput(measured=measured.data, simulated=simulated.data, fs=FS)
    )
    assert not notes
    lift = tire_lift_off(df, params)
    warnings: list[str] = []
    if lift.lifted:
        warnings.append(f"tire lift-off in the simulation at {lift.intervals[0][0]:.3f} s")
    if al.at_search_limit:
        warnings.append("alignment lag at the search limit")
    failures = failed_criteria(values.values, ACCEPTANCE)
    speed_measured = spec.speed_kmh * (1.0 + 0.01 * ((i % 5) - 2))
    windows = AlignedWindows(
        measured=measured, simulated=simulated, alignment=al, bump_time_s=al.start_time_s
    )
    extras = ModelExtras(
        lift_off=lift,
        peaks_measured=event_peaks(measured.data, FS),
        peaks_simulated=event_peaks(simulated.data, FS),
        simulated_full_car=full,
    )
    return RunComparison(
        run_id=spec.run_id,
        speed_kmh=spec.speed_kmh,
        raw=raw,
        detected=Detected(conditioned=cond, detection=det),
        speed=SpeedEstimate(
            nominal_kmh=spec.speed_kmh,
            measured_kmh=speed_measured,
            used_kmh=spec.speed_kmh,
            method="axle hits",
        ),
        compared=ComparedRun(windows=windows, metrics=values, extras=extras),
        raw_file=_raw_info(spec, i),
        warnings=tuple(warnings),
        passed=not failures,
        failures=failures,
    )


def make_group(speed: float, runs: Sequence[RunComparison]) -> SpeedGroup:
    """A :class:`SpeedGroup` of the compared runs at one nominal speed."""
    ok = [r.compared for r in runs if r.compared is not None]
    ids = tuple(r.run_id for r in runs if r.compared is not None)
    peaks = tuple(c.peak.measured_peak for c in ok)
    sim_peak = ok[0].peak.simulated_peak if ok else math.nan
    full = [p for c in ok if (p := c.extras.full_car_peak) is not None]
    band = time = inside = unc = None
    if len(ok) >= 2:
        n = min(c.measured.npts for c in ok)
        band = metrics.corridor([c.measured.data[:n] for c in ok])
        time = np.arange(n) / FS
        sim = ok[0].simulated.data[:n]
        inside = band.fraction_inside(sim)
        unc = metrics.validation_uncertainty(sim_peak, peaks, u_num=0.001, u_input=0.05)
    return SpeedGroup(
        speed_kmh=speed,
        run_ids=ids,
        driven_speed_kmh=float(
            np.mean([r.speed_measured_kmh or r.speed_kmh for r in runs if r.compared])
        )
        if ok
        else speed,
        measured_peaks=peaks,
        measured_peak_mean=float(np.mean(peaks)) if peaks else math.nan,
        measured_peak_std=float(np.std(peaks, ddof=1)) if len(peaks) >= 2 else None,
        simulated_peak=sim_peak,
        full_car_peak=full[0] if full else None,
        corridor=band,
        corridor_time=time,
        simulation_inside=inside,
        uncertainty=unc,
    )


def _trend(params: QuarterCarParams, full_car: FullCarParams | None) -> pd.DataFrame:
    speeds = np.linspace(15.0, 70.0, 23)
    cols: dict[str, Any] = {"speed_kmh": speeds, "quarter_car": [], "full_car": []}
    for v in speeds:
        df = simulate(params, BUMP, v, fs=FS, duration=SIM_DURATION)
        cols["quarter_car"].append(float(df["sprung_acceleration"].abs().max()))
        if full_car is not None:
            dff = simulate(full_car, BUMP, v, fs=FS, duration=SIM_DURATION)
            cols["full_car"].append(float(dff["sensor_acceleration"].abs().max()))
    if full_car is None:
        del cols["full_car"]
    return pd.DataFrame(cols)


REFERENCES = (
    Reference(
        source="Thesis Table 6.1", speed_kmh=20.0, value=2.7153, kind="measured", text="2.7153"
    ),
    Reference(source="Thesis Table 6.1", speed_kmh=40.0, value=1.90, kind="measured", text="1.90"),
    Reference(
        source=f"SYMBOLS {HOSTILE}",
        speed_kmh=40.0,
        value=2.1,
        kind="simulated",
        text="2.10000",
        note="as printed",
    ),
    Reference(
        source=f"SYMBOLS {HOSTILE}", speed_kmh=60.0, value=1.45e0, kind="simulated", text="1.45e0"
    ),
)


def make_comparison(
    specs: Sequence[RunSpec] | None = None,
    *,
    title: str = f"Synthetic bump campaign {HOSTILE}",
    with_full_car: bool = True,
    seed: int = 1,
) -> CampaignComparison:
    """Build a whole synthetic campaign comparison (4 runs by default).

    Parameters
    ----------
    specs : sequence of RunSpec, optional
        The runs; :func:`default_specs` when omitted.
    title : str
        Campaign title (hostile by default, to test escaping).
    with_full_car : bool
        Add the full-car simulation (overlay, trend column, group peaks).
    seed : int
        Seed of the noise generator.
    """
    specs = default_specs() if specs is None else tuple(specs)
    rng = np.random.default_rng(seed)
    params = QuarterCarParams.seed_table_5_1()
    full_car = FullCarParams.xuv500() if with_full_car else None
    runs = tuple(make_run(s, i, params, full_car, rng) for i, s in enumerate(specs))
    speeds = sorted({r.speed_kmh for r in runs})
    groups = tuple(
        g for v in speeds if (g := make_group(v, [r for r in runs if r.speed_kmh == v])).run_ids
    )
    table = pd.DataFrame([r.row for r in runs], columns=list(RESULT_COLUMNS))
    return CampaignComparison(
        name="synthetic-bumps",
        title=title,
        runs=runs,
        groups=groups,
        table=table,
        references=REFERENCES,
        vehicle=params.to_dict(),
        full_car=full_car.to_dict() if full_car is not None else None,
        road={"type": "half_sine_bump", "height": BUMP.height, "length": BUMP.length},
        processing={
            "chain": [dict(s) for s in CHAIN],
            "events": {"threshold_factor": 8.0, "min_separation": 1.0},
            "alignment": {"max_lag_s": 0.1},
            "speed_source": "nominal",
        },
        acceptance=dict(ACCEPTANCE),
        trend=_trend(params, full_car),
        software_version="0.1.0",
        created_at="2024-05-02T12:00:00+00:00",
        command=f"validate report data/synthetic --out 'out dir' {HOSTILE}",
    )
