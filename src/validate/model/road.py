"""Road inputs: the road interface and the bump shapes.

Every road is a height profile ``h(x)`` over the distance ``x`` travelled by the wheel (m),
zero for ``x < 0``: distance 0 is where the wheel reaches the bump (time 0 of a simulation).
At a constant speed V (m/s — the internal unit; the public ``simulate`` takes km/h) the road
displacement and velocity under the wheel are ``r(t) = h(V t)`` and ``ṙ(t) = V h'(V t)``.
Measured profiles are in :mod:`validate.model.profile`, random roads in
:mod:`validate.model.random_road`; :data:`validate.model.roads.ROADS` maps the manifest's
``[road] type`` to the classes.

Each road declares its manifest keys as :class:`~validate.model.params.Parameter` metadata on
its dataclass fields (label, unit, bounds; the default is the field's), checked on
construction by :func:`check_declared`, and says in :meth:`Road.describe` what input it is.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from validate.errors import ModelError
from validate.limits import HEIGHT_M, LENGTH_M, Range, check_range
from validate.model.params import (
    Kind,
    Parameter,
    check_finite,
    check_non_negative,
    check_positive,
)

__all__ = ["HalfSineBump", "Road", "TrapezoidalBump", "check_declared", "declare"]

_KEY = "parameter"
"""Key of a road field's metadata that holds its :class:`Parameter`."""


def declare(
    quantity: str,
    symbol: str = "",
    unit: str = "",
    *,
    limit: Range | None = None,
    zero: bool = False,
    signed: bool = False,
    kind: Kind = "number",
    choices: tuple[str, ...] = (),
    uncertain: bool = True,
) -> dict[str, Parameter]:
    """Field metadata declaring a road parameter (see :class:`Parameter` for the arguments).

    ``height: float = field(metadata=declare("bump height", "H", "m", limit=HEIGHT_M))``: the
    name and the default come from the field.
    """
    parameter = Parameter(
        name="",
        quantity=quantity,
        symbol=symbol,
        unit=unit,
        limit=limit,
        zero=zero,
        signed=signed,
        kind=kind,
        choices=choices,
        uncertain=uncertain,
    )
    return {_KEY: parameter}


class Road(ABC):
    """The interface of every road input: a height profile over distance.

    A subclass implements the abstract members below; :attr:`max_distance`,
    :attr:`breakpoints`, :meth:`parameters` and :meth:`from_parameters` have defaults, and
    :meth:`displacement` and :meth:`velocity` follow from :meth:`elevation` and :meth:`slope`.
    A new road type is one such class and one line in :data:`validate.model.roads.ROADS`.
    """

    @property
    @abstractmethod
    def extent(self) -> float:
        """Distance (m) after which the height stays at :attr:`end_height`.

        The simulation integrates the road input up to ``extent`` (plus the wheelbase) and
        solves the rest as a constant input.
        """

    @property
    @abstractmethod
    def end_height(self) -> float:
        """Height after :attr:`extent`, m (0 for a bump)."""

    @property
    @abstractmethod
    def max_step_length(self) -> float:
        """Longest distance step (m) the simulation may take while the road varies, so that
        its shape is resolved."""

    @property
    @abstractmethod
    def resolve_length(self) -> float | None:
        """A length (m) the output sampling itself must resolve with ten samples (the bump
        length), or None when any sampling will do."""

    @property
    def max_distance(self) -> float:
        """Longest distance the road is defined over (m): unlimited unless overridden."""
        return math.inf

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Distances (m) where the slope jumps; integrators stop there. None by default."""
        return ()

    @abstractmethod
    def elevation(self, x: np.ndarray) -> np.ndarray:
        """Road height h(x) at distances ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            Distances travelled by the wheel, m (0 where it reaches the road feature).

        Returns
        -------
        numpy.ndarray
            Heights, m, zero for ``x < 0``.
        """

    @abstractmethod
    def slope(self, x: np.ndarray) -> np.ndarray:
        """Road slope dh/dx at distances ``x`` (m), zero for ``x < 0``."""

    def displacement(self, t: np.ndarray, *, speed: float) -> np.ndarray:
        """Road displacement r(t) = h(V t) under the wheel, m (speed V in m/s)."""
        return self.elevation(speed * np.asarray(t, dtype=float))

    def velocity(self, t: np.ndarray, *, speed: float) -> np.ndarray:
        """Road velocity ṙ(t) = V h'(V t) under the wheel, m/s (speed V in m/s)."""
        return speed * self.slope(speed * np.asarray(t, dtype=float))

    @classmethod
    @abstractmethod
    def describe(cls) -> str:
        """What input this road type is, as plain text for the report's method section.

        Returns
        -------
        str
            One or two sentences with the equation, naming every parameter of
            :meth:`parameters` by its symbol (or, without one, its quantity).
        """

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """The manifest keys of this road type, in order.

        Returns
        -------
        tuple of Parameter
            By default the dataclass fields declared with :func:`declare`, named after the
            field and with its default (None: required).
        """
        if not dataclasses.is_dataclass(cls):
            return ()
        return tuple(
            f.metadata[_KEY].declared_by(f) for f in dataclasses.fields(cls) if _KEY in f.metadata
        )

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> Road:
        """Build the road from checked manifest values.

        Parameters
        ----------
        values : mapping
            A value for some or all of :meth:`parameters` (missing ones take their default);
            a ``file`` parameter is given as the resolved path.

        Returns
        -------
        Road
            By default ``cls(**values)``.
        """
        return cls(**values)


