"""What a campaign comparison produces: one :class:`RunComparison` per run, one
:class:`SpeedGroup` per nominal speed, and the :class:`CampaignComparison` that holds them
with the flat results table (``results.csv`` / ``results.json``).

These are plain frozen dataclasses: :func:`validate.campaign.compare` builds them and the
report renders them; neither side needs the other's internals.
"""

from __future__ import annotations

import html
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from validate.axle import AxleDelay
from validate.campaign.outputs import (
    check_output_file,
    check_output_folder,
    results_file,
    write_files,
)
from validate.errors import OutputError
from validate.events import EventDetection, EventPeaks
from validate.metric_table import METRICS, Column, ComfortPair, MetricResults
from validate.metrics import (
    Alignment,
    Corridor,
    ISO18571Result,
    PeakError,
    ValidationUncertainty,
)
from validate.model import LiftOff
from validate.propagation import OutputUncertainty
from validate.signal import Signal
from validate.units import to_si

if TYPE_CHECKING:  # input_uncertainty builds on this module
    from validate.campaign.input_uncertainty import InputUncertainty

__all__ = [
    "EXIT_VERDICTS_OK",
    "RESULT_COLUMNS",
    "RESULT_TABLE",
    "RUN_FACTS_AFTER",
    "RUN_FACTS_BEFORE",
    "VERDICTS",
    "AlignedWindows",
    "CalibratedComparison",
    "CampaignComparison",
    "ComparedRun",
    "Detected",
    "ModelExtras",
    "RawFileInfo",
    "Reference",
    "RunComparison",
    "SpeedEstimate",
    "SpeedGroup",
    "result_row",
    "results_files",
    "run_verdict",
]

RUN_FACTS_BEFORE: tuple[Column, ...] = (
    Column(column="run_id", label="run", text=True),
    Column(column="speed_kmh", label="nominal speed", unit="km/h", summary=True),
    Column(column="speed_measured_kmh", label="measured speed", unit="km/h", summary=True),
    Column(column="speed_measured_u_kmh", label="u(measured speed)", unit="km/h"),
    Column(column="speed_used_kmh", label="simulated at", unit="km/h"),
)
"""Columns before the metrics: the run and its speeds."""

RUN_FACTS_AFTER: tuple[Column, ...] = (
    Column(column="lag_s", label="alignment lag", unit="s"),
    Column(column="bump_time_s", label="bump met at", unit="s"),
    Column(
        column="full_car_peak", label="full-car peak", unit="m/s^2", summary=True, optional=True
    ),
    Column(column="passed", label="passed", text=True),
    Column(column="verdict", label="verdict", text=True),
    Column(column="warnings", label="warnings", text=True),
)
"""Columns after the metrics: alignment, the full car, the verdict."""

RESULT_TABLE: tuple[Column, ...] = (*RUN_FACTS_BEFORE, *METRICS, *RUN_FACTS_AFTER)
"""Every column of the results table, in order: run facts, then :data:`~validate.metric_table.
METRICS`, then alignment and verdict."""

RESULT_COLUMNS: tuple[str, ...] = tuple(c.column for c in RESULT_TABLE)
"""Columns of ``results.csv`` in order. Scripts rely on ``run_id``, ``speed_kmh``,
``measured_peak``, ``simulated_peak``, ``peak_error_rel`` (signed, (S − M)/M), ``iso18571``,
``iso18571_grade``, ``sprague_geers_c``, ``russell_c``, ``lag_s`` (alignment lag relative to
the detected onset, s), ``bump_time_s`` (where in the raw record the bump is met, s),
``a_w_measured``, ``a_w_simulated``, ``passed`` (True when the verdict is ``pass``, False when
it is ``fail``, empty otherwise: without criteria, when not compared, and outside the model's
validity, where the criteria's numbers validate nothing), ``verdict`` (one of
:data:`VERDICTS`) and ``warnings`` (``"; "`` separated)."""

