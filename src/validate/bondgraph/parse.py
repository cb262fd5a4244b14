"""Read a bond-graph file (TOML) into a checked :class:`~validate.bondgraph.spec.GraphSpec`.

The file has the sections ``[bond_graph]`` (name, title, and for nonlinear graphs ``solver`` and
``rtol``), ``[parameters]`` (numbers, or expressions over other parameters), ``[elements]``,
``[bonds] list = [[from, to], ...]`` and ``[outputs]`` (``name = "KIND:ELEMENT"`` or a linear
form of such quantities). Every refusal is one :class:`~validate.errors.ModelError` line that
starts with the file's name and names the culprit.
"""

from __future__ import annotations

import keyword
import re
import tomllib
from collections.abc import Mapping
from typing import Any, NoReturn

from validate.bondgraph.elements import parse_element
from validate.bondgraph.expressions import (
    GRAVITY,
    ExpressionError,
    Quantity,
    evaluate,
    linear_form,
    parameter_names,
)
from validate.bondgraph.spec import (
    JUNCTIONS,
    ONE_PORTS,
    TWO_PORTS,
    Bond,
    Element,
    GraphSpec,
    Output,
)
from validate.errors import ModelError
from validate.limits import MAX_NAME_LENGTH
from validate.units import to_si

__all__ = ["RESERVED_OUTPUTS", "parse_document", "parse_text"]

_SECTIONS = ("bond_graph", "parameters", "elements", "bonds", "outputs")
_HEADER_KEYS = ("name", "title", "solver", "rtol")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_LINE = re.compile(r"line (\d+)")
RESERVED_OUTPUTS = frozenset({"time", "speed_kmh"})
"""Column names an output may not take (the simulation's own columns)."""


def _fail(source: str, what: str) -> NoReturn:
    msg = f"{source}: {what}"
    raise ModelError(msg)


