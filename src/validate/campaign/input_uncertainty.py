"""The input uncertainty of a compared campaign (ASME V&V 20-2009 section 4): what the model's
uncertain inputs do to the simulated peak that enters the V&V 20 check.

The uncertain inputs are the ``[uncertainty]`` table's parameters and road dimensions
(:mod:`validate.campaign.uncertainty_spec`), each run's speed (declared, or ``"measured"``:
the speed estimate's own standard uncertainty, :mod:`validate.campaign.speed`), the sensor's
sensitivity (``[sensor] sensitivity_uncertainty``) and, with ``from = "calibrated"``, the fitted
parameters of ``calibrated.toml`` with their correlations. The model propagated is the one
compared: for each compared run, the quarter car with the run's tire at the speed it was
simulated at, sampled like its record, through the ``[sensor]`` chain and the campaign's
processing chain (:func:`~validate.campaign.simulated.condition`), and its peak |a| over the
compared window (the run's simulated peak, exactly: a test checks the nominal point against
the comparison). A speed group's S is the mean of its runs' peaks, as in the V&V 20 check.

Each sample of the inputs is one simulation per run; the runs sharing a sampling rate and the
linear tire go through :func:`~validate.model.simulate_sweep` together (one discretisation for
all their speeds). The sensor's sensitivity scales the peak (the chain is linear), so it costs
no simulation, and a peak already computed with the same values (a sensitivity row that moves
another run's speed) is not computed again (:func:`peak_model`).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from validate.campaign.calibrate_result import CALIBRATED_NAME, CALIBRATION_TABLE
from validate.campaign.compared_model import model_parameters, with_values
from validate.campaign.executors import shared_results, worker_pool
from validate.campaign.manifest import Manifest
from validate.campaign.results import RunComparison
from validate.campaign.simulated import conditioned_peak, model_id, simulation_duration
from validate.campaign.uncertainty_spec import SPEED_KEY, DeclaredUncertainty, uncertainty_keys
from validate.campaign.worker_manifest import Portable, portable, rebuilt
from validate.errors import CampaignError, ValidateError
from validate.model import simulate_sweep
from validate.propagation import Distribution, Model, OutputUncertainty, UncertainInput, propagate

__all__ = [
    "SENSITIVITY_INPUT",
    "InputUncertainty",
    "PeakCase",
    "declares_uncertainty",
    "input_uncertainty",
    "peak_cases",
    "peak_model",
    "uncertain_inputs",
]

SENSITIVITY_INPUT = "sensor_sensitivity"
"""Name of the sensor's sensitivity among the inputs (``[sensor] sensitivity_uncertainty``)."""

SEED = 20
"""Seed of the Sobol' points: the same campaign gives the same u_input."""


@dataclass(frozen=True, kw_only=True)
class PeakCase:
    """One compared run as the propagation simulates it.

    Attributes
    ----------
    run_id : str
    speed_kmh : float
        The speed the run was simulated at.
    fs : float
        Its record's sampling rate (the simulation is sampled alike).
    samples : int
        Conditioned samples in its compared window.
    tire : str
        ``linear`` or ``unilateral``: the tire its comparison used.
    """

    run_id: str
    speed_kmh: float
    fs: float
    samples: int
    tire: str


@dataclass(frozen=True, kw_only=True, eq=False)
class InputUncertainty:
    """u_input of a campaign's compared quantities.

    Attributes
    ----------
    inputs : tuple of UncertainInput
        The uncertain inputs, in the model's column order.
    correlated : tuple of str
        Inputs that enter with correlations (the calibrated parameters).
    runs : mapping of str to OutputUncertainty
        Each compared run's simulated peak, by run id.
    groups : mapping of float to OutputUncertainty
        Each speed group's S (the mean of its runs' simulated peaks), by nominal speed.
    not_assessed : tuple of str
        What was declared but could not be propagated, and why.
    seed : int
        Seed of the Sobol' points.
    """

    inputs: tuple[UncertainInput, ...]
    correlated: tuple[str, ...]
    runs: Mapping[str, OutputUncertainty]
    groups: Mapping[float, OutputUncertainty]
    not_assessed: tuple[str, ...]
    seed: int

    @property
    def samples(self) -> int:
        """N of the sampling estimate (the same for every output)."""
        return max((o.samples for o in self.runs.values()), default=0)


