"""What a campaign comparison produces: one :class:`RunComparison` per run, one
:class:`SpeedGroup` per nominal speed, and the :class:`CampaignComparison` that holds them
with the flat results table (``results.csv`` / ``results.json``).

These are plain frozen dataclasses: :func:`validate.campaign.compare` builds them and the
report renders them; neither side needs the other's internals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from validate.comfort import ComfortResult
from validate.events import EventDetection, EventPeaks
from validate.metrics import (
    Alignment,
    Corridor,
    ErrorMetrics,
    ISO18571Result,
    PeakError,
    Russell,
    SpragueGeers,
    ValidationUncertainty,
)
from validate.model import LiftOff
from validate.signal import Signal

__all__ = [
    "EXIT_VERDICTS_OK",
    "RESULT_COLUMNS",
    "VERDICTS",
    "CalibratedComparison",
    "CampaignComparison",
    "RawFileInfo",
    "Reference",
    "RunComparison",
    "SpeedGroup",
    "run_verdict",
]

RESULT_COLUMNS = (
    "run_id",
    "speed_kmh",
    "speed_measured_kmh",
    "speed_used_kmh",
    "measured_peak",
    "simulated_peak",
    "peak_error_rel",
    "peak_time_diff_s",
    "rmse",
    "nrmse",
    "correlation",
    "theil_u",
    "sprague_geers_m",
    "sprague_geers_p",
    "sprague_geers_c",
    "russell_m",
    "russell_p",
    "russell_c",
    "iso18571",
    "iso18571_corridor",
    "iso18571_phase",
    "iso18571_magnitude",
    "iso18571_slope",
    "iso18571_grade",
    "lag_s",
    "bump_time_s",
    "a_w_measured",
    "a_w_simulated",
    "vdv_measured",
    "vdv_simulated",
    "full_car_peak",
    "passed",
    "verdict",
    "warnings",
)
"""Columns of ``results.csv`` in order. Scripts rely on ``run_id``, ``speed_kmh``,
``measured_peak``, ``simulated_peak``, ``peak_error_rel`` (signed, (S − M)/M), ``iso18571``,
``iso18571_grade``, ``sprague_geers_c``, ``russell_c``, ``lag_s`` (alignment lag relative to
the detected onset, s), ``bump_time_s`` (where in the raw record the bump is met, s),
``a_w_measured``,
``a_w_simulated``, ``passed`` (True/False, empty without criteria or when not compared),
``verdict`` (one of :data:`VERDICTS`) and ``warnings`` (``"; "`` separated)."""

VERDICTS = ("pass", "fail", "not compared", "no criteria")
"""A run's verdict: ``pass``/``fail`` against the manifest's ``[acceptance]`` criteria;
``not compared`` when no metric could be computed (no event, window outside the record, ...),
whether or not there are criteria; ``no criteria`` when it was compared and the manifest has no
``[acceptance]``."""

EXIT_VERDICTS_OK = frozenset({"pass", "no criteria"})
"""Verdicts that let ``validate report`` exit 0; any other verdict gives exit code 1."""


def run_verdict(*, compared: bool, passed: bool | None) -> str:
    """The verdict of :data:`VERDICTS` for a run that was ``compared`` (or not) and ``passed``
    its criteria (None: no criteria)."""
    if not compared:
        return "not compared"
    if passed is None:
        return "no criteria"
    return "pass" if passed else "fail"


@dataclass(frozen=True, kw_only=True)
class RawFileInfo:
    """Provenance of a run's raw file, from the store's catalog."""

    path: str
    sha256: str
    size: int
    format: str
    reader_version: str
    channel: str
    ingested_at: str
    version: int


@dataclass(frozen=True, kw_only=True)
class Reference:
    """A published value from the manifest's ``[[reference]]`` entries, kept as written."""

    source: str
    speed_kmh: float
    value: float
    kind: str  # "measured" | "simulated"
    text: str  # the value exactly as published (e.g. "2.7153")
    unit: str = "m/s^2"
    note: str = ""


