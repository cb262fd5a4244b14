"""What :func:`validate.campaign.calibrate.calibrate` returns, and how it is written out.

The result dataclasses, their JSON form (:meth:`CalibrationResult.to_json_dict`), a plain-text
summary for the command line (:func:`summary_lines`, which returns lines and never prints)
and ``calibrated.toml`` (:func:`write_calibrated_toml`).
"""

from __future__ import annotations

import datetime as dt
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from validate.campaign.manifest import MANIFEST_NAME
from validate.campaign.outputs import calibration_file, check_output_file, write_files
from validate.errors import CampaignError, OutputError
from validate.model import QuarterCarParams

__all__ = [
    "CALIBRATED_NAME",
    "CALIBRATION_TABLE",
    "MODEL_PARAMETERS_TABLE",
    "CalibrationMetrics",
    "CalibrationResult",
    "FittedParameter",
    "RunFit",
    "summary_lines",
    "write_calibrated_toml",
]

CALIBRATED_NAME = "calibrated.toml"
PREVIOUS_NAME = "calibrated.previous.toml"
"""The ``calibrated.toml`` that a new ``validate calibrate --write`` replaced."""
MODEL_PARAMETERS_TABLE = "model.parameters"
"""The table of ``calibrated.toml`` holding a bond graph's fitted parameters (as in
``campaign.toml``: paste it over ``[model.parameters]``)."""
CALIBRATION_TABLE = "calibration"
"""The table of ``calibrated.toml`` with the fit's log-parameter uncertainty (``parameters``,
``std_log``, ``correlation``), for ``[uncertainty] from = "calibrated"``."""
"""File written beside the manifest by :func:`write_calibrated_toml`."""


def _rating(value: float) -> str:
    """A mean rating to 3 decimals, or why there is none."""
    return f"{value:.3f}" if math.isfinite(value) else "not assessed"


def _num(value: float | None) -> float | None:
    """A JSON-safe float: None for NaN, inf or None."""
    if value is None or not math.isfinite(value):
        return None
    return float(value)


@dataclass(frozen=True, kw_only=True)
class FittedParameter:
    """One fitted parameter.

    Attributes
    ----------
    name, unit : str
        ``[vehicle]`` key and its SI unit.
    start : float
        The manifest's value, where the fit started.
    value : float
        The fitted value.
    bounds : (float, float)
        The search interval, linear units.
    std_log : float
        Standard error of ``log(value)`` (a relative standard error); NaN when the data do
        not determine the parameter (singular ``JᵀJ``).
    ci95 : (float, float)
        95 % interval ``value·exp(∓1.96·std_log)``; NaN when ``std_log`` is.
    std_log_white : float
        ``std_log`` as if the residual samples were independent, ``s²(JᵀJ)⁻¹``: smaller than
        ``std_log`` by about the square root of the residual's correlation length (kept to
        show what the correction does).
    at_bound : bool
        The fitted value lies on a bound: the data want a value outside it.
    identified : bool
        False when a warning says the data cannot determine this parameter.
    determined : bool
        Its σ and correlations describe it, alone or with the parameters it is strongly
        correlated with (identified but for such a correlation): what ``[calibration]``
        keeps for ``[uncertainty] from = "calibrated"``, whose correlation matrix carries
        the pair. Was: only the identified ones, so a pair at r = 0.97 was dropped and
        u_input read 29 % low (tester).
    """

    name: str
    unit: str
    start: float
    value: float
    bounds: tuple[float, float]
    std_log: float
    ci95: tuple[float, float]
    std_log_white: float
    at_bound: bool
    identified: bool
    determined: bool = False


@dataclass(frozen=True, kw_only=True)
class RunFit:
    """One run in the fit.

    Attributes
    ----------
    run_id : str
    speed_kmh : float
        Speed the model is simulated at (the report's ``speed_used_kmh`` with the start
        parameters).
    samples : int
        Residual samples contributed (the aligned window).
    lag_start_s, lag_s : float
        Alignment lag (relative to the detected onset) from the report's cross-correlation
        with the start parameters, and after the fit.
    rms_before, rms_after : float
        r.m.s. of the residual before and after, m/s².
    rear_gain : float or None
        Fitted gain of the rear-axle hit relative to the front one, when the record seemed to
        show it (None otherwise; see the module notes of :mod:`validate.campaign.calibrate`).
    """

    run_id: str
    speed_kmh: float
    samples: int
    lag_start_s: float
    lag_s: float
    rms_before: float
    rms_after: float
    rear_gain: float | None


