"""A nonlinear bond graph as a piecewise-affine system (the model's HybridDynamics protocol).

Each nonlinear element j has a law ``w_j = φ_j(v_j)`` made of lines (:mod:`.piecewise`). A *mode*
is the segment each law is on; in it ``w = S v + c`` (S the slopes, c the intercepts) and, with
the solved junction structure (:mod:`.structure`) ``v = V_x x + V_r ṙ + V_c u_c + V_w w``::

    v = T (V_x x + V_r ṙ + V_c u_c + V_w c),   T = (I − V_w S)⁻¹
    ẋ = A_m x + B_m ṙ + b_m                     (A_m = D_x + D_w S T V_x, ...)

so every mode is affine, its Jacobian is ``A_m``, and the guards of element j are
``v_j − β_lo`` and ``β_hi − v_j``: the distances of its variable to the ends of its segment.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

from validate.bondgraph.structure import Affine, Structure
from validate.errors import ModelError
from validate.system.dynamics import RoadInput, Solver

__all__ = ["ModeMaps", "OutputMap", "PiecewiseSystem", "evaluation_order"]


@dataclass(frozen=True, kw_only=True, eq=False)
class OutputMap:
    """The outputs as ``Y w-affine rows`` plus bilinear (power) terms.

    Attributes
    ----------
    linear : Affine
        Rows over (x, ṙ, u_c, w), one per output.
    powers : tuple of (int, float, Affine, Affine)
        (output, coefficient, effort row, flow row) of each power term.
    """

    linear: Affine
    powers: tuple[tuple[int, float, Affine, Affine], ...]


@dataclass(frozen=True, kw_only=True, eq=False)
class ModeMaps:
    """One mode's affine maps: ``ẋ = a x + b ṙ + c``, ``v = lx x + lr ṙ + l0``,
    ``w = wx x + wr ṙ + w0``."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    lx: np.ndarray
    lr: np.ndarray
    l0: np.ndarray
    wx: np.ndarray
    wr: np.ndarray
    w0: np.ndarray


def _segments(mode: Hashable) -> tuple[int, ...]:
    """A mode as the tuple of segment indices it is."""
    if not isinstance(mode, tuple) or not all(isinstance(k, int) for k in mode):
        msg = f"internal error: mode {mode!r} is not a tuple of segment indices"
        raise ModelError(msg)
    return mode


def evaluation_order(vw: np.ndarray, names: tuple[str, ...], source: str) -> tuple[int, ...]:
    """An order in which each nonlinear element's variable depends only on earlier outputs.

    Raises
    ------
    ModelError
        If the dependency of the variables on the nonlinear outputs has a cycle (a nonlinear
        algebraic loop).
    """
    k = len(names)
    depends = np.abs(vw) > 1e-12 * max(1.0, float(np.abs(vw).max(initial=0.0)))
    order: list[int] = []
    left = set(range(k))
    while left:
        ready = [j for j in sorted(left) if not any(depends[j, i] for i in left)]
        if not ready:
            loop = ", ".join(names[j] for j in sorted(left))
            msg = (
                f"{source}: a nonlinear algebraic loop through {loop}: each one's variable "
                "depends on the others' law; add a storage element to break it"
            )
            raise ModelError(msg)
        order += ready
        left -= set(ready)
    return tuple(order)