def parse_text(text: str, source: str) -> dict[str, Any]:
    """Parse TOML text; a syntax error or a name defined twice becomes one ModelError line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        reason = str(exc)
        if "overwrite" in reason or "already" in reason:
            line = _LINE.search(reason)
            where = f" at line {line.group(1)}" if line else ""
            _fail(source, f"duplicate name{where}: a key is defined twice ({reason})")
        _fail(source, f"not valid TOML: {reason}")


def _check_name(source: str, what: str, name: str) -> None:
    if not _NAME.match(name) or keyword.iskeyword(name) or len(name) > MAX_NAME_LENGTH:
        _fail(
            source,
            f"{what} name {name!r} must be a letter or _ then letters, digits or _ "
            f"(at most {MAX_NAME_LENGTH} characters, not a Python keyword)",
        )


def _parameters(source: str, table: Any, overrides: Mapping[str, Any] | None) -> dict[str, float]:
    """Resolve ``[parameters]`` (numbers or expressions over each other), overrides applied."""
    if not isinstance(table, Mapping):
        _fail(source, f"[parameters] must be a table, got {table!r}")
    raw: dict[str, Any] = dict(table)
    for name in raw:
        _check_name(source, "parameter", name)
        if name == GRAVITY:
            _fail(source, f"duplicate name: parameter {GRAVITY!r} is standard gravity, 9.80665")
    for name, value in (overrides or {}).items():
        if name not in raw:
            known = ", ".join(raw) or "none"
            _fail(source, f"unknown parameter {name!r} to override (parameters: {known})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            _fail(source, f"override of {name!r} must be a number, got {value!r}")
        raw[name] = float(value)
    resolved: dict[str, float] = {}
    visiting: list[str] = []

    def resolve(name: str) -> float:
        if name in resolved:
            return resolved[name]
        if name in visiting:
            cycle = " -> ".join([*visiting[visiting.index(name) :], name])
            _fail(source, f"parameters refer to each other in a cycle: {cycle}")
        visiting.append(name)
        value = raw[name]
        try:
            if isinstance(value, str):
                for dep in sorted(parameter_names(value)):
                    if dep not in raw:
                        known = ", ".join(raw)
                        _fail(source, f"parameter {name!r}: unknown parameter {dep!r} ({known})")
                    resolve(dep)
            resolved[name] = evaluate(value, resolved)
        except ExpressionError as exc:
            _fail(source, f"parameter {name!r}: {exc}")
        visiting.pop()
        return resolved[name]

    for name in raw:
        resolve(name)
    return {name: resolved[name] for name in raw}


def _bonds(source: str, table: Any, names: Mapping[str, Element]) -> tuple[Bond, ...]:
    if not isinstance(table, Mapping) or set(table) != {"list"}:
        _fail(source, "[bonds] must hold exactly one key, list = [[from, to], ...]")
    items = table["list"]
    if not isinstance(items, list):
        _fail(source, f"[bonds] list must be a list of [from, to] pairs, got {items!r}")
    bonds = []
    for i, pair in enumerate(items):
        if not (
            isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)
        ):
            _fail(source, f"bond {i + 1} must be a pair of element names [from, to], got {pair!r}")
        for end in pair:
            if end not in names:
                _fail(
                    source,
                    f"bond {i + 1} {pair!r} names {end!r}, which [elements] does not declare",
                )
        if pair[0] == pair[1]:
            _fail(source, f"bond {i + 1} joins {pair[0]!r} to itself")
        bonds.append(Bond(index=i, tail=pair[0], head=pair[1]))
    return tuple(bonds)


def _topology(source: str, elements: tuple[Element, ...], bonds: tuple[Bond, ...]) -> None:
    """Each one-port has one bond, each TF/GY one in and one out, each junction two or more."""
    at: dict[str, list[Bond]] = {e.name: [] for e in elements}
    for b in bonds:
        at[b.tail].append(b)
        at[b.head].append(b)
    for e in elements:
        mine = at[e.name]
        if not mine:
            what = "junction" if e.kind in JUNCTIONS else "element"
            _fail(source, f"{what} {e.name!r} is not connected: no bond reaches it")
        if e.kind in JUNCTIONS and len(mine) < 2:
            _fail(source, f"junction {e.name!r} has 1 bond; a {e.kind}-junction joins two or more")
        if e.kind in ONE_PORTS and len(mine) != 1:
            _fail(source, f"element {e.name!r} has {len(mine)} bonds; a {e.kind} has exactly one")
        if e.kind in TWO_PORTS:
            ins = sum(b.head == e.name for b in mine)
            if len(mine) != 2 or ins != 1:
                _fail(
                    source,
                    f"{e.kind} {e.name!r} needs two bonds, one pointing in (port 1) and one "
                    f"out (port 2); it has {len(mine)} with {ins} pointing in",
                )
    parts = _parts(elements, bonds)
    if len(parts) > 1:  # a part joined to nothing else is moved by nothing (or is a 2nd model)
        main, *rest = sorted(parts, key=len, reverse=True)
        loose = "; ".join(", ".join(sorted(part)) for part in rest)
        _fail(
            source,
            f"the graph falls apart into {len(parts)} parts joined by no bond: {loose} "
            f"{'is' if len(rest) == 1 else 'are'} not joined to {', '.join(sorted(main)[:4])}"
            f"{', ...' if len(main) > 4 else ''} (one graph is one system)",
        )


def _parts(elements: tuple[Element, ...], bonds: tuple[Bond, ...]) -> list[set[str]]:
    """The connected parts of the graph (elements and junctions joined by bonds)."""
    links: dict[str, set[str]] = {e.name: set() for e in elements}
    for b in bonds:
        links[b.tail].add(b.head)
        links[b.head].add(b.tail)
    parts: list[set[str]] = []
    seen: set[str] = set()
    for name in links:
        if name in seen:
            continue
        part, todo = set(), [name]
        while todo:
            here = todo.pop()
            if here not in part:
                part.add(here)
                todo.extend(links[here] - part)
        seen |= part
        parts.append(part)
    return parts


_QUANTITY_OF = {
    "displacement": ("C",),
    "momentum": ("I",),
    "acceleration": ("I",),
}


def check_quantity(source: str, where: str, q: Quantity, names: Mapping[str, Element]) -> None:
    """Refuse a quantity that names an unknown element or one that does not have it."""
    element = names.get(q.element)
    if element is None:
        _fail(source, f"{where}: {q} names {q.element!r}, which [elements] does not declare")
    kinds = _QUANTITY_OF.get(q.kind)
    if kinds is not None and element.kind not in kinds:
        _fail(
            source,
            f"{where}: {q}: {q.kind} belongs to a {kinds[0]}; {q.element} is a {element.kind}",
        )
    junction = {"effort": "0", "flow": "1"}.get(q.kind)
    if element.kind in JUNCTIONS and element.kind != junction:
        _fail(
            source,
            f"{where}: {q}: a {element.kind}-junction has no common {q.kind}; "
            f"name one of its elements instead",
        )
    if element.kind in TWO_PORTS:
        _fail(source, f"{where}: {q}: a {element.kind} has two ports; name an element beside it")
    if q.kind == "power" and element.kind in JUNCTIONS:
        _fail(source, f"{where}: {q}: a junction has no power; name one of its elements")


def _outputs(
    source: str, table: Any, values: Mapping[str, float], names: Mapping[str, Element]
) -> tuple[Output, ...]:
    if not isinstance(table, Mapping):
        _fail(source, f'[outputs] must be a table of name = "KIND:ELEMENT", got {table!r}')
    outputs = []
    for name, entry in table.items():
        if name in RESERVED_OUTPUTS:
            _fail(source, f"duplicate name: output {name!r} is a column every simulation has")
        text, unit = _output_entry(source, name, entry)
        try:
            form = linear_form(text, values)
        except ExpressionError as exc:
            _fail(source, f"output {name!r}: {exc}")
        if not form.terms:
            _fail(source, f"output {name!r} = {text!r} names no quantity (KIND:ELEMENT)")
        for q, _ in form.terms:
            check_quantity(source, f"output {name!r}", q, names)
        outputs.append(Output(name=name, form=form, unit=unit))
    return tuple(outputs)


def _output_entry(source: str, name: str, entry: Any) -> tuple[str, str]:
    """An output's linear form (text) and its declared SI unit ("" when not declared): from
    ``name = "KIND:ELEMENT"`` or ``name = { value = "KIND:ELEMENT", unit = "rad/s^2" }`` (a
    rotational quantity, which the graph cannot tell from a translational one)."""
    if isinstance(entry, str):
        return entry, ""
    if isinstance(entry, Mapping):
        unknown = sorted(set(entry) - {"value", "unit"})
        if unknown:
            _fail(source, f"output {name!r}: unknown key(s) {', '.join(unknown)} (value, unit)")
        text, unit = entry.get("value"), entry.get("unit", "")
        if isinstance(text, str) and isinstance(unit, str):
            conversion = to_si(unit)
            if unit and (conversion.quantity == "unknown" or conversion.scale != 1.0):
                _fail(source, f"output {name!r}: unit {unit!r} is not an SI unit it knows")
            return text, conversion.si if unit else ""
    _fail(
        source,
        f'output {name!r} must be a string like "flow:I3" or a table '
        f'{{ value = "flow:I3", unit = "m/s" }}, got {entry!r}',
    )


def _header(source: str, table: Any) -> dict[str, Any]:
    if not isinstance(table, Mapping):
        _fail(source, f"[bond_graph] must be a table, got {table!r}")
    unknown = sorted(set(table) - set(_HEADER_KEYS))
    if unknown:
        _fail(source, f"[bond_graph]: unknown key {unknown[0]!r} (keys: {', '.join(_HEADER_KEYS)})")
    for key in ("name", "title"):
        if key in table and not isinstance(table[key], str):
            _fail(source, f"[bond_graph] {key} must be text, got {table[key]!r}")
    solver = table.get("solver", "auto")
    if solver not in ("auto", "DOP853", "Radau"):
        _fail(source, f'[bond_graph] solver must be "auto", "DOP853" or "Radau", got {solver!r}')
    rtol = table.get("rtol", 1e-10)
    if isinstance(rtol, bool) or not isinstance(rtol, int | float) or not 1e-13 <= rtol <= 1e-3:
        _fail(source, f"[bond_graph] rtol must be a number in [1e-13, 1e-3], got {rtol!r}")
    return {
        "solver": solver,
        "rtol": float(rtol),
        **{k: table[k] for k in ("name", "title") if k in table},
    }


def parse_document(
    document: Mapping[str, Any],
    *,
    source: str,
    default_name: str = "bond-graph",
    parameters: Mapping[str, Any] | None = None,
) -> GraphSpec:
    """Check a parsed bond-graph file and return its :class:`GraphSpec`.

    Parameters
    ----------
    document : mapping
        The TOML content.
    source : str
        What error messages call it (the file's path).
    default_name : str
        The graph's name when ``[bond_graph] name`` is missing.
    parameters : mapping, optional
        Values that replace ``[parameters]`` entries of the same name.

    Raises
    ------
    ModelError
        ``"<source>: ..."`` for anything the module docstring and
        :mod:`validate.bondgraph.elements` refuse.
    """
    if not isinstance(document, Mapping):
        _fail(source, f"a bond graph is a table of sections, got {type(document).__name__}")
    unknown = sorted(set(document) - set(_SECTIONS))
    if unknown:
        _fail(source, f"unknown section [{unknown[0]}]; sections are {', '.join(_SECTIONS)}")
    for section in ("elements", "bonds"):
        if section not in document:
            _fail(source, f"missing section [{section}]")
    header = _header(source, document.get("bond_graph", {}))
    values = _parameters(source, document.get("parameters", {}), parameters)
    table = document["elements"]
    if not isinstance(table, Mapping) or not table:
        _fail(source, "[elements] must be a table with at least one element")
    elements = []
    for name, entry in table.items():
        _check_name(source, "element", name)
        elements.append(parse_element(name, entry, values, source))
    names = {e.name: e for e in elements}
    for e in elements:
        for q, _ in e.form.terms if e.form else ():
            check_quantity(source, f"element {e.name!r}", q, names)
            if q.kind == "power":
                _fail(
                    source, f"element {e.name!r}: {q}: a modulated source is linear; power is not"
                )
    bonds = _bonds(source, document["bonds"], names)
    _topology(source, tuple(elements), bonds)
    outputs = _outputs(source, document.get("outputs", {}), values, names)
    return GraphSpec(
        name=header.get("name", default_name),
        title=header.get("title", ""),
        source=source,
        parameters=values,
        elements=tuple(elements),
        bonds=bonds,
        outputs=outputs,
        solver=header["solver"],
        rtol=header["rtol"],
        document=document,
        overrides={k: float(v) for k, v in (parameters or {}).items()},
    )
