"""The manifest's ``[uncertainty]`` table: the declared standard uncertainties of the model's
inputs, which :mod:`validate.campaign.input_uncertainty` propagates into the V&V 20 check.

::

    [uncertainty]
    suspension_damping = "10%"                         # of the [vehicle] value, normal
    suspension_stiffness = { u = "5%", dist = "lognormal" }
    sprung_mass = 10.0                                 # kg, in the parameter's SI unit
    height = { u = 0.002, dist = "uniform" }           # m: a road dimension ([road] keys)
    speed = "measured"                                 # each run's speed estimate and its u
    from = "calibrated"                                # calibrated.toml's fitted covariance

Keys: every quarter-car parameter of ``[vehicle]`` (:meth:`QuarterCarParams.parameters`),
every numeric key of the campaign's road type (:data:`~validate.model.ROADS`), ``speed`` (km/h,
a percentage of each run's speed, or ``"measured"``), and ``from = "calibrated"``. A value is
the standard uncertainty (k = 1): a number in the key's unit, a string ``"N%"`` relative to the
value, or a table ``{ u = …, dist = "normal" | "uniform" | "lognormal" }``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from validate.campaign._checks import check_keys, fail, number, string, table
from validate.model import ROADS, Parameter, QuarterCarParams
from validate.propagation import DISTRIBUTIONS, Distribution

__all__ = [
    "SPEED_KEY",
    "DeclaredUncertainty",
    "UncertaintySpec",
    "parse_uncertainty",
    "uncertainty_keys",
]

SPEED_KEY = "speed"
"""``[uncertainty] speed``: km/h, ``"N%"`` of each run's speed, or ``"measured"``."""

_FROM_KEY = "from"
_PERCENT = re.compile(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?\d+)?)\s*%\s*")


@dataclass(frozen=True, kw_only=True)
class DeclaredUncertainty:
    """One declared standard uncertainty.

    Attributes
    ----------
    name : str
        The ``[uncertainty]`` key.
    u : float or None
        Absolute standard uncertainty, in the key's unit (SI; km/h for the speed).
    relative : float or None
        Or a fraction of the value (``"10%"`` → 0.1).
    dist : {"normal", "uniform", "lognormal"}
        The distribution (:class:`~validate.propagation.UncertainInput`).
    """

    name: str
    u: float | None = None
    relative: float | None = None
    dist: Distribution = "normal"

    def standard(self, value: float) -> float:
        """The standard uncertainty for the best estimate ``value``."""
        if self.u is not None:
            return self.u
        return abs(value) * (self.relative or 0.0)

    @property
    def text(self) -> str:
        """How it was declared (``10%``, ``0.002``), for the budget's source column."""
        return f"{100 * self.relative:g}%" if self.relative is not None else f"{self.u:g}"


@dataclass(frozen=True, kw_only=True)
class UncertaintySpec:
    """A parsed ``[uncertainty]`` table.

    Attributes
    ----------
    parameters : tuple of DeclaredUncertainty
        Vehicle and road parameters, in the table's order.
    speed : DeclaredUncertainty, "measured" or None
        The run speeds' uncertainty.
    from_calibrated : bool
        ``from = "calibrated"``: the fitted parameters' covariance from ``calibrated.toml``.
    """

    parameters: tuple[DeclaredUncertainty, ...] = ()
    speed: DeclaredUncertainty | Literal["measured"] | None = None
    from_calibrated: bool = False


def uncertainty_keys(road_type: str, graph: Any = None) -> dict[str, Parameter]:
    """The model parameters ``[uncertainty]`` may name for a road type: the quarter car's (or,
    with ``[model] bond_graph``, the graph's ``[parameters]``, SI) and the road's numeric ones
    (their names must be distinct; ValueError, or for a graph ManifestError, if one clashes)."""
    vehicle = (
        {p.name: p for p in QuarterCarParams.parameters()}
        if graph is None
        else {name: Parameter(name=name, quantity=f"parameter {name}") for name in graph.parameters}
    )
    road = {
        p.name: p for p in ROADS[road_type].parameters() if p.kind == "number" and p.uncertain
    }  # a random road's length or band picks a realisation: no sensitivity (Parameter.uncertain)
    clash = set(vehicle) & set(road)
    if clash:  # a road type declared a [vehicle] name: the table could not tell them apart
        msg = f"road type {road_type!r} reuses the vehicle parameter name(s) {sorted(clash)}"
        raise ValueError(msg)
    return {**vehicle, **road}


def _declared(path: Path, key: str, value: Any, *, allow_measured: bool) -> Any:
    where = f"[uncertainty] {key}"
    dist: Any = "normal"
    raw = value
    if isinstance(value, dict):
        check_keys(path, where, value, ("u", "dist"), ("u",))
        raw = value["u"]
        dist = string(path, where, "dist", value.get("dist", "normal"))
        if dist not in DISTRIBUTIONS:
            raise fail(
                path, where, f"dist must be one of {', '.join(DISTRIBUTIONS)}, found {dist!r}"
            )
    if isinstance(raw, str):
        if allow_measured and raw == "measured" and not isinstance(value, dict):
            return "measured"
        match = _PERCENT.fullmatch(raw)
        if not match:
            expected = 'a number, a percentage like "10%"'
            if allow_measured:
                expected += ' or "measured"'
            raise fail(path, where, f"expected {expected}, found {raw!r}")
        relative = float(match.group(1)) / 100.0
        if not 0 < relative < 1:
            raise fail(
                path, where, f"a relative uncertainty must lie in (0 %, 100 %), found {raw!r}"
            )
        return DeclaredUncertainty(name=key, relative=relative, dist=dist)
    u = number(path, where, "u", raw)
    return DeclaredUncertainty(name=key, u=u, dist=dist)


def parse_uncertainty(path: Path, value: Any, road_type: str, graph: Any = None) -> UncertaintySpec:
    """``[uncertainty]``: see the module docstring.

    Raises
    ------
    ManifestError
        An unknown key (the message lists the known ones), a value that is not a positive
        number, a percentage in (0, 100) % or (for ``speed``) ``"measured"``, an unknown
        ``dist``, ``from`` other than ``"calibrated"``, or an empty table.
    """
    where = "[uncertainty]"
    section = table(path, where, value)
    try:
        keys = uncertainty_keys(road_type, graph)
    except ValueError as exc:
        raise fail(path, where, str(exc)) from None
    check_keys(path, where, section, {*keys, SPEED_KEY, _FROM_KEY})
    if not section:
        raise fail(path, where, "is empty: declare at least one uncertainty or remove the table")
    source = section.get(_FROM_KEY)
    if source is not None and source != "calibrated":
        raise fail(path, where, f'from must be "calibrated", found {source!r}')
    parameters = tuple(
        _declared(path, key, item, allow_measured=False)
        for key, item in section.items()
        if key in keys
    )
    speed = (
        _declared(path, SPEED_KEY, section[SPEED_KEY], allow_measured=True)
        if SPEED_KEY in section
        else None
    )
    return UncertaintySpec(parameters=parameters, speed=speed, from_calibrated=source is not None)
