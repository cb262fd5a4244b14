"""The run's speed from the record: the rear-axle hit's delay, or the full car's best fit.

Both work on conditioned windows (:func:`~validate.campaign.simulated.condition`): the delay
between the front and rear axle hits is ``wheelbase / V``; the full car's sensor response holds
both hits ``(a + b) / V`` apart, so the speed at which it correlates best with the measured
event is the run's speed as the model sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from validate.axle import AxleDelay, correlation_time, two_hit_delay
from validate.campaign.manifest import Manifest
from validate.campaign.sections import FullCarSpec
from validate.campaign.simulated import condition, simulated_record, simulated_signal
from validate.errors import ValidateError
from validate.metrics import align
from validate.model import simulate_sweep
from validate.signal import Signal

__all__ = ["SPEED_GRID", "SPEED_TOLERANCE", "FullCarSpeed", "full_car_speed", "rear_axle_delay"]

SPEED_TOLERANCE = 0.25
"""A speed from the axle hits further than this fraction from nominal is not trusted."""

SPEED_GRID = np.linspace(1 - SPEED_TOLERANCE / 2, 1 + SPEED_TOLERANCE / 2, 26)
"""Relative speeds tried (around nominal) by the full-car speed fit before refining."""


def rear_axle_delay(
    nominal_kmh: float, manifest: Manifest, alignment: Any, warnings: list[str]
) -> AxleDelay | None:
    """The rear-axle hit's delay and implied speed, from an aligned window (None when the
    wheelbase is unknown, the rear hit is not seen, or its speed is implausible)."""
    if manifest.wheelbase is None or alignment is None:
        return None
    try:
        delay = two_hit_delay(
            alignment.measured,
            alignment.simulated,
            alignment.fs,
            wheelbase=manifest.wheelbase,
            expected_delay=manifest.wheelbase / (nominal_kmh / 3.6),
        )
    except ValidateError as exc:
        warnings.append(f"speed from the axle hits not estimated ({exc})")
        return None
    if not delay.rear_seen or delay.front_gain == 0:
        return None
    if abs(delay.speed_kmh / nominal_kmh - 1) > SPEED_TOLERANCE:
        warnings.append(
            f"axle hits {delay.delay_s:.3f} s apart imply {delay.speed_kmh:.1f} "
            f"km/h, too far from the nominal {nominal_kmh:g} km/h: ignored"
        )
        return None
    return delay


@dataclass(frozen=True, kw_only=True)
class FullCarSpeed:
    """The full-car speed fit: the speed and its standard uncertainty (km/h)."""

    speed_kmh: float
    std_kmh: float
    """From the curvature of the fit's residual energy (see :func:`full_car_speed`); NaN when
    the optimum is not a smooth minimum."""


def full_car_speed(
    nominal_kmh: float,
    manifest: Manifest,
    spec: FullCarSpec,
    conditioned: Signal,
    fs_sim: float,
    *,
    pre: float,
    n_window: int,
    onset_index: int,
    duration: float,
) -> FullCarSpeed:
    r"""The speed at which the full car's sensor response (both axle hits, (a + b)/V apart)
    correlates best with the measured event: a grid over ±12.5 % of nominal (one
    :func:`~validate.model.simulate_sweep`), then a bounded scalar search between the grid
    neighbours of the best point.

    Notes
    -----
    The uncertainty treats the fit as least squares with the best gain: the residual energy is
    :math:`E(V) = |m|^2 (1 - \rho(V)^2)` for the correlation :math:`\rho` of the aligned
    window m with the model. With :math:`\sigma^2 = E_* \tau / (N - 2)` (τ the residual's
    integrated autocorrelation time, as for the axle-hit delay) and the second difference
    :math:`E''` at ±0.5 % of the speed, :math:`u^2(V) = 2 \sigma^2 / E''`. Model error that
    is not noise is not in it: a lower bound when the model is poor.
    """
    chain = manifest.processing["chain"]

    def aligned(sim: Signal) -> tuple[float, Any]:
        window = condition(sim, chain).data[:n_window]
        alignment = align(
            conditioned.data,
            window,
            conditioned.fs,
            onset_index=onset_index,
            max_lag_s=manifest.processing["max_lag_s"],
        )
        return -alignment.correlation, alignment

    def fit(speed: float) -> tuple[float, Any]:
        sim, _ = simulated_signal(
            spec.params,
            manifest,
            speed,
            fs_sim,
            pre=pre,
            duration=duration,
            sensor=spec.sensor,
            track=spec.bump_track,
        )
        return aligned(sim)

    def cost(speed: float) -> float:
        return fit(speed)[0]

    grid = SPEED_GRID * nominal_kmh
    # the grid in one sweep: every speed shares the discretised model
    rows = simulate_sweep(
        spec.params,
        manifest.road_model,
        grid,
        fs=fs_sim,
        duration=duration,
        sensor=spec.sensor,
        track=spec.bump_track,
    )
    costs = [
        aligned(
            simulated_record(
                row,
                fs_sim,
                pre=pre,
                model=type(spec.params).__name__,
                speed_kmh=float(v),
                duration=duration,
                sensor=manifest.sensor,
            )
        )[0]
        for row, v in zip(rows, grid, strict=True)
    ]
    k = int(np.argmin(costs))
    low, high = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(
        cost, bounds=(low, high), method="bounded", options={"xatol": 1e-3 * nominal_kmh}
    )
    speed = float(best.x)
    return FullCarSpeed(speed_kmh=speed, std_kmh=_fit_std(fit, speed))


def _fit_std(fit: Any, speed: float) -> float:
    """u(V) from the residual energy's curvature around ``speed`` (see full_car_speed)."""
    h = 0.005 * speed
    rho_0, alignment = fit(speed)
    rho = [-fit(speed - h)[0], -rho_0, -fit(speed + h)[0]]
    m = np.asarray(alignment.measured) - np.mean(alignment.measured)
    c = np.asarray(alignment.simulated) - np.mean(alignment.simulated)
    norm = float(np.dot(m, m))
    energy = [norm * (1 - r * r) for r in rho]
    curvature = (energy[0] - 2 * energy[1] + energy[2]) / (h * h)
    if not curvature > 0 or norm == 0:
        return math.nan
    gain = float(np.dot(m, c) / np.dot(c, c)) if np.dot(c, c) > 0 else 0.0
    residual = m - gain * c
    sigma2 = float(np.dot(residual, residual)) * correlation_time(residual) / max(m.size - 2, 1)
    return math.sqrt(2 * sigma2 / curvature)
