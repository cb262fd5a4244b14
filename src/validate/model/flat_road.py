"""The exact motion of one mode of a hybrid model while the road under every wheel is flat.

On a stretch where no road input varies (before the bump, on a flat top, after it: most of a
run), a mode of a :class:`~validate.system.dynamics.HybridDynamics` model is autonomous and
affine, :math:`\\dot x = A x + c`. With :math:`z = (x, 1)` and

.. math:: M = \\begin{pmatrix} A & c \\\\ 0 & 0 \\end{pmatrix}, \\qquad
          z(t + h) = e^{M h} z(t),

the state follows exactly on a grid of step :math:`h` (one matrix-vector product a step, done
in blocks: :math:`z_{bB + j} = e^{M j h} z_{bB}`), whatever :math:`A` (singular, as a wheel in
flight, or defective). The mode's guards are affine in the state, :math:`g(z) = G z`; a guard
that falls through zero between two grid points is located by Brent's method on the exact
:math:`g(e^{M \\tau} z_k)`, as ``solve_ivp`` locates an event on its dense output.

The grid is the output grid, its step cut so that :math:`h \\, \\max |\\lambda(A)| \\le 1/8`: a
guard, a combination of the mode's exponentials, cannot then fall through zero and rise back
between two grid points unless it grazes zero (an adaptive integrator checks its events only at
its own steps, which at the tolerances used here are several times longer). For
:func:`validate.model.hybrid_run.run_hybrid`, which integrates the stretches where the road
varies; the tests check both against Newton's equations integrated independently.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

from validate.system.dynamics import HybridDynamics

__all__ = ["MAX_GRID_POINTS", "FlatMode", "FlatPiece", "flat_mode", "flat_piece"]

MAX_GRID_POINTS = 2_000_000
"""More grid points than this for one stretch (a very fast mode): :func:`flat_piece` declines,
and the integrator runs the stretch instead."""

_BLOCK = 256
"""Grid points computed from one block start (:math:`e^{M j h}`, j < _BLOCK, made once)."""

_STEPS_PER_RATE = 8.0
"""The grid step is at most ``1 / (_STEPS_PER_RATE · max |λ(A)|)``."""

_AT_ZERO = 1e-12
"""A guard within this fraction of its terms' magnitudes of zero at a stretch's start is at
zero (the guard the mode was entered through)."""

_AFFINE_TOLERANCE = 1e-9
"""Relative mismatch above which a mode is taken not to be affine (the integrator runs it)."""


@dataclass(frozen=True, eq=False)
class FlatMode:
    """One mode on a flat road: :math:`\\dot z = M z` and its guards :math:`g = G z`.

    Attributes
    ----------
    m : numpy.ndarray
        (n + 1, n + 1): :math:`A` and :math:`c` bordered by a zero row.
    g : numpy.ndarray
        (k, n + 1): each guard's coefficients on :math:`z = (x, 1)`.
    rate : float
        :math:`\\max |\\lambda(A)|`, 1/s.
    steps : dict
        The grid's matrices by step ``h``: :math:`e^{M j h}` for j < ``_BLOCK`` and
        :math:`e^{M \\cdot \\_BLOCK \\cdot h}`, made at the mode's first stretch of a run and
        kept for the next (a model that changes mode often enters the same ones again).
    """

    m: np.ndarray
    g: np.ndarray
    rate: float
    steps: dict[float, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def grid(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """:math:`e^{M j h}` (j < ``_BLOCK``) and :math:`e^{M \\cdot \\_BLOCK \\cdot h}`."""
        if h not in self.steps:
            from scipy.linalg import expm

            phi = expm(self.m * h)
            powers = np.empty((_BLOCK, *phi.shape))
            powers[0] = np.eye(phi.shape[0])
            for j in range(1, _BLOCK):
                powers[j] = phi @ powers[j - 1]
            self.steps[h] = (powers, phi @ powers[-1])
        return self.steps[h]


@dataclass(frozen=True, eq=False)
class FlatPiece:
    """What :func:`flat_piece` found: the stretch's end, the state there, the guard that ended
    it (None at ``stop``), and the state at each output sample of the stretch.

    Attributes
    ----------
    t1 : float
        The time the stretch ends: ``stop``, or where ``guard`` fell through zero.
    x1 : numpy.ndarray
        The state at ``t1``.
    guard : int or None
        The index of the guard that fell through zero.
    samples : numpy.ndarray
        Indices into the output times of the samples in ``[t0, t1]``.
    states : numpy.ndarray
        (n, len(samples)): the state at those samples.
    """

    t1: float
    x1: np.ndarray
    guard: int | None
    samples: np.ndarray
    states: np.ndarray


def flat_mode(dyn: HybridDynamics, mode: Hashable, x: np.ndarray) -> FlatMode | None:
    """:math:`M` and :math:`G` of ``mode`` with every road input at rest, read from the model
    (its Jacobian, its right-hand side and guards at the origin and at the unit states); None
    when the right-hand side or the guards are not affine at ``x`` after all (then the
    integrator runs the stretch)."""
    n = x.size
    still = np.zeros(len(dyn.road_inputs))
    a = np.asarray(dyn.jacobian(mode), dtype=float)
    c = np.asarray(dyn.rhs(np.zeros(n), still, mode), dtype=float)
    g0 = np.asarray(dyn.guards(np.zeros(n), still, mode), dtype=float)
    gx = np.empty((g0.size, n))
    for i in range(n):
        unit = np.zeros(n)
        unit[i] = 1.0
        gx[:, i] = np.asarray(dyn.guards(unit, still, mode), dtype=float) - g0
    rhs, guards = dyn.rhs(x, still, mode), dyn.guards(x, still, mode)
    if not (_close(rhs, a @ x + c) and _close(guards, gx @ x + g0)):
        return None
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, c
    lam = np.linalg.eigvals(a) if n else np.zeros(1)
    return FlatMode(m=m, g=np.column_stack([gx, g0]), rate=float(np.abs(lam).max()))


def _close(value: np.ndarray, affine: np.ndarray) -> bool:
    scale = max(1.0, float(np.abs(value).max(initial=0.0)))
    return bool(np.abs(np.asarray(value) - affine).max(initial=0.0) <= _AFFINE_TOLERANCE * scale)


def flat_piece(
    flat: FlatMode, x0: np.ndarray, t0: float, stop: float, t_out: np.ndarray
) -> FlatPiece | None:
    """Follow ``flat`` from ``x0`` at ``t0`` until ``stop`` or the first guard that falls
    through zero (from ≥ 0 to ≤ 0, as a terminal ``solve_ivp`` event of direction −1).

    Parameters
    ----------
    flat : FlatMode
        The mode (:func:`flat_mode`).
    x0 : numpy.ndarray
        The state at ``t0``.
    t0, stop : float
        The stretch, s (``t0 < stop``).
    t_out : numpy.ndarray
        The output times ``k / fs`` of the whole run, evenly spaced from 0.

    Returns
    -------
    FlatPiece or None
        None when the stretch would need more than :data:`MAX_GRID_POINTS` grid points.
    """
    from scipy.linalg import expm

    step = float(t_out[1] - t_out[0]) if t_out.size > 1 else stop - t0
    cut = max(1, math.ceil(step * _STEPS_PER_RATE * flat.rate))
    h = step / cut
    k0 = int(np.searchsorted(t_out, t0))  # the first output sample at or after t0
    first = min(float(t_out[k0]) if k0 < t_out.size else stop, stop)
    count = max(0, math.floor((stop - first) / h * (1.0 + 1e-12)))  # grid points after first
    if count + 1 > MAX_GRID_POINTS:
        return None
    z0 = np.append(x0, 1.0)
    # the lead-in: t0 to the first grid point, in steps of at most h (to `first`, or to the
    # grid point after it when the stretch begins on one)
    lead_end = first if first > t0 else min(first + h, stop)
    parts = max(1, math.ceil((lead_end - t0) / h * (1.0 - 1e-12)))
    d = (lead_end - t0) / parts
    lead_step = expm(flat.m * d)
    lead = np.empty((parts, z0.size))
    lead[0] = lead_step @ z0
    for i in range(1, parts):
        lead[i] = lead_step @ lead[i - 1]
    if first > t0:
        lead[-1] = expm(flat.m * (first - t0)) @ z0  # exactly at the output sample
    event = _lead_crossing(flat, z0, t0, d, lead)
    z_first = lead[-1] if first > t0 else z0
    powers, jump = flat.grid(h)
    # a crossing in the lead-in leaves the grid point at t0 alone (when the stretch began on
    # an output sample): the grid first + j h, j = 0 .. count, its first interval after the
    # lead-in, is followed only without one
    blocks: list[np.ndarray] = [z0[None, :]] if event is not None and first == t0 else []
    skip = 0 if first > t0 else 1  # grid point 1 ends the lead-in when it began on `first`
    previous = flat.g @ (z_first if first > t0 else lead[-1])
    start, z_block = 0, z_first
    while start <= count and event is None:
        size = min(_BLOCK, count + 1 - start)
        z = np.einsum("kij,j->ki", powers[:size], z_block)  # grid points start .. start+size-1
        values = z @ flat.g.T  # (size, guards)
        down = _falls(previous, values)
        down[: max(0, skip + 1 - start)] = False  # up to the lead-in's end: checked there
        hit = np.flatnonzero(down.any(axis=1))
        if hit.size:
            j = int(hit[0])  # the crossing is in (grid point start + j - 1, start + j]
            t_a = first + (start + j - 1) * h
            z_a = z[j - 1] if j > 0 else blocks[-1][-1]
            t_b = first + (start + j) * h
            event = _first_root(flat, t_a, t_b, z_a, np.flatnonzero(down[j]))
            z = z[:j]
        blocks.append(z)
        previous = values[-1]
        z_block = jump @ z_block
        start += size
    grid = np.concatenate(blocks) if blocks else np.empty((0, z0.size))
    if event is not None:
        t1, guard, z1 = event
    else:
        t_last = first + count * h
        z_last = grid[-1] if grid.size else z_first
        t1, guard, z1 = stop, None, expm(flat.m * (stop - t_last)) @ z_last
    # the output samples are every cut-th grid point, from first
    n_out = min(t_out.size - k0, (grid.shape[0] + cut - 1) // cut)
    samples = np.arange(k0, k0 + n_out)
    samples = samples[t_out[samples] <= t1]
    states = grid[::cut][: samples.size, :-1].T
    return FlatPiece(t1=float(t1), x1=z1[:-1].copy(), guard=guard, samples=samples, states=states)


def _lead_crossing(
    flat: FlatMode, z0: np.ndarray, t0: float, d: float, lead: np.ndarray
) -> tuple[float, int, np.ndarray] | None:
    """The first guard crossing in the lead-in from ``t0``: the states ``lead`` at ``t0 + i d``
    (i = 1 ..). A guard at zero at ``t0`` is the one the mode was entered through: it falls
    back through zero in the first step when it moves into the mode (``ġ > 0``) and is at or
    below zero at its end -- a flight shorter than the step, found on ``g(τ) / τ``, whose
    value at 0 is ``ġ`` (was: that guard was not looked at until the first output sample, and
    a wheel that landed before it flew on through the road). The other guards as on the grid.
    """
    g0 = flat.g @ z0
    rate = flat.g @ (flat.m @ z0)
    # at zero beside its terms, or beside what it changes by over a step (a guard on one
    # state that the crossing just left at 1e-17)
    entered = np.abs(g0) <= _AT_ZERO * (np.abs(flat.g) @ np.abs(z0) + np.abs(rate) * d)
    values = lead @ flat.g.T
    back = np.flatnonzero(entered & (rate > 0.0) & (values[0] <= 0.0))
    found = [] if back.size == 0 else [_first_root(flat, t0, t0 + d, z0, back, ratio=True)]
    down = _falls(np.where(entered, -1.0, g0), values)
    hit = np.flatnonzero(down.any(axis=1))
    if hit.size:
        i = int(hit[0])
        z_a, t_a = (z0, t0) if i == 0 else (lead[i - 1], t0 + i * d)
        found.append(_first_root(flat, t_a, t0 + (i + 1) * d, z_a, np.flatnonzero(down[i])))
    return min(found, key=lambda e: e[0]) if found else None


def _falls(previous: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Which guards fall through zero between consecutive points: row ``j`` for the interval
    from point ``j - 1`` (``previous`` for ``j = 0``) to point ``j`` of ``values`` (points by
    guards), from ``>= 0`` to ``<= 0`` and not at zero at both ends (a terminal ``solve_ivp``
    event of direction -1)."""
    both = np.vstack([previous[None, :], values])
    return (both[:-1] >= 0.0) & (both[1:] <= 0.0) & ~((both[:-1] == 0.0) & (both[1:] == 0.0))