VERDICTS = ("pass", "fail", "outside_validity", "not_compared", "no_criteria")
"""A run's verdict, the one logic behind ``results.csv``/``.json``, the summary and the exit code:

``not_compared``
    no metric could be computed (no event, window outside the record, ...);
``outside_validity``
    compared, but an assumption of the model fails inside the compared window (the linear
    tire pulls the wheel down where a real tire would leave the road), or the record cannot
    give the compared quantity there (a rate too low for the wheel-hop mode, a peak cut by
    saturation or clipping, a channel not in m/s² for the quarter car): its numbers do not
    validate the model, whatever the criteria say;
``pass`` / ``fail``
    against the manifest's ``[acceptance]`` criteria;
``no_criteria``
    compared and valid, and the manifest has no ``[acceptance]``."""

EXIT_VERDICTS_OK = frozenset({"pass", "no_criteria"})
"""Verdicts that let ``validate report`` exit 0; any other verdict gives exit code 1."""


def run_verdict(*, compared: bool, passed: bool | None, valid: bool = True) -> str:
    """The verdict of :data:`VERDICTS` for a run that was ``compared`` (or not), inside the
    model's ``valid`` domain (or not) and ``passed`` its criteria (None: no criteria)."""
    if not compared:
        return "not_compared"
    if not valid:
        return "outside_validity"
    if passed is None:
        return "no_criteria"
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
    quantity: str = ""
    """What the value is, as the manifest states it (empty: not stated)."""
    model_value: float | None = None
    """The model's conditioned peak at this speed (the quarter car, or the full car for a
    reference with ``model = "full"``), m/s²; None when it cannot be computed."""
    like_for_like: bool = False
    """The reference is defined like the compared quantity (``quantity =
    "conditioned_peak"`` of an acceleration): only then is :attr:`error_rel` a validation
    error."""

    @property
    def value_si(self) -> float | None:
        """The value in m/s², as the model's (``0.1064 g`` is 1.0434 m/s²); None for a unit
        that is not an acceleration's. Was: the value taken as m/s² whatever its unit."""
        conversion = to_si(self.unit)
        return self.value * conversion.scale if conversion.quantity == "acceleration" else None

    @property
    def error_rel(self) -> float | None:
        """(model − reference) / reference, the reference in m/s² (:attr:`value_si`)."""
        value = self.value_si
        if self.model_value is None or value is None or value == 0:
            return None
        return (self.model_value - value) / value


@dataclass(frozen=True, kw_only=True, eq=False)
class Detected:
    """Stage 1: the conditioned record and the bump events found in it."""

    conditioned: Signal
    """The whole measured record after the processing chain (at the analysis rate)."""
    detection: EventDetection
    """Event detection on ``conditioned`` (times in the raw record's time)."""


@dataclass(frozen=True, kw_only=True)
class SpeedEstimate:
    """Stage 2: the run's speed, nominal, measured (when it could be) and simulated at."""

    nominal_kmh: float
    measured_kmh: float | None
    """From the speed channel, the full-car fit or the axle hits; None when none could."""
    used_kmh: float
    """The speed the compared simulation ran at (``speed_source``)."""
    method: str
    """``"speed channel"``, ``"full-car fit"``, ``"axle hits"`` or ``"none"``."""
    measured_u_kmh: float | None = None
    """Standard uncertainty of ``measured_kmh``: the speed channel's spread over the event, or
    the curvature of the axle-hit fit or of the full-car fit (a lower bound: noise only); None
    where it could not be estimated."""
    axle_delay: AxleDelay | None = None
    """The rear-axle hit's delay, when it was seen."""


@dataclass(frozen=True, kw_only=True, eq=False)
class AlignedWindows:
    """Stage 3: the measured and simulated windows on one time base."""

    measured: Signal
    """The aligned measured window (t0 = -window_pre: time 0 is the bump instant)."""
    simulated: Signal
    """The simulated window on the same time base, through the same chain."""
    alignment: Alignment
    bump_time_s: float
    """Where in the raw record the bump is met (s)."""