@dataclass(frozen=True, kw_only=True, eq=False)
class RunComparison:
    """One run: its signals at every stage, the alignment, each metric, warnings, verdict.

    Metric fields are None when the run could not be compared (no event found, ...); then
    ``warnings`` says why.
    """

    run_id: str
    speed_kmh: float
    speed_measured_kmh: float | None
    speed_used_kmh: float
    raw: Signal
    """The measured signal as stored (SI, empty history)."""
    detection: EventDetection | None
    """Event detection on the conditioned measured signal (times in the raw record's time)."""
    measured_conditioned: Signal | None
    """The whole measured record after the processing chain."""
    measured: Signal | None
    """The aligned measured window (t0 = 0 at the simulation's bump instant)."""
    simulated: Signal | None
    """The simulated window on the same time base, through the same chain."""
    simulated_full_car: Signal | None
    alignment: Alignment | None
    peaks_measured: EventPeaks | None
    peaks_simulated: EventPeaks | None
    peak: PeakError | None
    errors: ErrorMetrics | None
    sprague_geers: SpragueGeers | None
    russell: Russell | None
    iso18571: ISO18571Result | None
    comfort_measured: ComfortResult | None
    comfort_simulated: ComfortResult | None
    lift_off: LiftOff | None
    raw_file: RawFileInfo
    warnings: tuple[str, ...] = ()
    passed: bool | None = None
    failures: tuple[str, ...] = ()
    """The acceptance criteria this run fails, in words."""
    row: dict[str, Any] = field(default_factory=dict)
    """This run's row of the results table (empty when the run could not be compared)."""

    @property
    def verdict(self) -> str:
        """One of :data:`VERDICTS`."""
        return run_verdict(compared=self.measured is not None, passed=self.passed)


@dataclass(frozen=True, kw_only=True, eq=False)
class SpeedGroup:
    """Runs at one nominal speed: spread of the measured peaks, corridor, V&V 20 figures."""

    speed_kmh: float
    run_ids: tuple[str, ...]
    measured_peaks: tuple[float, ...]
    measured_peak_mean: float
    measured_peak_std: float | None
    """Sample standard deviation (ddof = 1); None for a single run."""
    simulated_peak: float
    full_car_peak: float | None
    corridor: Corridor | None
    """Mean ± k·σ of the aligned measured windows (None for a single run)."""
    corridor_time: Any | None
    simulation_inside: float | None
    """Fraction of the simulated window inside the corridor."""
    uncertainty: ValidationUncertainty | None


@dataclass(frozen=True, kw_only=True, eq=False)
class CalibratedComparison:
    """The campaign compared again with the quarter car of ``calibrated.toml``."""

    source: str
    """Path of the ``calibrated.toml`` used."""
    vehicle: dict[str, float]
    """Its quarter-car parameters, SI."""
    table: pd.DataFrame
    """One row per run, :data:`RESULT_COLUMNS`, with the calibrated model."""


@dataclass(frozen=True, kw_only=True, eq=False)
class CampaignComparison:
    """A whole campaign compared: what the report shows and the results files hold."""

    name: str
    title: str
    runs: tuple[RunComparison, ...]
    groups: tuple[SpeedGroup, ...]
    table: pd.DataFrame
    """One row per run, columns :data:`RESULT_COLUMNS` first."""
    references: tuple[Reference, ...]
    vehicle: dict[str, float]
    """Quarter-car parameters, SI."""
    full_car: dict[str, Any] | None
    road: dict[str, Any]
    processing: dict[str, Any]
    """The chain (list of step dicts), event detection and alignment settings, speed source."""
    acceptance: dict[str, float]
    trend: pd.DataFrame
    """Simulated peak vs speed on a dense grid: ``speed_kmh``, ``quarter_car`` and, when
    configured, ``full_car`` (m/s²)."""
    software_version: str
    created_at: str
    command: str = ""
    calibrated: CalibratedComparison | None = None
    """Present when ``calibrated.toml`` (from ``validate calibrate --write``) lies beside the
    manifest: the report then shows nominal and calibrated results side by side."""
