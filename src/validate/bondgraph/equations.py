"""Readable state equations, read off the causal graph as the thesis' appendix writes them.

Each bond's effort is written by the end that sets it and its flow by the other end (see
:mod:`.causality`): a source by its name, an I's flow as ``p_I/m``, a C's effort as ``k*q_C``,
an R's effort as ``r*f`` (or flow ``e/r``), a 0-junction's effort as that of its one
effort-imposing bond and the flow it gives back as the signed sum of the others, a 1-junction
dually, a TF ``e1 = n*e2``, ``f2 = n*f1``, a GY ``e1 = r*f2``, ``e2 = r*f1``. The state
equations are ``d(p_I) = e`` and ``d(q_C) = f``. For the seed's quarter car this gives its
appendix, up to the names and the sign of the displacement states::

    d(p_I3) = SE2 + K6*q_C6 + R7*(p_I9/M9 - p_I3/M3)

A variable met again while it is being written closes an algebraic loop: it is kept as a
symbol and defined by an implicit equation of its own.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from validate.bondgraph.causality import Causality
from validate.bondgraph.expressions import Quantity
from validate.bondgraph.spec import Bond, Element, GraphSpec
from validate.bondgraph.structure import state_name

__all__ = ["state_equations"]

_SIMPLE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z|[0-9.]+(e[+-]?[0-9]+)?\Z")


@dataclass(frozen=True)
class _Sym:
    name: str


@dataclass(frozen=True)
class _Scaled:
    factor: str
    expr: _Ex
    divide: bool


@dataclass(frozen=True)
class _Sum:
    terms: tuple[tuple[int, _Ex], ...]


_Ex = _Sym | _Scaled | _Sum


def _add(*signed: tuple[int, _Ex]) -> _Ex:
    terms: list[tuple[int, _Ex]] = []
    for s, e in signed:
        if isinstance(e, _Sum):
            terms += [(s * t, x) for t, x in e.terms]
        else:
            terms.append((s, e))
    return terms[0][1] if len(terms) == 1 and terms[0][0] == 1 else _Sum(tuple(terms))


def _neg(e: _Ex) -> _Ex:
    return _add((-1, e))


def _sign(s: float, e: _Ex) -> _Ex:
    return e if s > 0 else _neg(e)


def _scale(factor: str, e: _Ex, *, divide: bool = False) -> _Ex:
    if not _SIMPLE.match(factor):
        factor = f"({factor})"
    if isinstance(e, _Sum) and len(e.terms) == 1:
        s, inner = e.terms[0]
        return _add((s, _Scaled(factor, inner, divide)))
    return _Scaled(factor, e, divide)


def _render(e: _Ex) -> str:
    if isinstance(e, _Sym):
        return e.name
    if isinstance(e, _Scaled):
        inner = _render(e.expr)
        if isinstance(e.expr, _Sum) or (e.divide and isinstance(e.expr, _Scaled)):
            inner = f"({inner})"
        return f"{inner}/{e.factor}" if e.divide else f"{e.factor}*{inner}"
    if not e.terms:
        return "0"
    parts = []
    for i, (s, x) in enumerate(e.terms):
        text = _render(x)
        if isinstance(x, _Sum):
            text = f"({text})"
        parts.append(
            ("-" if s < 0 else "") + text if i == 0 else (" - " if s < 0 else " + ") + text
        )
    return "".join(parts)


class _Walk:
    def __init__(self, spec: GraphSpec, causality: Causality) -> None:
        self.spec = spec
        self.setter = causality.effort_from
        self.memo: dict[tuple[str, int], _Ex] = {}
        self.active: set[tuple[str, int]] = set()
        self.loops: set[tuple[str, int]] = set()
        self.defs: dict[str, _Ex] = {}

    def label(self, key: tuple[str, int]) -> str:
        bond = self.spec.bonds[key[1]]
        for end in (bond.head, bond.tail):
            if self.spec.by_name[end].kind in ("I", "C", "R", "Se", "Sf", "MSe", "MSf"):
                return f"{key[0]}_{end}"
        return f"{key[0]}[{bond}]"

    def var(self, key: tuple[str, int], compute: Callable[[], _Ex]) -> _Ex:
        if key in self.memo:
            return self.memo[key]
        if key in self.active or key in self.loops:
            self.loops.add(key)
            return _Sym(self.label(key))
        self.active.add(key)
        ex = compute()
        self.active.discard(key)
        if key in self.loops:
            self.defs[self.label(key)] = ex
            ex = _Sym(self.label(key))
        self.memo[key] = ex
        return ex

    def effort(self, b: Bond) -> _Ex:
        return self.var(("e", b.index), lambda: self._effort(b))

    def flow(self, b: Bond) -> _Ex:
        return self.var(("f", b.index), lambda: self._flow(b))

    def _effort(self, b: Bond) -> _Ex:
        node = self.setter[b.index]
        e = self.spec.by_name[node]
        bonds = self.spec.incident[node]
        if e.kind in ("Se", "MSe"):
            return _Sym(node)
        if e.kind == "C":
            q = _Sym(state_name(e))
            if e.curve:
                return _Sym(f"{e.text}({q.name})")
            if e.unilateral:
                return _Sym(f"max({_render(_scale(e.text, q, divide=e.compliance))}, 0)")
            return _scale(e.text, q, divide=True) if e.compliance else _scale(e.text, q)
        if e.kind == "R":
            own = _sign(self.spec.natural(node), self.flow(b))
            return _Sym(f"{e.text}({_render(own)})") if e.nonlinear else _scale(e.text, own)
        if e.kind == "0":
            strong = next(x for x in bonds if self.setter[x.index] != node)
            return self.effort(strong)
        if e.kind == "1":
            sb = self.spec.sign(node, b)
            return _add(
                *((-int(sb * self.spec.sign(node, x)), self.effort(x)) for x in bonds if x != b)
            )
        port1, port2 = self._ports(e)
        if e.kind == "TF":
            return (
                _scale(e.text, self.effort(port2))
                if b == port1
                else _scale(e.text, self.effort(port1), divide=True)
            )
        return _scale(e.text, self.flow(port2 if b == port1 else port1))

    def _flow(self, b: Bond) -> _Ex:
        node = b.other(self.setter[b.index])
        e = self.spec.by_name[node]
        bonds = self.spec.incident[node]
        sigma = self.spec.natural(node) if e.kind not in ("0", "1", "TF", "GY") else 1.0
        if e.kind in ("Sf", "MSf"):
            return _sign(sigma, _Sym(node))
        if e.kind == "I":
            return _sign(sigma, _scale(e.text, _Sym(state_name(e)), divide=True))
        if e.kind == "R":
            if e.nonlinear:
                return _sign(sigma, _Sym(f"{e.text}_inverse({_render(self.effort(b))})"))
            return _sign(sigma, _scale(e.text, self.effort(b), divide=True))
        if e.kind == "1":
            strong = next(x for x in bonds if self.setter[x.index] == node)
            return self.flow(strong)
        if e.kind == "0":
            sb = self.spec.sign(node, b)
            return _add(
                *((-int(sb * self.spec.sign(node, x)), self.flow(x)) for x in bonds if x != b)
            )
        port1, port2 = self._ports(e)
        if e.kind == "TF":
            return (
                _scale(e.text, self.flow(port1))
                if b == port2
                else _scale(e.text, self.flow(port2), divide=True)
            )
        return _scale(e.text, self.effort(port1 if b == port2 else port2), divide=True)

    def _ports(self, e: Element) -> tuple[Bond, Bond]:
        b1, b2 = self.spec.incident[e.name]
        return (b1, b2) if b1.head == e.name else (b2, b1)

    def quantity(self, q: Quantity) -> _Ex:
        e = self.spec.by_name[q.element]
        b = self.spec.incident[q.element][0]
        if q.kind in ("displacement", "momentum"):
            return _Sym(state_name(e))
        if q.kind == "effort":
            return self.effort(b)
        if q.kind == "acceleration":
            return _scale(e.text, self.effort(b), divide=True)
        own = 1.0 if e.kind == "1" else self.spec.natural(q.element)
        return _sign(own, self.flow(b))


def _definition(walk: _Walk, e: Element) -> str | None:
    if e.road is not None:
        side = f", {e.road.track} track" if e.road.track else ""
        where = f"{e.road.position:g} m behind the front axle{side}"
        return f"{e.name} = road velocity under the wheel, {where}"
    if e.kind in ("Se", "Sf"):
        return f"{e.name} = {e.text}"
    if e.form is not None:
        text = e.form.text
        for q, _ in e.form.terms:
            text = re.sub(
                rf"\b{q.kind}\s*:\s*{q.element}\b", f"({_render(walk.quantity(q))})", text
            )
        return f"{e.name} = {text}"
    if e.curve:
        points = ", ".join(f"({x:g}, {y:g})" for x, y in e.curve)
        var = "q" if e.kind == "C" else "f"
        clip = ", clipped at 0 (unilateral)" if e.unilateral else ""
        return f"{e.text}({var}) = piecewise linear through {points}, extrapolated linearly{clip}"
    if e.unilateral:
        return f"{e.name} is unilateral: its effort is never negative (it only pushes)"
    return None


def state_equations(spec: GraphSpec, causality: Causality) -> tuple[str, ...]:
    """The state equations ``d(state) = ...``, then the sources' and laws' definitions and any
    algebraic loop's implicit equation, as text."""
    walk = _Walk(spec, causality)
    lines = []
    for e in spec.elements:
        if e.kind not in ("I", "C"):
            continue
        b = spec.incident[e.name][0]
        rhs = walk.effort(b) if e.kind == "I" else _sign(spec.natural(e.name), walk.flow(b))
        lines.append(f"d({state_name(e)}) = {_render(rhs)}")
    for e in spec.elements:
        text = _definition(walk, e)
        if text:
            lines.append(text)
    for name, ex in walk.defs.items():
        lines.append(f"{name} = {_render(ex)}    (algebraic loop, solved as one linear equation)")
    return tuple(lines)
