"""A bond graph described as lines of text, for ``validate model check`` (the caller prints)."""

from __future__ import annotations

from validate.bondgraph.graph import BondGraph

__all__ = ["summary_lines"]


def summary_lines(graph: BondGraph) -> list[str]:
    """Name and title, states, road inputs, outputs, parameters, the causality notes, the state
    equations and the static equilibrium of the storage elements.

    Returns
    -------
    list of str
        One line each; sections start with their name and a colon.
    """
    spec = graph.spec
    lines = [
        f"bond graph {graph.name!r}: {graph.title or '(no title)'} ({spec.source})",
        f"  {len(spec.elements)} elements and junctions, {len(spec.bonds)} bonds; "
        + (
            "linear: state space, exact solution"
            if graph.is_linear
            else "nonlinear: adaptive solver"
        ),
        f"states ({len(graph.states)}): {', '.join(graph.states)}",
        "road inputs: "
        + (
            ", ".join(
                f"{r.name} ({r.position:g} m behind the front axle"
                + (f", {r.track} track)" if r.track else ")")
                for r in graph.road_inputs
            )
            if graph.road_inputs
            else "none"
        ),
        f"outputs: {', '.join(graph.outputs)}",
        "parameters: " + ", ".join(f"{k} = {v:g}" for k, v in graph.parameters.items()),
        "causality:",
        *(f"  {note}" for note in graph.notes),
        "state equations (deviations from rest):",
        *(f"  {line}" for line in graph.equations()),
    ]
    rest = graph.equilibrium()
    stored = {
        k: v
        for k, v in rest.efforts.items()
        if any(e.name == k and e.kind == "C" for e in spec.elements)
    }
    if stored:
        lines.append("at rest: " + ", ".join(f"effort of {k} = {v:.6g}" for k, v in stored.items()))
    return lines
