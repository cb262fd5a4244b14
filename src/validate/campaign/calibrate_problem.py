"""The least-squares problem of :mod:`validate.campaign.calibrate`: each run's prepared data,
the conditioned simulated windows for parameters p(θ), the residual and its Jacobian, and the
covariance of the fitted log-parameters (the equations are in that module's docstring).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal as sps
from scipy.interpolate import make_interp_spline

from validate.alignment import Alignment
from validate.campaign.compared_model import parameter_value, with_values
from validate.campaign.manifest import Manifest
from validate.campaign.results import RunComparison
from validate.campaign.simulated import (
    condition,
    model_id,
    simulated_record,
    simulation_duration,
)
from validate.campaign.speed import rear_axle_delay
from validate.model import simulate_sweep

__all__ = [
    "FD_STEP",
    "SINGULAR_RCOND",
    "Model",
    "Problem",
    "Progress",
    "Run",
    "covariance",
    "prepare_run",
]

FD_STEP = 1e-6
"""Relative step of the finite differences in the parameters (log scale)."""
SINGULAR_RCOND = 1e-10
"""Singular values below this fraction of the largest are treated as zero (undetermined)."""

Progress = Callable[[int, float], None]


@dataclass(frozen=True, kw_only=True, eq=False)
class Run:
    """What the residual of one run needs, prepared once."""

    id: str
    speed_kmh: float
    fs: float
    """Rate of the aligned windows (the analysis rate of :func:`condition`)."""
    fs_sim: float
    """Rate the simulation is sampled at: the raw record's, as in compare_run."""
    pre: float
    """Seconds at rest before the bump (``window_pre``)."""
    length: int
    onset: int
    lag0: float
    lag_bounds: tuple[float, float]
    spline: Any
    slope: Any
    index: np.ndarray
    rear: tuple[int, float] | None
    lag_start_s: float
    comparison: RunComparison


def _rear(manifest: Manifest, speed_kmh: float, alignment: Alignment) -> tuple[int, float] | None:
    """(delay in samples, rear/front gain) when the record shows the rear-axle hit."""
    delay = rear_axle_delay(speed_kmh, manifest, alignment, [])
    if delay is None:
        return None
    return round(delay.delay_s * alignment.fs), delay.rear_gain / delay.front_gain


def prepare_run(manifest: Manifest, comparison: RunComparison, warnings: list[str]) -> Run | None:
    if comparison.compared is None or comparison.detected is None:
        why = "; ".join(w for w in comparison.warnings if "compared" in w) or "not compared"
        warnings.append(f"run {comparison.run_id!r} left out of the fit: {why}")
        return None
    if not comparison.aggregated:  # its record cannot give the quantity (a cut peak, ...)
        why = "; ".join(comparison.compared.record_limits)
        warnings.append(f"run {comparison.run_id!r} left out of the fit: {why}")
        return None
    alignment = comparison.compared.alignment
    proc = manifest.processing
    m = comparison.detected.conditioned.data
    fs = alignment.fs
    onset = round(alignment.start_index - alignment.lag_samples)
    length = comparison.compared.measured.npts  # the report's window (window_end)
    k = round(proc["max_lag_s"] * fs)
    lo, hi = float(max(-k, -onset)), float(min(k, m.size - onset - length))
    if not hi > lo:
        warnings.append(f"run {comparison.run_id!r} left out of the fit: no room to align")
        return None
    spline = make_interp_spline(np.arange(m.size, dtype=np.float64), m, k=3)
    margin = min(1e-3, (hi - lo) / 4)
    return Run(
        id=comparison.run_id,
        speed_kmh=comparison.speed_used_kmh,
        fs=fs,
        fs_sim=comparison.raw.fs,
        pre=proc["window_pre"],
        length=length,
        onset=onset,
        lag0=float(np.clip(alignment.lag_samples, lo + margin, hi - margin)),
        lag_bounds=(lo, hi),
        spline=spline,
        slope=spline.derivative(),
        index=np.arange(length, dtype=np.float64),
        rear=_rear(manifest, comparison.speed_kmh, alignment),
        lag_start_s=alignment.lag_s,
        comparison=comparison,
    )


class Model:
    """The conditioned simulated windows of every run, for parameters p(θ)."""

    def __init__(self, manifest: Manifest, runs: list[Run], names: tuple[str, ...]) -> None:
        self.manifest = manifest
        self.runs = runs
        self.names = names
        self.start: Any = manifest.compared_model  # the quarter car, or [model] bond_graph
        self.log_start = np.log([parameter_value(self.start, n) for n in names])
        proc = manifest.processing
        self.chain = proc["chain"]
        self.duration = simulation_duration(proc)
        self.groups: dict[float, list[int]] = {}
        for i, run in enumerate(runs):
            self.groups.setdefault(run.fs_sim, []).append(i)
        self.evaluations = 0

    def params(self, theta: np.ndarray) -> Any:
        """The model with the fitted parameters at ``exp(log p_start + θ)``."""
        values = np.exp(self.log_start + np.asarray(theta))
        return with_values(self.start, dict(zip(self.names, values.tolist(), strict=True)))

    def windows(self, theta: np.ndarray) -> list[np.ndarray]:
        """One simulation per distinct (record rate, speed), vectorised over speeds
        (:func:`~validate.model.simulate_sweep`), then each run's :func:`condition` (the chain
        and the analysis rate, as compare_run) and window."""
        self.evaluations += 1
        params = self.params(theta)
        out: list[np.ndarray] = [np.empty(0)] * len(self.runs)
        for fs, members in self.groups.items():
            speeds = sorted({self.runs[i].speed_kmh for i in members})
            rows = simulate_sweep(
                params,
                self.manifest.road_model,
                speeds,
                fs=fs,
                duration=self.duration,
                output=self.manifest.model.output,
                unilateral_tire=False,  # calibrate refuses [model] tire other than linear
            )
            for i in members:
                run = self.runs[i]
                sim = simulated_record(
                    rows[speeds.index(run.speed_kmh)],
                    fs,
                    pre=run.pre,
                    model=model_id(params),
                    speed_kmh=run.speed_kmh,
                    duration=self.duration,
                    sensor=self.manifest.sensor,
                )
                window = condition(sim, self.chain).data
                out[i] = window[: run.length]
        return out


