"""The :class:`BondGraph`: a checked, causally assigned and solved bond graph.

It is what :func:`~validate.bondgraph.load_bond_graph` returns. A linear graph gives its state
space (``validate.model.StateSpace``, driven by the road velocities, in deviations from rest); any
graph gives its readable state equations, its static equilibrium and, through ``dynamics()``,
the description :func:`validate.model.simulate` runs (the :class:`~validate.system.dynamics.
DynamicModel` protocol): :class:`~validate.system.dynamics.LinearDynamics` for a linear graph,
a :class:`~validate.bondgraph.hybrid.PiecewiseSystem` for a nonlinear one.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from validate.bondgraph.causality import Causality, assign_causality
from validate.bondgraph.equations import state_equations
from validate.bondgraph.expressions import LinearForm
from validate.bondgraph.hybrid import OutputMap, PiecewiseSystem, evaluation_order
from validate.bondgraph.parse import parse_document
from validate.bondgraph.rest import Equilibrium, equilibrium_of, hybrid_rest, linear_rest
from validate.bondgraph.spec import Element, GraphSpec
from validate.bondgraph.structure import Affine, Structure, build_structure
from validate.errors import ModelError
from validate.system.dynamics import DynamicModel, LinearDynamics, PowerTerm, RoadInput
from validate.system.linear import StateSpace
from validate.units import to_si

__all__ = ["BondGraph", "compile_graph"]

_CHANNEL_QUANTITY = {
    "acceleration": "acceleration",
    "flow": "velocity",
    "displacement": "displacement",
    "effort": "force",
}
"""The quantity of a measured channel (:mod:`validate.units`) that a graph quantity's kind is,
in a graph of translation (a vehicle's vertical motion)."""

_ATOL_VELOCITY = 1e-11
"""Absolute tolerance of a momentum state, per unit inertia (m/s)."""
_ATOL_DISPLACEMENT = 1e-12
"""Absolute tolerance of a displacement state (m or rad)."""


def _split(st: Structure, form: LinearForm) -> tuple[Affine, list[tuple[float, Affine, Affine]]]:
    """A form's linear part, and its power terms as (coefficient, effort, flow)."""
    linear = LinearForm(
        terms=tuple(t for t in form.terms if t[0].kind != "power"),
        constant=form.constant,
        text=form.text,
    )
    powers = []
    for q, c in form.terms:
        if q.kind == "power":
            effort = replace(q, kind="effort")
            flow = replace(q, kind="flow")
            powers.append((c, st.through(*st.quantity(effort)), st.through(*st.quantity(flow))))
    return st.form(linear), powers


def _stack(rows: list[Affine], st: Structure) -> Affine:
    n, m, k, w = len(st.states), len(st.road), len(st.constants), len(st.nonlinear)
    return Affine(
        x=np.array([r.x for r in rows]).reshape(len(rows), n),
        r=np.array([r.r for r in rows]).reshape(len(rows), m),
        c=np.array([r.c for r in rows]).reshape(len(rows), k),
        w=np.array([r.w for r in rows]).reshape(len(rows), w),
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class BondGraph:
    """A bond graph ready to simulate.

    Attributes
    ----------
    spec : GraphSpec
        The checked file.
    causality : Causality
        The causal assignment (SCAP).
    structure : Structure
        The solved junction structure.
    """

    spec: GraphSpec
    causality: Causality
    structure: Structure

    @property
    def name(self) -> str:
        """The graph's name (``[bond_graph] name``)."""
        return self.spec.name

    @property
    def title(self) -> str:
        """The graph's title."""
        return self.spec.title

    @property
    def parameters(self) -> Mapping[str, float]:
        """Parameter values, overrides applied."""
        return self.spec.parameters

    @property
    def set_parameters(self) -> dict[str, float]:
        """The parameters given as numbers (in the file or by an override): what
        :meth:`with_parameters` may pass on, unlike :attr:`parameters`, which also holds the
        values of those defined by an expression (``sensor_x = "a"``): passed on, those would
        no longer follow the parameters they are defined by."""
        raw = self.spec.document.get("parameters", {})
        return {
            name: value
            for name, value in self.spec.parameters.items()
            if name in self.spec.overrides or not isinstance(raw.get(name), str)
        }

    @property
    def states(self) -> tuple[str, ...]:
        """State names: ``p_I`` for each I, ``q_C`` for each C, in file order."""
        return self.structure.states

    @property
    def road_inputs(self) -> tuple[RoadInput, ...]:
        """The road inputs (Sf with ``input = "road"``), in file order."""
        return tuple(e.road for e in self.structure.road if e.road is not None)

    @property
    def outputs(self) -> tuple[str, ...]:
        """Declared output names."""
        return tuple(o.name for o in self.spec.outputs)

    def output_quantity(self, name: str) -> str | None:
        """The physical quantity of output ``name`` as :mod:`validate.units` names a channel's
        (``acceleration``, ``velocity``, ``displacement``, ``force``), when the output is one
        kind of graph quantity with coefficients ±1 (``acceleration:I3``,
        ``displacement:C6``, ``flow:s1 - flow:s2``); None for another combination, whose
        coefficients may carry units. A unit the file declares for the output decides
        (``{ value = "acceleration:Ip", unit = "rad/s^2" }``: an ``angular acceleration``; a
        pitch inertia's acceleration was taken for a vertical one)."""
        (output,) = (o for o in self.spec.outputs if o.name == name)
        if output.unit:
            return to_si(output.unit).quantity
        form = output.form
        kinds = {q.kind for q, _ in form.terms}
        if len(kinds) != 1 or any(abs(c) != 1.0 for _, c in form.terms):
            return None
        return _CHANNEL_QUANTITY.get(kinds.pop())

    @property
    def is_linear(self) -> bool:
        """True when no C or R has a curve and no C is unilateral."""
        return not self.structure.nonlinear

    @property
    def notes(self) -> tuple[str, ...]:
        """Causality notes (algebraic loops and how they are solved)."""
        return self.causality.notes

    def with_parameters(self, parameters: Mapping[str, Any]) -> BondGraph:
        """The same graph with more ``[parameters]`` replaced (everything re-derived: a
        parameter defined as an expression of a replaced one follows it)."""
        spec = parse_document(
            self.spec.document,
            source=self.spec.source,
            default_name=self.spec.name,
            parameters={**self.spec.overrides, **parameters},
        )
        return compile_graph(spec)

    def state_space(self) -> StateSpace:
        """The linear graph as ``ẋ = A x + B ṙ``, ``y = C x + D ṙ`` (deviations from rest).

        Returns
        -------
        StateSpace
            States :attr:`states`; inputs the road velocities (``input_kind =
            "road_velocity"``); outputs the declared outputs that are linear (a power output
            is a product and is left out).

        Raises
        ------
        ModelError
            For a nonlinear graph (a curve or a unilateral C).

        Notes
        -----
        ``A = G M⁻¹ N``, ``B = G M⁻¹ P_r`` with the junction-structure equations of
        :mod:`validate.bondgraph.structure`; a constant source (gravity) only moves the
        equilibrium, so it is not an input.
        """
        if not self.is_linear:
            names = ", ".join(e.name for e in self.structure.nonlinear)
            msg = (
                f"{self.spec.source}: {self.name!r} is nonlinear ({names}) and has no state "
                "space; simulate() integrates it"
            )
            raise ModelError(msg)
        st = self.structure
        rows = [(o.name, st.form(o.form)) for o in self.spec.outputs if not _has_power(o.form)]
        out = _stack([r for _, r in rows], st)
        return StateSpace(
            A=st.dx.x,
            B=st.dx.r,
            C=out.x,
            D=out.r,
            states=st.states,
            inputs=tuple(e.name for e in st.road),
            outputs=tuple(n for n, _ in rows),
            input_kind="road_velocity",
        )

    def rest_state_space(self) -> StateSpace:
        """The state matrices that hold about the static equilibrium: :meth:`state_space` for
        a linear graph; for a nonlinear one the affine mode at rest (each curve on its segment
        at the equilibrium, a unilateral C in contact), without outputs. Its eigenvalues are
        the small motions' modes about rest, e.g. the wheel hop the record's rate must
        resolve.

        Raises
        ------
        ModelError
            When the graph has no static equilibrium.
        """
        if self.is_linear:
            return self.state_space()
        system = self.dynamics()
        if not isinstance(system, PiecewiseSystem):
            msg = "internal error: a nonlinear graph without a piecewise system"
            raise ModelError(msg)
        maps = system.maps(system.rest_mode())
        n, m = maps.a.shape[0], len(self.structure.road)
        return StateSpace(
            A=maps.a,
            B=maps.b,
            C=np.zeros((0, n)),
            D=np.zeros((0, m)),
            states=self.structure.states,
            inputs=tuple(e.name for e in self.structure.road),
            outputs=(),
            input_kind="road_velocity",
        )

    def equations(self) -> tuple[str, ...]:
        """Readable state equations ``d(p_I3) = ...``, then definitions and loop equations."""
        loops = self.causality.notes if self.causality.arbitrary else ()
        return state_equations(self.spec, self.causality) + tuple(f"note: {n}" for n in loops)

    def effort_element(self, output: str) -> Element | None:
        """The C element whose effort the declared ``output`` is exactly (``effort:C11``), or
        None: what a tire-contact check needs to know of a graph's ``tire_force``."""
        for declared in self.spec.outputs:
            if declared.name != output:
                continue
            terms = declared.form.terms
            if len(terms) == 1 and terms[0][1] == 1.0 and terms[0][0].kind == "effort":
                name = terms[0][0].element
                return next(
                    (e for e in self.spec.elements if e.name == name and e.kind == "C"), None
                )
        return None

    def equilibrium(self) -> Equilibrium:
        """The static equilibrium (gravity and other constant sources; flat road)."""
        st = self.structure
        if self.is_linear:
            return equilibrium_of(st, linear_rest(st), np.zeros(0))
        system = self.dynamics()
        if not isinstance(system, PiecewiseSystem):
            msg = "internal error: a nonlinear graph without a piecewise system"
            raise ModelError(msg)
        maps = system.maps(system.rest_mode())
        w = maps.wx @ system.x_rest + maps.w0
        return equilibrium_of(st, system.x_rest, w)

    def dynamics(self) -> LinearDynamics | PiecewiseSystem:
        """What :func:`validate.model.simulate` runs (the DynamicModel protocol)."""
        return self._dynamics

    @cached_property
    def _dynamics(self) -> LinearDynamics | PiecewiseSystem:
        return self._linear() if self.is_linear else self._hybrid()

    def _linear(self) -> LinearDynamics:
        st = self.structure
        x0 = linear_rest(st)
        rows: list[Affine] = []
        extra: list[Affine] = []
        terms: list[PowerTerm] = []
        n_out = len(self.spec.outputs)
        for i, o in enumerate(self.spec.outputs):
            linear, powers = _split(st, o.form)
            rows.append(linear)
            for c, effort, flow in powers:
                rest = [float(a.x @ x0 + a.c @ st.u_c) for a in (effort, flow)]
                terms.append(
                    PowerTerm(
                        output=i,
                        coefficient=c,
                        effort_row=n_out + len(extra),
                        flow_row=n_out + len(extra) + 1,
                        effort_rest=rest[0],
                        flow_rest=rest[1],
                    )
                )
                extra += [effort, flow]
        out = _stack(rows + extra, st)
        names = self.outputs + tuple(f"helper{i}" for i in range(len(extra)))
        ss = StateSpace(
            A=st.dx.x,
            B=st.dx.r,
            C=out.x,
            D=out.r,
            states=st.states,
            inputs=tuple(e.name for e in st.road),
            outputs=names,
            input_kind="road_velocity",
        )
        return LinearDynamics(
            name=self.name,
            ss=ss,
            road_inputs=self.road_inputs,
            outputs=self.outputs,
            power_terms=tuple(terms),
        )

    def _hybrid(self) -> PiecewiseSystem:
        st = self.structure
        linear: list[Affine] = []
        powers: list[tuple[int, float, Affine, Affine]] = []
        for i, o in enumerate(self.spec.outputs):
            lin, pw = _split(st, o.form)
            linear.append(lin)
            powers += [(i, c, e, f) for c, e, f in pw]
        atol = np.array(
            [_ATOL_VELOCITY * e.value if e.kind == "I" else _ATOL_DISPLACEMENT for e in st.storage]
        )
        names = tuple(e.name for e in st.nonlinear)
        system = PiecewiseSystem(
            name=self.name,
            states=st.states,
            outputs=self.outputs,
            road_inputs=self.road_inputs,
            atol=atol,
            rtol=self.spec.rtol,
            solver=self.spec.solver,
            structure=st,
            output_map=OutputMap(linear=_stack(linear, st), powers=tuple(powers)),
            order=evaluation_order(st.v.w, names, self.spec.source),
        )
        x0 = hybrid_rest(system)
        u0 = np.zeros((len(st.road), 1))
        y0 = system.absolute(x0[:, None], u0, system.mode(x0, u0[:, 0]))[:, 0]
        return replace(system, x_rest=x0, y_rest=y0)


def _has_power(form: LinearForm) -> bool:
    return any(q.kind == "power" for q, _ in form.terms)


def compile_graph(spec: GraphSpec) -> BondGraph:
    """Assign causality to ``spec`` and solve its junction structure.

    Raises
    ------
    ModelError
        For a causal conflict, derivative causality, or a singular junction structure.
    """
    causality = assign_causality(spec)
    structure = build_structure(spec, causality)
    return BondGraph(spec=spec, causality=causality, structure=structure)


if TYPE_CHECKING:

    def _implements_the_protocol(graph: BondGraph) -> DynamicModel:
        return graph  # mypy checks that a BondGraph is a DynamicModel