def peak_cases(runs: Sequence[RunComparison]) -> list[PeakCase]:
    """The compared runs as :class:`PeakCase` (runs not compared are left out)."""
    return [
        PeakCase(
            run_id=r.run_id,
            speed_kmh=r.speed_used_kmh,
            fs=r.raw.fs,
            samples=r.compared.simulated.npts,
            tire=r.compared.extras.tire,
        )
        for r in runs
        if r.compared is not None
    ]


def _calibration(manifest: Manifest) -> tuple[list[UncertainInput], np.ndarray]:
    """The fitted parameters of ``calibrated.toml`` as lognormal inputs and their correlation.

    Raises
    ------
    CampaignError
        No ``calibrated.toml`` or no ``[calibration]`` table in it, or ``campaign.toml``'s
        ``[vehicle]`` is not the calibrated one (the covariance belongs to those values).
    """
    path = manifest.root / CALIBRATED_NAME
    if path.is_symlink() or not path.is_file():
        msg = (
            f"{manifest.path}: [uncertainty] from = 'calibrated' needs {path} "
            "(run `validate calibrate --write`)"
        )
        raise CampaignError(msg)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as exc:
        msg = f"{path}: cannot read the calibration ({exc})"
        raise CampaignError(msg) from None
    table = doc.get(CALIBRATION_TABLE)
    graph = manifest.model.graph
    # the fitted values: [vehicle], or a bond graph's [model.parameters]
    where = "[vehicle]" if graph is None else "[model.parameters]"
    fitted_table = (
        doc.get("vehicle", {}) if graph is None else doc.get("model", {}).get("parameters", {})
    )
    current = model_parameters(manifest)
    if not isinstance(table, dict) or not {"parameters", "std_log", "correlation"} <= set(table):
        msg = (
            f"{path}: no [{CALIBRATION_TABLE}] table with parameters, std_log and correlation "
            "(written by `validate calibrate --write` since version 0.9 when the runs determine "
            "a fitted parameter; none did, or calibrate again)"
        )
        raise CampaignError(msg)
    names = [str(n) for n in table["parameters"]]
    for name, written in fitted_table.items():  # the others as they were calibrated with
        if name in names or name not in current or not isinstance(written, int | float):
            continue
        if not math.isclose(float(current[name]), float(written), rel_tol=1e-6):
            msg = (
                f"{manifest.path}: [uncertainty] from = 'calibrated': {where} {name} = "
                f"{float(current[name]):g}, but {CALIBRATED_NAME} was fitted with {name} = "
                f"{float(written):g}; calibrate again (the covariance belongs to those values; "
                "was: used without a word)"
            )
            raise CampaignError(msg)
    declared = uncertainty_keys(manifest.road.type, graph)
    inputs = []
    for name, sigma in zip(names, table["std_log"], strict=True):
        if name not in current:
            msg = f"{path}: [{CALIBRATION_TABLE}] names {name!r}, not a parameter of the model"
            raise CampaignError(msg)
        value = float(current[name])
        fitted = float(fitted_table.get(name, math.nan))
        if not math.isclose(value, fitted, rel_tol=1e-6):
            msg = (
                f"{manifest.path}: [uncertainty] from = 'calibrated': {where} {name} = "
                f"{value:g}, but {CALIBRATED_NAME} fitted {fitted:g}; paste its {where} into "
                "campaign.toml first (the covariance belongs to the fitted values)"
            )
            raise CampaignError(msg)
        p = declared[name]
        inputs.append(
            UncertainInput(
                name=name,
                label=p.label,
                unit=p.unit,
                value=value,
                u=value * math.sqrt(math.expm1(float(sigma) ** 2)),
                dist="lognormal",
                median=True,  # the fit's σ_ln is about the fitted value
                source=f"calibration (σ_ln = {float(sigma):.2g})",
            )
        )
    correlation = np.asarray(table["correlation"], dtype=np.float64)
    if correlation.shape != (len(names), len(names)):
        msg = f"{path}: [{CALIBRATION_TABLE}] correlation is not {len(names)}x{len(names)}"
        raise CampaignError(msg)
    return inputs, correlation


