"""The model the runs are compared with, whichever it is: the built-in quarter car of
``[vehicle]``, or the bond graph of ``[model] bond_graph``.

What a comparison needs to know of it beyond its simulation is here: its tire contact check
(the linear tire leaving the road puts a run outside the model's validity), which tire it has,
and its eigenvalues for the modal metrics. For a bond graph the contact check needs the
static load of its tire, read off the graph's equilibrium: the graph must declare an output
``tire_force`` that is the effort of one C element (``"effort:C11"``, as the built-in graphs
do). Without it the contact is not checked, and the run says so.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from validate.campaign.manifest import Manifest
from validate.errors import CampaignError
from validate.model import (
    LiftOff,
    QuarterCarParams,
    StateSpace,
    state_space,
    tire_lift_off,
    tire_lift_off_at,
    worst_tire,
)

__all__ = [
    "TIRE_OUTPUT",
    "cannot_pull",
    "eigen_model",
    "lift_off",
    "model_name",
    "model_parameters",
    "model_tire",
    "parameter_value",
    "quarter_car",
    "rest_model",
    "with_values",
]

TIRE_OUTPUT = "tire_force"
"""The output of a bond graph its tire contact is checked on (the effort of one C element);
a graph with several tires declares one per tire, ``tire_force_<corner>`` (the full car's
``tire_force_fl`` … ``tire_force_rr``)."""


def quarter_car(manifest: Manifest) -> QuarterCarParams:
    """The campaign's ``[vehicle]`` quarter car.

    Raises
    ------
    CampaignError
        When a ``[model] bond_graph`` campaign has none (``[vehicle]`` left out).
    """
    if manifest.quarter_car is None:
        msg = f"{manifest.path}: no quarter car here: [vehicle] is left out ([model] bond_graph)"
        raise CampaignError(msg)
    return manifest.quarter_car


def model_parameters(manifest: Manifest) -> Mapping[str, float]:
    """The compared model's parameters by name: ``[vehicle]``'s, or the bond graph's
    ``[parameters]`` (with ``[model.parameters]`` applied)."""
    graph = manifest.model.graph
    return manifest.vehicle if graph is None else graph.parameters


def parameter_value(model: Any, name: str) -> float:
    """Parameter ``name`` of the quarter car (a field) or of a bond graph (its parameters)."""
    if isinstance(model, QuarterCarParams):
        return float(getattr(model, name))
    return float(model.parameters[name])


def with_values(model: Any, values: Mapping[str, float]) -> Any:
    """The quarter car or bond graph ``model`` with the parameters ``values`` changed.

    Raises
    ------
    ModelError
        A value the model refuses (a negative mass, say).
    """
    if isinstance(model, QuarterCarParams):
        return replace(model, **values)
    return model.with_parameters(values)


def _tires(graph: Any) -> list[tuple[str, Any]]:
    """(output, C element) of each tire of ``graph``: its outputs ``tire_force`` and
    ``tire_force_<corner>`` that are exactly the effort of one C element."""
    names = [o.name for o in graph.spec.outputs]
    tires = []
    for name in names:
        if name == TIRE_OUTPUT or name.startswith(TIRE_OUTPUT + "_"):
            element = graph.effort_element(name)
            if element is not None:
                tires.append((name, element))
    return tires


def model_name(manifest: Manifest) -> str:
    """``quarter car``, or ``bond graph NAME``."""
    graph = manifest.model.graph
    return "quarter car" if graph is None else f"bond graph {graph.name}"


def model_tire(manifest: Manifest, frame: Any) -> str:
    """``unilateral`` when the simulation let the tire leave the road (the quarter car's
    unilateral tire, or a bond graph each of whose tires cannot pull: :func:`cannot_pull`),
    else ``linear``."""
    graph = manifest.model.graph
    if graph is None:
        return "unilateral" if frame.attrs.get("unilateral_tire") else "linear"
    tires = _tires(graph)
    if not tires:
        return "linear"
    rest = graph.equilibrium().efforts
    return "unilateral" if all(cannot_pull(e, rest[e.name]) for _, e in tires) else "linear"


def cannot_pull(tire: Any, static_effort: float) -> bool:
    """Whether the tire C's law never gives an effort of the other sign than at rest: it can
    leave the road, not pull the wheel down. ``unilateral = true``, or a ``curve`` whose
    points are all on the side of rest (zero allowed) and that is extrapolated away from the
    other side (the first and last segments' slopes, :mod:`validate.bondgraph.piecewise`).
    Was: only ``unilateral``, so a tire written as ``curve = [[-1, 0], [0, 0], [1, 150000]]``,
    which simulates the same contact loss, read as a linear tire lifting off."""
    if tire.unilateral:
        return True
    if not tire.curve or static_effort == 0.0:
        return False
    sign = math.copysign(1.0, static_effort)
    points = tire.curve
    efforts = [sign * e for _, e in points]
    (q0, e0), (q1, e1) = points[0], points[1]
    (qa, ea), (qb, eb) = points[-2], points[-1]
    first = sign * (e1 - e0) / (q1 - q0)  # the slope toward -inf
    last = sign * (eb - ea) / (qb - qa)  # toward +inf
    return min(efforts) >= 0.0 and first <= 0.0 and last >= 0.0


def lift_off(manifest: Manifest, frame: Any, warnings: list[str] | None = None) -> LiftOff:
    """Where the compared model's tire would leave the road in ``frame``.

    A bond graph's tires are its outputs ``tire_force`` or ``tire_force_<corner>``
    (:data:`TIRE_OUTPUT`); with several, the result is the worst tire's (the least margin to
    lift-off) with every tire in ``corners``, as the full car's. For a bond graph without a
    checkable tire output the result is empty and, when ``warnings`` is given, a warning says
    the contact was not checked.
    """
    graph = manifest.model.graph
    if graph is None:
        return tire_lift_off(frame, quarter_car(manifest))
    tires = [(name, e) for name, e in _tires(graph) if name in frame]
    if not tires:
        if warnings is not None:
            warnings.append(
                f"tire contact not checked: the bond graph {graph.name!r} declares no output "
                f'{TIRE_OUTPUT} = "effort:C..." (or {TIRE_OUTPUT}_<corner>) of its tire'
            )
        return LiftOff(intervals=(), peak_force=0.0, time_of_peak=0.0, static_load=0.0)
    return worst_tire(
        [
            tire_lift_off_at(
                frame,
                _static_load(graph, e.name),
                name,
                corner=name.removeprefix(TIRE_OUTPUT).lstrip("_"),
            )
            for name, e in tires
        ]
    )


@functools.lru_cache(maxsize=16)
def _static_load(graph: Any, tire: str) -> float:
    """|effort| of the tire C at the graph's equilibrium (solved once per graph: a run checks
    its contact up to three times)."""
    return abs(float(graph.equilibrium().efforts[tire]))


def rest_model(manifest: Manifest) -> StateSpace:
    """The compared model's state space about rest (:meth:`BondGraph.rest_state_space`: a
    nonlinear graph's mode at the static equilibrium), whose highest natural frequency a
    record's rate must resolve."""
    graph = manifest.model.graph
    if graph is None:
        return state_space(quarter_car(manifest))
    return graph.rest_state_space()


def eigen_model(manifest: Manifest) -> StateSpace | None:
    """The compared model's state space for its eigenvalues (None for a nonlinear graph:
    :func:`rest_model` is its mode at rest only)."""
    graph = manifest.model.graph
    return rest_model(manifest) if graph is None or graph.is_linear else None