@dataclass(frozen=True, kw_only=True, eq=False)
class ModelExtras:
    """Stage 5: what the model side adds beyond the metrics."""

    lift_off: LiftOff
    """When the quarter car's tire leaves the road (or, for the linear tire, would)."""
    tire: str = "linear"
    """The quarter car's tire model in the compared simulation: ``linear`` or ``unilateral``."""
    assumptions: tuple[str, ...] = ()
    """Model assumptions that fail inside the compared window, in words (the verdict is then
    ``outside_validity``)."""
    peaks_measured: EventPeaks
    peaks_simulated: EventPeaks
    simulated_full_car: Signal | None
    """The full car's sensor response on the same window (None: no ``[full_car]``)."""

    @property
    def full_car_peak(self) -> float | None:
        """max |a| of the full car's window."""
        if self.simulated_full_car is None:
            return None
        return float(np.max(np.abs(self.simulated_full_car.data)))


@dataclass(frozen=True, kw_only=True, eq=False)
class ComparedRun:
    """Everything a compared run produced, stage by stage (none of it optional)."""

    windows: AlignedWindows
    metrics: MetricResults
    """Stage 4: every family of the metric table and each metric's value."""
    extras: ModelExtras
    record_limits: tuple[str, ...] = ()
    """Why the record cannot give the compared quantity over the compared window, in words
    (:func:`~validate.campaign.record_checks.record_limits`: too low a rate, a cut peak, not
    an acceleration); the verdict is then ``outside_validity``."""

    @property
    def measured(self) -> Signal:
        return self.windows.measured

    @property
    def simulated(self) -> Signal:
        return self.windows.simulated

    @property
    def alignment(self) -> Alignment:
        return self.windows.alignment

    @property
    def peak(self) -> PeakError:
        """The peak-error family's result."""
        result: PeakError = self.metrics.results["peak"]
        return result

    @property
    def iso18571(self) -> ISO18571Result:
        result: ISO18571Result = self.metrics.results["iso18571"]
        return result

    @property
    def comfort(self) -> ComfortPair | None:
        """ISO 2631-1 of both windows (None when it could not be evaluated)."""
        result: ComfortPair | None = self.metrics.results["comfort"]
        return result


@dataclass(frozen=True, kw_only=True, eq=False)
class RunComparison:
    """One run: the stages it passed, warnings, verdict.

    A run stops at the first stage that cannot be done (no event found, window outside the
    record, ...): the later stages are None and ``warnings`` says why.
    """

    run_id: str
    speed_kmh: float
    raw: Signal
    """The measured signal as stored (SI, empty history)."""
    raw_file: RawFileInfo
    location: str = ""
    """Where the sensor sits (``[[runs]] location``; empty: not stated)."""
    detected: Detected | None = None
    speed: SpeedEstimate | None = None
    compared: ComparedRun | None = None
    warnings: tuple[str, ...] = ()
    passed: bool | None = None
    """Whether the run meets the acceptance criteria (None: no criteria, or not compared).
    Its numbers may still validate nothing: :attr:`verdict` says whether the run passed (the
    table's ``passed`` column follows the verdict)."""
    failures: tuple[str, ...] = ()
    """The acceptance criteria this run fails, in words."""

    @property
    def unit(self) -> str:
        """The SI unit of the run's compared values (its peaks, errors, histories): its
        channel's (m/s^2 for one stored without a unit), which the compared model output is
        in; for a run whose output is of another quantity (``outside_validity``:
        :func:`~validate.campaign.record_checks.record_limits`) both, ``"m/s^2 measured, m
        simulated"`` (was: the channel's alone, on the model's metres too)."""
        measured = self.raw.unit or "m/s^2"
        simulated = self.compared.simulated.unit if self.compared is not None else ""
        if not simulated or simulated == measured:
            return measured
        return f"{measured} measured, {simulated} simulated"

    @property
    def verdict(self) -> str:
        """One of :data:`VERDICTS`."""
        c = self.compared
        return run_verdict(
            compared=c is not None,
            passed=self.passed,
            valid=c is None or not (c.extras.assumptions or c.record_limits),
        )

    @property
    def aggregated(self) -> bool:
        """Whether this run's numbers enter the campaign's aggregates: the speed groups (mean
        ± σ, corridor, V&V 20), the trend figure's measured points, the verdict box's means
        and the overview's. True when it was compared and its record gives the compared
        quantity over the window (no :attr:`ComparedRun.record_limits`: a cut peak, a rate
        too low, a channel in another unit would enter the means as if measured); a run
        outside the model's validity (:attr:`ModelExtras.assumptions`) still does, its
        record being sound."""
        return self.compared is not None and not self.compared.record_limits

    @property
    def speed_measured_kmh(self) -> float | None:
        return None if self.speed is None else self.speed.measured_kmh

    @property
    def speed_used_kmh(self) -> float:
        return self.speed_kmh if self.speed is None else self.speed.used_kmh

    @property
    def row(self) -> dict[str, Any]:
        """This run's row of the results table: a value (or None) for every column of
        :data:`RESULT_COLUMNS`, none other."""
        return result_row(self)


