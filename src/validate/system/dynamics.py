"""What :func:`validate.model.simulate` needs of a model it did not build (a bond graph).

``validate.model`` never imports the packages that define such models; they hand over one of
two descriptions through :class:`DynamicModel.dynamics`:

- :class:`LinearDynamics`: a state space ``ẋ = A x + B ṙ``, ``y = C x + D ṙ`` driven by the road
  velocity under each wheel, in deviations from the static equilibrium. It is simulated with the
  exact first-order-hold solution of :mod:`validate.system.linear`, like the built-in models.
- :class:`HybridDynamics`: a right-hand side ``ẋ = f_m(x, ṙ)`` that is smooth on each *mode*
  ``m`` (a segment of every piecewise-linear curve, a tire in or out of contact), with guard
  functions that are positive while the state stays in its mode. It is integrated by an
  adaptive solver that stops at every guard crossing (:mod:`validate.model.hybrid_run`).

Both list their :class:`RoadInput` s: where each wheel is (distance behind the front axle) and
on which track, so the same road reaches each input at the right time.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np

from validate.system.linear import StateSpace

__all__ = [
    "DynamicModel",
    "HybridDynamics",
    "LinearDynamics",
    "PowerTerm",
    "RoadInput",
    "Solver",
]

Solver = Literal["auto", "DOP853", "Radau"]
"""Integrator of a hybrid model: ``auto`` picks Radau when the model is stiff for the run."""


@dataclass(frozen=True, kw_only=True)
class RoadInput:
    """One road input of a model: a flow source equal to the road's vertical velocity.

    Parameters
    ----------
    name : str
        Name of the input (the bond graph's Sf element).
    position : float
        Distance behind the front axle, m (>= 0): the road reaches it ``position / V`` later.
    track : {"left", "right"} or None
        The side of the car; None for an input that sees the road whichever track the bump
        lies under (a quarter car).
    """

    name: str
    position: float = 0.0
    track: Literal["left", "right"] | None = None


@dataclass(frozen=True, kw_only=True)
class PowerTerm:
    """A bilinear part of an output: ``c · ((e0 + y_e)(f0 + y_f) − e0 f0)``.

    Parameters
    ----------
    output : int
        Index of the output (in :attr:`LinearDynamics.outputs`) the term adds to.
    coefficient : float
        The factor c.
    effort_row, flow_row : int
        Rows of the state space whose outputs are the deviations ``y_e``, ``y_f`` of the effort
        and the flow from rest.
    effort_rest, flow_rest : float
        Effort ``e0`` and flow ``f0`` at rest, so that the term is the power's deviation from
        its value at rest.
    """

    output: int
    coefficient: float
    effort_row: int
    flow_row: int
    effort_rest: float
    flow_rest: float


@dataclass(frozen=True, kw_only=True, eq=False)
class LinearDynamics:
    """A linear model driven by road velocities, in deviations from its static equilibrium.

    Parameters
    ----------
    name : str
        Model name (recorded in ``df.attrs["model"]``).
    ss : StateSpace
        ``input_kind == "road_velocity"``, one input per :attr:`road_inputs`. Its first
        ``len(outputs)`` rows are the outputs' linear parts; any further rows are the efforts and
        flows that :attr:`power_terms` multiply.
    road_inputs : tuple of RoadInput
        Where each input column meets the road.
    outputs : tuple of str
        The output names, in order (the columns of a simulation).
    power_terms : tuple of PowerTerm
        Bilinear parts of outputs (power), empty for a purely linear output set.
    """

    name: str
    ss: StateSpace
    road_inputs: tuple[RoadInput, ...]
    outputs: tuple[str, ...]
    power_terms: tuple[PowerTerm, ...] = ()


class HybridDynamics(Protocol):
    """A nonlinear model that is smooth on each of finitely many modes.

    States are absolute (not deviations); :attr:`x_rest` is the static equilibrium, where a
    simulation starts, and :meth:`observe` returns the outputs' deviations from their values
    at rest. ``u`` is always the vector of road velocities, one per :attr:`road_inputs`.
    """

    @property
    def name(self) -> str:
        """Model name."""

    @property
    def states(self) -> tuple[str, ...]:
        """State names."""

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output names, in the order :meth:`observe` returns them."""

    @property
    def road_inputs(self) -> tuple[RoadInput, ...]:
        """The road inputs, in the order of ``u``."""

    @property
    def x_rest(self) -> np.ndarray:
        """The static equilibrium (state at rest on a flat road)."""

    @property
    def atol(self) -> np.ndarray:
        """Absolute tolerance per state for the integrator."""

    @property
    def rtol(self) -> float:
        """Relative tolerance of the integrator."""

    @property
    def solver(self) -> Solver:
        """The integrator to use, or ``auto``."""

    def mode(self, x: np.ndarray, u: np.ndarray) -> Hashable:
        """The mode the state ``x`` is in with inputs ``u``."""

    def rest_mode(self) -> Hashable:
        """The mode at :attr:`x_rest` on a flat road (zero road velocities)."""

    def rhs(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """``ẋ`` in ``mode`` (smooth in x and u, extended past the mode's guards)."""

    def jacobian(self, mode: Hashable) -> np.ndarray:
        """``∂ẋ/∂x`` in ``mode`` (constant: each mode is affine)."""

    def guards(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """Values that are positive while ``x`` stays in ``mode``; one crossing zero ends it."""

    def crossed(self, mode: Hashable, guard: int, x: np.ndarray, u: np.ndarray) -> Hashable:
        """The mode entered when ``guard`` crosses zero at ``x``."""

    def observe(self, x: np.ndarray, u: np.ndarray, mode: Hashable) -> np.ndarray:
        """Outputs for states ``x`` (n, N) and inputs ``u`` (m, N) in ``mode``: (p, N)."""


@runtime_checkable
class DynamicModel(Protocol):
    """A model :func:`validate.model.simulate` accepts besides the built-in parameter objects."""

    def dynamics(self) -> LinearDynamics | HybridDynamics:
        """Return the linear or the hybrid description of the model."""
