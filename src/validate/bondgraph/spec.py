"""The checked content of a bond-graph file: elements, bonds, outputs, parameters.

Sign conventions (Karnopp, Margolis & Rosenberg, "System Dynamics", ch. 5):

- Each bond carries an effort ``e`` and a flow ``f``; its half-arrow points from its first to
  its second name, the direction of positive power ``e·f``.
- 0-junction: the efforts of its bonds are equal; the flows sum to zero, counted positive on
  bonds pointing in. 1-junction: the flows are equal; the efforts sum to zero likewise.
- A one-port's *own* effort is its bond's effort; its own flow is the bond's flow when the
  half-arrow points the natural way — out of a source (Se, Sf, MSe, MSf), into an I, C or R —
  and minus it otherwise. ``effort:X`` and ``flow:X`` are these own variables.
- I: ``ṗ = e``, ``f = p/m``. C: ``q̇ = f``, ``e = k q`` (or ``q/c``, or the curve ``e(q)``).
  R: ``e = r f`` (or the curve ``e(f)``). A source imposes its value on its own variable.
- TF (first bond in, second out): ``e1 = n e2``, ``f2 = n f1``. GY: ``e1 = r f2``, ``e2 = r f1``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

from validate.bondgraph.expressions import LinearForm
from validate.system.dynamics import RoadInput, Solver

__all__ = [
    "ELEMENT_KINDS",
    "JUNCTIONS",
    "ONE_PORTS",
    "SOURCES",
    "TWO_PORTS",
    "Bond",
    "Element",
    "ElementKind",
    "GraphSpec",
    "Output",
]

ElementKind = Literal["Se", "Sf", "MSe", "MSf", "I", "C", "R", "TF", "GY", "0", "1"]
ELEMENT_KINDS: tuple[ElementKind, ...] = (
    "Se",
    "Sf",
    "MSe",
    "MSf",
    "I",
    "C",
    "R",
    "TF",
    "GY",
    "0",
    "1",
)
SOURCES = frozenset({"Se", "Sf", "MSe", "MSf"})
ONE_PORTS = SOURCES | {"I", "C", "R"}
TWO_PORTS = frozenset({"TF", "GY"})
JUNCTIONS = frozenset({"0", "1"})


@dataclass(frozen=True, kw_only=True)
class Element:
    """One element or junction of the graph.

    Attributes
    ----------
    name : str
        Its name in the file.
    kind : ElementKind
        ``Se``, ``Sf``, ``MSe``, ``MSf``, ``I``, ``C``, ``R``, ``TF``, ``GY``, ``0``, ``1``.
    value : float
        Inertia (I), stiffness (C, also when given as a compliance), resistance (R), modulus
        (TF, GY) or the constant of a source; 0 where it does not apply.
    text : str
        The value as written, for equations (the compliance for a C given one).
    compliance : bool
        A C given by its compliance (``e = q/c``).
    curve : tuple of (float, float)
        Piecewise-linear effort vs own variable (q for C, f for R); empty if linear.
    unilateral : bool
        A C that only pushes: its effort is ``max(e(q), 0)``.
    road : RoadInput or None
        For an Sf with ``input = "road"``: where it meets the road.
    form : LinearForm or None
        For MSe/MSf: the value as a linear form of quantities.
    label : str
        Free text from the file.
    """

    name: str
    kind: ElementKind
    value: float = 0.0
    text: str = ""
    compliance: bool = False
    curve: tuple[tuple[float, float], ...] = ()
    unilateral: bool = False
    road: RoadInput | None = None
    form: LinearForm | None = None
    label: str = ""

    @property
    def nonlinear(self) -> bool:
        """True for a C or R with a curve, or a unilateral C."""
        return bool(self.curve) or self.unilateral


@dataclass(frozen=True, kw_only=True)
class Bond:
    """A power bond, half-arrow from ``tail`` to ``head``; ``index`` is its place in the list."""

    index: int
    tail: str
    head: str

    def other(self, name: str) -> str:
        """The element at the other end from ``name``."""
        return self.head if name == self.tail else self.tail

    def __str__(self) -> str:
        return f"{self.tail}→{self.head}"


@dataclass(frozen=True, kw_only=True)
class Output:
    """A declared output: its column name, its value as a linear form of quantities, and its
    SI unit when the file declares one (``""``: not declared)."""

    name: str
    form: LinearForm
    unit: str = ""


@dataclass(frozen=True, kw_only=True, eq=False)
class GraphSpec:
    """A bond-graph file, checked: names, types, values and connections.

    Attributes
    ----------
    name, title : str
        From ``[bond_graph]`` (the name defaults to the file's stem).
    source : str
        The file (or ``<string>``) that error messages name.
    parameters : mapping of str to float
        Resolved parameter values (overrides applied).
    elements : tuple of Element
        In the order of the file.
    bonds : tuple of Bond
        In the order of ``[bonds] list``.
    outputs : tuple of Output
        In the order of ``[outputs]``.
    solver : {"auto", "DOP853", "Radau"}
        Integrator for a nonlinear graph.
    rtol : float
        Its relative tolerance.
    document : mapping
        The parsed file, to rebuild the graph with other parameters.
    overrides : mapping of str to float
        The parameter values given instead of the file's (derived parameters follow them).
    """

    name: str
    title: str
    source: str
    parameters: Mapping[str, float]
    elements: tuple[Element, ...]
    bonds: tuple[Bond, ...]
    outputs: tuple[Output, ...]
    solver: Solver = "auto"
    rtol: float = 1e-10
    document: Mapping[str, Any] = field(default_factory=dict)
    overrides: Mapping[str, float] = field(default_factory=dict)

    @cached_property
    def by_name(self) -> Mapping[str, Element]:
        """Elements by name."""
        return {e.name: e for e in self.elements}

    @cached_property
    def incident(self) -> Mapping[str, tuple[Bond, ...]]:
        """The bonds at each element, in bond order."""
        found: dict[str, list[Bond]] = {e.name: [] for e in self.elements}
        for b in self.bonds:
            found[b.tail].append(b)
            found[b.head].append(b)
        return {k: tuple(v) for k, v in found.items()}

    def natural(self, name: str) -> float:
        """+1 if the bond of one-port ``name`` points the natural way, else −1 (see module)."""
        element = self.by_name[name]
        bond = self.incident[name][0]
        outward = bond.tail == name
        return 1.0 if outward == (element.kind in SOURCES) else -1.0

    def sign(self, junction: str, bond: Bond) -> float:
        """+1 for a bond pointing into ``junction``, −1 for one pointing out."""
        return 1.0 if bond.head == junction else -1.0
