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

from validate.axle import AxleDelay, correlation_time, two_hit_delay
from validate.campaign.manifest import Manifest
from validate.campaign.sections import FullCarSpec
from validate.campaign.simulated import condition, simulated_record
from validate.errors import ValidateError
from validate.metrics import align
from validate.model import simulate_sweep
from validate.signal import Signal

__all__ = [
    "REFINE_POINTS",
    "SPEED_GRID",
    "SPEED_TOLERANCE",
    "FullCarSpeed",
    "full_car_speed",
    "rear_axle_delay",
    "refined_minimum",
]

SPEED_TOLERANCE = 0.25
"""A speed from the axle hits further than this fraction from nominal is not trusted."""

SPEED_GRID = np.linspace(1 - SPEED_TOLERANCE / 2, 1 + SPEED_TOLERANCE / 2, 26)
"""Relative speeds tried (around nominal) by the full-car speed fit before refining."""

REFINE_POINTS = 9
"""Speeds of the full-car fit's refinement sweep, spread over the two grid steps around the
grid's best point (a spacing of 0.25 % of nominal, refined by a parabola)."""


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
    correlates best with the measured event: a coarse grid over ±12.5 % of nominal
    (:data:`SPEED_GRID`), then one bounded refinement between the grid neighbours of the best
    point (:data:`REFINE_POINTS` speeds and the vertex of the parabola through the best three);
    each stage is one :func:`~validate.model.simulate_sweep` (every speed shares the
    discretised model), and so are the three speeds of the uncertainty.

    Notes
    -----
    With the cost :math:`c(V) = -\rho(V)` (ρ the alignment's correlation) at the refinement's
    best speed :math:`V_j` and its neighbours :math:`V_j \mp d`, the fitted speed is the vertex
    :math:`V = V_j + d (c_{j-1} - c_{j+1}) / (2 (c_{j-1} - 2 c_j + c_{j+1}))`, within
    :math:`\pm d/2` of :math:`V_j` as :math:`c_j` is the smallest (:math:`V_j` itself when it
    is a bound).

    The uncertainty treats the fit as least squares with the best gain: the residual energy is
    :math:`E(V) = |m|^2 (1 - \rho(V)^2)` for the correlation :math:`\rho` of the aligned
    window m with the model. With :math:`\sigma^2 = E_* \tau / (N - 2)` (τ the residual's
    integrated autocorrelation time, as for the axle-hit delay) and the second difference
    :math:`E''` at ±0.5 % of the speed, :math:`u^2(V) = 2 \sigma^2 / E''`. Model error that
    is not noise is not in it: a lower bound when the model is poor.
    """
    chain = manifest.processing["chain"]

    def fits(speeds: np.ndarray) -> list[tuple[float, Any]]:
        """(−correlation, alignment) at each speed, from one sweep."""
        rows = simulate_sweep(
            spec.params,
            manifest.road_model,
            speeds,
            fs=fs_sim,
            duration=duration,
            sensor=spec.sensor,
            track=spec.bump_track,
            unilateral_tire=False,  # the full car's tires are linear
        )
        out = []
        for row, v in zip(rows, speeds, strict=True):
            sim = simulated_record(
                row,
                fs_sim,
                pre=pre,
                model=type(spec.params).__name__,
                speed_kmh=float(v),
                duration=duration,
                sensor=manifest.sensor,
            )
            window = condition(sim, chain).data[:n_window]
            alignment = align(
                conditioned.data,
                window,
                conditioned.fs,
                onset_index=onset_index,
                max_lag_s=manifest.processing["max_lag_s"],
            )
            out.append((-alignment.correlation, alignment))
        return out

    grid = SPEED_GRID * nominal_kmh
    k = int(np.argmin([c for c, _ in fits(grid)]))
    fine = np.linspace(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], REFINE_POINTS)
    speed = refined_minimum(fine, np.array([c for c, _ in fits(fine)]))
    h = 0.005 * speed
    return FullCarSpeed(
        speed_kmh=speed, std_kmh=_fit_std(fits(np.array([speed - h, speed, speed + h])), h)
    )


def refined_minimum(speeds: np.ndarray, costs: np.ndarray) -> float:
    """The minimum of ``costs`` sampled at the equally spaced ``speeds``: the vertex of the
    parabola through the best sample and its neighbours (see :func:`full_car_speed`), which
    lies within half a spacing of the best sample; the best sample itself at a bound (or when
    a cost is NaN)."""
    j = int(np.argmin(costs))
    if j == 0 or j == speeds.size - 1:
        return float(speeds[j])
    d = float(speeds[1] - speeds[0])
    c0, c1, c2 = (float(c) for c in costs[j - 1 : j + 2])
    curvature = c0 - 2 * c1 + c2  # > 0: c1 is the first smallest
    if not curvature > 0:
        return float(speeds[j])
    return float(speeds[j]) + 0.5 * d * (c0 - c2) / curvature


def _fit_std(fitted: list[tuple[float, Any]], h: float) -> float:
    """u(V) from the residual energy's curvature, from the fits at V − h, V, V + h (see
    :func:`full_car_speed`)."""
    (c_low, _), (c_mid, alignment), (c_high, _) = fitted
    rho = [-c_low, -c_mid, -c_high]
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
