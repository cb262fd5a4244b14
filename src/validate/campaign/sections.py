"""The manifest's model and analysis sections: ``[road]``, ``[full_car]``, ``[processing]``,
``[acceptance]`` and ``[[reference]]``."""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from validate.bondgraph import BUILTIN_PREFIX, BondGraph, load_bond_graph
from validate.campaign._checks import build, check_keys, fail, inside, number, string, table
from validate.chain import validate_chain
from validate.comfort import COMFORT_WEIGHTINGS
from validate.errors import ValidateError
from validate.events import DETECTION_LIMITS, detect_events
from validate.limits import MAX_WINDOW_S, SPEED_KMH, TIME_PARAMETER_S, VEHICLE_LENGTH_M
from validate.metric_table import ACCEPTANCE_KEYS, criterion
from validate.model import ROADS, FullCarParams, Parameter, QuarterCarParams, Road
from validate.model.quarter_car import graph_parameters
from validate.model.simulation import Track
from validate.sensor import SensorSpec

__all__ = [
    "ACCEPTANCE_KEYS",
    "COMPARED_QUANTITY",
    "DEFAULT_CHAIN",
    "DEFAULT_OUTPUT",
    "DEFAULT_PROCESSING",
    "RECORD_TIME_STEPS",
    "SENSOR_KEYS",
    "TIRES",
    "WINDOW_ENDS",
    "FullCarSpec",
    "ModelSpec",
    "ReferenceSpec",
    "RoadSpec",
    "parameter_value",
    "parse_acceptance",
    "parse_full_car",
    "parse_model",
    "parse_processing",
    "parse_references",
    "parse_road",
    "parse_sensor",
]

_FULL_CAR_OPTIONS = ("preset", "sensor", "bump_track")
_REFERENCE_KEYS = {"source", "speed_kmh", "value", "kind", "unit", "model", "note", "quantity"}
COMPARED_QUANTITY = "conditioned_peak"
"""``[[reference]] quantity`` of a value defined like the compared one: max |a| of the sensor
signal after the campaign's processing chain, in m/s². Any other quantity (free text, e.g.
``"peak |a|, unfiltered"``) is shown with the model's error but marked not like-for-like."""
_DETECTION_KEYS = tuple(
    name
    for name, p in inspect.signature(detect_events).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY and name != "t0"
)
_DECIMAL = re.compile(r"\s*[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\s*")

DEFAULT_CHAIN: tuple[dict[str, Any], ...] = (
    {"step": "detrend", "method": "constant"},
    {"step": "lowpass", "cutoff": 20.0, "order": 4},
)
"""The conditioning applied to measured and simulated signals alike unless ``[processing]
chain`` says otherwise: remove the mean, then a zero-phase 4th-order Butterworth low-pass at
20 Hz (above the wheel hop near 10-12 Hz, below the engine orders)."""

RECORD_TIME_STEPS = ("trim", "offset")
"""Chain steps whose parameters are times in a signal's own time base (``trim``; ``offset``
with a ``window``): refused in a campaign's chain, which conditions the record and the
simulation alike although their time bases differ."""

WINDOW_ENDS = ("post", "rear_axle")
"""``[processing] window_end``: ``post`` (the window ends ``window_post`` s after the bump) or
``rear_axle`` (it ends when the rear wheel reaches the bump, wheelbase/V after the front, or
at ``window_post`` if that is earlier: for a model without a rear axle, which cannot produce
the rear hit)."""

DEFAULT_PROCESSING: dict[str, Any] = {
    "speed_source": "nominal",
    "window_pre": 0.25,
    "window_post": 2.5,
    "max_lag_s": 0.15,
    "comfort_weighting": "auto",
    "detection": {},
    "window_end": "post",
}
"""``[processing]`` defaults besides ``chain``: the compared window runs from ``window_pre`` s
before to ``window_post`` s after the bump instant; alignment searches ±``max_lag_s`` around
the detected onset; ``detection`` holds keyword arguments of
:func:`validate.events.detect_events`; ``speed_source`` picks the speed the simulation uses
(``nominal``, or ``measured`` from the axle-hit interval)."""


@dataclass(frozen=True, kw_only=True)
class RoadSpec:
    """The ``[road]`` section as written (type and its parameters, SI)."""

    type: str
    params: dict[str, Any]


