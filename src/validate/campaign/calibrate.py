"""Fit quarter-car parameters to every run of a campaign at once (``validate calibrate``).

The fit minimises the same mismatch that the report shows: each run's measured record is
conditioned by the manifest's chain, its event found and the quarter car (simulated at the
run's speed, through the same chain) aligned to it exactly as in
:func:`~validate.campaign.compare_run.compare_run`; the residual is the difference of the two
aligned windows, stacked over runs.

Notes
-----
**Residual.** For run r with conditioned measured record m_r, detected onset o_r, lag ℓ_r
(samples) and window length L_r, and the conditioned simulation c_r(p) on the window's grid
(sample 0 at ``-window_pre``)::

    e_r,i(θ, ℓ) = m̃_r(o_r + ℓ_r + i) − c_r,i(p(θ)),      i = 0 … L_r − 1,

where m̃_r is the cubic interpolating spline of m_r (as in :func:`validate.metrics.align`),
and ``cost = ½ Σ_r Σ_i e²``. Runs are not weighted: the same sensor's noise is in each.

**Scaling.** Parameter j is searched as θ_j = log(p_j / p_j,start) (θ = 0 at the start),
within log bounds (default p_start/10 … 10·p_start); a stiffness and a damping then take
comparable steps and stay positive.

**Lag.** The lags ℓ_r are fitted together with θ, as nuisance parameters bounded to
±``max_lag_s`` around the onset (the report's search range), starting from the report's
cross-correlation lag with the start parameters. Re-running :func:`~validate.metrics.align` at
every evaluation would make the residual jump whenever the best integer lag changes (its
parabolic refinement is not differentiable there), and a finite-difference Jacobian taken across
such a jump is meaningless. With ℓ_r a parameter the residual is C² in ℓ (a cubic spline) and
smooth in θ (exact discrete-time solution, linear filters), the lag columns of the Jacobian are
exact (``∂e/∂ℓ = m̃′``), and the parameter intervals account for the lag's uncertainty. At the
optimum the lag minimises the residual, which for a good fit is the cross-correlation maximum;
the metrics after the fit are computed by the report's own code with its own alignment.

**Rear axle.** When the manifest gives a wheelbase and the record seems to show the rear-axle
hit (:func:`validate.axle.two_hit_delay` on the start alignment, as the report's alignment
template does), the modelled window is the front-hit response c plus a copy delayed by the
measured axle delay k, ``c_i + g_r c_{i−k}``; the delay is held fixed and the gain g_r is
fitted (a linear nuisance parameter starting from the measured ratio of the two hits), so a
rear hit detected in ringing and noise where there is none fits to g ≈ 0 instead of biasing
the parameters.

**Jacobian.** Parameter columns by forward differences, step h = 1e-6 in θ (one model
evaluation each; the simulation is exact to rounding, so the truncation error O(h) dominates);
lag columns analytic.

**Covariance.** With J the Jacobian (parameters and lags) at the solution, n its columns and m
the residual samples, the textbook estimate is ``s²(JᵀJ)⁻¹`` with ``s² = 2·cost/(m − n)``. It
assumes independent residual samples; after a low-pass chain they are correlated over many
samples (for 20 Hz at 2048 Hz over about 50) and that estimate is too small by that factor.
The covariance used is the sandwich

.. math:: C = (J^T J)^{-1} \\left(\\sum_r J_r^T \\Sigma_r J_r\\right) (J^T J)^{-1},\\qquad
          J_r^T \\Sigma_r J_r \\approx \\frac1N \\sum_k \\hat S_r(f_k)\\,
          \\operatorname{Re}\\big(\\hat J_r(f_k)^H \\hat J_r(f_k)\\big),

with Ĵ_r the FFT (zero-padded to N ≥ 2L_r) of run r's Jacobian rows and Ŝ_r the Welch
estimate of its residual's power spectral density (two-sided, per sample; Hann segments of
about half a second, not detrended, since a segment mean would remove the low frequencies
where the body mode's Jacobian lives): for white residuals it is ``s²JᵀJ`` and C is the
textbook estimate. On synthetic campaigns (white noise through the 20 Hz chain) the
standardised errors (fit − truth)/σ have a spread close to 1 with C, and about 5 with the
textbook estimate. The 95 % interval of parameter j is
``exp(θ_j ± 1.96 σ_j)·p_start`` with σ_j² = C_jj, and the correlation is C_ij/(σ_i σ_j).

**Identifiability.** A parameter is flagged when ``JᵀJ`` (scaled to unit diagonal) is singular
in a direction that involves it (e.g. all five parameters together: scaling every mass,
stiffness and damping by the same factor leaves the acceleration unchanged), when its interval
is wider than its value (hi − lo > value), or when it correlates with another beyond ±0.95.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from validate.campaign.calibrate_problem import (
    Model,
    Problem,
    Progress,
    Run,
    covariance,
    prepare_run,
)
from validate.campaign.calibrate_result import (
    CALIBRATED_NAME,
    CalibrationMetrics,
    CalibrationResult,
    FittedParameter,
    RunFit,
    summary_lines,
    write_calibrated_toml,
)
from validate.campaign.compare import RunTask, compare_runs, ingested_runs
from validate.campaign.compared_model import parameter_value, quarter_car
from validate.campaign.manifest import Manifest, load_manifest
from validate.campaign.results import RunComparison
from validate.errors import CampaignError, ValidateError
from validate.model import VEHICLE_PARAMETERS, QuarterCarParams

__all__ = [
    "BOUND_FACTOR",
    "CALIBRATED_NAME",
    "CORRELATION_LIMIT",
    "DEFAULT_PARAMS",
    "PARAMETERS",
    "CalibrationMetrics",
    "CalibrationResult",
    "FittedParameter",
    "RunFit",
    "calibrate",
    "summary_lines",
    "write_calibrated_toml",
]

PARAMETERS = tuple(p.name for p in QuarterCarParams.parameters())
"""Names of the quarter-car parameters that can be fitted (the ``[vehicle]`` keys)."""

DEFAULT_PARAMS = ("suspension_stiffness", "suspension_damping")
"""Fitted unless told otherwise."""

BOUND_FACTOR = 10.0
"""Default bounds: start / BOUND_FACTOR … start · BOUND_FACTOR."""

CORRELATION_LIMIT = 0.95
"""|correlation| above this between two fitted parameters is a warning."""

Z95 = 1.959963984540054
AT_BOUND = 1e-3
"""A fitted log-parameter closer than this fraction of its log range to a bound is 'at' it."""


def _check_names(params: Sequence[str], allowed: Sequence[str] = PARAMETERS) -> tuple[str, ...]:
    names = (params,) if isinstance(params, str) else tuple(params)
    if not names:
        msg = f"no parameter to fit; choose from {', '.join(allowed)}"
        raise ValidateError(msg)
    for name in names:
        if name not in allowed:
            msg = f"unknown parameter {name!r}; valid parameters: {', '.join(allowed)}"
            raise ValidateError(msg)
    if len(set(names)) != len(names):
        msg = f"parameter listed twice in {', '.join(names)}"
        raise ValidateError(msg)
    return names


def _check_bounds(
    names: tuple[str, ...], start: dict[str, float], bounds: Mapping[str, Any] | None
) -> list[tuple[float, float]]:
    given = dict(bounds or {})
    extra = set(given) - set(names)
    if extra:
        msg = (
            f"bounds given for {', '.join(sorted(extra))}, which is not fitted ({', '.join(names)})"
        )
        raise ValidateError(msg)
    result = []
    for name in names:
        p0 = start[name]
        if not p0 > 0:
            msg = (
                f"{name} starts at {p0:g} in the manifest; the fit works on log({name}) "
                "and needs a positive start value"
            )
            raise ValidateError(msg)
        lo, hi = given.get(name, (p0 / BOUND_FACTOR, p0 * BOUND_FACTOR))
        try:
            lo, hi = float(lo), float(hi)
        except (TypeError, ValueError):
            msg = f"bounds for {name} must be two numbers (lo, hi), got {given[name]!r}"
            raise ValidateError(msg) from None
        if not (0 < lo < hi and math.isfinite(hi)):
            msg = f"bounds for {name} must satisfy 0 < lo < hi < inf, got ({lo:g}, {hi:g})"
            raise ValidateError(msg)
        if not lo < p0 < hi:
            msg = (
                f"bounds ({lo:g}, {hi:g}) for {name} exclude its start value {p0:g} "
                "(the manifest's); widen them so that the start lies strictly inside"
            )
            raise ValidateError(msg)
        result.append((lo, hi))
    return result


def _comparisons(
    manifest: Manifest, warnings: list[str], skipped: list[str], jobs: int
) -> tuple[list[RunTask], list[RunComparison]]:
    """Compare every ingested run with the start parameters (the report's own code)."""
    tasks, missing = ingested_runs(manifest)
    for run_id in missing:
        warnings.append(f"run {run_id!r} is not ingested: left out of the fit")
        skipped.append(run_id)
    if not tasks:
        msg = (
            f"{manifest.path}: none of the {len(manifest.runs)} runs is ingested; "
            f"run `validate ingest {manifest.root}`"
        )
        raise CampaignError(msg)
    return tasks, compare_runs(manifest, tasks, jobs=jobs)


def _vehicle_as_written(manifest: Manifest) -> dict[str, float]:
    """``[vehicle]`` as in the file (the five parameters and the optional wheelbase)."""
    with open(manifest.path, "rb") as fh:
        table = tomllib.load(fh).get("vehicle", {})
    return {**manifest.vehicle, **{k: float(v) for k, v in table.items()}}


def _metrics(comparisons: Sequence[RunComparison]) -> CalibrationMetrics:
    rows = [c.row for c in comparisons if c.aggregated]  # as the fit's runs (prepare_run)
    if not rows:
        return CalibrationMetrics(peak_error_mean_abs=math.nan, iso18571_mean=math.nan, runs=0)
    return CalibrationMetrics(
        peak_error_mean_abs=float(np.mean([abs(r["peak_error_rel"]) for r in rows])),
        iso18571_mean=_mean_of_assessed([r["iso18571"] for r in rows]),
        runs=len(rows),
    )


def _exp(z: float) -> float:
    """e^z, inf past the largest float (a parameter the data hardly inform has a log-sigma in
    the hundreds: was an OverflowError traceback)."""
    return math.inf if z >= 709.0 else math.exp(z)  # NaN (undetermined) stays NaN


def _mean_of_assessed(values: Sequence[float | None]) -> float:
    """The mean of the values that were assessed (NaN: none was; the ISO 18571 rating is not
    assessed without a common time origin)."""
    assessed = [v for v in values if v is not None]
    return float(np.mean(assessed)) if assessed else math.nan


def _fitted(
    names: tuple[str, ...],
    fitted_params: Any,
    x: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    limits: list[tuple[float, float]],
    start: dict[str, float],
    sandwich: np.ndarray,
    white: np.ndarray,
    undetermined: set[str],
    warnings: list[str],
) -> tuple[list[FittedParameter], np.ndarray]:
    """Each fitted parameter with its 95 % interval and whether the runs identify it (not at
    a bound, interval narrower than the value, not strongly correlated with another), and the
    correlation matrix of the log-parameters; what is not identified is said in ``warnings``."""
    n = len(names)
    lower, upper = bounds
    sigma = np.sqrt(np.clip(np.diag(sandwich)[:n], 0, None))
    sigma_white = np.sqrt(np.clip(np.diag(white)[:n], 0, None))
    for i, name in enumerate(names):
        if name in undetermined:
            sigma[i] = sigma_white[i] = math.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = sandwich[:n, :n] / np.outer(sigma, sigma)
    np.fill_diagonal(corr, 1.0)
    for i, name in enumerate(names):
        if name in undetermined:
            corr[i, :] = corr[:, i] = math.nan

    fitted: list[FittedParameter] = []
    for i, name in enumerate(names):
        value = parameter_value(fitted_params, name)
        unit = VEHICLE_PARAMETERS[name].unit if name in VEHICLE_PARAMETERS else ""
        ci = (value * _exp(-Z95 * sigma[i]), value * _exp(Z95 * sigma[i]))
        at_bound = bool(min(x[i] - lower[i], upper[i] - x[i]) < AT_BOUND * (upper[i] - lower[i]))
        ok = name not in undetermined
        if at_bound:
            ok = False
            warnings.append(
                f"{name} ended at its bound {value:.5g} {unit} of "
                f"[{limits[i][0]:.5g}, {limits[i][1]:.5g}]: the data want a value outside; "
                "its interval is not reliable"
            )
        if ok and ci[1] - ci[0] > value:
            ok = False
            warnings.append(
                f"{name} is not identified by these runs: its 95 % interval "
                f"[{ci[0]:.4g}, {ci[1]:.4g}] is wider than the value {value:.4g}"
            )
        fitted.append(
            FittedParameter(
                name=name,
                unit=unit,
                start=start[name],
                value=value,
                bounds=limits[i],
                std_log=float(sigma[i]),
                ci95=ci,
                std_log_white=float(sigma_white[i]),
                at_bound=at_bound,
                identified=ok,
                determined=ok,  # the correlations below leave it determined with its partner
            )
        )
    for i in range(n):
        for j in range(i + 1, n):
            if abs(corr[i, j]) > CORRELATION_LIMIT:
                warnings.append(
                    f"{names[i]} and {names[j]} are strongly correlated (r = {corr[i, j]:+.3f}):"
                    " the data determine mainly a combination of the two"
                )
                fitted[i] = replace(fitted[i], identified=False)
                fitted[j] = replace(fitted[j], identified=False)
    return fitted, corr


def _run_fits(
    runs: list[Run], problem: Problem, x: np.ndarray, residual0: np.ndarray, residual: np.ndarray
) -> list[RunFit]:
    """Per run: its fitted lag, the residual r.m.s. before and after, the rear-hit gain."""
    n = problem.n
    run_fits = []
    for r, run in enumerate(runs):
        rows = slice(problem.offsets[r], problem.offsets[r + 1])
        run_fits.append(
            RunFit(
                run_id=run.id,
                speed_kmh=run.speed_kmh,
                samples=run.length,
                lag_start_s=run.lag_start_s,
                lag_s=float(x[n + r]) / run.fs,
                rms_before=float(np.sqrt(np.mean(residual0[rows] ** 2))),
                rms_after=float(np.sqrt(np.mean(residual[rows] ** 2))),
                rear_gain=(float(x[problem.gain_index[r]]) if r in problem.gain_index else None),
            )
        )
    return run_fits


def calibrate(
    campaign_dir: str | os.PathLike[str],
    *,
    params: Sequence[str] = DEFAULT_PARAMS,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    progress: Progress | None = None,
    max_nfev: int = 100,
    jobs: int = 1,
) -> CalibrationResult:
    """Fit quarter-car parameters to all runs of a campaign by least squares.

    Parameters
    ----------
    campaign_dir : path-like
        The campaign folder (or its ``campaign.toml``); its runs must be ingested.
    params : sequence of str
        ``[vehicle]`` keys to fit, any of :data:`PARAMETERS`; the others keep the manifest's
        values. Default suspension stiffness and damping.
    bounds : mapping, optional
        ``{name: (lo, hi)}`` in SI units for some fitted parameters; default for each
        ``start/10 … 10·start``. The start value must lie strictly inside.
    progress : callable, optional
        ``progress(iteration, cost)`` at every Jacobian evaluation (once per solver
        iteration, and at the start).
    max_nfev : int
        Most residual evaluations the solver may take (``least_squares``' ``max_nfev``; the
        Jacobians cost ``len(params)`` more model evaluations each, reported in
        ``evaluations``). When it runs out the result says ``converged=False``.
    jobs : int
        Compare the runs before and after the fit this many at a time in worker processes
        (the fit itself is one vectorised evaluation over all runs); same results.

    Returns
    -------
    CalibrationResult
        Fitted values with 95 % intervals, correlations, cost and the report's metrics
        before and after, evaluations, convergence and warnings.

    Raises
    ------
    ValidateError
        An unknown or repeated parameter name (the message lists the valid ones), bounds
        that exclude the start value or are not 0 < lo < hi, a start value of zero.
    CampaignError
        Nothing ingested, no run that can be compared (no event in any record), or a
        ``[model] tire`` other than ``linear`` (the fit simulates the linear quarter car).
    ManifestError
        A missing or bad ``campaign.toml``.

    Notes
    -----
    The residual, the log scaling, the lag handling and the covariance are described in the
    module docstring (:mod:`validate.campaign.calibrate`). The metrics before and after come
    from :func:`~validate.campaign.compare_run.compare_run` itself, so they are the report's;
    its ISO 18571 rating (at 10 kHz, with dynamic time warping) costs about a second per run
    each time, usually more than the fit. Runs that cannot be compared are
    left out with a warning. The speed of each run is the report's ``speed_used_kmh`` with
    the start parameters (nominal, or from the axle hits with ``speed_source =
    "measured"``), held fixed during the fit.
    """
    if isinstance(max_nfev, bool) or not isinstance(max_nfev, int) or max_nfev < 1:
        msg = f"max_nfev must be a positive integer, got {max_nfev!r}"
        raise ValidateError(msg)
    manifest = load_manifest(campaign_dir)
    graph = manifest.model.graph
    if graph is not None and tuple(params) == DEFAULT_PARAMS:
        msg = (
            f"{manifest.path}: [model] bond_graph {graph.name!r}: name the graph's parameters "
            f"to fit (--params NAME,...), any of {', '.join(graph.parameters)}"
        )
        raise ValidateError(msg)
    names = _check_names(params, PARAMETERS if graph is None else tuple(graph.parameters))
    if manifest.tire != "linear":
        msg = (
            f"{manifest.path}: calibration fits the linear quarter car, but [model] tire = "
            f"{manifest.tire!r}; calibrate with tire = 'linear' on runs where the tire stays "
            "on the road"
        )
        raise CampaignError(msg)
    start = quarter_car(manifest).to_dict() if graph is None else dict(graph.parameters)
    limits = _check_bounds(names, start, bounds)
    warnings: list[str] = []
    skipped: list[str] = []
    tasks, comparisons = _comparisons(manifest, warnings, skipped, jobs)
    runs = []
    for comparison in comparisons:
        run = prepare_run(manifest, comparison, warnings)
        if run is None:
            skipped.append(comparison.run_id)
        else:
            runs.append(run)
    if not runs:
        msg = f"{manifest.path}: no run can be compared (no event found in any record)"
        raise CampaignError(msg)

    model = Model(manifest, runs, names)
    problem = Problem(model, progress)
    n = len(names)
    log0 = model.log_start
    rear = [r.rear[1] for r in runs if r.rear is not None]
    x0 = np.concatenate([np.zeros(n), [r.lag0 for r in runs], rear])
    lower = np.concatenate(
        [
            np.log([lo for lo, _ in limits]) - log0,
            [r.lag_bounds[0] for r in runs],
            [-np.inf] * len(rear),
        ]
    )
    upper = np.concatenate(
        [
            np.log([hi for _, hi in limits]) - log0,
            [r.lag_bounds[1] for r in runs],
            [np.inf] * len(rear),
        ]
    )
    residual0 = problem.residual(x0)
    fit = least_squares(
        problem.residual,
        x0,
        jac=problem.jacobian,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        max_nfev=max_nfev,
    )
    residual = problem.residual(fit.x)
    if not isinstance(fit.jac, np.ndarray):  # problem.jacobian is dense, so is fit.jac
        msg = f"least_squares returned a {type(fit.jac).__name__} Jacobian, not an array"
        raise CampaignError(msg)
    sandwich, white, cov_warnings, undetermined = covariance(problem, fit.jac, residual, names)
    warnings += cov_warnings
    converged = fit.status > 0
    if not converged:
        warnings.append(
            f"the fit did not converge ({fit.message.rstrip('.')}; max_nfev={max_nfev}): "
            "the values are the last iterate, not a minimum"
        )

    fitted_params = model.params(fit.x[:n])
    fitted, corr = _fitted(
        names,
        fitted_params,
        fit.x,
        (lower, upper),
        limits,
        start,
        sandwich,
        white,
        undetermined,
        warnings,
    )

    fitted_values = {p.name: p.value for p in fitted}
    model_parameters = None
    if graph is None:
        vehicle = {**_vehicle_as_written(manifest), **fitted_values}
        after = replace(manifest, quarter_car=fitted_params, vehicle=vehicle)
    else:
        vehicle = _vehicle_as_written(manifest)
        model_parameters = {**graph.set_parameters, **fitted_values}
        after = replace(manifest, model=replace(manifest.model, graph=fitted_params))
    fitted_ids = {r.id for r in runs}
    by_id = {
        c.run_id: c
        for c in compare_runs(after, [t for t in tasks if t[0] in fitted_ids], jobs=jobs)
    }
    comparisons_after = [by_id[r.id] for r in runs]
    run_fits = _run_fits(runs, problem, fit.x, residual0, residual)
    return CalibrationResult(
        campaign=manifest.name,
        manifest_path=manifest.path,
        parameters=tuple(fitted),
        correlation=corr,
        vehicle=vehicle,
        model_parameters=model_parameters,
        cost_before=0.5 * float(residual0 @ residual0),
        cost_after=0.5 * float(residual @ residual),
        metrics_before=_metrics([r.comparison for r in runs]),
        metrics_after=_metrics(comparisons_after),
        evaluations=model.evaluations,
        iterations=problem.iterations,
        converged=converged,
        status=int(fit.status),
        message=str(fit.message),
        residuals=int(residual.size),
        runs=tuple(run_fits),
        skipped=tuple(skipped),
        warnings=tuple(warnings),
    )