def _speed_inputs(
    speed: DeclaredUncertainty | str | None, runs: Sequence[RunComparison]
) -> tuple[list[UncertainInput], list[str]]:
    inputs: list[UncertainInput] = []
    missing: list[str] = []
    if speed is None:
        return inputs, missing
    for r in runs:
        if r.compared is None:
            continue
        if speed == "measured":
            u = None if r.speed is None else r.speed.measured_u_kmh
            method = "none" if r.speed is None else r.speed.method
            source = f"measured ({method})"
            dist: Distribution = "normal"
            measured = None if r.speed is None else r.speed.measured_kmh
            if u is not None and measured is not None and measured != r.speed_used_kmh:
                # simulated at another speed than the estimate (speed_source = "nominal"):
                # its distance from the estimate is part of the speed's error (was: left out,
                # 50 km/h simulated against 46.86 +- 0.66 km/h measured read as +- 0.66)
                off = r.speed_used_kmh - measured
                u = math.hypot(u, off)
                source += f", simulated {off:+.3g} km/h from it"
        else:
            assert isinstance(speed, DeclaredUncertainty)
            u, source, dist = speed.standard(r.speed_used_kmh), f"declared {speed.text}", speed.dist
        if u is None or not u > 0:
            missing.append(
                f"speed of run {r.run_id}: the speed estimate ({source}) has no standard "
                "uncertainty, so its share is not assessed"
            )
            continue
        inputs.append(
            UncertainInput(
                name=f"{SPEED_KEY}:{r.run_id}",
                label=f"speed of run {r.run_id}",
                unit="km/h",
                value=r.speed_used_kmh,
                u=float(u),
                dist=dist,
                source=source,
            )
        )
    return inputs, missing


def uncertain_inputs(
    manifest: Manifest, runs: Sequence[RunComparison]
) -> tuple[list[UncertainInput], np.ndarray | None, list[str]]:
    """The campaign's uncertain inputs, their correlation matrix (None: independent) and the
    declared ones that cannot be propagated (with why).

    Raises
    ------
    CampaignError
        As :func:`_calibration` for ``from = "calibrated"``, or a parameter declared both in
        ``[uncertainty]`` and by the calibration.
    """
    spec = manifest.uncertainty
    inputs: list[UncertainInput] = []
    missing: list[str] = []
    correlation = None
    if spec is not None:
        if spec.from_calibrated:
            inputs, correlation = _calibration(manifest)
        keys = uncertainty_keys(manifest.road.type, manifest.model.graph)
        for declared in spec.parameters:
            if any(p.name == declared.name for p in inputs):
                msg = (
                    f"{manifest.path}: [uncertainty] {declared.name} is declared and also comes "
                    "from the calibration (from = 'calibrated'); keep one"
                )
                raise CampaignError(msg)
            p = keys[declared.name]
            model_values = model_parameters(manifest)
            value = float(
                model_values[p.name]
                if p.name in model_values
                else getattr(manifest.road_model, p.name)
            )
            u = declared.standard(value)
            if not u > 0:
                missing.append(f"{p.label}: {declared.text} of {value:g} is 0")
                continue
            try:
                declared_input = UncertainInput(
                    name=p.name,
                    label=p.label,
                    unit=p.unit,
                    value=value,
                    u=u,
                    dist=declared.dist,
                    source=f"declared {declared.text}",
                )
            except ValidateError as exc:  # a lognormal of a value <= 0: named with its file
                raise CampaignError(f"{manifest.path}: [uncertainty] {exc}") from None
            inputs.append(declared_input)
        speeds, missing_speeds = _speed_inputs(spec.speed, runs)
        inputs += speeds
        missing += missing_speeds
    sensor = manifest.sensor
    if sensor is not None and sensor.sensitivity_uncertainty > 0:
        inputs.append(
            UncertainInput(
                name=SENSITIVITY_INPUT,
                label="sensor sensitivity",
                unit="",
                value=sensor.sensitivity,
                u=sensor.sensitivity_uncertainty,
                source="[sensor] sensitivity_uncertainty",
            )
        )
    if correlation is not None:
        full = np.eye(len(inputs))
        k = correlation.shape[0]
        full[:k, :k] = correlation
        correlation = full
    return inputs, correlation, missing