def result_row(run: RunComparison) -> dict[str, Any]:
    """The row of :data:`RESULT_COLUMNS` for ``run``.

    Raises
    ------
    RuntimeError
        When a computed value has no column or a column has no source (a defect of the
        tables, caught by every test that compares a run).
    """
    c = run.compared
    facts: dict[str, Any] = {
        "run_id": run.run_id,
        "speed_kmh": run.speed_kmh,
        "speed_measured_kmh": run.speed_measured_kmh,
        "speed_measured_u_kmh": None if run.speed is None else run.speed.measured_u_kmh,
        "speed_used_kmh": run.speed_used_kmh,
        "lag_s": c.alignment.lag_s if c else None,
        "bump_time_s": c.windows.bump_time_s if c else None,
        "full_car_peak": c.extras.full_car_peak if c else None,
        "passed": {"pass": True, "fail": False}.get(run.verdict),
        "verdict": run.verdict,
        "warnings": "; ".join(run.warnings),
    }
    values = dict.fromkeys(m.column for m in METRICS) if c is None else dict(c.metrics.values)
    if set(facts) & set(values) or set(facts) | set(values) != set(RESULT_COLUMNS):
        extra = sorted((set(facts) | set(values)) - set(RESULT_COLUMNS))
        missing = sorted(set(RESULT_COLUMNS) - set(facts) - set(values))
        msg = f"results table out of step: no column for {extra}, no value for {missing}"
        raise RuntimeError(msg)
    merged = {**facts, **values}
    return {column: merged[column] for column in RESULT_COLUMNS}


