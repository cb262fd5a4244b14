"""Piecewise-linear constitutive laws: the ``curve`` of a C or R, and a unilateral C.

A curve ``[[x0, y0], ..., [xn, yn]]`` is linear between its points and extrapolated linearly past
both ends with the first and last segments' slopes, so its breakpoints are the inner points
``x1 … x(n−1)``. A unilateral C only pushes: ``e(q) = max(φ(q), 0)``, which adds a breakpoint
where ``φ`` crosses zero (for a linear spring, at ``q = 0``). Each law is stored as its
breakpoints ``β`` and one line ``y = s_k v + c_k`` per segment ``k`` (segment k spans
``[β_{k−1}, β_k)``), which is what the hybrid simulation switches between.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from validate.errors import ModelError

__all__ = ["Piecewise", "from_curve", "unilateral_spring"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Piecewise:
    """``y = slopes[k] v + intercepts[k]`` on segment ``k = searchsorted(breaks, v, "right")``.

    Attributes
    ----------
    breaks : numpy.ndarray
        Breakpoints, strictly increasing, shape (K,).
    slopes, intercepts : numpy.ndarray
        One line per segment, shape (K + 1,).
    """

    breaks: np.ndarray
    slopes: np.ndarray
    intercepts: np.ndarray

    def segment(self, v: float) -> int:
        """The segment holding ``v`` (a breakpoint belongs to the segment above it)."""
        return int(np.searchsorted(self.breaks, v, side="right"))

    def __call__(self, v: np.ndarray) -> np.ndarray:
        """Evaluate at ``v`` (any shape)."""
        v = np.asarray(v, dtype=float)
        k = np.searchsorted(self.breaks, v, side="right")
        return self.slopes[k] * v + self.intercepts[k]

    def bounds(self, k: int) -> tuple[float, float]:
        """The interval ``[lo, hi)`` of segment ``k`` (infinite at the ends)."""
        lo = float(self.breaks[k - 1]) if k > 0 else -np.inf
        hi = float(self.breaks[k]) if k < self.breaks.size else np.inf
        return lo, hi

    def inverse(self, name: str) -> Piecewise:
        """The inverse law ``v(y)``, for an R whose causality gives it the effort.

        Raises
        ------
        ModelError
            If the law is not strictly increasing (it has no single-valued inverse).
        """
        if np.any(self.slopes <= 0.0):
            msg = (
                f"R {name!r} is in conductance causality (its effort is imposed) but its curve "
                "is not strictly increasing, so the flow is not a function of the effort"
            )
            raise ModelError(msg)
        return Piecewise(
            breaks=self(self.breaks),
            slopes=1.0 / self.slopes,
            intercepts=-self.intercepts / self.slopes,
        )


def _rebuild(breaks: np.ndarray, lines: Sequence[tuple[float, float]]) -> Piecewise:
    slopes = np.array([s for s, _ in lines], dtype=float)
    intercepts = np.array([c for _, c in lines], dtype=float)
    return Piecewise(breaks=np.asarray(breaks, dtype=float), slopes=slopes, intercepts=intercepts)


def _clip(law: Piecewise) -> Piecewise:
    """``max(law, 0)``: split segments where the line crosses zero, zero where it is negative."""
    cuts = set(law.breaks.tolist())
    for k in range(law.slopes.size):
        s, c = law.slopes[k], law.intercepts[k]
        lo, hi = law.bounds(k)
        if s != 0.0 and lo < -c / s < hi:
            cuts.add(float(-c / s))
    breaks = np.array(sorted(cuts))
    lines: list[tuple[float, float]] = []
    edges = np.concatenate([[breaks[0] - 1.0], breaks, [breaks[-1] + 1.0]]) if breaks.size else None
    for k in range(breaks.size + 1):
        mid = 0.0 if edges is None else 0.5 * (edges[k] + edges[k + 1])
        j = law.segment(mid)
        positive = float(law.slopes[j] * mid + law.intercepts[j]) > 0.0
        lines.append((float(law.slopes[j]), float(law.intercepts[j])) if positive else (0.0, 0.0))
    return _rebuild(breaks, lines)


def from_curve(points: Sequence[tuple[float, float]], *, unilateral: bool = False) -> Piecewise:
    """The law through ``points`` (x increasing), extrapolated linearly; clipped at 0 if
    ``unilateral``."""
    x = np.array([p[0] for p in points], dtype=float)
    y = np.array([p[1] for p in points], dtype=float)
    slopes = np.diff(y) / np.diff(x)
    intercepts = y[:-1] - slopes * x[:-1]
    law = Piecewise(breaks=x[1:-1], slopes=slopes, intercepts=intercepts)
    return _clip(law) if unilateral else law


def unilateral_spring(stiffness: float) -> Piecewise:
    """``e = max(k q, 0)``: a spring that only pushes (breakpoint at q = 0)."""
    return Piecewise(
        breaks=np.array([0.0]),
        slopes=np.array([0.0, float(stiffness)]),
        intercepts=np.zeros(2),
    )
