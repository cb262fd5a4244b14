"""Vehicle parameter metadata in one place: each parameter's key, label, unit and bounds are
declared once (``VEHICLE_PARAMETERS``), and the model checks, the manifest, calibration and the
report all read them from there."""

from __future__ import annotations

import ast
import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from _campaigns import model_record, write_campaign
from conftest import MANIFEST_HEAD, RUNS
from validate.campaign import calibrate as calibrate_module
from validate.campaign import ingest, load_manifest
from validate.campaign.calibrate import calibrate, write_calibrated_toml
from validate.errors import ManifestError, ModelError
from validate.limits import Range
from validate.model import VEHICLE_PARAMETERS, FullCarParams, QuarterCarParams
from validate.report.views import parameter_rows

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "validate"
CLASSES = (QuarterCarParams, FullCarParams)


@pytest.mark.parametrize("cls", CLASSES)
def test_every_field_has_exactly_one_declaration_with_a_unit(cls):
    names = [f.name for f in dataclasses.fields(cls)]
    declared = cls.parameters()
    assert [p.name for p in declared] == names
    for f, p in zip(dataclasses.fields(cls), declared, strict=True):
        assert p.unit and p.limit is not None and p.quantity, p
        assert dataclasses.replace(p, default=None) == VEHICLE_PARAMETERS[f.name]
        default = None if f.default is dataclasses.MISSING else f.default
        assert p.default == default and p.required == (default is None)


def test_shared_parameters_are_the_same_declaration():
    quarter = {p.name: p for p in QuarterCarParams.parameters()}
    full = {p.name: p for p in FullCarParams.parameters()}
    assert set(quarter) < set(full)
    for name, p in quarter.items():
        assert full[name] == p


def _name_tables(tree: ast.AST) -> list[int]:
    """Lines of dict or set literals holding two or more vehicle parameter names as plain
    strings: a second table of parameter facts (units, limits, which may be zero). Tuples are
    selections (the parameters fitted by default) and pass."""
    names = set(VEHICLE_PARAMETERS) - {"track", "wheelbase"}  # common words as well
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            items = node.keys
        elif isinstance(node, ast.Set):
            items = node.elts
        else:
            continue
        found = {k.value for k in items if isinstance(k, ast.Constant) and k.value in names}
        if len(found) >= 2:
            lines.append(node.lineno)
    return lines


def test_no_other_module_keeps_a_table_of_parameters():
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "model" / "params.py":
            continue
        lines = _name_tables(ast.parse(path.read_text(encoding="utf-8")))
        if lines:
            offenders[str(path.relative_to(PACKAGE))] = lines
    assert offenders == {}


def test_the_table_check_finds_a_table():
    source = (
        'UNITS = {"sprung_mass": "kg", "tire_stiffness": "N/m"}\n'
        'FIT = ("sprung_mass", "tire_stiffness")\n'
        'ZERO = {"suspension_damping", "cg_height"}\n'
    )
    assert _name_tables(ast.parse(source)) == [1, 3]


# ------------------------------------------------------ one change shows up in every consumer
CHANGED = {"quantity": "damper rate", "symbol": "c", "unit": "kN·s/m"}


@pytest.fixture
def changed_damping(monkeypatch):
    """``suspension_damping`` declared with another label and unit."""
    changed = dataclasses.replace(VEHICLE_PARAMETERS["suspension_damping"], **CHANGED)
    monkeypatch.setitem(VEHICLE_PARAMETERS, "suspension_damping", changed)  # type: ignore[arg-type]
    return changed


GOOD = {
    "sprung_mass": 378.25,
    "unsprung_mass": 38.42,
    "suspension_stiffness": 14900.0,
    "suspension_damping": 475.0,
    "tire_stiffness": 150000.0,
}


def test_a_changed_unit_reaches_the_model_and_the_report(changed_damping):
    with pytest.raises(ModelError, match="suspension_damping must be >= 0 kN·s/m"):
        QuarterCarParams(**(GOOD | {"suspension_damping": -1.0}))
    rows = {r["name"]: r for r in parameter_rows(GOOD)}
    assert (rows["suspension_damping"]["label"], rows["suspension_damping"]["unit"]) == (
        "damper rate c",
        "kN·s/m",
    )
    assert rows["tire_stiffness"]["unit"] == "N/m"
    full = {r["name"]: r for r in parameter_rows(FullCarParams.xuv500().to_dict())}
    assert full["suspension_damping"]["unit"] == "kN·s/m"
    assert full["pitch_inertia"]["label"] == "pitch inertia J_p"


def test_changed_bounds_reach_the_manifest(campaign, monkeypatch):
    changed = dataclasses.replace(
        VEHICLE_PARAMETERS["suspension_damping"], limit=Range(1e3, 1e4, "N s/m"), zero=False
    )
    monkeypatch.setitem(VEHICLE_PARAMETERS, "suspension_damping", changed)  # type: ignore[arg-type]
    with pytest.raises(ManifestError) as info:
        load_manifest(campaign)
    assert str(info.value) == (
        f"{campaign / 'campaign.toml'}: [vehicle]: suspension_damping must be within "
        "1000 .. 10000 N s/m, found 475"
    )
    text = MANIFEST_HEAD.replace("suspension_damping = 475.0", "suspension_damping = 0.0")
    (campaign / "campaign.toml").write_text(text + RUNS, encoding="utf-8")
    with pytest.raises(ManifestError, match=r"suspension_damping must be > 0, found 0"):
        load_manifest(campaign)


def test_full_car_section_requires_the_declared_parameters(campaign):
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + RUNS + "\n[full_car]\nsprung_mass = 1500.0\n", encoding="utf-8"
    )
    with pytest.raises(ManifestError) as info:
        load_manifest(campaign)
    required = [
        p.name for p in FullCarParams.parameters() if p.required and p.name != "sprung_mass"
    ]
    assert str(info.value).endswith(f"missing {', '.join(required)} (or give preset = 'xuv500')")
    assert "cg_height" not in required and "anti_roll_front" not in required


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """Two synthetic runs of the quarter car, ingested."""
    rng = np.random.default_rng(5)
    runs = [
        {"id": f"v{v}", "nominal": v, "data": model_record(v, bump_time=1.2, duration=4.0, rng=rng)}
        for v in (25.0, 45.0)
    ]
    root = write_campaign(tmp_path_factory.mktemp("meta") / "c", runs, extra="")
    ingest(root)
    return root


def test_a_changed_unit_reaches_calibration(two_runs, changed_damping):
    assert tuple(p.name for p in QuarterCarParams.parameters()) == calibrate_module.PARAMETERS
    result = calibrate(two_runs, params=("suspension_damping",), max_nfev=3)
    assert result.parameter("suspension_damping").unit == "kN·s/m"
    path = write_calibrated_toml(result)
    text = path.read_text(encoding="utf-8")
    assert "suspension_damping: 475 -> " in text
    line = next(t for t in text.splitlines() if t.startswith("suspension_damping = "))
    assert line.endswith("# kN·s/m, fitted")
    assert next(t for t in text.splitlines() if t.startswith("tire_stiffness = ")).endswith(
        "# N/m, as in campaign.toml"
    )
    vehicle = tomllib.loads(text)["vehicle"]
    assert list(vehicle) == [*calibrate_module.PARAMETERS, "wheelbase"]
