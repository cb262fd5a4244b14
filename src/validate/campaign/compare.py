"""``validate.campaign.compare``: every run of a campaign against the model, at its speed.

Runs at one nominal speed form a group: the spread of their measured peaks, a corridor of
their aligned histories, and the comparison error with its validation uncertainty in the
spirit of ASME V&V 20. The results table has one row per run with the columns of
:data:`~validate.campaign.results.RESULT_COLUMNS`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import math
import os
import tomllib
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from validate._version import __version__
from validate.campaign.calibrate_result import CALIBRATED_NAME
from validate.campaign.compare_run import compare_run, compared_quantity
from validate.campaign.compared_model import model_name
from validate.campaign.executors import dask_results, shared_results, worker_pool
from validate.campaign.input_uncertainty import (
    InputUncertainty,
    input_uncertainty,
    uncertain_inputs,
)
from validate.campaign.manifest import Manifest, load_manifest
from validate.campaign.results import (
    RESULT_COLUMNS,
    CalibratedComparison,
    CampaignComparison,
    RawFileInfo,
    Reference,
    RunComparison,
    SpeedGroup,
)
from validate.campaign.sections import COMPARED_QUANTITY, DEFAULT_OUTPUT
from validate.campaign.simulated import conditioned_peak, model_id
from validate.campaign.store import SignalRecord, Store, load_signal
from validate.campaign.worker_manifest import portable, rebuilt, with_vehicle
from validate.errors import CampaignError, ValidateError
from validate.metrics import PeakError, corridor, validation_uncertainty
from validate.model import QuarterCarParams
from validate.model.simulation import Track, simulate, simulate_sweep
from validate.signal import Signal
from validate.units import quantity_of, si_unit
from validate.workers import check_interrupt, workers_draw

__all__ = [
    "TREND_POINTS",
    "AfterRun",
    "Batch",
    "CampaignWork",
    "compare",
    "compare_batches",
    "compare_runs",
    "ingested_runs",
    "iter_compare",
    "prepare",
]

RunTask = tuple[str, SignalRecord, RawFileInfo]
"""(run id, stored signal with its catalog digest, raw-file provenance): what a comparison of
one run needs; loading the signal checks the file against the catalog."""

TREND_POINTS = 41
"""Speeds on the simulated trend curve (evenly spaced over the campaign's range ±10 %)."""


def compare(
    campaign_dir: str | os.PathLike[str],
    *,
    progress: Callable[[str], None] | None = None,
    command: str = "",
    jobs: int = 1,
    client: Any = None,
) -> CampaignComparison:
    """Compare every ingested run of a campaign with the model at the same speed.

    Parameters
    ----------
    campaign_dir : path-like
        The campaign folder; every run must be ingested (``validate ingest``).
    progress : callable, optional
        Called with the run id after each comparison of a run (twice per run when the
        campaign's ``calibrated.toml`` is compared as well: :attr:`CampaignWork.comparisons`).
    command : str
        The command line, kept for the report.
    jobs : int
        Compare this many runs at once: in this process and ``jobs - 1`` worker processes;
        the results are the same as with ``jobs=1`` (each run's comparison is independent and
        deterministic).
    client : distributed.Client, optional
        Compare the runs on this Dask cluster instead (``jobs`` is then not used): same
        results as with ``jobs=1``. The workers must reach the campaign at the same path.

    Returns
    -------
    CampaignComparison
        Runs, speed groups, the results table (``.table``) and what the report needs.

    Raises
    ------
    CampaignError
        When a run is not ingested or its raw file changed since (ingest again).
    """
    work = prepare(campaign_dir)
    local = client is None and jobs > 1
    with worker_pool(jobs) if local else contextlib.nullcontext() as pool:
        results = compare_batches(
            work.batches(), jobs=jobs, client=client, progress=progress, pool=pool
        )
        return work.assemble(results, command=command, jobs=jobs if local else 1, pool=pool)


Batch = tuple[Manifest, Sequence[RunTask]]
"""A manifest, with the quarter car and bond-graph parameters to compare, and its runs."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class CampaignWork:
    """A campaign checked and ready to compare (:func:`prepare`): what its runs need, and how
    their comparisons become a :class:`CampaignComparison` (:meth:`assemble`)."""

    manifest: Manifest
    tasks: tuple[RunTask, ...]
    """Every run of the manifest, ingested (newest version each)."""
    calibrated: tuple[Path, dict[str, float]] | None
    """``calibrated.toml`` and its quarter car, compared as well (None: none, or a bond graph)."""

    def batches(self) -> list[Batch]:
        """The nominal comparison, then the calibrated one when there is a calibrated.toml."""
        batches: list[Batch] = [(self.manifest, self.tasks)]
        if self.calibrated is not None:
            batches.append((with_vehicle(self.manifest, self.calibrated[1]), self.tasks))
        return batches

    @property
    def comparisons(self) -> int:
        """How many run comparisons :meth:`batches` holds (what a progress bar counts)."""
        return len(self.tasks) * (1 if self.calibrated is None else 2)

    def assemble(
        self,
        results: Sequence[Sequence[RunComparison]],
        *,
        command: str = "",
        jobs: int = 1,
        pool: ProcessPoolExecutor | None = None,
    ) -> CampaignComparison:
        """The campaign comparison from ``results``, the runs of each of :meth:`batches` in
        task order (:func:`compare_batches`); the campaign-level work (speed groups, V&V 20,
        references, the trend, the input uncertainty) is done here, in this process, but for
        the input uncertainty's simulations, which this process shares with ``jobs - 1``
        worker processes (those of ``pool`` when given:
        :func:`~validate.campaign.executors.worker_pool`)."""
        manifest = self.manifest
        runs = list(results[0])
        calibrated = None
        if self.calibrated is not None:
            path, vehicle = self.calibrated
            calibrated = CalibratedComparison(
                source=str(path), vehicle=vehicle, table=_table(list(results[1]))
            )
        by_speed = _speed_groups(runs)
        quantity = _campaign_quantity(manifest, runs)
        inputs = input_uncertainty(manifest, runs, by_speed, jobs=jobs, pool=pool)
        return CampaignComparison(
            name=manifest.name,
            title=manifest.title,
            runs=tuple(runs),
            groups=_groups(manifest, runs, by_speed, inputs),
            table=_table(runs),
            references=_references(manifest, runs),
            vehicle=dict(manifest.vehicle),
            full_car=manifest.full_car.to_dict() if manifest.full_car else None,
            road={"type": manifest.road.type, **manifest.road.params},
            processing=dict(manifest.processing),
            acceptance=dict(manifest.acceptance),
            trend=_trend(manifest, runs),
            software_version=__version__,
            created_at=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            command=command,
            tire=manifest.tire,
            model=model_name(manifest),
            graph=manifest.model.graph,
            model_output=manifest.model.output,
            compared_quantity=quantity,
            compared_unit=si_unit(quantity),
            calibrated=calibrated,
            input_uncertainty=inputs,
            input_uncertainty_note=_not_propagated(manifest, runs) if inputs is None else "",
        )


def _campaign_quantity(manifest: Manifest, runs: list[RunComparison]) -> str:
    """What the campaign compares: its model output's quantity
    (:func:`~validate.campaign.compare_run.compared_quantity`), or, for an output whose
    quantity the graph does not tell (a sum with coefficients), that of the runs' channels
    when they share one (``unknown`` else)."""
    quantity = compared_quantity(manifest)[1]
    if quantity is not None:
        return quantity
    channels = {quantity_of(run.unit) for run in runs}
    return channels.pop() if len(channels) == 1 else "unknown"


def _not_propagated(manifest: Manifest, runs: list[RunComparison]) -> str:
    """Why a declared ``[uncertainty]`` gave nothing to propagate ("" when none is declared)."""
    if manifest.uncertainty is None:
        return ""
    _, _, missing = uncertain_inputs(manifest, runs)
    return "; ".join(missing) or "no run could be compared"


def prepare(campaign_dir: str | os.PathLike[str]) -> CampaignWork:
    """Check a campaign for :func:`compare` without computing anything: its manifest, every run
    ingested, a ``calibrated.toml`` readable.

    Raises
    ------
    ManifestError
        For a bad manifest.
    CampaignError
        When a run is not ingested, or ``calibrated.toml`` is a link or unreadable.
    StoreError
        When the store is unusable.
    """
    manifest = load_manifest(campaign_dir)
    tasks, missing = ingested_runs(manifest)
    if missing:
        msg = f"{manifest.path}: run {missing[0]!r} is not ingested; run `validate ingest`"
        raise CampaignError(msg)
    return CampaignWork(manifest=manifest, tasks=tuple(tasks), calibrated=_calibrated(manifest))


def load_calibrated(manifest: Manifest) -> tuple[Path, dict[str, float]] | None:
    """The ``[vehicle]`` of ``calibrated.toml`` beside the manifest, checked, or None."""
    path = manifest.root / CALIBRATED_NAME
    if path.is_symlink():
        msg = f"{path}: is a symbolic link; calibrated parameters are read only from the campaign"
        raise CampaignError(msg)
    if not path.is_file():
        return None
    try:
        with open(path, "rb") as fh:
            table = tomllib.load(fh).get("vehicle")
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as exc:
        msg = f"{path}: cannot read the calibrated parameters ({exc})"
        raise CampaignError(msg) from None
    if not isinstance(table, dict):
        msg = f"{path}: no [vehicle] table"
        raise CampaignError(msg)
    vehicle: dict[str, Any] = {k: table.get(k) for k in manifest.vehicle}  # checked below
    try:
        QuarterCarParams(**vehicle)
    except (TypeError, ValidateError) as exc:
        msg = f"{path}: [vehicle]: {exc}"
        raise CampaignError(msg) from None
    return path, {k: float(v) for k, v in vehicle.items()}


def _calibrated(manifest: Manifest) -> tuple[Path, dict[str, float]] | None:
    """``calibrated.toml`` and its quarter car, when there is one to compare the runs with
    again (never for a bond-graph model: the file holds a quarter car)."""
    if manifest.model.graph is not None:
        return None
    return load_calibrated(manifest)


def ingested_runs(manifest: Manifest) -> tuple[list[RunTask], list[str]]:
    """The manifest's runs that are in the store (newest version each), and the ids of those
    that are not.

    Raises
    ------
    CampaignError
        When nothing has been ingested at all.
    StoreError
        When the store is unusable (a symbolic link in it, a damaged catalog).
    """
    store = Store(manifest.root)
    if not store.exists:
        msg = f"{manifest.root}: nothing ingested yet; run `validate ingest {manifest.root}`"
        raise CampaignError(msg)
    with store.connect() as con:
        store.check_manifest(con, manifest.path)
        latest = store.latest(con)
    tasks: list[RunTask] = []
    missing: list[str] = []
    for run in manifest.runs:
        record = latest.get(run.id)
        if record is None:
            missing.append(run.id)
            continue
        info = RawFileInfo(
            path=record.raw_path,
            sha256=record.sha256,
            size=record.size,
            format=record.format,
            reader_version=record.reader_version,
            channel=record.channel,
            ingested_at=record.ingested_at,
            version=record.version,
        )
        tasks.append((run.id, record.selected, info))
    return tasks, missing


def _compare_one(
    manifest_path: str,
    vehicle: dict[str, float],
    graph_parameters: dict[str, float] | None,
    run_id: str,
    stored: SignalRecord,
    info: RawFileInfo,
) -> RunComparison:
    """One run, from files only (what a worker process receives), with ``vehicle`` as the
    quarter car and ``graph_parameters`` as the bond graph's (the manifest's own, or fitted
    ones); the stored signal is checked against its catalog digest
    (:class:`~validate.errors.StoreError` when it differs)."""
    manifest = rebuilt(manifest_path, vehicle, graph_parameters)
    return compare_run(manifest, manifest.run(run_id), load_signal(stored), info)


def _worker_call(manifest: Manifest, task: RunTask) -> tuple[Any, ...]:
    """The arguments of :func:`_compare_one` for ``task`` compared with ``manifest``, with the
    files the worker reads (the manifest, the stored signal) as absolute paths: a Dask
    worker runs in a working directory of its own."""
    path, vehicle, graph = portable(manifest)
    run_id, stored, info = task
    stored = dataclasses.replace(
        stored, campaign=stored.campaign.resolve(), file=stored.file.resolve()
    )
    return (str(Path(path).resolve()), vehicle, graph, run_id, stored, info)


AfterRun = Callable[[int, RunComparison], Any]
"""What a worker does with a run of a batch it compared, beside returning it: ``then(task
index, comparison)`` (the report's section of the run, drawn where the run was)."""


def _compare_then(then: AfterRun | None, t: int, *call: Any) -> tuple[RunComparison, Any]:
    """:func:`_compare_one` of ``call`` and ``then(t, comparison)`` (None without ``then``),
    in one worker."""
    result = _compare_one(*call)
    return result, None if then is None else then(t, result)


def iter_compare(
    batches: Sequence[Batch],
    *,
    jobs: int = 1,
    client: Any = None,
    then: Sequence[AfterRun | None] | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> Iterator[tuple[int, int, RunComparison, Any]]:
    """``(batch index, task index, run comparison, extra)`` for every run of every batch, as
    each comparison completes.

    In this process with ``jobs=1`` (in task order); else every run of every batch is
    submitted at once, so the workers stay busy across batches (campaigns): to ``jobs - 1``
    worker processes, which this process joins (it takes the runs from the end that no worker
    has started: :func:`~validate.campaign.executors.shared_results`), or to the Dask cluster
    of ``client`` (``jobs`` not used). A worker
    reloads the manifest from its path and uses the batch manifest's ``vehicle`` as its
    quarter car and the parameters of its ``model.graph`` as its bond graph's, so the results
    equal ``jobs=1``.

    ``then`` holds for each batch a function (importable by name: a worker unpickles it, with
    each of that batch's tasks only) or None; with ``jobs > 1`` or a cluster it is called on
    each comparison of its batch, and its value is ``extra``: in this process as each
    comparison arrives, or, with two local workers or more
    (:func:`~validate.workers.workers_draw`), where the comparison was made (in a worker, or
    in this process beside them). ``extra`` is None for a batch without one, and with
    ``jobs=1`` (the caller does that work itself). ``pool``: the caller's
    ``jobs - 1`` local workers (:func:`~validate.campaign.executors.worker_pool`; else a pool
    for this call).

    Raises
    ------
    CampaignError
        When ``jobs < 1``.
    ClusterError
        When a Dask task lost every worker that ran it, or a worker runs another validate.
    """
    if jobs < 1:
        msg = f"jobs must be >= 1, found {jobs}"
        raise CampaignError(msg)
    where = [(b, t) for b, (_, tasks) in enumerate(batches) for t in range(len(tasks))]

    def compared(i: int) -> RunComparison:
        """Task ``i`` compared in this process."""
        b, t = where[i]
        manifest, tasks = batches[b]
        run_id, stored, info = tasks[t]
        return compare_run(manifest, manifest.run(run_id), load_signal(stored), info)

    if client is None and (jobs == 1 or len(where) == 1):
        for i, (b, t) in enumerate(where):
            check_interrupt()
            yield b, t, compared(i), None
        return
    calls = [_worker_call(batches[b][0], batches[b][1][t]) for b, t in where]
    after = [None if then is None else then[b] for b, _ in where]

    def arrived(i: int, run: RunComparison) -> Any:
        """Task ``i``'s ``then``, in this process (None without one)."""
        f = after[i]
        return None if f is None else f(where[i][1], run)

    if client is not None:
        names = [f"{batches[b][0].path}: run {batches[b][1][t][0]!r}" for b, t in where]
        for i, result in dask_results(client, _compare_one, calls, names=names):
            yield (*where[i], result, arrived(i, result))
        return
    there = workers_draw(jobs)  # else this process does every task's then, as each arrives
    sent = after if there else [None] * len(after)
    calls = [(f, where[i][1], *call) for i, (f, call) in enumerate(zip(sent, calls, strict=True))]

    def here(i: int) -> tuple[RunComparison, Any]:
        """Task ``i`` compared in this process beside the workers, with its ``then`` as a
        worker does it when they do theirs."""
        run = compared(i)
        return run, arrived(i, run) if there else None

    with worker_pool(jobs) if pool is None else contextlib.nullcontext(pool) as workers:
        for i, (result, extra) in shared_results(
            here, _compare_then, calls, pool=workers, jobs=jobs
        ):
            yield (*where[i], result, extra if there else arrived(i, result))


def compare_batches(
    batches: Sequence[Batch],
    *,
    jobs: int = 1,
    client: Any = None,
    progress: Callable[[str], None] | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> list[list[RunComparison]]:
    """:func:`iter_compare` collected: for each batch its runs' comparisons in task order;
    ``progress`` is called with the run id as each comparison completes."""
    done: list[list[RunComparison | None]] = [[None] * len(tasks) for _, tasks in batches]
    for b, t, result, _ in iter_compare(batches, jobs=jobs, client=client, pool=pool):
        done[b][t] = result
        if progress is not None:
            progress(result.run_id)
    return [[r for r in runs if r is not None] for runs in done]


def compare_runs(
    manifest: Manifest,
    tasks: Sequence[RunTask],
    *,
    jobs: int = 1,
    client: Any = None,
    progress: Callable[[str], None] | None = None,
) -> list[RunComparison]:
    """Compare runs with ``manifest``'s model, ``jobs`` at a time (or on the Dask cluster of
    ``client``), in task order: :func:`compare_batches` of one batch.

    With ``jobs > 1`` or a client each run goes to a worker that reloads the manifest and
    uses ``manifest.vehicle`` as its quarter car and the parameters of
    ``manifest.model.graph`` as its bond graph's, so the results equal ``jobs=1``.
    """
    return compare_batches([(manifest, tasks)], jobs=jobs, client=client, progress=progress)[0]


def _table(runs: list[RunComparison]) -> pd.DataFrame:
    return pd.DataFrame([run.row for run in runs], columns=list(RESULT_COLUMNS))


def _windows(run: RunComparison) -> tuple[Signal, Signal, PeakError]:
    """The aligned measured and simulated windows and the peak error of a compared run."""
    if run.compared is None:
        msg = f"run {run.run_id!r}: no aligned measured and simulated windows to group"
        raise CampaignError(msg)
    return run.compared.measured, run.compared.simulated, run.compared.peak


def _speed_groups(runs: list[RunComparison]) -> dict[float, list[str]]:
    """Nominal speed → the ids of its runs that enter the aggregates
    (:attr:`RunComparison.aggregated`), by increasing speed."""
    by_speed: dict[float, list[str]] = {}
    for run in sorted(runs, key=lambda r: r.speed_kmh):
        if run.aggregated:
            by_speed.setdefault(run.speed_kmh, []).append(run.run_id)
    return by_speed


def _groups(
    manifest: Manifest,
    runs: list[RunComparison],
    by_speed: dict[float, list[str]],
    inputs: InputUncertainty | None = None,
) -> tuple[SpeedGroup, ...]:
    """Each speed of ``by_speed`` (:func:`_speed_groups`) with its V&V 20 check."""
    by_id = {r.run_id: r for r in runs}
    groups = []
    for speed, ids in by_speed.items():
        members = [by_id[i] for i in ids]
        propagated = inputs.groups[speed] if inputs is not None else None
        windows = [_windows(r) for r in members]
        peaks = tuple(peak.measured_peak for _, _, peak in windows)
        sim_peaks = [peak.simulated_peak for _, _, peak in windows]
        simulated_peak = float(np.mean(sim_peaks))
        full = [peak for r in members if r.compared and (peak := r.compared.extras.full_car_peak)]
        band = inside = time = None
        same_grid = len({(m.npts, m.fs) for m, _, _ in windows}) == 1
        if len(members) >= 2 and same_grid:
            band = corridor([m.data for m, _, _ in windows])
            inside = band.fraction_inside(windows[0][1].data)
            time = windows[0][0].time
        uncertainty = None
        if len(members) >= 2:
            uncertainty = validation_uncertainty(
                simulated_peak,
                list(peaks),
                u_num=_numerical_uncertainty(manifest, members[0]),
                u_input=0.0 if propagated is None else propagated.u_input,
            )
        groups.append(
            SpeedGroup(
                speed_kmh=speed,
                run_ids=tuple(r.run_id for r in members),
                driven_speed_kmh=float(
                    np.mean([r.speed_measured_kmh or r.speed_kmh for r in members])
                ),
                measured_peaks=peaks,
                measured_peak_mean=float(np.mean(peaks)),
                measured_peak_std=float(np.std(peaks, ddof=1)) if len(peaks) > 1 else None,
                simulated_peak=simulated_peak,
                full_car_peak=float(np.mean(full)) if full else None,
                corridor=band,
                corridor_time=time,
                simulation_inside=inside,
                uncertainty=uncertainty,
                input_uncertainty=propagated,
            )
        )
    return tuple(groups)


def _conditioned_peak(
    manifest: Manifest,
    params: Any,
    speed_kmh: float,
    fs: float,
    *,
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
    output: str = DEFAULT_OUTPUT,
    unilateral_tire: bool,
) -> float:
    """max |a| of a simulation conditioned by the campaign's chain, over the compared window."""
    post = manifest.processing["window_post"]
    frame = simulate(
        params,
        manifest.road_model,
        speed_kmh,
        fs=fs,
        duration=post,
        sensor=sensor,
        track=track,
        unilateral_tire=unilateral_tire,
    )
    acceleration = frame[output].to_numpy()
    return conditioned_peak(
        acceleration, manifest, fs, speed_kmh=speed_kmh, model=model_id(params), duration=post
    )


def _may_leave_road(manifest: Manifest) -> bool:
    """Whether the compared model is simulated with the unilateral tire away from a run: for
    ``[model] tire = "unilateral"``, and for ``"auto"`` too, which simulates the linear tire
    only where it stays on the road over the compared window, and there the two are equal."""
    return manifest.tire != "linear"


def _model_peak(manifest: Manifest, speed_kmh: float, fs: float, *, unilateral_tire: bool) -> float:
    """:func:`_conditioned_peak` of the compared model (the quarter car, or the bond graph's
    ``[model] output``)."""
    return _conditioned_peak(
        manifest,
        manifest.compared_model,
        speed_kmh,
        fs,
        output=manifest.model.output,
        unilateral_tire=unilateral_tire,
    )


def _numerical_uncertainty(manifest: Manifest, run: RunComparison) -> float:
    """|peak at fs - peak at 2 fs| of the conditioned simulation with the run's tire: the
    discretisation's share (the solution is exact for the held input; what remains is the
    output sampling)."""
    unilateral = (  # the quarter car's unilateral tire; a bond graph models its own contact
        manifest.model.graph is None
        and run.compared is not None
        and run.compared.extras.tire == "unilateral"
    )
    coarse, fine = (
        _model_peak(manifest, run.speed_used_kmh, fs, unilateral_tire=unilateral)
        for fs in (run.raw.fs, 2 * run.raw.fs)
    )
    return abs(coarse - fine)


def _references(manifest: Manifest, runs: list[RunComparison]) -> tuple[Reference, ...]:
    """The manifest's references, each with the model's conditioned peak at its speed (the
    quarter car, or the full car for ``model = "full"`` when configured), sampled like the
    fastest compared record, and whether it is defined like the compared quantity."""
    compared = [r for r in runs if r.compared is not None] or runs
    fs = max(r.raw.fs for r in compared)
    out = []
    for r in manifest.references:
        model_value: float | None = None
        try:
            if r.model == "full" and manifest.full_car is not None:
                spec = manifest.full_car
                model_value = _conditioned_peak(
                    manifest,
                    spec.params,
                    r.speed_kmh,
                    fs,
                    sensor=spec.sensor,
                    track=spec.bump_track,
                    unilateral_tire=False,
                )
            elif r.model != "full":
                model_value = _model_peak(
                    manifest, r.speed_kmh, fs, unilateral_tire=_may_leave_road(manifest)
                )
        except ValidateError:
            model_value = None
        written = {k: v for k, v in dataclasses.asdict(r).items() if k != "model"}
        reference = Reference(**written, model_value=model_value)
        like = r.quantity == COMPARED_QUANTITY and reference.value_si is not None
        out.append(dataclasses.replace(reference, like_for_like=like))
    return tuple(out)


def _trend(manifest: Manifest, runs: list[RunComparison]) -> pd.DataFrame:
    """Simulated peaks on a speed grid, sampled like the fastest compared record (NaN where the
    chain cannot be applied at that rate, e.g. no run could be compared)."""
    speeds = [r.speed_kmh for r in runs]
    grid = np.linspace(0.9 * min(speeds), 1.1 * max(speeds), TREND_POINTS)
    compared = [r for r in runs if r.compared is not None] or runs
    fs = max(r.raw.fs for r in compared)
    columns: dict[str, Any] = {"speed_kmh": grid}
    columns["quarter_car"] = _swept_peaks(  # the compared model's (a bond graph's, with [model])
        manifest,
        manifest.compared_model,
        grid,
        fs,
        output=manifest.model.output,
        unilateral_tire=_may_leave_road(manifest),
    )
    if manifest.full_car is not None:
        spec = manifest.full_car
        columns["full_car"] = _swept_peaks(
            manifest,
            spec.params,
            grid,
            fs,
            sensor=spec.sensor,
            track=spec.bump_track,
            unilateral_tire=False,
        )
    return pd.DataFrame(columns)


LIFT_MARGIN = 0.05
"""A linear-tire row whose total tire force comes within this fraction of the static load of
zero is simulated again with the unilateral tire (:func:`_where_it_leaves_the_road`)."""


def _where_it_leaves_the_road(
    rows: np.ndarray,
    params: QuarterCarParams,
    manifest: Manifest,
    grid: np.ndarray,
    fs: float,
    duration: float,
    output: str,
) -> np.ndarray:
    """The unilateral tire's rows of ``output`` from the linear sweep ``rows`` of ``params``:
    the two tires are the same model until the wheel leaves the road, so only the speeds at which
    the linear tire's total force comes near zero (within :data:`LIFT_MARGIN` of the static
    load, which a flight between two samples cannot escape) are simulated with the
    unilateral tire (an event-driven run each, ~10x a linear one)."""
    force = simulate_sweep(
        params,
        manifest.road_model,
        grid,
        fs=fs,
        duration=duration,
        output="tire_force",
        unilateral_tire=False,
    )
    load = params.static_tire_load
    near = np.flatnonzero(np.min(force, axis=1) + load <= LIFT_MARGIN * load)
    if near.size:
        rows = rows.copy()
        rows[near] = simulate_sweep(
            params,
            manifest.road_model,
            grid[near],
            fs=fs,
            duration=duration,
            output=output,
            unilateral_tire=True,
        )
    return rows


def _swept_peaks(
    manifest: Manifest,
    params: Any,
    grid: np.ndarray,
    fs: float,
    *,
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
    output: str = DEFAULT_OUTPUT,
    unilateral_tire: bool,
) -> list[float]:
    """:func:`_conditioned_peak` at every speed of ``grid``: one simulation sweep for all of
    them, each row then through the sensor and the chain as a run's simulation goes (equal to
    one ``simulate`` per speed: ``simulate_sweep``'s rows are ``simulate``'s columns). When the
    sweep is refused (the rate puts too few samples on the bump at some speed), speed by
    speed, NaN where one is refused."""
    post = manifest.processing["window_post"]
    name = model_id(params)
    try:
        rows = simulate_sweep(
            params,
            manifest.road_model,
            grid,
            fs=fs,
            duration=post,
            output=output,
            sensor=sensor,
            track=track,
            unilateral_tire=False,  # the unilateral rows below, where the wheel may leave
        )
        if unilateral_tire and isinstance(params, QuarterCarParams):
            rows = _where_it_leaves_the_road(rows, params, manifest, grid, fs, post, output)
    except ValidateError:
        rows = None
    peaks = []
    for k, speed in enumerate(grid):
        try:
            if rows is None:
                peak = _conditioned_peak(
                    manifest,
                    params,
                    float(speed),
                    fs,
                    sensor=sensor,
                    track=track,
                    output=output,
                    unilateral_tire=unilateral_tire,
                )
            else:
                peak = conditioned_peak(
                    rows[k], manifest, fs, speed_kmh=float(speed), model=name, duration=post
                )
        except ValidateError:
            peak = math.nan
        peaks.append(peak)
    return peaks
