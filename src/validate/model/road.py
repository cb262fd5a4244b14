"""Road inputs: the road base class and the bump shapes.

Every road is a height profile ``h(x)`` over the distance ``x`` travelled by the wheel (m),
zero for ``x < 0``: distance 0 is where the wheel reaches the bump (time 0 of a simulation).
At a constant speed V (m/s — the internal unit; the public ``simulate`` takes km/h) the road
displacement and velocity under the wheel are ``r(t) = h(V t)`` and ``ṙ(t) = V h'(V t)``.
Measured profiles are in :mod:`validate.model.profile`, random roads in
:mod:`validate.model.random_road`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from validate.errors import ModelError
from validate.limits import HEIGHT_M, LENGTH_M, check_range
from validate.model.params import check_finite, check_non_negative, check_positive

__all__ = ["HalfSineBump", "Road", "TrapezoidalBump"]


class Road:
    """Base class of the road inputs (a height profile over distance).

    Subclasses implement :meth:`elevation`, :meth:`slope` and the properties below
    (``max_distance`` and ``breakpoints`` have defaults).

    Attributes
    ----------
    extent : float
        Distance (m) after which the height stays at ``end_height``.
    end_height : float
        Height after ``extent``, m.
    max_step_length : float
        Longest distance step (m) the simulation may take while the road varies, so that
        its shape is resolved.
    resolve_length : float or None
        A length (m) that the output sampling itself must resolve with at least ten
        samples (the bump length), or None.
    max_distance : float
        Longest distance the road is defined over (m).
    breakpoints : tuple of float
        Distances where the slope jumps (integrators stop there).
    """

    @property
    def extent(self) -> float:
        """Distance (m) after which the height stays at :attr:`end_height`."""
        raise NotImplementedError

    @property
    def end_height(self) -> float:
        """Height after :attr:`extent`, m."""
        raise NotImplementedError

    @property
    def max_step_length(self) -> float:
        """Longest distance step (m) the simulation may take while the road varies."""
        raise NotImplementedError

    @property
    def resolve_length(self) -> float | None:
        """A length (m) the output sampling must resolve with ten samples, or None."""
        raise NotImplementedError

    @property
    def max_distance(self) -> float:
        """Longest distance the road is defined over (m): unlimited unless overridden."""
        return math.inf

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Distances (m) where the slope jumps; integrators stop there."""
        return ()

    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road height h(x) (m) at distances ``x`` (m), zero before 0."""
        raise NotImplementedError

    def slope(self, x: np.ndarray) -> np.ndarray:
        """Road slope dh/dx at distances ``x`` (m)."""
        raise NotImplementedError

    def displacement(self, t: np.ndarray, *, speed: float) -> np.ndarray:
        """Road displacement r(t) = h(V t) under the wheel, m (speed V in m/s)."""
        return self.elevation(speed * np.asarray(t, dtype=float))

    def velocity(self, t: np.ndarray, *, speed: float) -> np.ndarray:
        """Road velocity ṙ(t) = V h'(V t) under the wheel, m/s (speed V in m/s)."""
        return speed * self.slope(speed * np.asarray(t, dtype=float))