class Problem:
    """Residual and Jacobian of x = (θ_1 … θ_n, ℓ_1 … ℓ_R, g_1 … g_Q) for ``least_squares``:
    parameters, lags, and the rear-hit gains of the Q runs that show a rear hit."""

    def __init__(self, model: Model, progress: Progress | None) -> None:
        self.model = model
        self.runs = model.runs
        self.n = len(model.names)
        self.progress = progress
        self.iterations = 0
        self._cache: tuple[bytes, list[np.ndarray]] | None = None
        self.offsets = np.cumsum([0] + [r.length for r in self.runs])
        rear = [r for r, run in enumerate(self.runs) if run.rear is not None]
        start = self.n + len(self.runs)
        self.gain_index = {r: start + q for q, r in enumerate(rear)}

    def windows(self, theta: np.ndarray) -> list[np.ndarray]:
        key = np.asarray(theta, dtype=np.float64).tobytes()
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, self.model.windows(theta))
        return self._cache[1]

    def modelled(self, plain: list[np.ndarray], x: np.ndarray) -> list[np.ndarray]:
        """Front-hit windows plus, where seen, the rear copy ``g · c[i − k]``."""
        out = []
        for r, (run, c) in enumerate(zip(self.runs, plain, strict=True)):
            if run.rear is not None:
                k = run.rear[0]
                c = c.copy()
                c[k:] += x[self.gain_index[r]] * plain[r][: c.size - k]
            out.append(c)
        return out

    def residual(self, x: np.ndarray) -> np.ndarray:
        sims = self.modelled(self.windows(x[: self.n]), x)
        return np.concatenate(
            [
                run.spline(run.onset + x[self.n + r] + run.index) - sims[r]
                for r, run in enumerate(self.runs)
            ]
        )

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        self.iterations += 1
        theta = np.array(x[: self.n], dtype=np.float64)
        plain = self.windows(theta)
        base = np.concatenate(self.modelled(plain, x))
        jac = np.zeros((base.size, x.size))
        for j in range(self.n):
            step = theta.copy()
            step[j] += FD_STEP
            moved = np.concatenate(self.modelled(self.model.windows(step), x))
            jac[:, j] = -(moved - base) / FD_STEP
        for r, run in enumerate(self.runs):
            rows = slice(self.offsets[r], self.offsets[r + 1])
            jac[rows, self.n + r] = run.slope(run.onset + x[self.n + r] + run.index)
            if run.rear is not None:
                k = run.rear[0]
                column = np.zeros(run.length)
                column[k:] = -plain[r][: run.length - k]
                jac[rows, self.gain_index[r]] = column
        if self.progress is not None:
            self.progress(self.iterations, 0.5 * float(np.sum(self.residual(x) ** 2)))
        return jac


def _noise_term(problem: Problem, jac: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """Σ_r J_rᵀ Σ_r J_r from each run's residual spectrum (see the module notes)."""
    total = np.zeros((jac.shape[1], jac.shape[1]))
    for r, run in enumerate(problem.runs):
        rows = slice(problem.offsets[r], problem.offsets[r + 1])
        e, j_r = residual[rows], jac[rows]
        nperseg = min(e.size, 1 << math.ceil(math.log2(max(run.fs / 2, 16))))
        freq, psd = sps.welch(e, fs=1.0, nperseg=nperseg, detrend=False, return_onesided=False)
        order = np.argsort(freq)
        n_fft = 1 << math.ceil(math.log2(2 * e.size))
        grid = np.fft.fftfreq(n_fft)
        spectrum = np.interp(grid, freq[order], psd[order])
        f_j = np.fft.fft(j_r, n=n_fft, axis=0)
        total += np.real(f_j.conj().T @ (spectrum[:, None] * f_j)) / n_fft
    return total


def covariance(
    problem: Problem, jac: np.ndarray, residual: np.ndarray, names: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray, list[str], set[str]]:
    """Covariance of all of x (sandwich and white), warnings, parameters not determined."""
    n = len(names)
    warnings: list[str] = []
    hessian = jac.T @ jac
    scale = np.sqrt(np.diag(hessian))
    scale[scale == 0] = 1.0
    unit = hessian / np.outer(scale, scale)
    eigval, eigvec = np.linalg.eigh(unit)
    null = eigval <= SINGULAR_RCOND * max(eigval[-1], 1e-300)
    undetermined: set[str] = set()
    for k in np.flatnonzero(null):
        vec = eigvec[:n, k]
        involved = [names[i] for i in np.flatnonzero(np.abs(vec) > 0.1)]
        undetermined.update(involved)
        warnings.append(
            "JᵀJ is singular: the data determine only a combination of "
            f"{', '.join(involved) or 'the lags'}; their intervals are not given"
        )
    inv_unit = eigvec[:, ~null] @ np.diag(1 / eigval[~null]) @ eigvec[:, ~null].T
    inverse = inv_unit / np.outer(scale, scale)
    sandwich = inverse @ _noise_term(problem, jac, residual) @ inverse
    m, p = residual.size, jac.shape[1]
    white = inverse * (float(residual @ residual) / max(m - p, 1))
    return sandwich, white, warnings, undetermined