@dataclass(frozen=True, kw_only=True)
class FullCarSpec:
    """``[full_car]``: parameters, sensor position (x forward, y left of the CG, m) and the
    track that meets the bump."""

    params: FullCarParams
    sensor: tuple[float, float] | None
    bump_track: Track

    def to_dict(self) -> dict[str, Any]:
        """Parameters, sensor and bump track as plain values (for reports)."""
        return {**asdict(self.params), "sensor": self.sensor, "bump_track": self.bump_track}


@dataclass(frozen=True, kw_only=True)
class ReferenceSpec:
    """A ``[[reference]]`` entry: a published value, with its text exactly as written."""

    source: str
    speed_kmh: float
    value: float
    text: str
    kind: str
    unit: str = "m/s^2"
    model: str = ""
    note: str = ""
    quantity: str = ""
    """What the value is (:data:`COMPARED_QUANTITY` or free text; empty: not stated)."""


def parameter_value(path: Path, where: str, parameter: Parameter, value: Any) -> Any:
    """A manifest value checked against its declaration (:class:`validate.model.Parameter`).

    A ``number`` must be finite, > 0 (>= 0 when ``zero``, of either sign when ``signed``) and
    within ``limit``; an ``integer`` an integer >= 0 (> 0 unless ``zero``); a ``flag`` true or
    false; a ``choice`` one of ``choices``; a ``file`` a string (the caller resolves it).

    Raises
    ------
    ManifestError
        ``"<file>: <where>: <key> must be ..., found ..."``.
    """
    p = parameter
    if p.kind == "number":
        return number(
            path, where, p.name, value, positive=not p.signed, allow_zero=p.zero, limit=p.limit
        )
    if p.kind == "integer":
        lowest = 0 if p.zero else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < lowest:
            raise fail(path, where, f"{p.name} must be an integer >= {lowest}, found {value!r}")
        return value
    if p.kind == "flag":
        if not isinstance(value, bool):
            raise fail(path, where, f"{p.name} must be true or false, found {value!r}")
        return value
    text = string(path, where, p.name, value)
    if p.kind == "choice" and text not in p.choices:
        raise fail(path, where, f"{p.name} must be one of {', '.join(p.choices)}, found {text!r}")
    return text


def parse_road(path: Path, root: Path, value: Any) -> tuple[RoadSpec, Road]:
    """``[road]``: ``type`` names a road of :data:`validate.model.ROADS`; the other keys are that
    road's declared parameters (:meth:`validate.model.Road.parameters`), each checked by
    :func:`parameter_value`; a file is resolved inside the campaign folder ``root``."""
    where = "[road]"
    road = table(path, where, value)
    road_type = string(path, where, "type", road.get("type"))
    if road_type not in ROADS:
        known = ", ".join(sorted(ROADS))
        raise fail(path, where, f"unknown type {road_type!r} (known: {known})")
    factory = ROADS[road_type]
    declared = factory.parameters()
    required = [p.name for p in declared if p.required]
    check_keys(path, where, road, {"type", *(p.name for p in declared)}, ("type", *required))
    params = {
        p.name: parameter_value(path, where, p, road[p.name]) for p in declared if p.name in road
    }
    values = {
        p.name: _existing_file(path, root, where, p, params[p.name])
        if p.kind == "file"
        else params[p.name]
        for p in declared
        if p.name in params
    }
    try:
        model = factory.from_parameters(values)
    except ValidateError as exc:
        raise fail(path, where, str(exc)) from None
    return RoadSpec(type=road_type, params=params), model


def _existing_file(path: Path, root: Path, where: str, parameter: Parameter, file: str) -> Path:
    """``file`` resolved inside ``root``; it must exist."""
    resolved = inside(path, root, where, file)
    if not resolved.is_file():
        raise fail(path, where, f"{parameter.quantity} {file!r} not found")
    return resolved