def _inside(x: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    return x, (x >= 0.0) & (x <= length)


@dataclass(frozen=True)
class HalfSineBump(Road):
    """A half-sine bump of height H and length L (seed eq. 5.1/5.2, Table 5.2).

    Parameters
    ----------
    height : float
        Bump height H, m (non-zero, ``|H|`` within :data:`validate.limits.HEIGHT_M`; negative
        for a dip).
    length : float
        Bump length L along the road, m, within :data:`validate.limits.LENGTH_M`.

    Notes
    -----
    ``h(x) = H sin(π x / L)`` for ``0 ≤ x ≤ L``, zero elsewhere, so at speed V
    ``r(t) = H sin(π V t / L)`` for ``0 ≤ t ≤ L/V`` and ``ṙ(t) = (π H V / L) cos(π V t / L)``.
    The seed's flow source is ``SF = −ṙ`` written with ``PI = 3.1427`` (and 3.1421): typos for
    π, which is used here.
    """

    height: float
    length: float

    def __post_init__(self) -> None:
        h = check_finite("HalfSineBump", "height", self.height)
        if h == 0.0:
            msg = "HalfSineBump.height is 0 m; give a non-zero height (e.g. 0.05)"
            raise ModelError(msg)
        check_range(h, HEIGHT_M, "HalfSineBump.height", error=ModelError, signed=True)
        object.__setattr__(self, "height", h)
        length = check_positive("HalfSineBump", "length", self.length, "m")
        check_range(length, LENGTH_M, "HalfSineBump.length", error=ModelError)
        object.__setattr__(self, "length", length)

    @property
    def extent(self) -> float:
        return self.length

    @property
    def end_height(self) -> float:
        return 0.0

    @property
    def max_step_length(self) -> float:
        return self.length / 1000.0

    @property
    def resolve_length(self) -> float:
        return self.length

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (0.0, self.length)

    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road height h(x) (m) at distances ``x`` (m)."""
        x, on = _inside(x, self.length)
        return np.where(on, self.height * np.sin(np.pi * x / self.length), 0.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        x, on = _inside(x, self.length)
        k = np.pi / self.length
        return np.where(on, self.height * k * np.cos(k * x), 0.0)


@dataclass(frozen=True)
class TrapezoidalBump(Road):
    """A trapezoidal (flat-topped) bump, optionally with rounded (half-cosine) ramps.

    Parameters
    ----------
    height : float
        Plateau height H, m (non-zero, ``|H|`` within :data:`validate.limits.HEIGHT_M`;
        negative for a dip).
    ramp_length : float
        Length of each ramp, R, m, within :data:`validate.limits.LENGTH_M`.
    plateau_length : float
        Length of the flat top, P, m, 0 or within the same limits (0 gives a triangle or a
        cosine hump).
    rounded : bool
        False: straight ramps (slope jumps at the four corners); True: half-cosine ramps
        ``H (1 − cos(π x / R)) / 2`` with a continuous slope.

    Notes
    -----
    Total length ``L = 2R + P``: up ramp on ``[0, R]``, plateau on ``[R, R+P]``, down ramp on
    ``[R+P, L]``.
    """

    height: float
    ramp_length: float
    plateau_length: float
    rounded: bool = False

    def __post_init__(self) -> None:
        h = check_finite("TrapezoidalBump", "height", self.height)
        if h == 0.0:
            msg = "TrapezoidalBump.height is 0 m; give a non-zero height (e.g. 0.05)"
            raise ModelError(msg)
        check_range(h, HEIGHT_M, "TrapezoidalBump.height", error=ModelError, signed=True)
        object.__setattr__(self, "height", h)
        r = check_positive("TrapezoidalBump", "ramp_length", self.ramp_length, "m")
        p = check_non_negative("TrapezoidalBump", "plateau_length", self.plateau_length, "m")
        check_range(r, LENGTH_M, "TrapezoidalBump.ramp_length", error=ModelError)
        check_range(p, LENGTH_M, "TrapezoidalBump.plateau_length", error=ModelError, zero=True)
        object.__setattr__(self, "ramp_length", r)
        object.__setattr__(self, "plateau_length", p)

    @property
    def length(self) -> float:
        """Total bump length 2R + P, m."""
        return 2.0 * self.ramp_length + self.plateau_length

    @property
    def extent(self) -> float:
        return self.length

    @property
    def end_height(self) -> float:
        return 0.0

    @property
    def max_step_length(self) -> float:
        shortest = self.ramp_length
        if self.plateau_length > 0.0:
            shortest = min(shortest, self.plateau_length)
        return shortest / 500.0

    @property
    def resolve_length(self) -> float:
        return self.length

    @property
    def breakpoints(self) -> tuple[float, ...]:
        r, p = self.ramp_length, self.plateau_length
        return tuple(sorted({0.0, r, r + p, 2 * r + p}))

    def _ramp(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height fraction and its derivative per unit ramp position u in [0, 1]."""
        if self.rounded:
            return 0.5 * (1.0 - np.cos(np.pi * u)), 0.5 * np.pi * np.sin(np.pi * u)
        return u, np.ones_like(u)

    def _shape(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        r, p = self.ramp_length, self.plateau_length
        up = np.clip(x / r, 0.0, 1.0)
        down = np.clip((2 * r + p - x) / r, 0.0, 1.0)
        fu, du = self._ramp(up)
        fd, dd = self._ramp(down)
        on_up = (x >= 0) & (x < r)
        on_down = (x > r + p) & (x <= 2 * r + p)
        frac = np.where(x < r + p, fu, fd)
        frac = np.where((x < 0) | (x > 2 * r + p), 0.0, frac)
        dfrac = np.where(on_up, du / r, 0.0) - np.where(on_down, dd / r, 0.0)
        return self.height * frac, self.height * dfrac

    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road height (m) at distances ``x`` (m)."""
        return self._shape(x)[0]

    def slope(self, x: np.ndarray) -> np.ndarray:
        return self._shape(x)[1]
