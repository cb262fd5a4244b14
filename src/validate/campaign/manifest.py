"""The campaign manifest ``campaign.toml``: parsing and checks.

Every key is checked: unknown keys, wrong types, missing required keys, duplicate run ids and
paths that leave the campaign folder are errors that name the file and the place (section,
run number and id, key), so that a typo never passes silently. The optional analysis sections
are parsed in :mod:`validate.campaign.sections`.
"""

from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from validate.campaign._checks import build, check_keys, fail, inside, number, string, table
from validate.campaign.run_keys import NO_KEYS, READER_KEYS, ReaderKeys, parse_run_keys
from validate.campaign.sections import (
    FullCarSpec,
    ModelSpec,
    ReferenceSpec,
    RoadSpec,
    parameter_value,
    parse_acceptance,
    parse_full_car,
    parse_model,
    parse_processing,
    parse_references,
    parse_road,
    parse_sensor,
)
from validate.campaign.uncertainty_spec import UncertaintySpec, parse_uncertainty
from validate.comfort import AXES, EXPOSURE_S, LOCATIONS
from validate.errors import ManifestError
from validate.io import FORMAT_NAMES
from validate.limits import MAX_NAME_LENGTH, SPEED_KMH
from validate.model import VEHICLE_PARAMETERS, QuarterCarParams, Road
from validate.sensor import SensorSpec

__all__ = ["MANIFEST_NAME", "Manifest", "RunSpec", "load_manifest"]

NO_MODEL = ModelSpec()
"""``[model]`` left out: the built-in quarter car with the linear tire."""

MANIFEST_NAME = "campaign.toml"

_NAME = re.compile(r"[a-z0-9_-]+")
_RUN_ID = re.compile(r"[A-Za-z0-9_.-]+")
_WHEELBASE = VEHICLE_PARAMETERS["wheelbase"]
_RUN_KEYS = {
    "id",
    "speed_kmh",
    "file",
    "channel",
    "unit",
    "format",
    "location",
    "bump_time",
    "axis",
    "exposure_s",
    *READER_KEYS,
}
_SECTIONS = {
    "campaign",
    "vehicle",
    "road",
    "runs",
    "full_car",
    "processing",
    "acceptance",
    "reference",
    "model",
    "sensor",
    "uncertainty",
}


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """One ``[[runs]]`` entry.

    Parameters
    ----------
    id : str
        Run id, unique in the campaign: ``[A-Za-z0-9_.-]+``, at most
        :data:`validate.limits.MAX_NAME_LENGTH` characters, not only dots.
    speed_kmh : float
        Nominal speed in km/h, within :data:`validate.limits.SPEED_KMH`.
    file : str
        Raw file, relative to the campaign folder, as written in the manifest.
    path : pathlib.Path
        The raw file resolved inside the campaign folder.
    channel : str or None
        Channel name; optional when the file holds one channel.
    unit : str or None
        Unit of the channel when the file does not say (CSV without units).
    format : str or None
        Reader to use instead of sniffing.
    bump_time : float or None
        When the (front) wheel meets the bump, s in the record's own time, from an independent
        trigger (a light barrier, a marker): the window is then placed there instead of by
        cross-correlation, and the phase metrics are assessed.
    axis : str
        The sensor axis, one of :data:`~validate.comfort.AXES` (empty: not stated, taken as
        vertical); checked against the comfort weighting.
    location : str
        Where the accelerometer sits, one of :data:`~validate.comfort.LOCATIONS` (empty: not
        stated); ISO 2631-1 figures are given only at a seat, backrest or floor.
    exposure_s : float or None
        The exposure the record represents, s (within :data:`~validate.comfort.EXPOSURE_S`):
        the whole-exposure comfort values scale the record's VDV to it
        (:func:`~validate.comfort.evaluate_exposure`). None: the record is the exposure.
    reader : ReaderKeys
        How to read the raw file (:mod:`validate.campaign.run_keys`: time column and format,
        units, axes, resample, max_gap, start/end, speed channel; ``unit`` as above).
    """

    id: str
    speed_kmh: float
    file: str
    path: Path
    channel: str | None = None
    unit: str | None = None
    format: str | None = None
    location: str = ""
    bump_time: float | None = None
    axis: str = ""
    exposure_s: float | None = None
    reader: ReaderKeys = NO_KEYS