def declares_uncertainty(manifest: Manifest) -> bool:
    """Whether the campaign declares any input uncertainty (``[uncertainty]``, or a
    ``[sensor] sensitivity_uncertainty``): without, u_input is not assessed."""
    sensor = manifest.sensor
    return manifest.uncertainty is not None or (
        sensor is not None and sensor.sensitivity_uncertainty > 0
    )


PeakKey = tuple[tuple[float, ...], int, float]
"""(the model's and the road's values, case index, speed): one simulated peak."""

WorkItem = tuple[tuple[float, ...], np.ndarray, dict[int, set[float]]]
"""(the values' key, a row of input values holding them, case index -> speeds to compute)."""

PARALLEL_ITEMS = 4
"""With ``jobs > 1``, a batch of at least this many value sets goes to the worker processes."""


def _peak_computer(
    manifest: Manifest, cases: Sequence[PeakCase], inputs: Sequence[UncertainInput]
) -> Callable[[Sequence[WorkItem]], dict[PeakKey, float]]:
    """The peaks of work items: for each value set, the cases' peaks at their speeds."""
    proc = manifest.processing
    duration = simulation_duration(proc)
    columns = {p.name: i for i, p in enumerate(inputs)}
    graph = manifest.model.graph
    output = manifest.model.output
    vehicle_keys = [k for k in model_parameters(manifest) if k in columns]
    road_keys = [p.name for p in type(manifest.road_model).parameters() if p.name in columns]
    # the quarter car's unilateral tire (a graph models its own contact, whatever the case)
    unilateral = [case.tire == "unilateral" and graph is None for case in cases]

    name = model_id(manifest.compared_model)

    def peak(acceleration: np.ndarray, case: PeakCase, speed: float) -> float:
        return conditioned_peak(
            acceleration,
            manifest,
            case.fs,
            speed_kmh=speed,
            model=name,
            duration=duration,
            samples=case.samples,
        )

    def models(row: np.ndarray) -> tuple[Any, Any]:
        """The compared model and the road with the row's values."""
        try:
            values = {k: float(row[columns[k]]) for k in vehicle_keys}
            params = with_values(manifest.compared_model, values)
            road: Any = manifest.road_model  # every registered road is a dataclass
            if road_keys:
                road = replace(road, **{k: float(row[columns[k]]) for k in road_keys})
        except ValidateError as exc:
            sample = ", ".join(f"{p.name} = {row[j]:.4g}" for j, p in enumerate(inputs))
            msg = (
                f"{manifest.path}: [uncertainty]: a sample of the inputs ({sample}) leaves "
                f"the model's range ({exc}); give such an input dist = 'lognormal' or a "
                "smaller u"
            )
            raise CampaignError(msg) from None
        return params, road

    def compute(items: Sequence[WorkItem]) -> dict[PeakKey, float]:
        """Each item's peaks with its model and road: one sweep per sampling rate and tire."""
        peaks: dict[PeakKey, float] = {}
        for key, row, todo in items:
            params, road = models(row)
            by_fs: dict[tuple[float, bool], list[tuple[int, float]]] = {}
            for j, speeds in todo.items():
                for speed in sorted(speeds):
                    by_fs.setdefault((cases[j].fs, unilateral[j]), []).append((j, speed))
            for (fs, tire), members in by_fs.items():
                rows = simulate_sweep(
                    params,
                    road,
                    [v for _, v in members],
                    fs=fs,
                    duration=duration,
                    output=output,
                    unilateral_tire=tire,
                )
                for acc, (j, speed) in zip(rows, members, strict=True):
                    peaks[key, j, speed] = peak(acc, cases[j], speed)
        return peaks

    return compute


