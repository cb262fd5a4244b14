"""Integrate a :class:`~validate.system.dynamics.HybridDynamics` model over a road.

The run starts at the model's static equilibrium. The time axis is cut at every instant where
the road under some wheel has a slope break (the bump's ends) and, inside each piece, the
integrator (``scipy.integrate.solve_ivp``) stops at every guard crossing — a curve breakpoint,
a tire leaving or regaining the road — and restarts in the new mode. Each mode's right-hand
side is smooth, so no step straddles a kink and the error stays at the tolerance. Where the
road under every wheel is flat (before and after the bump: most of a run), a mode is
autonomous and affine, and its motion and guard crossings are computed exactly instead
(:mod:`validate.model.flat_road`; not for a stiff model on Radau).

The integrator is DOP853 (explicit, 8th order) unless the model asks for Radau (implicit,
5th order, with the mode's exact Jacobian), or asks for ``auto`` and is stiff for the run: its
largest eigenvalue at rest, times the duration, exceeds :data:`STIFF_LIMIT` (so that an
explicit method would need more than ~2·10⁴ steps for stability alone).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

# scipy's signal, stats, interpolate, optimize and integrate are imported in the functions that
# use them: together ~1 s, which `validate status` and the manifest's checks do not need
from validate.errors import ModelError
from validate.model.flat_road import FlatMode, flat_mode, flat_piece
from validate.model.road import Road
from validate.system.dynamics import HybridDynamics

__all__ = ["MAX_MODE_CHANGES", "STIFF_LIMIT", "HybridRun", "choose_solver", "run_hybrid"]

STIFF_LIMIT = 1.2e5
"""``max |λ| · duration`` above which ``auto`` picks Radau."""

MAX_MODE_CHANGES = 10_000
"""More guard crossings than this in one run is chattering: the run is refused."""


@dataclass(frozen=True, kw_only=True, eq=False)
class HybridRun:
    """The result of :func:`run_hybrid`.

    Attributes
    ----------
    outputs : numpy.ndarray
        Shape (p, n): the model's outputs at ``t = k/fs``, deviations from rest.
    solver : {"DOP853", "Radau"}
        The integrator used.
    mode_changes : int
        Number of guard crossings (curve breakpoints passed, contact changes).
    evaluations : int
        Right-hand-side evaluations of the integrator, over the pieces where the road varies
        (where it is flat, each mode's motion is exact: :mod:`validate.model.flat_road`).
    """

    outputs: np.ndarray
    solver: Literal["DOP853", "Radau"]
    mode_changes: int
    evaluations: int


def choose_solver(dyn: HybridDynamics, duration: float) -> Literal["DOP853", "Radau"]:
    """The integrator for ``dyn``: its own choice, or by stiffness at rest for ``auto``."""
    if dyn.solver in ("DOP853", "Radau"):
        return dyn.solver
    jac = dyn.jacobian(dyn.rest_mode())
    lam = np.linalg.eigvals(jac) if jac.size else np.zeros(1)
    return "Radau" if float(np.abs(lam).max()) * duration > STIFF_LIMIT else "DOP853"


@dataclass(kw_only=True)
class _Guard:
    """``solve_ivp`` event: guard ``index`` of ``mode`` falls through zero (terminal)."""

    dyn: HybridDynamics
    index: int
    mode: Hashable
    u_at: Callable[[float], np.ndarray]
    terminal: bool = True
    direction: float = -1.0

    def __call__(self, t: float, x: np.ndarray) -> float:
        return float(self.dyn.guards(x, self.u_at(t), self.mode)[self.index])


@dataclass(kw_only=True)
class _Rhs:
    """``ẋ(t, x)`` of one mode, for ``solve_ivp``."""

    dyn: HybridDynamics
    mode: Hashable
    u_at: Callable[[float], np.ndarray]

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.dyn.rhs(x, self.u_at(t), self.mode)


@dataclass(kw_only=True)
class _RoadVelocity:
    """``ṙ`` under each wheel during one piece: only the wheels on the road feature vary."""

    road: Road
    speed: float
    offsets: np.ndarray
    gains: np.ndarray
    varying: np.ndarray  # bool per input

    def __call__(self, t: float) -> np.ndarray:
        u = np.zeros(self.offsets.size)
        if self.varying.any():
            k = self.varying
            u[k] = self.gains[k] * self.speed * self.road.slope(self.speed * t - self.offsets[k])
        return u


def _stops(road: Road, speed: float, offsets: np.ndarray, t_end: float) -> list[float]:
    """Times where the road under some wheel has a slope break, then ``t_end``."""
    marks = (*road.breakpoints, road.extent)
    times = {(d + off) / speed for d in marks for off in offsets}
    return sorted({t for t in times if 0.0 < t < t_end} | {t_end})


def _check_chattering(dyn: HybridDynamics, changes: int, t: float) -> None:
    if changes > MAX_MODE_CHANGES:
        msg = (
            f"model {dyn.name!r} changed mode over {MAX_MODE_CHANGES} times by t = {t:g} s; "
            "the run is chattering"
        )
        raise ModelError(msg)


def run_hybrid(
    dyn: HybridDynamics,
    road: Road,
    speed: float,
    *,
    fs: float,
    n: int,
    gains: np.ndarray,
) -> HybridRun:
    """Integrate ``dyn`` from rest over ``road`` at ``speed`` (m/s); outputs at ``k/fs``.

    Parameters
    ----------
    dyn : HybridDynamics
        The model.
    road : Road
        The road; each input sees it ``position`` metres after the front wheel.
    speed : float
        Speed, m/s.
    fs : float
        Output rate, Hz.
    n : int
        Number of output samples.
    gains : numpy.ndarray
        1 for the inputs the road reaches, 0 for the other track.

    Returns
    -------
    HybridRun

    Raises
    ------
    ModelError
        If the integrator fails or the model chatters between modes.
    """
    from scipy.integrate import solve_ivp

    offsets = np.array([i.position for i in dyn.road_inputs], dtype=float)
    active = offsets[gains != 0.0] if np.any(gains != 0.0) else offsets[:1]
    t_out = np.arange(n) / fs
    t_end = float(t_out[-1])

    everywhere = _RoadVelocity(
        road=road, speed=speed, offsets=offsets, gains=gains, varying=gains != 0.0
    )

    def on_feature(t0: float, t1: float) -> _RoadVelocity:
        # the stops include each wheel's arrival at 0 and at the road's extent, so a wheel
        # whose midpoint of the piece is off the feature sees a constant road all piece long
        mid = speed * 0.5 * (t0 + t1) - offsets
        varying = (gains != 0.0) & (mid > 0.0) & (mid < road.extent)
        return replace(everywhere, varying=varying)

    method = choose_solver(dyn, t_end)
    max_step = np.inf if road.breakpoints else road.max_step_length / speed
    x = np.array(dyn.x_rest, dtype=float)
    nx = x.size
    mode = dyn.mode(x, everywhere(1e-12 * t_end))
    modes: list[Hashable] = [mode]
    states = np.empty((nx, n))
    which = np.zeros(n, dtype=int)
    changes = 0
    evaluations = 0
    crossed = False  # the mode was just switched across a guard (trust it over a rounding sign)
    flats: dict[Hashable, FlatMode | None] = {}  # each mode's exact motion on a flat road

    def keep(samples: np.ndarray, values: np.ndarray, mode: Hashable) -> None:
        """The states at output ``samples`` (indices or a mask), computed in ``mode``."""
        states[:, samples] = values
        if mode not in modes:
            modes.append(mode)
        which[samples] = modes.index(mode)

    t0 = 0.0
    for stop in _stops(road, speed, active, t_end):
        u_at = on_feature(t0, stop)
        while t0 < stop:
            u0 = u_at(t0 + 1e-9 * (stop - t0))
            if not crossed and np.any(dyn.guards(x, u0, mode) < 0.0):
                mode = dyn.mode(x, u0)  # an input jump at a road breakpoint moved the state
            crossed = False
            piece = None
            if method == "DOP853" and not u_at.varying.any():  # the road is flat here
                if mode not in flats:
                    flats[mode] = flat_mode(dyn, mode, x)
                found = flats[mode]
                piece = None if found is None else flat_piece(found, x, t0, stop, t_out)
            if piece is not None:
                if piece.samples.size:
                    keep(piece.samples, piece.states, mode)
                x, t1 = piece.x1, piece.t1
                if piece.guard is not None:
                    mode = dyn.crossed(mode, piece.guard, x, u_at(t1 + 1e-9 * (stop - t1)))
                    changes += 1
                    crossed = True
                    _check_chattering(dyn, changes, t1)
                t0 = t1
                continue
            rhs = _Rhs(dyn=dyn, mode=mode, u_at=u_at)
            guards = dyn.guards(x, u0, mode)
            events = [_Guard(dyn=dyn, index=i, mode=mode, u_at=u_at) for i in range(guards.size)]
            if method == "Radau":
                sol = solve_ivp(
                    rhs,
                    (t0, stop),
                    x,
                    method="Radau",
                    rtol=dyn.rtol,
                    atol=dyn.atol,
                    events=events or None,
                    dense_output=True,
                    max_step=max_step,
                    jac=dyn.jacobian(mode),
                )
            else:
                sol = solve_ivp(
                    rhs,
                    (t0, stop),
                    x,
                    method="DOP853",
                    rtol=dyn.rtol,
                    atol=dyn.atol,
                    events=events or None,
                    dense_output=True,
                    max_step=max_step,
                )
            if sol.status == -1 or sol.sol is None:
                msg = f"model {dyn.name!r}: the {method} integrator failed at t = {t0:g} s: "
                raise ModelError(msg + str(sol.message))
            evaluations += int(sol.nfev)
            t1 = float(sol.t[-1])
            sel = (t_out >= t0) & (t_out <= t1)
            if sel.any():  # a short piece may hold no output sample
                keep(sel, sol.sol(t_out[sel]), mode)
            x = sol.y[:, -1]
            if sol.status == 1 and sol.t_events is not None:
                for i, te in enumerate(sol.t_events):
                    if te.size:
                        mode = dyn.crossed(mode, i, x, u_at(t1 + 1e-9 * (stop - t1)))
                        changes += 1
                        crossed = True
                _check_chattering(dyn, changes, t1)
            t0 = t1
    u_out = gains[:, None] * speed * road.slope(speed * t_out[None, :] - offsets[:, None])
    y = np.empty((len(dyn.outputs), n))
    for k, m in enumerate(modes):
        sel = which == k
        if sel.any():
            y[:, sel] = dyn.observe(states[:, sel], u_out[:, sel], m)
    return HybridRun(outputs=y, solver=method, mode_changes=changes, evaluations=evaluations)