@dataclass(frozen=True, kw_only=True)
class CalibrationMetrics:
    """Campaign metrics of the report (same runs, same alignment) for one parameter set.

    Attributes
    ----------
    peak_error_mean_abs : float
        Mean over runs of ``|peak_error_rel|``.
    iso18571_mean : float
        Mean over the runs where it was assessed of the ISO/TS 18571 rating (NaN: none, no
        run with a ``bump_time``).
    runs : int
        Runs compared.
    """

    peak_error_mean_abs: float
    iso18571_mean: float
    runs: int

    def to_json_dict(self) -> dict[str, Any]:
        """``{"peak_error_mean_abs", "iso18571_mean", "runs"}``."""
        return {
            "peak_error_mean_abs": _num(self.peak_error_mean_abs),
            "iso18571_mean": _num(self.iso18571_mean),
            "runs": self.runs,
        }


@dataclass(frozen=True, kw_only=True, eq=False)
class CalibrationResult:
    """Result of a campaign calibration.

    Attributes
    ----------
    campaign : str
        Campaign name.
    manifest_path : pathlib.Path
        The ``campaign.toml`` the start values came from.
    parameters : tuple of FittedParameter
        The fitted parameters, in the order asked.
    correlation : numpy.ndarray
        Correlation matrix of the fitted (log) parameters, ``(n, n)``; NaN rows for
        parameters the data cannot determine.
    vehicle : dict
        The whole ``[vehicle]`` table with the fitted values in place.
    cost_before, cost_after : float
        ``½ Σ r²`` (m²/s⁴) at the start (lags from the report's alignment) and at the end.
    metrics_before, metrics_after : CalibrationMetrics
        The report's campaign metrics with the start and the fitted parameters.
    evaluations : int
        Model evaluations (one evaluation simulates every run), including the Jacobians.
    iterations : int
        Jacobian evaluations (one per accepted step of the solver, plus the first).
    converged : bool
        ``least_squares`` status > 0 (a tolerance was met); False when ``max_nfev`` ran out.
    status : int
        ``least_squares`` status.
    message : str
        ``least_squares`` message.
    residuals : int
        Number of residual samples m.
    runs : tuple of RunFit
        Runs used.
    skipped : tuple of str
        Ids of runs left out (not ingested, no event).
    warnings : tuple of str
        Runs left out, parameters the data cannot identify, bounds reached, no convergence.
    """

    campaign: str
    manifest_path: Path
    parameters: tuple[FittedParameter, ...]
    correlation: np.ndarray
    vehicle: dict[str, float]
    cost_before: float
    cost_after: float
    metrics_before: CalibrationMetrics
    metrics_after: CalibrationMetrics
    evaluations: int
    iterations: int
    converged: bool
    status: int
    message: str
    residuals: int
    runs: tuple[RunFit, ...]
    skipped: tuple[str, ...]
    warnings: tuple[str, ...]
    model_parameters: dict[str, float] | None = None
    """With ``[model] bond_graph``: all the graph's parameters, the fitted ones replaced (then
    ``vehicle`` is ``[vehicle]`` as written, not fitted)."""

    def parameter(self, name: str) -> FittedParameter:
        """The fitted parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        msg = f"{name!r} was not fitted; fitted: {', '.join(p.name for p in self.parameters)}"
        raise KeyError(msg)

    def to_json_dict(self) -> dict[str, Any]:
        """The result as plain JSON types (NaN and inf become None).

        Returns
        -------
        dict
            ``{"campaign", "parameters": {NAME: {"start", "value", "ci95": [lo, hi], "unit",
            "bounds", "identified"}}, "correlation": {NAME: {NAME: r}}, "cost_before",
            "cost_after", "warnings", "converged", "status", "message", "nfev" (model
            evaluations), "iterations", "residuals", "metrics_before", "metrics_after",
            "runs": [...], "skipped", "vehicle"}``.
        """
        names = [p.name for p in self.parameters]
        return {
            "campaign": self.campaign,
            "parameters": {
                p.name: {
                    "start": p.start,
                    "value": p.value,
                    "ci95": [_num(p.ci95[0]), _num(p.ci95[1])],
                    "unit": p.unit,
                    "bounds": list(p.bounds),
                    "identified": p.identified,
                }
                for p in self.parameters
            },
            "correlation": {
                a: {b: _num(float(self.correlation[i, j])) for j, b in enumerate(names)}
                for i, a in enumerate(names)
            },
            "cost_before": _num(self.cost_before),
            "cost_after": _num(self.cost_after),
            "warnings": list(self.warnings),
            "converged": self.converged,
            "status": self.status,
            "message": self.message,
            "nfev": self.evaluations,
            "iterations": self.iterations,
            "residuals": self.residuals,
            "metrics_before": self.metrics_before.to_json_dict(),
            "metrics_after": self.metrics_after.to_json_dict(),
            "runs": [
                {
                    "run_id": r.run_id,
                    "speed_kmh": r.speed_kmh,
                    "samples": r.samples,
                    "lag_start_s": r.lag_start_s,
                    "lag_s": r.lag_s,
                    "rms_before": _num(r.rms_before),
                    "rms_after": _num(r.rms_after),
                    "rear_gain": r.rear_gain,
                }
                for r in self.runs
            ],
            "skipped": list(self.skipped),
            "vehicle": dict(self.vehicle),
            "model_parameters": None
            if self.model_parameters is None
            else dict(self.model_parameters),
        }


def _interval(p: FittedParameter) -> str:
    if not math.isfinite(p.ci95[0]):
        return "95 % interval: not determined"
    return f"95 % interval [{p.ci95[0]:.5g}, {p.ci95[1]:.5g}]"


def summary_lines(result: CalibrationResult) -> list[str]:
    """The result as lines of text for a terminal (the caller prints them).

    One line per parameter (start → value, interval, unit), the cost and the campaign
    metrics before and after, the evaluations, the convergence verdict and every warning
    (prefixed ``warning:``).
    """
    width = max(len(p.name) for p in result.parameters)
    lines = [
        f"calibration of {result.campaign}: {len(result.runs)} runs, {result.residuals} samples"
    ]
    for p in result.parameters:
        lines.append(
            f"  {p.name:<{width}}  {p.start:12.6g} -> {p.value:12.6g} {p.unit:<6}  {_interval(p)}"
        )
    b, a = result.metrics_before, result.metrics_after
    lines += [
        f"  cost {result.cost_before:.6g} -> {result.cost_after:.6g} (1/2 sum r^2, m^2/s^4)",
        f"  mean |peak error| {b.peak_error_mean_abs:.4f} -> {a.peak_error_mean_abs:.4f}; "
        f"mean ISO 18571 {_rating(b.iso18571_mean)} -> {_rating(a.iso18571_mean)}",
        f"  {result.evaluations} model evaluations, {result.iterations} iterations",
        "  converged" if result.converged else f"  did not converge: {result.message}",
    ]
    lines += [f"warning: {w}" for w in result.warnings]
    return lines


def _toml_float(value: float) -> str:
    text = repr(float(f"{value:.7g}"))
    return text if any(c in text for c in ".en") else text + ".0"


def _calibration_table(result: CalibrationResult) -> list[str]:
    """``[calibration]``: the determined parameters' σ of ln(value) and their correlation
    (:attr:`FittedParameter.determined`), what ``[uncertainty] from = "calibrated"``
    propagates (empty when none is)."""
    index = [
        i for i, p in enumerate(result.parameters) if p.determined and math.isfinite(p.std_log)
    ]
    if not index:
        return []
    names = ", ".join(f'"{result.parameters[i].name}"' for i in index)
    sigmas = ", ".join(_toml_float(result.parameters[i].std_log) for i in index)
    rows = ", ".join(
        "[" + ", ".join(_toml_float(float(result.correlation[i, j])) for j in index) + "]"
        for i in index
    )
    return [
        "",
        f'[{CALIBRATION_TABLE}]  # for [uncertainty] from = "calibrated": ln(value) ~ normal',
        f"parameters = [{names}]",
        f"std_log = [{sigmas}]",
        f"correlation = [{rows}]",
    ]


def write_calibrated_toml(
    result: CalibrationResult, manifest_path: str | os.PathLike[str] | None = None
) -> Path:
    """Write ``calibrated.toml`` beside the manifest; ``campaign.toml`` is never edited.

    Parameters
    ----------
    result : CalibrationResult
        The fit.
    manifest_path : path-like, optional
        The manifest or its campaign folder; default ``result.manifest_path``.

    Returns
    -------
    pathlib.Path
        The file written (one it replaces is kept as :data:`PREVIOUS_NAME`): a comment
        header (date, fitted parameters with start, value and 95 % interval, cost,
        convergence, warnings) and a ``[vehicle]`` table with all five
        quarter-car parameters (the fitted ones replaced) and the wheelbase when the manifest
        gives one, ready to paste over ``[vehicle]`` in ``campaign.toml`` (it comes last);
        before it a ``[calibration]`` table (``parameters``, ``std_log``, ``correlation`` of
        the identified ones) for ``[uncertainty] from = "calibrated"``.

    Raises
    ------
    CampaignError
        When the folder does not exist.
    OutputError
        When ``calibrated.toml`` is a symbolic link or a folder, or cannot be written (it is
        written atomically: the old file stays whole until the new one replaces it).
    """
    folder = _calibrated_folder(
        Path(manifest_path) if manifest_path is not None else result.manifest_path
    )
    now = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    lines = [
        f"# {CALIBRATED_NAME}: model parameters fitted by `validate calibrate` on {now}",
        f"# campaign {result.campaign!r}, {len(result.runs)} runs "
        f"({', '.join(r.run_id for r in result.runs)}), {result.residuals} samples",
        "# least squares on the aligned, conditioned time histories; 95 % intervals from the",
        "# Jacobian with the residual's correlation accounted for",
    ]
    for p in result.parameters:
        lines.append(f"#   {p.name}: {p.start:.6g} -> {p.value:.6g} {p.unit}, {_interval(p)}")
    lines.append(f"# cost (1/2 sum r^2) {result.cost_before:.6g} -> {result.cost_after:.6g}")
    lines.append("# converged" if result.converged else f"# DID NOT CONVERGE: {result.message}")
    lines += [f"# warning: {w}" for w in result.warnings]
    lines += _calibration_table(result)  # before the fitted table, which is pasted to the end
    fitted = {p.name for p in result.parameters}
    if result.model_parameters is not None:  # a bond graph's: paste over [model.parameters]
        lines += ["", f"[{MODEL_PARAMETERS_TABLE}]"]
        for key, value in result.model_parameters.items():
            note = "fitted" if key in fitted else "as before"
            lines.append(f"{key} = {_toml_float(value)}  # {note}")
        return _replace_calibrated(folder, "\n".join(lines) + "\n")
    lines += ["", "[vehicle]"]
    declared = {p.name: p for p in QuarterCarParams.parameters()}
    for key, parameter in declared.items():
        note = "fitted" if key in fitted else "as in campaign.toml"
        lines.append(f"{key} = {_toml_float(result.vehicle[key])}  # {parameter.unit}, {note}")
    for key, value in result.vehicle.items():
        if key not in declared:
            lines.append(f"{key} = {_toml_float(value)}")
    return _replace_calibrated(folder, "\n".join(lines) + "\n")


def _calibrated_folder(given: Path) -> Path:
    """The campaign folder of a manifest or folder path, where calibrated.toml goes."""
    folder = given.parent if given.name == MANIFEST_NAME or given.is_file() else given
    if not folder.is_dir():
        msg = f"{folder}: no such campaign folder to write {CALIBRATED_NAME} into"
        raise CampaignError(msg)
    return folder


def check_calibrated_writable(manifest_path: str | os.PathLike[str]) -> None:
    """Refuse, before a fit, a ``calibrated.toml`` that :func:`write_calibrated_toml` could not
    write: a user's file under its name or :data:`PREVIOUS_NAME`, a symbolic link, a folder
    this process cannot write (was: refused after the whole fit).

    Raises
    ------
    CampaignError, OutputError
        As :func:`write_calibrated_toml` would.
    """
    folder = _calibrated_folder(Path(manifest_path))
    _targets(folder)
    if not os.access(folder, os.W_OK | os.X_OK):
        msg = f"{folder}: cannot be written ({CALIBRATED_NAME} goes there)"
        raise OutputError(msg)


def _targets(folder: Path) -> tuple[Path, Path]:
    """``calibrated.toml`` and :data:`PREVIOUS_NAME` in ``folder``, checked as outputs."""
    path = check_output_file(folder / CALIBRATED_NAME, campaigns=[folder], own=calibration_file)
    previous = check_output_file(folder / PREVIOUS_NAME, campaigns=[folder], own=calibration_file)
    return path, previous


def _replace_calibrated(folder: Path, text: str) -> Path:
    """Write ``text`` to ``folder/calibrated.toml``; the file it replaces is kept as
    :data:`PREVIOUS_NAME` (a manifest may depend on it: ``[uncertainty] from =
    "calibrated"`` with its ``[vehicle]`` pasted), both together (:func:`~validate.campaign.
    outputs.write_files`)."""
    path, previous = _targets(folder)
    files: dict[str, bytes | str] = {}
    if path.exists():
        files[previous.name] = path.read_bytes()
    files[path.name] = text
    write_files(folder, files)
    return path