def parse_full_car(path: Path, value: Any) -> FullCarSpec:
    """``[full_car]``: the 7-DOF parameters (``preset = "xuv500"`` starts from the seed's
    Table 5.1 values, keys given override them), ``sensor = [x, y]``, ``bump_track``."""
    where = "[full_car]"
    section = table(path, where, value)
    declared = FullCarParams.parameters()
    check_keys(path, where, section, {*(p.name for p in declared), *_FULL_CAR_OPTIONS})
    values: dict[str, Any] = {}
    preset = section.get("preset")
    if preset is not None:
        if preset != "xuv500":
            raise fail(path, where, f"preset {preset!r} is not known (known: 'xuv500')")
        values = asdict(FullCarParams.xuv500())
    for p in declared:
        if p.name in section:
            values[p.name] = parameter_value(path, where, p, section[p.name])
    missing = [p.name for p in declared if p.required and p.name not in values]
    if missing:
        raise fail(path, where, f"missing {', '.join(missing)} (or give preset = 'xuv500')")
    sensor = None
    if "sensor" in section:
        raw = section["sensor"]
        if not (
            isinstance(raw, list)
            and len(raw) == 2
            and all(
                isinstance(v, int | float)
                and not isinstance(v, bool)
                and math.isfinite(v)
                and abs(v) <= VEHICLE_LENGTH_M.hi
                for v in raw
            )
        ):
            raise fail(
                path,
                where,
                f"sensor must be [x, y] in metres from the CG (each within "
                f"±{VEHICLE_LENGTH_M.hi:g} m), found {raw!r}",
            )
        sensor = (float(raw[0]), float(raw[1]))
    bump_track = section.get("bump_track", "both")
    if bump_track not in ("both", "left", "right"):
        raise fail(
            path, where, f"bump_track must be 'both', 'left' or 'right', found {bump_track!r}"
        )
    params = build(path, where, FullCarParams, values)
    return FullCarSpec(params=params, sensor=sensor, bump_track=bump_track)


def parse_processing(path: Path, value: Any) -> dict[str, Any]:
    """``[processing]`` merged over :data:`DEFAULT_PROCESSING`, with ``chain`` checked."""
    where = "[processing]"
    section = table(path, where, value)
    check_keys(path, where, section, {"chain", *DEFAULT_PROCESSING})
    result = {**DEFAULT_PROCESSING, "chain": [dict(s) for s in DEFAULT_CHAIN]}
    if "chain" in section:
        chain = section["chain"]
        if not isinstance(chain, list) or not all(isinstance(s, dict) for s in chain):
            raise fail(
                path,
                where,
                "chain must be a list of tables like { step = 'lowpass', cutoff = 20.0 }",
            )
        try:
            validate_chain(chain)
        except ValidateError as exc:
            raise fail(path, f"{where} chain", str(exc)) from None
        for number_, step in enumerate(chain, start=1):
            if step.get("step") in RECORD_TIME_STEPS and (
                step.get("step") == "trim" or step.get("window") is not None
            ):
                raise fail(
                    path,
                    f"{where} chain step {number_} ({step['step']})",
                    "its times refer to the record's own time base, but the chain runs on the "
                    "simulation as well (whose time starts window_pre s before the bump), so "
                    "the two would be cut or shifted differently; the compared window is set "
                    "by window_pre/window_post around the detected bump",
                )
        result["chain"] = [dict(s) for s in chain]
    if "speed_source" in section:
        if section["speed_source"] not in ("nominal", "measured"):
            raise fail(
                path,
                where,
                f"speed_source must be 'nominal' or 'measured', found {section['speed_source']!r}",
            )
        result["speed_source"] = section["speed_source"]
    if "window_end" in section:
        if section["window_end"] not in WINDOW_ENDS:
            raise fail(
                path,
                where,
                f"window_end must be one of {', '.join(map(repr, WINDOW_ENDS))}, "
                f"found {section['window_end']!r}",
            )
        result["window_end"] = section["window_end"]
    for key in ("window_pre", "window_post", "max_lag_s"):
        if key in section:
            result[key] = number(
                path,
                where,
                key,
                section[key],
                allow_zero=key == "window_pre",
                limit=TIME_PARAMETER_S,
            )
    window = result["window_pre"] + result["window_post"] + result["max_lag_s"]
    if window > MAX_WINDOW_S:
        raise fail(
            path,
            where,
            f"window_pre + window_post + max_lag_s = {window:g} s, above the limit of "
            f"{MAX_WINDOW_S:g} s (a bump event, both axle hits and the body's decay, lasts a "
            "few seconds)",
        )
    if "comfort_weighting" in section:
        if section["comfort_weighting"] not in COMFORT_WEIGHTINGS:
            raise fail(
                path,
                where,
                "comfort_weighting must be one of "
                f"{', '.join(map(repr, COMFORT_WEIGHTINGS))}, found "
                f"{section['comfort_weighting']!r}",
            )
        result["comfort_weighting"] = section["comfort_weighting"]
    if "detection" in section:
        detection = table(path, f"{where} detection", section["detection"])
        check_keys(path, f"{where} detection", detection, _DETECTION_KEYS)
        result["detection"] = {
            k: number(path, f"{where} detection", k, v, allow_zero=True, limit=DETECTION_LIMITS[k])
            for k, v in detection.items()
        }
    return result