def _worker_peaks(
    where: Portable,
    cases: Sequence[PeakCase],
    inputs: Sequence[UncertainInput],
    items: Sequence[WorkItem],
) -> dict[PeakKey, float]:
    """:func:`_peak_computer`'s peaks in a worker process, the manifest rebuilt from files."""
    return _peak_computer(rebuilt(*where), cases, inputs)(items)


def _chunks(items: list[WorkItem], count: int) -> list[list[WorkItem]]:
    """``items`` in ``count`` contiguous chunks of nearly equal length."""
    bounds = np.linspace(0, len(items), count + 1).round().astype(int)
    return [items[a:b] for a, b in itertools.pairwise(bounds) if b > a]


def peak_model(
    manifest: Manifest,
    cases: Sequence[PeakCase],
    inputs: Sequence[UncertainInput],
    *,
    jobs: int = 1,
    pool: ProcessPoolExecutor | None = None,
) -> Model:
    """The batched model ``(N, d) -> (N, len(cases))``: each case's simulated peak for each row
    of input values (columns in the order of ``inputs``).

    Parameters
    ----------
    manifest, cases, inputs
        The campaign, its compared runs' cases and the uncertain inputs.
    jobs : int
        With ``jobs > 1`` a batch of :data:`PARALLEL_ITEMS` or more value sets is computed by
        this process and ``jobs - 1`` worker processes (:mod:`validate.workers`,
        :func:`~validate.campaign.executors.shared_results`), each value set whole in one of
        them: the same computations as in this process alone, so the same peaks.
    pool : ProcessPoolExecutor, optional
        Those worker processes, kept for every batch (:func:`~validate.campaign.executors.
        worker_pool`); else each batch starts its own.

    Notes
    -----
    A case's peak depends only on the model's parameters, the road's and the case's own speed
    (the sensor's sensitivity scales it afterwards), so the model keeps each peak it computed
    by those values and computes each once: across the rows of the sensitivities, where a
    run's speed moves only that run's case and the sensitivity none, and across batches. The
    cases still to compute that share the model's and the road's values go through
    :func:`~validate.model.simulate_sweep` together, one sweep per sampling rate.

    Raises
    ------
    CampaignError
        When a sampled row leaves the model's valid range (a negative mass, say): the message
        names the input values and suggests a lognormal or a smaller u.
    """
    columns = {p.name: i for i, p in enumerate(inputs)}
    vehicle_keys = [k for k in model_parameters(manifest) if k in columns]
    road_keys = [p.name for p in type(manifest.road_model).parameters() if p.name in columns]
    speed_columns = [columns.get(f"{SPEED_KEY}:{c.run_id}") for c in cases]
    nominal_gain = manifest.sensor.sensitivity if manifest.sensor is not None else 1.0
    compute = _peak_computer(manifest, cases, inputs)
    peaks: dict[PeakKey, float] = {}

    def model(x: np.ndarray) -> np.ndarray:
        keys = []
        todo: dict[tuple[float, ...], tuple[np.ndarray, dict[int, set[float]]]] = {}
        for row in x:
            key = tuple(float(row[columns[k]]) for k in (*vehicle_keys, *road_keys))
            speeds = [
                c.speed_kmh if col is None else float(row[col])
                for c, col in zip(cases, speed_columns, strict=True)
            ]
            keys.append((key, speeds))
            for j, speed in enumerate(speeds):
                if (key, j, speed) not in peaks:
                    todo.setdefault(key, (row, {}))[1].setdefault(j, set()).add(speed)
        items = [(key, row, needed) for key, (row, needed) in todo.items()]
        if jobs > 1 and len(items) >= PARALLEL_ITEMS:
            where = portable(manifest)
            chunks = _chunks(items, jobs)
            calls = [(where, tuple(cases), tuple(inputs), c) for c in chunks]
            with worker_pool(jobs) if pool is None else contextlib.nullcontext(pool) as workers:
                for _, found in shared_results(
                    lambda k: compute(chunks[k]), _worker_peaks, calls, pool=workers, jobs=jobs
                ):
                    peaks.update(found)
        else:
            peaks.update(compute(items))
        out = np.array([[peaks[key, j, v] for j, v in enumerate(speeds)] for key, speeds in keys])
        out = out.reshape(x.shape[0], len(cases))
        if SENSITIVITY_INPUT in columns:
            out *= x[:, columns[SENSITIVITY_INPUT]][:, None] / nominal_gain
        return out

    return model


