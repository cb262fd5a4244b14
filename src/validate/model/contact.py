"""Tire contact: detect lift-off in a linear run, and simulate the unilateral tire.

The linear models let the tire pull the wheel down (tension) whenever the dynamic tire force
is below minus the static wheel load. Physically the tire then leaves the road: the total tire
force ``F0 + F_dyn`` cannot be negative. :func:`tire_lift_off` reports when a linear run is in
that regime, and :func:`simulate_unilateral` integrates the quarter car with a no-tension tire.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from validate.errors import ModelError
from validate.model.dynamic_run import simulate_dynamic
from validate.model.params import FullCarParams, QuarterCarParams
from validate.model.quarter_car import QUARTER_CAR_OUTPUTS, quarter_car_graph
from validate.model.road import Road
from validate.model.run_checks import check_run, speeds_ms

__all__ = [
    "LiftOff",
    "lift_off_intervals",
    "simulate_unilateral",
    "static_loads",
    "tire_lift_off",
    "tire_lift_off_at",
]


@dataclass(frozen=True, kw_only=True)
class LiftOff:
    """Where a run's dynamic tire force exceeds the static wheel load (the tire would lift).

    Attributes
    ----------
    intervals : tuple of (float, float)
        Start and end times (s) with total tire force ``F0 + F_dyn <= 0``; the ends are
        interpolated between samples. Empty if the tire stays on the road.
    peak_force : float
        Largest dynamic unloading ``max(−F_dyn)``, N (0 if the tire is never unloaded).
    time_of_peak : float
        When it occurs, s.
    static_load : float
        Static wheel load F0, N (g = 9.80665 m/s²).
    corner : str
        ``""`` for the quarter car; for the full car the worst corner (``fl`` … ``rr``).
    corners : tuple of LiftOff
        Full car: the result for each corner; empty for the quarter car.
    """

    intervals: tuple[tuple[float, float], ...]
    peak_force: float
    time_of_peak: float
    static_load: float
    corner: str = ""
    corners: tuple[LiftOff, ...] = ()

    @property
    def lifted(self) -> bool:
        """True if the tire leaves the road at some time (the linear model is invalid)."""
        return bool(self.intervals)

    @property
    def margin(self) -> float:
        """``static_load − peak_force`` in N; negative means lift-off."""
        return self.static_load - self.peak_force


def static_loads(params: QuarterCarParams | FullCarParams) -> dict[str, float]:
    """Static wheel loads in N: ``{"": (M_s+M_us) g}`` or per corner for the full car."""
    if isinstance(params, QuarterCarParams):
        return {"": params.static_tire_load}
    if isinstance(params, FullCarParams):
        return params.static_tire_loads()
    msg = f"params must be QuarterCarParams or FullCarParams, got {type(params).__name__}"
    raise ModelError(msg)


def lift_off_intervals(
    t: np.ndarray, dynamic_force: np.ndarray, static_load: float
) -> tuple[tuple[float, float], ...]:
    """Return the time intervals where ``static_load + dynamic_force <= 0``.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times, s, increasing.
    dynamic_force : numpy.ndarray
        Dynamic tire force at those times, N (positive adds to the load).
    static_load : float
        Static wheel load, N.

    Returns
    -------
    tuple of (float, float)
        Interval ends interpolated linearly between the samples either side of a crossing.
    """
    total = static_load + np.asarray(dynamic_force, dtype=float)
    off = total <= 1e-9 * static_load
    if not off.any():
        return ()
    edges = np.diff(off.astype(np.int8))
    starts = [int(i) + 1 for i in np.flatnonzero(edges == 1)]
    ends = [int(i) for i in np.flatnonzero(edges == -1)]
    if off[0]:
        starts.insert(0, 0)
    if off[-1]:
        ends.append(off.size - 1)

    def cross(i: int, j: int) -> float:
        # zero of the total force between samples i and j
        fi, fj = total[i], total[j]
        if fi == fj:
            return float(t[j])
        return float(t[i] + (t[j] - t[i]) * fi / (fi - fj))

    out = []
    for s, e in zip(starts, ends, strict=True):
        t0 = cross(s - 1, s) if s > 0 else float(t[0])
        t1 = cross(e, e + 1) if e + 1 < off.size else float(t[-1])
        out.append((t0, t1))
    return tuple(out)


def _one(t: np.ndarray, f: np.ndarray, load: float, corner: str) -> LiftOff:
    k = int(np.argmax(-f))
    return LiftOff(
        intervals=lift_off_intervals(t, f, load),
        peak_force=max(0.0, float(-f[k])),
        time_of_peak=float(t[k]),
        static_load=load,
        corner=corner,
    )


def tire_lift_off_at(
    df: pd.DataFrame, static_load: float, column: str = "tire_force", *, corner: str = ""
) -> LiftOff:
    """:func:`tire_lift_off` of one tire whose static load is known (a bond graph's, from its
    equilibrium): ``df[column]`` is the dynamic tire force (compression positive); ``corner``
    names the tire."""
    if column not in df:
        msg = f"the DataFrame has no {column!r} column for the tire contact check"
        raise ModelError(msg)
    t = np.asarray(df.index, dtype=float)
    return _one(t, df[column].to_numpy(), float(static_load), corner)


def worst_tire(each: Sequence[LiftOff]) -> LiftOff:
    """Of several tires' results, the one with the least margin to lift-off, all of them in
    its ``corners`` (one tire: its own result)."""
    if len(each) == 1:
        return each[0]
    worst = min(each, key=lambda r: r.margin)
    return replace(worst, corners=tuple(each))


def tire_lift_off(df: pd.DataFrame, params: QuarterCarParams | FullCarParams) -> LiftOff:
    """Report when the dynamic tire force of a run exceeds the static wheel load.

    Parameters
    ----------
    df : pandas.DataFrame
        A :func:`~validate.model.simulate` result (``tire_force``, or ``tire_force_fl`` …
        ``tire_force_rr`` for the full car), indexed by time in s.
    params : QuarterCarParams or FullCarParams
        The vehicle that was simulated (for the static loads).

    Returns
    -------
    LiftOff
        For the full car, the worst corner with all four in ``corners``.

    Raises
    ------
    ModelError
        If ``df`` has no tire-force column for this model.

    Notes
    -----
    Static load ``F0 = (M_s + M_us)·g`` for the quarter car, and per corner
    ``m_s g b/(2(a+b)) + m_us g`` (front) or ``m_s g a/(2(a+b)) + m_us g`` (rear) for the
    full car, with g = 9.80665 m/s². Lift-off is ``F0 + F_dyn <= 0``.
    """
    if not isinstance(df, pd.DataFrame):
        msg = f"tire_lift_off needs a simulate() DataFrame, got {type(df).__name__}"
        raise ModelError(msg)
    loads = static_loads(params)
    t = np.asarray(df.index, dtype=float)
    if isinstance(params, QuarterCarParams):
        if "tire_force" not in df:
            msg = "the DataFrame has no 'tire_force' column; pass a quarter-car simulate() result"
            raise ModelError(msg)
        return _one(t, df["tire_force"].to_numpy(), loads[""], "")
    missing = [f"tire_force_{c}" for c in loads if f"tire_force_{c}" not in df]
    if missing:
        msg = f"the DataFrame lacks {', '.join(missing)}; pass a full-car simulate() result"
        raise ModelError(msg)
    return worst_tire([_one(t, df[f"tire_force_{c}"].to_numpy(), loads[c], c) for c in loads])


def _unilateral_columns(df: pd.DataFrame, params: QuarterCarParams) -> pd.DataFrame:
    """The quarter car's columns of a run of its unilateral-tire graph.

    ``tire_deflection`` is the tire's compression beyond the static one,
    ``tire_force / k_t``: while the wheel is airborne the force is ``−F0`` (zero total force)
    and the deflection ``−F0/k_t`` (no compression), as a tire that cannot pull has. The
    contact changes are the graph run's mode changes (the tire is its only switch).
    """
    out = df.copy()
    out["tire_deflection"] = out["tire_force"] / params.tire_stiffness
    out = out[list(QUARTER_CAR_OUTPUTS)]
    out.attrs = {**df.attrs, "contact_changes": int(df.attrs.get("mode_changes", 0))}
    return out


def simulate_unilateral(
    params: QuarterCarParams,
    road: Road,
    speed_kmh: float,
    *,
    fs: float,
    duration: float,
    rtol: float | None = None,
) -> pd.DataFrame:
    """Simulate the quarter car with a tire that cannot pull (contact loss and regain).

    Parameters
    ----------
    params : QuarterCarParams
        The quarter car.
    road : Road
        Road input.
    speed_kmh : float
        Speed, km/h.
    fs, duration : float
        Output sampling (Hz) and run length (s), as for :func:`simulate`.
    rtol : float, optional
        Relative tolerance of the adaptive integrator (default the graph's ``[bond_graph]
        rtol``, 1e-10).

    Returns
    -------
    pandas.DataFrame
        The columns of the linear quarter car. While the wheel is airborne ``tire_force``
        is ``−F0`` (zero total force) and ``tire_deflection`` is ``−F0/k_t`` (no compression).

    Notes
    -----
    The model is the bond graph ``builtin:quarter-car-unilateral``: the tire C11 only pushes,
    so in contact the linear equations hold while ``F0 + K11·q_C11 > 0`` and airborne the
    tire's effort is ``−F0``. The graph's hybrid integration (DOP853, or Radau when stiff)
    stops at every contact change and at the road's slope breakpoints and restarts in the
    other mode (:mod:`validate.model.hybrid_run`). The tests check it against an event-driven
    integration of the Newtonian equations written out by hand.
    """
    if not isinstance(params, QuarterCarParams):
        msg = "unilateral_tire=True is available for the quarter car only"
        raise ModelError(msg)
    n = check_run(fs, duration, outputs=len(QUARTER_CAR_OUTPUTS))
    v = float(speeds_ms(speed_kmh)[0])
    graph = quarter_car_graph(params, unilateral=True, rtol=rtol)
    df = simulate_dynamic(
        graph, road, v, speed_kmh=float(speed_kmh), fs=float(fs), n=n, track="both"
    )
    df = _unilateral_columns(df, params)
    df.attrs.update({"model": "quarter_car", "unilateral_tire": True})
    return df