@dataclass(frozen=True, kw_only=True, eq=False)
class PiecewiseSystem:
    """The hybrid form of a nonlinear graph; see the module docstring.

    Implements :class:`validate.system.dynamics.HybridDynamics`.
    """

    name: str
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    road_inputs: tuple[RoadInput, ...]
    atol: np.ndarray
    rtol: float
    solver: Solver
    structure: Structure
    output_map: OutputMap
    order: tuple[int, ...]
    x_rest: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y_rest: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _cache: dict[Hashable, ModeMaps] = field(default_factory=dict)

    def maps(self, mode: Hashable) -> ModeMaps:
        """The affine maps of ``mode`` (a tuple of segment indices), cached."""
        found = self._cache.get(mode)
        if found is not None:
            return found
        mode = _segments(mode)
        st = self.structure
        s = np.diag([law.slopes[k] for law, k in zip(st.laws, mode, strict=True)])
        c = np.array([law.intercepts[k] for law, k in zip(st.laws, mode, strict=True)])
        t = np.linalg.inv(np.eye(len(mode)) - st.v.w @ s)
        lx, lr = t @ st.v.x, t @ st.v.r
        l0 = t @ (st.v.c @ st.u_c + st.v.w @ c)
        wx, wr, w0 = s @ lx, s @ lr, s @ l0 + c
        maps = ModeMaps(
            a=st.dx.x + st.dx.w @ wx,
            b=st.dx.r + st.dx.w @ wr,
            c=st.dx.c @ st.u_c + st.dx.w @ w0,
            lx=lx,
            lr=lr,
            l0=l0,
            wx=wx,
            wr=wr,
            w0=w0,
        )
        self._cache[mode] = maps
        return maps

    def mode(self, x: np.ndarray, u: np.ndarray) -> tuple[int, ...]:
        """Segments of each law at ``x``, evaluated in dependency order."""
        st = self.structure
        w = np.zeros(len(st.laws))
        seg = [0] * len(st.laws)
        base = st.v.x @ x + st.v.r @ u + st.v.c @ st.u_c
        for j in self.order:
            vj = float(base[j] + st.v.w[j] @ w)
            seg[j] = st.laws[j].segment(vj)
            w[j] = float(st.laws[j](np.array(vj)))
        return tuple(seg)

    def rest_mode(self) -> tuple[int, ...]:
        """The mode at the static equilibrium :attr:`x_rest` on a flat road."""
        return self.mode(self.x_rest, np.zeros(len(self.road_inputs)))

    def rhs(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """``ẋ = A_m x + B_m ṙ + b_m``."""
        m = self.maps(mode)
        return m.a @ x + m.b @ u + m.c

    def jacobian(self, mode: Hashable) -> np.ndarray:
        """``A_m``."""
        return self.maps(mode).a

    def guards(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """``v − lo`` and ``hi − v`` for each law with breakpoints (1 for an open end).

        Notes
        -----
        Two guards per law, not ``min(v − lo, hi − v)``: entering a segment through one end
        leaves that guard at zero (to rounding, perhaps just below), so a step that crossed the
        whole segment would show no sign change of the minimum; the far end's guard starts
        clearly positive.
        """
        m = self.maps(mode)
        segments = _segments(mode)
        v = m.lx @ x + m.lr @ u + m.l0
        out = []
        for j, law in enumerate(self.structure.laws):
            if law.breaks.size:
                lo, hi = law.bounds(segments[j])
                out.append(v[j] - lo if np.isfinite(lo) else 1.0)
                out.append(hi - v[j] if np.isfinite(hi) else 1.0)
        return np.array(out, dtype=float)

    def crossed(self, mode: Hashable, guard: int, x: np.ndarray, u: np.ndarray) -> tuple[int, ...]:
        """The mode across ``guard``: one segment down (its lower end) or up (its upper end)."""
        del x, u  # the HybridDynamics protocol passes them; a curve's next segment needs neither
        guarded = [j for j, law in enumerate(self.structure.laws) if law.breaks.size]
        seg = list(_segments(mode))
        seg[guarded[guard // 2]] += 1 if guard % 2 else -1
        return tuple(seg)

    def absolute(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """Outputs (not deviations) for states (n, N) and inputs (m, N)."""
        m = self.maps(mode)
        st = self.structure
        w = m.wx @ x + m.wr @ u + m.w0[:, None]
        const = st.u_c[:, None]

        def value(a: Affine) -> np.ndarray:
            return a.x @ x + a.r @ u + a.c @ const + a.w @ w

        y = value(self.output_map.linear)
        for k, coefficient, effort, flow in self.output_map.powers:
            y[k] += coefficient * value(effort) * value(flow)
        return y

    def observe(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """Outputs minus their values at rest."""
        return self.absolute(x, u, mode) - self.y_rest[:, None]