TIRES = ("linear", "unilateral", "auto")
"""``[model] tire``: ``linear`` (the thesis' tire spring, which can pull the wheel down: a run
where it would leave the road inside the compared window is ``outside_validity``),
``unilateral`` (the tire cannot pull: contact loss and regain simulated), ``auto`` (linear,
and unilateral for a run where the linear tire would leave the road in the window)."""


DEFAULT_OUTPUT = "sprung_acceleration"
"""The model output compared with the measured channel unless ``[model] output`` says."""


@dataclass(frozen=True, kw_only=True, eq=False)
class ModelSpec:
    """``[model]``: the quarter car's tire, or the bond graph validated instead of it.

    Attributes
    ----------
    tire : str
        One of :data:`TIRES` (the built-in quarter car's tire).
    bond_graph : str
        ``bond_graph`` as written (a file inside the campaign or ``builtin:NAME``); empty: the
        built-in quarter car of ``[vehicle]``.
    graph : BondGraph or None
        The loaded graph with ``[model.parameters]`` applied.
    output : str
        The model output compared with the measured channel.
    """

    tire: str = "linear"
    bond_graph: str = ""
    graph: BondGraph | None = None
    output: str = DEFAULT_OUTPUT


QUARTER_CAR_GRAPHS = (f"{BUILTIN_PREFIX}quarter-car", f"{BUILTIN_PREFIX}quarter-car-unilateral")
"""The built-in graphs of the quarter car, whose parameters ``[vehicle]`` gives when it is there
(as it does the default model's)."""


def parse_model(
    path: Path,
    value: Any,
    root: Path | None = None,
    vehicle: QuarterCarParams | None = None,
) -> ModelSpec:
    """``[model]``: ``tire`` (one of :data:`TIRES`, default ``linear``), or ``bond_graph`` (a
    file inside the campaign folder, or ``builtin:NAME`` of
    :data:`validate.bondgraph.BUILTIN_MODELS`) with ``output`` (default
    :data:`DEFAULT_OUTPUT`) and ``[model.parameters]`` overrides of the graph's parameters.
    A graph of :data:`QUARTER_CAR_GRAPHS` takes ``vehicle``'s values (the ``[vehicle]``
    quarter car) under those overrides, as the default model does (was: its own Table 5.1
    values, whatever ``[vehicle]`` said, while the report listed ``[vehicle]``'s).

    Raises
    ------
    ManifestError
        Unknown keys, a tire other than linear with a bond graph (the graph models its own
        contact: ``unilateral = true`` on the tire's C), a file outside the campaign, any
        refusal of the graph (its one-line message), an unknown parameter or output.
    """
    where = "[model]"
    section = table(path, where, value)
    check_keys(path, where, section, ("tire", "bond_graph", "output", "parameters"))
    tire = string(path, where, "tire", section.get("tire", "linear"))
    if tire not in TIRES:
        raise fail(path, where, f"tire must be one of {', '.join(TIRES)}, found {tire!r}")
    if "bond_graph" not in section:
        for key in ("output", "parameters"):
            if key in section:
                raise fail(path, where, f"{key} needs bond_graph (the model it belongs to)")
        return ModelSpec(tire=tire)
    if tire != "linear":
        raise fail(
            path,
            where,
            f"tire = {tire!r} is for the built-in quarter car; a bond graph models its own "
            "contact (unilateral = true on the tire's C element)",
        )
    source = string(path, where, "bond_graph", section["bond_graph"])
    overrides = table(path, f"{where} parameters", section.get("parameters", {}))
    for key, v in overrides.items():
        number(path, f"{where} parameters", key, v, positive=False)
    if source.startswith(BUILTIN_PREFIX):
        target: str | Path = source
    else:
        target = inside(path, root or path.parent, where, source)
    given = dict(overrides)
    if source in QUARTER_CAR_GRAPHS and vehicle is not None:
        given = {**graph_parameters(vehicle), **overrides}
    try:
        graph = load_bond_graph(target, parameters=given or None)
    except ValidateError as exc:
        raise fail(path, f"{where} bond_graph {source!r}", str(exc)) from None
    unknown = sorted(set(overrides) - set(graph.parameters))
    if unknown:
        known = ", ".join(graph.parameters)
        raise fail(path, f"{where} parameters", f"unknown {unknown} (the graph has {known})")
    output = string(path, where, "output", section.get("output", DEFAULT_OUTPUT))
    if output not in graph.outputs:
        raise fail(
            path, where, f"output {output!r} is not one of the graph's: {', '.join(graph.outputs)}"
        )
    # what every run would fail on, refused here (was: each run not_compared, exit 1)
    if not graph.structure.road:
        raise fail(
            path,
            f"{where} bond_graph {source!r}",
            'it has no road input, so the bump moves nothing; add an Sf with input = "road"',
        )
    try:
        graph.equilibrium()  # with the overrides
    except ValidateError as exc:
        raise fail(path, f"{where} bond_graph {source!r}", str(exc)) from None
    return ModelSpec(tire=tire, bond_graph=source, graph=graph, output=output)