def input_uncertainty(
    manifest: Manifest,
    runs: Sequence[RunComparison],
    groups: Mapping[float, Sequence[str]],
    *,
    seed: int = SEED,
    jobs: int = 1,
    pool: ProcessPoolExecutor | None = None,
) -> InputUncertainty | None:
    """Propagate the campaign's input uncertainty to every compared run's simulated peak and
    every speed group's S, by sensitivities and by sampling
    (:func:`validate.propagation.propagate`).

    Parameters
    ----------
    manifest : Manifest
    runs : sequence of RunComparison
        The compared runs (others are left out).
    groups : mapping of float to sequence of str
        Nominal speed → the run ids whose simulated peaks average to the group's S.
    seed : int
        Seed of the Sobol' points.
    jobs : int
        Worker processes for the model's evaluations (one pool for all of them:
        :func:`peak_model`); the same results.
    pool : ProcessPoolExecutor, optional
        The caller's pool of ``jobs`` workers (:func:`~validate.campaign.executors.
        worker_pool`), used instead of a pool of its own.

    Returns
    -------
    InputUncertainty or None
        None when nothing is declared (no ``[uncertainty]``, no sensor sensitivity
        uncertainty) or no run was compared: u_input is then not assessed.
    """
    cases = peak_cases(runs)
    inputs, correlation, missing = uncertain_inputs(manifest, runs)
    if not inputs or not cases:
        return None
    index = {c.run_id: j for j, c in enumerate(cases)}
    weights = np.zeros((len(cases), len(groups)))
    for g, members in enumerate(groups.values()):
        for run_id in members:
            weights[index[run_id], g] = 1.0 / len(members)
    names = [c.run_id for c in cases] + [f"S at {speed:g} km/h" for speed in groups]
    own = pool is None and jobs > 1
    with worker_pool(jobs) if own else contextlib.nullcontext(pool) as workers:
        runs_model = peak_model(manifest, cases, inputs, jobs=jobs, pool=workers)

        def model(x: np.ndarray) -> np.ndarray:
            y = runs_model(x)
            return np.hstack([y, y @ weights])

        results = propagate(model, inputs, names, correlation=correlation, seed=seed)
    correlated = (
        ()
        if correlation is None
        else tuple(
            p.name for i, p in enumerate(inputs) if np.any(np.delete(correlation[i], i) != 0)
        )
    )
    return InputUncertainty(
        inputs=tuple(inputs),
        correlated=correlated,
        runs={c.run_id: results[j] for j, c in enumerate(cases)},
        groups={speed: results[len(cases) + g] for g, speed in enumerate(groups)},
        not_assessed=tuple(missing),
        seed=seed,
    )