def _first_root(
    flat: FlatMode,
    t_a: float,
    t_b: float,
    z_a: np.ndarray,
    guards: np.ndarray,
    *,
    ratio: bool = False,
) -> tuple[float, int, np.ndarray]:
    """The earliest of ``guards`` falling through zero in ``(t_a, t_b]`` from ``z_a``: its
    time (Brent's method on the exact motion, to solve_ivp's tolerances), index and state.
    ``ratio``: the guards are at zero at ``t_a``; their next zero is that of ``g(τ) / τ``
    (``ġ`` at 0)."""
    from scipy.linalg import expm
    from scipy.optimize import brentq

    eps = float(np.finfo(float).eps)
    best: tuple[float, int] | None = None
    for i in guards:
        row = flat.g[int(i)]

        def value(tau: float, row: np.ndarray = row) -> float:
            if ratio:
                if tau == 0.0:
                    return float(row @ (flat.m @ z_a))
                return float(row @ (expm(flat.m * tau) @ z_a)) / tau
            return float(row @ (expm(flat.m * tau) @ z_a))

        width = t_b - t_a
        if value(width) == 0.0:
            tau = width
        else:
            tau = float(brentq(value, 0.0, width, xtol=4 * eps * max(1.0, t_b), rtol=4 * eps))
        if best is None or tau < best[0]:
            best = (tau, int(i))
    assert best is not None
    tau, guard = best
    return t_a + tau, guard, expm(flat.m * tau) @ z_a