@dataclass(frozen=True, kw_only=True, eq=False)
class SpeedGroup:
    """Runs at one nominal speed: spread of the measured peaks, corridor, V&V 20 figures."""

    speed_kmh: float
    run_ids: tuple[str, ...]
    driven_speed_kmh: float
    """Mean of the runs' speeds as driven: measured where it could be, else nominal."""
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
    input_uncertainty: OutputUncertainty | None = None
    """u_input of ``simulated_peak`` with its budget (None: not assessed, no
    ``[uncertainty]``); its sampling value is the u_input of ``uncertainty``."""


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
    tire: str = "linear"
    """``[model] tire`` of the quarter car (:data:`~validate.campaign.sections.TIRES`)."""
    model: str = "quarter car"
    """The compared model: ``quarter car``, or ``bond graph NAME`` (``[model] bond_graph``)."""
    graph: Any = None
    """The :class:`~validate.bondgraph.BondGraph` compared (None: the quarter car)."""
    model_output: str = "sprung_acceleration"
    """The model output compared with the measured channel."""
    compared_quantity: str = "acceleration"
    """What :attr:`model_output` is (:func:`validate.units.quantity_of`'s word: the quarter
    car's acceleration; a bond graph's output may be a displacement, a force, ...)."""
    compared_unit: str = "m/s^2"
    """The SI unit of :attr:`compared_quantity`: of every peak, error and history of the
    campaign's groups and trend (a run's own: :attr:`RunComparison.unit`)."""
    calibrated: CalibratedComparison | None = None
    """Present when ``calibrated.toml`` (from ``validate calibrate --write``) lies beside the
    manifest: the report then shows nominal and calibrated results side by side."""
    input_uncertainty: InputUncertainty | None = None
    """The ``[uncertainty]`` propagated to every run's and group's simulated peak (None: not
    assessed)."""
    input_uncertainty_note: str = ""
    """Why :attr:`input_uncertainty` is None: no table declared (empty), or what kept the
    declared inputs from being propagated (was: said to be no table either way)."""

    def save(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Write ``results.csv`` and ``results.json`` (:func:`results_files`) into ``folder``
        (created if need be), each atomically, never through a symlink nor into a campaign's
        ``raw/`` or ``.validate/`` folder or over its manifest. The HTML report is
        ``validate.render(comparison)``.

        Returns
        -------
        list of Path
            The files written.

        Raises
        ------
        OutputError
            When a file may not or cannot be written there.
        """
        out = check_output_folder(folder)  # before the folder is made
        files = results_files(self)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            msg = f"{folder}: cannot create the folder ({exc.strerror or exc})"
            raise OutputError(msg) from None
        paths = [check_output_file(out / name, own=results_file) for name in files]
        write_files(
            out, {path.name: payload for path, payload in zip(paths, files.values(), strict=True)}
        )
        return paths

    def _repr_html_(self) -> str:
        """The verdict counts and the summary columns per run, as an HTML table (notebooks)."""
        return summary_html(self)


def _jsonable(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return None if not math.isfinite(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _records(table: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows as JSON-ready dicts: NaN and None as null, numpy scalars as Python numbers."""
    return [
        {str(k): _jsonable(v) for k, v in row.items()}
        for row in table.astype(object).where(table.notna(), None).to_dict(orient="records")
    ]


def group_record(group: SpeedGroup) -> dict[str, Any]:
    """One speed group of ``results.json``: its runs, peaks and the ASME V&V 20 check
    (``n``, ``error``, ``u_val``, ``dof`` (null when infinite), ``coverage_factor``,
    ``vv20_verdict`` — one of
    :data:`~validate.metrics.VV20_VERDICTS`, null with a single run)."""
    u = group.uncertainty
    return {
        "speed_kmh": group.speed_kmh,
        "run_ids": list(group.run_ids),
        "n": len(group.run_ids),
        "measured_peak_mean": _jsonable(group.measured_peak_mean),
        "measured_peak_std": _jsonable(group.measured_peak_std),
        "simulated_peak": _jsonable(group.simulated_peak),
        "error": None if u is None else _jsonable(u.error),
        "u_val": None if u is None else _jsonable(u.u_val),
        "dof": None if u is None else _jsonable(u.dof),
        "coverage": None if u is None else u.coverage,
        "coverage_factor": None if u is None else _jsonable(u.k),
        "vv20_verdict": None if u is None else u.verdict,
        **input_record(group.input_uncertainty),
    }


def input_record(propagated: OutputUncertainty | None) -> dict[str, Any]:
    """The input-uncertainty fields of a group or run in ``results.json``: ``u_input``
    (sampling; null when not assessed), ``u_input_first_order``, ``u_input_samples``,
    ``u_input_settled``, ``u_input_nonlinear`` and ``input_budget`` (one row per input:
    ``name``, ``value``, ``unit``, ``u``, ``dist``, ``source``, ``sensitivity``,
    ``contribution``, ``share``, ``sobol_first``)."""
    p = propagated
    if p is None:
        return {"u_input": None, "u_input_assessed": False, "input_budget": []}
    return {
        "u_input": _jsonable(p.u_input),
        "u_input_assessed": True,
        "u_input_first_order": _jsonable(p.u_first_order),
        "u_input_samples": p.samples,
        "u_input_settled": p.settled,
        "u_input_nonlinear": p.nonlinear,
        "input_budget": [
            {
                "name": b.name,
                "value": _jsonable(b.value),
                "unit": b.unit,
                "u": _jsonable(b.u),
                "dist": b.dist,
                "source": b.source,
                "sensitivity": _jsonable(b.sensitivity),
                "contribution": _jsonable(b.contribution),
                "share": _jsonable(b.share),
                "sobol_first": _jsonable(b.sobol_first),
            }
            for b in p.budget
        ],
        "u_input_warnings": list(p.warnings),
    }


def inputs_record(inputs: InputUncertainty | None) -> dict[str, Any] | None:
    """``results.json``'s ``input_uncertainty``: the inputs, the correlated ones, the seed, N,
    what was not assessed and each run's :func:`input_record` (None: not assessed)."""
    if inputs is None:
        return None
    return {
        "inputs": [
            {
                "name": p.name,
                "value": p.value,
                "unit": p.unit,
                "u": p.u,
                "dist": p.dist,
                "source": p.source,
            }
            for p in inputs.inputs
        ],
        "correlated": list(inputs.correlated),
        "seed": inputs.seed,
        "samples": inputs.samples,
        "not_assessed": list(inputs.not_assessed),
        "runs": {run_id: input_record(p) for run_id, p in inputs.runs.items()},
    }


def results_files(comparison: CampaignComparison) -> dict[str, bytes]:
    """The contents of ``results.csv`` and ``results.json``, by file name.

    ``results.json`` is ``{"campaign", "title", "software_version", "created_at", "compared":
    {"output", "quantity", "unit"}, "runs": [row, ...], "groups": [:func:`group_record`,
    ...], "calibrated": null | {"source", "vehicle", "runs"}, "input_uncertainty": null |
    {"inputs", "correlated", "seed", "samples", "not_assessed", "runs": {RUN:
    :func:`input_record`}}}``; everything but
    ``created_at`` is the same for the same inputs.
    """
    csv_text = comparison.table.to_csv(index=False)  # every float to the last bit (repr)
    calibrated = None
    if comparison.calibrated is not None:
        calibrated = {
            "source": comparison.calibrated.source,
            "vehicle": comparison.calibrated.vehicle,
            "runs": _records(comparison.calibrated.table),
        }
    doc = {
        "campaign": comparison.name,
        "title": comparison.title,
        "software_version": comparison.software_version,
        "created_at": comparison.created_at,
        # what the runs' peaks and errors are of, and in (a bond graph's may be metres)
        "compared": {
            "output": comparison.model_output,
            "quantity": comparison.compared_quantity,
            "unit": comparison.compared_unit,
        },
        "runs": _records(comparison.table),
        "groups": [group_record(g) for g in comparison.groups],
        "calibrated": calibrated,
        "input_uncertainty": inputs_record(comparison.input_uncertainty),
    }
    return {
        "results.csv": csv_text.encode("utf-8"),
        "results.json": (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode("utf-8"),
    }


def summary_html(comparison: CampaignComparison) -> str:
    """A plain HTML summary of ``comparison``: title, verdict counts, and per run its verdict and
    the summary columns of :data:`RESULT_TABLE` (the full report is ``validate.render``)."""
    counts = {v: sum(r.verdict == v for r in comparison.runs) for v in VERDICTS}
    columns = [c for c in RESULT_TABLE if c.summary]
    unit = comparison.compared_unit
    heads = [f"{c.label} ({c.unit_for(unit)})" if c.unit_for(unit) else c.label for c in columns]
    head = "".join(f"<th>{html.escape(text)}</th>" for text in heads)
    body = []
    for run in comparison.runs:
        row = run.row
        cells = "".join(f"<td>{html.escape(_short(row[c.column]))}</td>" for c in columns)
        body.append(
            f"<tr><th>{html.escape(run.run_id)}</th><td>{html.escape(run.verdict)}</td>{cells}</tr>"
        )
    tally = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    return (
        f"<p><strong>{html.escape(comparison.title)}</strong> ({html.escape(comparison.name)}): "
        f"{html.escape(tally)} of {len(comparison.runs)} runs</p>"
        f"<table><thead><tr><th>run</th><th>verdict</th>{head}</tr></thead>"
        f"<tbody>{''.join(body)}</tbody></table>"
    )


def _short(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.4g}" if isinstance(value, float) else str(value)