SENSOR_KEYS = tuple(f.name for f in dataclasses.fields(SensorSpec))
"""Keys of ``[sensor]``: the fields of :class:`validate.sensor.SensorSpec`."""


def parse_sensor(path: Path, value: Any) -> SensorSpec:
    """``[sensor]``: the analogue measurement chain of the recorded channel (AC coupling and
    its corner, anti-alias low-pass, sensitivity and its uncertainty), which the simulation
    then goes through as well (:func:`validate.sensor.sensor_filter`)."""
    where = "[sensor]"
    section = table(path, where, value)
    check_keys(path, where, section, SENSOR_KEYS, ("coupling",))
    kwargs: dict[str, Any] = {"coupling": string(path, where, "coupling", section["coupling"])}
    for key in SENSOR_KEYS:
        if key in section and key != "coupling":
            raw = section[key]
            if isinstance(raw, bool) or not isinstance(raw, int | float):
                raise fail(path, where, f"{key} must be a number, found {raw!r}")
            kwargs[key] = raw
    spec: SensorSpec = build(path, where, SensorSpec, kwargs)
    return spec


def parse_acceptance(path: Path, value: Any) -> dict[str, float]:
    """``[acceptance]``: the criteria of the metric table (:data:`~validate.metric_table.
    ACCEPTANCE_KEYS`) that are given."""
    where = "[acceptance]"
    section = table(path, where, value)
    check_keys(path, where, section, ACCEPTANCE_KEYS)
    criteria = {k: number(path, where, k, section[k], allow_zero=True) for k in section}
    for key, limit in criteria.items():
        rule = criterion(key)[1]
        at_most = rule.at_most
        if at_most is not None and limit > at_most:
            fraction = " (a fraction: 0.05 is 5 %)" if rule.op == "<=" else ""
            raise fail(path, where, f"{key} must be <= {at_most:g}{fraction}, found {limit:g}")
    return criteria


def parse_references(path: Path, value: Any) -> tuple[ReferenceSpec, ...]:
    """``[[reference]]``: source, speed_kmh, value (a number, or a string to keep its exact
    published digits), kind (``measured`` | ``simulated``), optional unit, model, note."""
    if not isinstance(value, list):
        raise fail(path, "[[reference]]", "must be an array of tables")
    result = []
    for index, item in enumerate(value, start=1):
        where = f"[[reference]] #{index}"
        entry = table(path, where, item)
        check_keys(path, where, entry, _REFERENCE_KEYS, ("source", "speed_kmh", "value", "kind"))
        raw = entry["value"]
        if isinstance(raw, str):
            if not _DECIMAL.fullmatch(raw):
                raise fail(path, where, f"value {raw[:40]!r} is not a number")
            number_value = number(path, where, "value", float(raw), positive=False)
            text = raw.strip()
        else:
            number_value = number(path, where, "value", raw, positive=False)
            text = str(raw)
        if entry["kind"] not in ("measured", "simulated"):
            raise fail(
                path, where, f"kind must be 'measured' or 'simulated', found {entry['kind']!r}"
            )
        result.append(
            ReferenceSpec(
                source=string(path, where, "source", entry["source"]),
                speed_kmh=number(path, where, "speed_kmh", entry["speed_kmh"], limit=SPEED_KMH),
                value=number_value,
                text=text,
                kind=entry["kind"],
                unit=string(path, where, "unit", entry.get("unit", "m/s^2")),
                model=string(path, where, "model", entry.get("model", "")),
                note=string(path, where, "note", entry.get("note", "")),
                quantity=string(path, where, "quantity", entry.get("quantity", "")),
            )
        )
    return tuple(result)
