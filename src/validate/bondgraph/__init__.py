"""Bond-graph models: the seed thesis' modelling method (chapter 4) as files the tool reads.

A model is a TOML file of elements (Se, Sf, MSe, MSf, I, C, R, TF, GY, junctions 0 and 1),
bonds and outputs. Loading it checks every name and value, assigns causality by the sequential
causality assignment procedure (refusing causal conflicts and derivative causality), and solves
the junction structure once; the result simulates through :func:`validate.model.simulate`.

Public names::

    load_bond_graph(path, parameters=None)       BondGraph from a file or "builtin:NAME"
    parse_bond_graph(text_or_mapping, source=)   BondGraph from TOML text or a mapping
    builtin_bond_graph(name, parameters=None)    quarter-car, quarter-car-unilateral, full-car
    BUILTIN_MODELS                               their names and files
    BondGraph                                    .state_space(), .equations(), .equilibrium(),
                                                 .dynamics(), .with_parameters(), .notes
    Equilibrium, Causality                       results
"""

from __future__ import annotations

from validate.bondgraph.causality import Causality
from validate.bondgraph.graph import BondGraph
from validate.bondgraph.load import (
    BUILTIN_MODELS,
    BUILTIN_PREFIX,
    builtin_bond_graph,
    load_bond_graph,
    parse_bond_graph,
)
from validate.bondgraph.rest import Equilibrium

__all__ = [
    "BUILTIN_MODELS",
    "BUILTIN_PREFIX",
    "BondGraph",
    "Causality",
    "Equilibrium",
    "builtin_bond_graph",
    "load_bond_graph",
    "parse_bond_graph",
]