def check_declared(road: Road) -> None:
    """Check and normalise the declared numbers and integers of a dataclass road in place.

    A number must be finite, > 0 (>= 0 with ``zero``; non-zero of either sign with
    ``signed``) and within ``limit``; an integer must be >= 0 (> 0 without ``zero``).
    Flags, choices and files are the class's to check.

    Raises
    ------
    ModelError
        ``"<Class>.<name> must be ..."``, naming the value found.
    """
    owner = type(road).__name__
    for p in type(road).parameters():
        value = getattr(road, p.name)
        if p.kind == "number":
            value = _number(owner, p, value)
        elif p.kind == "integer":
            value = _integer(owner, p, value)
        object.__setattr__(road, p.name, value)


def _number(owner: str, p: Parameter, value: Any) -> float:
    what = f"{owner}.{p.name}"
    if isinstance(value, bool):
        msg = f"{what} must be a number, got {value!r}"
        raise ModelError(msg)
    if p.signed:
        x = check_finite(owner, p.name, value)
        if x == 0.0 and not p.zero:
            msg = f"{what} is 0 {p.unit}; give a non-zero {p.quantity}".replace("  ", " ")
            raise ModelError(msg)
    elif p.zero:
        x = check_non_negative(owner, p.name, value, p.unit)
    else:
        x = check_positive(owner, p.name, value, p.unit)
    if p.limit is not None:
        check_range(x, p.limit, what, error=ModelError, zero=p.zero, signed=p.signed)
    return x


def _integer(owner: str, p: Parameter, value: Any) -> int:
    lowest = 0 if p.zero else 1
    try:
        n = operator.index(value)
    except TypeError:
        n = None
    if isinstance(value, bool) or n is None or n < lowest:
        msg = f"{owner}.{p.name} must be an integer >= {lowest}, got {value!r}"
        raise ModelError(msg)
    return n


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

    height: float = field(metadata=declare("bump height", "H", "m", limit=HEIGHT_M, signed=True))
    length: float = field(metadata=declare("bump length", "L", "m", limit=LENGTH_M))

    def __post_init__(self) -> None:
        check_declared(self)

    @classmethod
    def describe(cls) -> str:
        return (
            "A half-sine bump of height H and length L (seed eq. 5.1/5.2): "
            "h(x) = H sin(πx/L) for 0 ≤ x ≤ L and 0 elsewhere, so at speed V "
            "r(t) = H sin(πVt/L) for 0 ≤ t ≤ L/V."
        )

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

    height: float = field(metadata=declare("plateau height", "H", "m", limit=HEIGHT_M, signed=True))
    ramp_length: float = field(metadata=declare("ramp length", "R", "m", limit=LENGTH_M))
    plateau_length: float = field(
        metadata=declare("plateau length", "P", "m", limit=LENGTH_M, zero=True)
    )
    rounded: bool = field(default=False, metadata=declare("rounded ramps", kind="flag"))

    def __post_init__(self) -> None:
        check_declared(self)

    @classmethod
    def describe(cls) -> str:
        return (
            "A trapezoidal bump of height H: a ramp of length R up, a plateau of length P, "
            "a ramp of length R down (total length 2R + P), r(t) = h(Vt) at speed V. The "
            "ramps are straight, or with rounded ramps half-cosines H(1 − cos(πx/R))/2 with "
            "a continuous slope."
        )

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
