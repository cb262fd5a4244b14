"""Tire contact: detect lift-off in a linear run, and simulate the unilateral tire.

The linear models let the tire pull the wheel down (tension) whenever the dynamic tire force
is below minus the static wheel load. Physically the tire then leaves the road: the total tire
force ``F0 + F_dyn`` cannot be negative. :func:`tire_lift_off` reports when a linear run is in
that regime, and :func:`simulate_unilateral` integrates the quarter car with a no-tension tire.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from validate.errors import ModelError
from validate.model.params import FullCarParams, QuarterCarParams
from validate.model.quarter_car import QUARTER_CAR_OUTPUTS, quarter_car_state_space
from validate.model.road import Road
from validate.model.run_checks import check_run, speeds_ms, substeps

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


def tire_lift_off_at(df: pd.DataFrame, static_load: float, column: str = "tire_force") -> LiftOff:
    """:func:`tire_lift_off` of one tire whose static load is known (a bond graph's, from its
    equilibrium): ``df[column]`` is the dynamic tire force (compression positive)."""
    if column not in df:
        msg = f"the DataFrame has no {column!r} column for the tire contact check"
        raise ModelError(msg)
    t = np.asarray(df.index, dtype=float)
    return _one(t, df[column].to_numpy(), float(static_load), "")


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
    each = tuple(_one(t, df[f"tire_force_{c}"].to_numpy(), loads[c], c) for c in loads)
    worst = min(each, key=lambda r: r.margin)
    return LiftOff(
        intervals=worst.intervals,
        peak_force=worst.peak_force,
        time_of_peak=worst.time_of_peak,
        static_load=worst.static_load,
        corner=worst.corner,
        corners=each,
    )


_HOLD_SAMPLES = 0.01
"""Each phase's event is held for this fraction of a sample interval (:class:`_TireForceZero`)."""


@dataclass(kw_only=True)
class _TireForceZero:
    """``solve_ivp`` event: the total tire force ``F0 − K11·Q11`` reaches zero.

    ``solve_ivp`` stops there (``terminal``) when it crosses in ``direction``: −1 to leave
    the road, +1 to land again.
    """

    f0: float
    k11: float
    direction: float = -1.0
    terminal: bool = True
    hold_until: float = -math.inf
    """Up to this time the event reads as on the near side of the crossing (``-direction``):
    a phase starts on the switching surface (F = 0 up to round-off), and a start value on the
    far side would hide the next crossing (a landing missed, the wheel flying on through the
    road) or count the start itself as one."""

    def __call__(self, t: float, x: np.ndarray) -> float:
        if t <= self.hold_until:
            return -self.direction
        return self.f0 - self.k11 * x[2]


def simulate_unilateral(
    params: QuarterCarParams,
    road: Road,
    speed_kmh: float,
    *,
    fs: float,
    duration: float,
    rtol: float = 1e-9,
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
    rtol : float
        Relative tolerance of the DOP853 integrator.

    Returns
    -------
    pandas.DataFrame
        The columns of the linear quarter car. While the wheel is airborne ``tire_force``
        is ``−F0`` (zero total force) and ``tire_deflection`` is ``−F0/k_t`` (no compression).

    Notes
    -----
    The seed's states ``x = [P9, P3, Q11, Q6]`` (deviations from equilibrium) obey the linear
    equations while ``F0 − K11·Q11 > 0``; while airborne the tire term ``−K11·Q11`` in
    ``d(P9)`` becomes ``−F0``. ``scipy.integrate.solve_ivp`` (DOP853) runs each contact phase
    with a terminal event on ``F0 − K11·Q11 = 0`` and restarts in the other phase; it also
    stops at the road's slope breakpoints.
    """

    if not isinstance(params, QuarterCarParams):
        msg = "unilateral_tire=True is available for the quarter car only"
        raise ModelError(msg)
    n = check_run(fs, duration, outputs=len(QUARTER_CAR_OUTPUTS))
    v = float(speeds_ms(speed_kmh)[0])
    substeps(road, v, float(fs), n / float(fs))
    ss = quarter_car_state_space(params, road_input="velocity")
    a, b = ss.A, ss.B[:, 0]
    f0 = params.static_tire_load
    k11 = params.tire_stiffness
    m9, m3 = params.unsprung_mass, params.sprung_mass
    a_air = a.copy()
    a_air[0, 2] = 0.0
    c_air = np.zeros(4)
    c_air[0] = -f0

    def rhs(contact: bool) -> Callable[[float, np.ndarray], np.ndarray]:
        mat, const = (a, 0.0) if contact else (a_air, c_air)

        def f(t: float, x: np.ndarray) -> np.ndarray:
            return mat @ x + b * float(road.velocity(np.array(t), speed=v)) + const

        return f

    gap = _TireForceZero(f0=f0, k11=k11)
    t_out = np.arange(n) / float(fs)
    t_end = t_out[-1]
    stops = sorted({bp / v for bp in road.breakpoints if 0 < bp / v < t_end} | {t_end})
    states = np.zeros((4, n))
    contact_flag = np.ones(n, dtype=bool)
    x = np.zeros(4)
    t0 = 0.0
    contact = True
    atol = np.array([1e-9, 1e-9, 1e-13, 1e-13]) * max(1.0, m3 / 100.0)
    events = 0
    for stop in stops:
        while t0 < stop:
            gap.direction = -1.0 if contact else 1.0
            gap.hold_until = t0 + _HOLD_SAMPLES / float(fs)
            sol = solve_ivp(
                rhs(contact),
                (t0, stop),
                x,
                method="DOP853",
                rtol=rtol,
                atol=atol,
                events=gap,
                dense_output=True,
            )
            t1 = float(sol.t[-1])
            sel = (t_out >= t0) & (t_out <= t1)
            if sol.sol is None or sol.t_events is None:
                msg = "solve_ivp returned no dense output or no event times (both were asked for)"
                raise ModelError(msg)
            if sel.any():  # a short phase may hold no output sample
                states[:, sel] = sol.sol(t_out[sel])
                contact_flag[sel] = contact
            x = sol.y[:, -1]
            if sol.status == 1 and sol.t_events[0].size:
                contact = not contact
                events += 1
                if events > 10_000:
                    msg = "the tire switched contact over 10000 times; the run is chattering"
                    raise ModelError(msg)
            t0 = t1
    rdot = road.velocity(t_out, speed=v)
    dx = a @ states + np.outer(b, rdot)
    dx_air = a_air @ states + np.outer(b, rdot) + c_air[:, None]
    dx = np.where(contact_flag[None, :], dx, dx_air)
    tire_force = np.where(contact_flag, -k11 * states[2], -f0)
    out = {
        "sprung_acceleration": dx[1] / m3,
        "unsprung_acceleration": dx[0] / m9,
        "suspension_deflection": -states[3],
        "tire_deflection": tire_force / k11,
        "tire_force": tire_force,
    }
    df = pd.DataFrame(out, index=pd.Index(t_out, name="time"))[list(QUARTER_CAR_OUTPUTS)]
    df.attrs.update(
        {
            "model": "quarter_car",
            "speed_kmh": float(speed_kmh),
            "fs": float(fs),
            "road": repr(road),
            "track": "both",
            "unilateral_tire": True,
            "contact_changes": events,
        }
    )
    return df
