"""The manifest's model and analysis sections: ``[road]``, ``[full_car]``, ``[processing]``,
``[acceptance]`` and ``[[reference]]``."""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from validate.campaign._checks import build, check_keys, fail, inside, number, string, table
from validate.chain import validate_chain
from validate.errors import ValidateError
from validate.events import DETECTION_LIMITS, detect_events
from validate.limits import (
    DAMPING_N_S_M,
    HEIGHT_M,
    INERTIA_KG_M2,
    LENGTH_M,
    MASS_KG,
    MAX_WINDOW_S,
    ROLL_STIFFNESS_N_M_RAD,
    SPEED_KMH,
    STIFFNESS_N_M,
    TIME_PARAMETER_S,
    VEHICLE_LENGTH_M,
    Range,
)
from validate.model import FullCarParams, HalfSineBump, Road, RoadProfile, TrapezoidalBump
from validate.model.simulate import Track

__all__ = [
    "ACCEPTANCE_KEYS",
    "DEFAULT_CHAIN",
    "DEFAULT_PROCESSING",
    "RECORD_TIME_STEPS",
    "FullCarSpec",
    "ReferenceSpec",
    "RoadSpec",
    "parse_acceptance",
    "parse_full_car",
    "parse_processing",
    "parse_references",
    "parse_road",
]

_ROAD_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {  # required, optional
    "half_sine_bump": (("height", "length"), ()),
    "trapezoidal_bump": (("height", "ramp_length", "plateau_length"), ("rounded",)),
    "profile": (("file",), ()),
}
_ROAD_LIMITS: dict[str, Range] = {
    "height": HEIGHT_M,
    "length": LENGTH_M,
    "ramp_length": LENGTH_M,
    "plateau_length": LENGTH_M,
}
_FULL_CAR_LIMITS: dict[str, Range] = {
    "sprung_mass": MASS_KG,
    "pitch_inertia": INERTIA_KG_M2,
    "roll_inertia": INERTIA_KG_M2,
    "cg_to_front": VEHICLE_LENGTH_M,
    "cg_to_rear": VEHICLE_LENGTH_M,
    "track": VEHICLE_LENGTH_M,
    "unsprung_mass": MASS_KG,
    "suspension_stiffness": STIFFNESS_N_M,
    "suspension_damping": DAMPING_N_S_M,
    "tire_stiffness": STIFFNESS_N_M,
    "anti_roll_front": ROLL_STIFFNESS_N_M_RAD,
    "anti_roll_rear": ROLL_STIFFNESS_N_M_RAD,
    "cg_height": VEHICLE_LENGTH_M,
}
_FULL_CAR_NUMBERS = tuple(_FULL_CAR_LIMITS)
_FULL_CAR_REQUIRED = _FULL_CAR_NUMBERS[:10]
_MAY_BE_ZERO = {"suspension_damping", "anti_roll_front", "anti_roll_rear", "cg_height"}
ACCEPTANCE_KEYS = (
    "peak_error_max",
    "iso18571_min",
    "sprague_geers_max",
    "russell_max",
    "correlation_min",
)
"""Criteria: ``|peak_error_rel| <= peak_error_max``, ``iso18571 >= iso18571_min``,
``sprague_geers_c <= sprague_geers_max``, ``russell_c <= russell_max``,
``correlation >= correlation_min``."""
_REFERENCE_KEYS = {"source", "speed_kmh", "value", "kind", "unit", "model", "note"}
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

DEFAULT_PROCESSING: dict[str, Any] = {
    "speed_source": "nominal",
    "window_pre": 0.25,
    "window_post": 2.5,
    "max_lag_s": 0.15,
    "comfort_weighting": "Wk",
    "detection": {},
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


def parse_road(path: Path, root: Path, value: Any) -> tuple[RoadSpec, Road]:
    """``[road]``: ``half_sine_bump`` (height, length), ``trapezoidal_bump`` (height,
    ramp_length, plateau_length, rounded) or ``profile`` (file: distance, height CSV)."""
    where = "[road]"
    road = table(path, where, value)
    road_type = string(path, where, "type", road.get("type"))
    if road_type not in _ROAD_KEYS:
        known = ", ".join(sorted(_ROAD_KEYS))
        raise fail(path, where, f"unknown type {road_type!r} (known: {known})")
    required, optional = _ROAD_KEYS[road_type]
    check_keys(path, where, road, {"type", *required, *optional}, ("type", *required))
    if road_type == "profile":
        file = string(path, where, "file", road["file"])
        resolved = inside(path, root, where, file)
        if not resolved.is_file():
            raise fail(path, where, f"profile file {file!r} not found")
        try:
            model: Road = RoadProfile.from_csv(resolved)
        except ValidateError as exc:
            raise fail(path, where, str(exc)) from None
        return RoadSpec(type=road_type, params={"file": file}), model
    params: dict[str, Any] = {
        k: number(path, where, k, road[k], allow_zero=k == "plateau_length", limit=_ROAD_LIMITS[k])
        for k in required
    }
    if "rounded" in road:
        if not isinstance(road["rounded"], bool):
            raise fail(path, where, f"rounded must be true or false, found {road['rounded']!r}")
        params["rounded"] = road["rounded"]
    factory = HalfSineBump if road_type == "half_sine_bump" else TrapezoidalBump
    return RoadSpec(type=road_type, params=params), build(path, where, factory, params)


def parse_full_car(path: Path, value: Any) -> FullCarSpec:
    """``[full_car]``: the 7-DOF parameters (``preset = "xuv500"`` starts from the seed's
    Table 5.1 values, keys given override them), ``sensor = [x, y]``, ``bump_track``."""
    where = "[full_car]"
    section = table(path, where, value)
    check_keys(path, where, section, {*_FULL_CAR_NUMBERS, "preset", "sensor", "bump_track"})
    values: dict[str, Any] = {}
    preset = section.get("preset")
    if preset is not None:
        if preset != "xuv500":
            raise fail(path, where, f"preset {preset!r} is not known (known: 'xuv500')")
        values = asdict(FullCarParams.xuv500())
    for key in _FULL_CAR_NUMBERS:
        if key in section:
            values[key] = number(
                path,
                where,
                key,
                section[key],
                allow_zero=key in _MAY_BE_ZERO,
                limit=_FULL_CAR_LIMITS[key],
            )
    missing = [k for k in _FULL_CAR_REQUIRED if k not in values]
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
        if section["comfort_weighting"] not in ("Wk", "Wd"):
            raise fail(
                path,
                where,
                f"comfort_weighting must be 'Wk' or 'Wd', found {section['comfort_weighting']!r}",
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


def parse_acceptance(path: Path, value: Any) -> dict[str, float]:
    """``[acceptance]``: the criteria of :data:`ACCEPTANCE_KEYS` that are given."""
    where = "[acceptance]"
    section = table(path, where, value)
    check_keys(path, where, section, ACCEPTANCE_KEYS)
    criteria = {k: number(path, where, k, section[k], allow_zero=True) for k in section}
    for key in ("iso18571_min", "correlation_min"):
        if key in criteria and criteria[key] > 1:
            raise fail(path, where, f"{key} must be <= 1, found {criteria[key]:g}")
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
            )
        )
    return tuple(result)