@dataclass(frozen=True, kw_only=True)
class Manifest:
    """A parsed, checked ``campaign.toml``.

    ``vehicle`` holds the ``[vehicle]`` numbers as written and ``quarter_car`` the model built
    from them; ``processing`` is ``[processing]`` merged over the defaults; ``wheelbase`` is
    ``[vehicle] wheelbase`` or, failing that, a + b of ``[full_car]``.
    """

    path: Path
    root: Path
    name: str
    title: str
    vehicle: dict[str, float]
    road: RoadSpec
    runs: tuple[RunSpec, ...]
    quarter_car: QuarterCarParams | None
    """The quarter car of ``[vehicle]``; None when a ``[model] bond_graph`` campaign has no
    quarter car (``[vehicle]`` left out, or only its ``wheelbase``)."""
    road_model: Road
    processing: dict[str, Any]
    acceptance: dict[str, float]
    references: tuple[ReferenceSpec, ...] = ()
    full_car: FullCarSpec | None = None
    wheelbase: float | None = None
    sensor: SensorSpec | None = None
    """``[sensor]``: the recorded channel's analogue chain, applied to the simulation too."""
    tire: str = "linear"
    """``[model] tire``: the quarter car's tire, one of :data:`~validate.campaign.sections.
    TIRES` (``linear``, the thesis' model, by default)."""
    uncertainty: UncertaintySpec | None = None
    """``[uncertainty]``: the declared input uncertainties (None: u_input not assessed)."""
    model: ModelSpec = NO_MODEL
    """``[model]``: the bond graph validated instead of the quarter car, and its output."""

    @property
    def compared_model(self) -> Any:
        """What the runs are compared with: ``[model] bond_graph`` when given, else the quarter
        car of ``[vehicle]``."""
        return self.model.graph if self.model.graph is not None else self.quarter_car

    def run(self, run_id: str) -> RunSpec:
        """Return the run with id ``run_id``."""
        for run in self.runs:
            if run.id == run_id:
                return run
        msg = f"{self.path}: no run with id {run_id!r}"
        raise ManifestError(msg)


