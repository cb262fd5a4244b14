"""Causality: the sequential causality assignment procedure (SCAP) and its refusals.

For each bond, causality says which end sets the effort (the other end sets the flow; the
causal stroke is drawn at the end that receives the effort). The procedure (Karnopp, Margolis
& Rosenberg, "System Dynamics", §5.2; the seed thesis §4.1.3–4.1.4):

1. each source gets its required causality (Se, MSe set effort; Sf, MSf set flow), and the
   consequences are propagated: a 0-junction accepts exactly one bond that imposes its effort
   and imposes it on all the others; a 1-junction accepts exactly one bond that imposes its flow;
   a TF passes causality through, a GY inverts it;
2. each storage element in turn gets integral causality (an I receives effort and sets flow, a C
   receives flow and sets effort), propagated likewise;
3. each R still unassigned gets resistance causality (receives flow, sets effort), propagated;
   it closes an algebraic loop, which the linear solve handles and the notes report;
4. any bond still unassigned (a loop of junctions) gets an arbitrary causality, propagated.

A source or junction that must accept two conflicting assignments is a causal conflict; a
storage element forced into the opposite of integral causality is in derivative causality.
Both are refused with one :class:`~validate.errors.ModelError` line naming the junction or the
element and what imposes it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from validate.bondgraph.spec import Bond, GraphSpec
from validate.errors import ModelError

__all__ = ["Causality", "assign_causality"]


@dataclass(frozen=True, kw_only=True)
class Causality:
    """The causal assignment of every bond.

    Attributes
    ----------
    effort_from : tuple of str
        For each bond (in file order), the element or junction that sets its effort.
    resistance : tuple of str
        R elements in resistance causality (they set effort from flow); the other Rs are in
        conductance causality.
    arbitrary : tuple of str
        What SCAP steps 3–4 assigned by choice (Rs, or bonds ``A→B``): each closes an
        algebraic loop.
    notes : tuple of str
        Readable notes on the assignment.
    """

    effort_from: tuple[str, ...]
    resistance: tuple[str, ...]
    arbitrary: tuple[str, ...]
    notes: tuple[str, ...]

    def stroke_at(self, bond: Bond) -> str:
        """The end of ``bond`` that carries the causal stroke (the one receiving effort)."""
        return bond.other(self.effort_from[bond.index])


def _names(origin: frozenset[str]) -> str:
    items = sorted(origin)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


class _Scap:
    def __init__(self, spec: GraphSpec) -> None:
        self.spec = spec
        self.setter: list[str | None] = [None] * len(spec.bonds)
        self.origin: list[frozenset[str]] = [frozenset()] * len(spec.bonds)
        self.queue: deque[str] = deque()

    def fail(self, what: str) -> None:
        msg = f"{self.spec.source}: {what}"
        raise ModelError(msg)

    def junction_conflict(self, node: str, origin: frozenset[str], imposed: str) -> None:
        kind = self.spec.by_name[node].kind
        own = "effort" if kind == "0" else "flow" if kind == "1" else ""
        if kind not in ("0", "1"):
            self.fail(
                f"causal conflict at {kind} {node!r}: {_names(origin)} impose incompatible "
                "causality on it"
            )
        if imposed == own:
            self.fail(
                f"causal conflict at {kind}-junction {node!r}: {_names(origin)} both impose "
                f"its {own}"
            )
        self.fail(
            f"causal conflict at {kind}-junction {node!r}: {_names(origin)} impose {imposed} on "
            f"every bond and nothing imposes its {own}"
        )

    def set(self, bond: Bond, setter: str, origin: frozenset[str]) -> bool:
        """Assign ``setter`` to ``bond``; False if it already has the other one."""
        current = self.setter[bond.index]
        if current is not None:
            return current == setter
        self.setter[bond.index] = setter
        self.origin[bond.index] = origin
        self.queue.extend((bond.tail, bond.head))
        return True

    def propagate(self) -> None:
        while self.queue:
            node = self.queue.popleft()
            kind = self.spec.by_name[node].kind
            if kind in ("0", "1"):
                self.junction(node, kind)
            elif kind in ("TF", "GY"):
                self.two_port(node, kind)

    def junction(self, node: str, kind: str) -> None:
        bonds = self.spec.incident[node]
        mine = [b for b in bonds if self.setter[b.index] == node]
        theirs = [b for b in bonds if self.setter[b.index] not in (None, node)]
        free = [b for b in bonds if self.setter[b.index] is None]
        # 0-junction: exactly one bond imposes effort on it (theirs); 1-junction: exactly one
        # bond imposes flow on it, i.e. the junction sets that bond's effort (mine)
        strong, weak = (theirs, mine) if kind == "0" else (mine, theirs)
        strong_is = "effort" if kind == "0" else "flow"
        weak_is = "flow" if kind == "0" else "effort"
        if len(strong) > 1:
            self.junction_conflict(
                node, self.origin[strong[0].index] | self.origin[strong[1].index], strong_is
            )
        if len(strong) == 1:
            for b in free:
                self.set(b, node if kind == "0" else b.other(node), self.origin[strong[0].index])
        elif not free:
            origin = frozenset().union(*(self.origin[b.index] for b in weak))
            self.junction_conflict(node, origin, weak_is)
        elif len(free) == 1:
            origin = frozenset().union(*(self.origin[b.index] for b in weak))
            b = free[0]
            self.set(b, b.other(node) if kind == "0" else node, origin)

    def two_port(self, node: str, kind: str) -> None:
        b1, b2 = self.spec.incident[node]
        s1, s2 = self.setter[b1.index], self.setter[b2.index]
        origin = self.origin[b1.index] | self.origin[b2.index]
        if s1 is not None and s2 is not None:
            through = (s1 == node) != (s2 == node)
            if through != (kind == "TF"):
                self.junction_conflict(node, origin, "")
            return
        if s1 is None and s2 is None:
            return
        known, other = (b1, b2) if s1 is not None else (b2, b1)
        sets_known = self.setter[known.index] == node
        sets_other = not sets_known if kind == "TF" else sets_known
        self.set(other, node if sets_other else other.other(node), self.origin[known.index])

    def source(self, name: str, sets_effort: bool) -> None:
        bond = self.spec.incident[name][0]
        other = bond.other(name)
        if not self.set(bond, name if sets_effort else other, frozenset({name})):
            origin = self.origin[bond.index] | {name}
            imposed = "effort" if sets_effort else "flow"
            if self.spec.by_name[other].kind in ("0", "1", "TF", "GY"):
                self.junction_conflict(other, origin, imposed)
            self.fail(f"causal conflict on the bond {bond}: {_names(origin)} both impose {imposed}")
        self.propagate()

    def storage(self, name: str, kind: str) -> None:
        bond = self.spec.incident[name][0]
        other = bond.other(name)
        sets_effort = kind == "C"
        if not self.set(bond, name if sets_effort else other, frozenset({name})):
            imposed = "flow" if kind == "I" else "effort"
            state = "momentum" if kind == "I" else "displacement"
            hint = (
                "merge the rigidly joined inertias or put a compliance between them"
                if kind == "I"
                else "merge the parallel compliances or put a resistance or inertia between them"
            )
            self.fail(
                f"{kind} {name!r} is in derivative causality: {_names(self.origin[bond.index])} "
                f"imposes its {imposed} through {other!r}, so its {state} is not a state; {hint}"
            )
        self.propagate()


def assign_causality(spec: GraphSpec) -> Causality:
    """Assign causality to every bond of ``spec`` by SCAP (see the module docstring).

    Raises
    ------
    ModelError
        For a causal conflict (naming the junction and the sources) or a storage element in
        derivative causality (naming it and what imposes it).
    """
    scap = _Scap(spec)
    for e in spec.elements:
        if e.kind in ("Se", "MSe", "Sf", "MSf"):
            scap.source(e.name, sets_effort=e.kind in ("Se", "MSe"))
    for e in spec.elements:
        if e.kind in ("I", "C"):
            scap.storage(e.name, e.kind)
    arbitrary: list[str] = []
    notes: list[str] = []
    for e in spec.elements:
        bond = spec.incident[e.name][0]
        if e.kind == "R" and scap.setter[bond.index] is None:
            scap.set(bond, e.name, frozenset({e.name}))
            scap.propagate()
            arbitrary.append(e.name)
            notes.append(
                f"{e.name} had no causality imposed by sources or storage and was given "
                "resistance causality: it closes an algebraic loop, solved as one linear equation"
            )
    for bond in spec.bonds:
        if scap.setter[bond.index] is None:
            scap.set(bond, bond.tail, frozenset({bond.tail}))
            scap.propagate()
            arbitrary.append(str(bond))
            notes.append(
                f"bond {bond} closes a loop of junctions and was given causality arbitrarily: an "
                "algebraic loop, solved as one linear equation"
            )
    setter = [s if s is not None else "" for s in scap.setter]
    for e in spec.elements:
        if e.kind in ("0", "1", "TF", "GY"):
            scap.queue.append(e.name)
    scap.propagate()  # re-checks every junction and two-port on the final assignment
    resistance = tuple(
        e.name
        for e in spec.elements
        if e.kind == "R" and setter[spec.incident[e.name][0].index] == e.name
    )
    if not notes:
        notes.append("every storage element is in integral causality; no algebraic loop")
    return Causality(
        effort_from=tuple(setter),
        resistance=resistance,
        arbitrary=tuple(arbitrary),
        notes=tuple(notes),
    )