def load_manifest(campaign_dir: str | os.PathLike[str]) -> Manifest:
    """Read and check ``CAMPAIGN_DIR/campaign.toml``.

    Parameters
    ----------
    campaign_dir : path-like
        The campaign folder (or the manifest file itself).

    Returns
    -------
    Manifest

    Raises
    ------
    ManifestError
        When the manifest is missing, is not valid TOML (the message gives tomllib's line and
        column), has unknown or missing keys, wrong types, a number outside its limit in
        :mod:`validate.limits` (a 1e308 m wheelbase, a 1e-300 km/h speed), a bad campaign name
        or run id (characters, length, only dots), duplicate run ids, or a run file outside the
        campaign folder.
    """
    given = Path(campaign_dir)
    path = given if given.name == MANIFEST_NAME or given.is_file() else given / MANIFEST_NAME
    root = path.parent
    if not path.is_file():
        msg = f"{path}: no campaign manifest here (expected {MANIFEST_NAME} in {root})"
        raise ManifestError(msg)
    try:
        raw = path.read_bytes()
        doc = tomllib.loads(raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        msg = f"{path}: not valid TOML: {exc}"
        raise ManifestError(msg) from None
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        msg = f"{path}: line {line}: not UTF-8 text ({exc.reason} at byte {exc.start})"
        raise ManifestError(msg) from None
    except RecursionError:
        msg = f"{path}: not valid TOML: arrays or tables nested too deeply"
        raise ManifestError(msg) from None
    check_keys(path, "top level", doc, _SECTIONS, ("campaign", "road", "runs"))
    graph_given = isinstance(doc.get("model"), dict) and "bond_graph" in doc["model"]
    if "vehicle" not in doc and not graph_given:
        raise fail(
            path, "top level", "missing required key 'vehicle' (or a [model] bond_graph to compare)"
        )
    campaign = doc["campaign"]
    if not isinstance(campaign, dict):
        raise fail(path, "[campaign]", "must be a table")
    check_keys(path, "[campaign]", campaign, {"name", "title"}, ("name",))
    name = string(path, "[campaign]", "name", campaign["name"])
    if len(name) > MAX_NAME_LENGTH:
        raise fail(
            path,
            "[campaign]",
            f"name {_cut(name)} has {len(name)} characters, more than the limit of "
            f"{MAX_NAME_LENGTH}",
        )
    if not _NAME.fullmatch(name):
        raise fail(path, "[campaign]", f"name {name!r} must match [a-z0-9_-]+")
    title = string(path, "[campaign]", "title", campaign.get("title", name))

    vehicle_table = table(path, "[vehicle]", doc.get("vehicle", {}))
    declared = QuarterCarParams.parameters()
    # with a bond graph, [vehicle] may be left out or hold only the wheelbase
    only_wheelbase = graph_given and set(vehicle_table) <= {_WHEELBASE.name}
    check_keys(
        path,
        "[vehicle]",
        vehicle_table,
        {*(p.name for p in declared), _WHEELBASE.name},
        [] if only_wheelbase else [p.name for p in declared if p.required],
    )
    vehicle = {
        p.name: parameter_value(path, "[vehicle]", p, vehicle_table[p.name])
        for p in declared
        if p.name in vehicle_table
    }
    wheelbase = (
        parameter_value(path, "[vehicle]", _WHEELBASE, vehicle_table[_WHEELBASE.name])
        if _WHEELBASE.name in vehicle_table
        else None
    )
    quarter_car = None if only_wheelbase else build(path, "[vehicle]", QuarterCarParams, vehicle)
    road, road_model = parse_road(path, root, doc["road"])

    runs_list = doc["runs"]
    if not isinstance(runs_list, list) or not runs_list:
        raise fail(path, "[[runs]]", "expected at least one [[runs]] table")
    runs: list[RunSpec] = []
    seen: dict[str, int] = {}
    for index, entry in enumerate(runs_list, start=1):
        where = f"[[runs]] #{index}"
        if not isinstance(entry, dict):
            raise fail(path, where, "must be a table")
        if isinstance(entry.get("id"), str):
            where = f"[[runs]] #{index} (id {_cut(entry['id'])})"
        check_keys(path, where, entry, _RUN_KEYS, ("id", "speed_kmh", "file"))
        run_id = string(path, where, "id", entry["id"])
        _check_run_id(path, where, run_id)
        if run_id in seen:
            raise fail(
                path, where, f"duplicate run id {run_id!r} (first used by run #{seen[run_id]})"
            )
        seen[run_id] = index
        speed = number(path, where, "speed_kmh", entry["speed_kmh"], limit=SPEED_KMH)
        file = string(path, where, "file", entry["file"])
        resolved = inside(path, root, where, file)
        optional = {
            k: string(path, where, k, entry[k]) for k in ("channel", "unit", "format") if k in entry
        }
        if "location" in entry:
            location = string(path, where, "location", entry["location"])
            if location not in LOCATIONS:
                known = ", ".join(LOCATIONS)
                raise fail(path, where, f"location {location!r} is not one of {known}")
            optional["location"] = location
        if "axis" in entry:
            axis = string(path, where, "axis", entry["axis"])
            if axis not in AXES:
                raise fail(path, where, f"axis {axis!r} is not one of {', '.join(AXES)}")
            optional["axis"] = axis
        bump_time = None
        if "bump_time" in entry:
            bump_time = number(path, where, "bump_time", entry["bump_time"], positive=False)
        exposure = None
        if "exposure_s" in entry:
            exposure = number(path, where, "exposure_s", entry["exposure_s"], limit=EXPOSURE_S)
        if "format" in optional and optional["format"] not in FORMAT_NAMES:
            known = ", ".join(sorted(FORMAT_NAMES))
            raise fail(path, where, f"format {optional['format']!r} is not one of {known}")
        runs.append(
            RunSpec(
                id=run_id,
                speed_kmh=speed,
                file=file,
                path=resolved,
                bump_time=bump_time,
                exposure_s=exposure,
                reader=parse_run_keys(path, where, entry),
                **optional,
            )
        )
    full_car = parse_full_car(path, doc["full_car"]) if "full_car" in doc else None
    if wheelbase is None and full_car is not None:
        wheelbase = full_car.params.wheelbase
    processing = parse_processing(path, doc.get("processing", {}))
    model = parse_model(path, doc.get("model", {}), root, vehicle=quarter_car)
    if processing["window_end"] == "rear_axle" and wheelbase is None:
        raise fail(
            path,
            "[processing]",
            "window_end = 'rear_axle' needs the wheelbase ([vehicle] wheelbase or [full_car])",
        )
    return Manifest(
        path=path,
        root=root,
        name=name,
        title=title,
        vehicle=vehicle,
        road=road,
        runs=tuple(runs),
        quarter_car=quarter_car,
        road_model=road_model,
        processing=processing,
        acceptance=parse_acceptance(path, doc.get("acceptance", {})),
        references=parse_references(path, doc.get("reference", [])),
        full_car=full_car,
        wheelbase=wheelbase,
        tire=model.tire,
        model=model,
        sensor=parse_sensor(path, doc["sensor"]) if "sensor" in doc else None,
        uncertainty=(
            parse_uncertainty(path, doc["uncertainty"], road.type, model.graph)
            if "uncertainty" in doc
            else None
        ),
    )


def _cut(text: str) -> str:
    """``repr(text)``, cut to :data:`validate.limits.MAX_NAME_LENGTH` characters."""
    shown = repr(text)
    return shown if len(shown) <= MAX_NAME_LENGTH + 2 else shown[: MAX_NAME_LENGTH - 1] + "..."


def _check_run_id(path: Path, where: str, run_id: str) -> None:
    """A run id names files in the store: ``[A-Za-z0-9_.-]+`` as a whole (no trailing
    newline), at most :data:`validate.limits.MAX_NAME_LENGTH` characters, and not ``.``,
    ``..`` or any other id made of dots only (it would name the store's own folders)."""
    if len(run_id) > MAX_NAME_LENGTH:
        raise fail(
            path,
            where,
            f"id has {len(run_id)} characters, more than the limit of {MAX_NAME_LENGTH}",
        )
    if not _RUN_ID.fullmatch(run_id):
        raise fail(path, where, f"id {run_id!r} must match [A-Za-z0-9_.-]+")
    if not run_id.strip("."):
        raise fail(
            path,
            where,
            f"id {run_id!r} is only dots: it would name a folder of the store itself; "
            "use letters or digits",
        )
