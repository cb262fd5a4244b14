"""The road registry: every ``[road] type`` parses from campaign.toml, simulates, is labelled
and described from its own declaration; ``iso8608`` end to end."""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
from typing import ClassVar

import numpy as np
import pytest
import scipy.signal

from _report_fixture import default_specs, make_comparison
from conftest import MANIFEST_HEAD, RUNS
from validate.campaign import load_manifest
from validate.campaign import sections as sections_module
from validate.errors import ManifestError
from validate.model import ROADS, HalfSineBump, ISO8608Road, Road, simulate
from validate.model.road import check_declared, declare
from validate.report import views
from validate.report.render import render_method

ROAD_BLOCK = 'type = "half_sine_bump"\nheight = 0.05\nlength = 0.4'

EXAMPLES = {
    "half_sine_bump": 'type = "half_sine_bump"\nheight = 0.05\nlength = 0.4',
    "trapezoidal_bump": (
        'type = "trapezoidal_bump"\nheight = 0.04\nramp_length = 0.1\nplateau_length = 0.3\n'
        "rounded = true"
    ),
    "profile": 'type = "profile"\nfile = "road.csv"',
    "iso8608": 'type = "iso8608"\nroad_class = "C"\nlength = 200.0\nseed = 3\nfade_in = 1.0',
}
"""A valid ``[road]`` of each registered type (a new type needs one here: see below)."""

HALF_SINE_FORMULA = "H sin(πVt/L)"

# ISO 8608 (Table, class geometric means): G_d(n0) = 16e-6 m^3 for class A, x4 per class
ISO8608_GD_N0 = {"A": 16e-6, "C": 256e-6, "E": 4096e-6}


def _campaign(campaign, road: str):
    (campaign / "road.csv").write_text("distance,height_mm\n0,0\n0.2,30\n0.5,30\n0.7,0\n2,0\n")
    (campaign / "campaign.toml").write_text(
        (MANIFEST_HEAD + RUNS).replace(ROAD_BLOCK, road), encoding="utf-8"
    )
    return campaign


def _one_line_error(campaign, road: str) -> str:
    with pytest.raises(ManifestError) as info:
        load_manifest(_campaign(campaign, road))
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(f"{campaign / 'campaign.toml'}: [road]: "), text
    return text


def test_every_registered_road_has_an_example():
    assert set(EXAMPLES) == set(ROADS)


@pytest.mark.parametrize("road_type", sorted(EXAMPLES))
def test_every_road_type_parses_and_simulates(campaign, road_type):
    manifest = load_manifest(_campaign(campaign, EXAMPLES[road_type]))
    assert manifest.road.type == road_type
    assert type(manifest.road_model) is ROADS[road_type]
    written = dict(line.split(" = ") for line in EXAMPLES[road_type].splitlines()[1:])
    assert set(manifest.road.params) == set(written)
    frame = simulate(manifest.quarter_car, manifest.road_model, 30.0, fs=1000.0, duration=2.0)
    values = frame.to_numpy()
    assert np.isfinite(values).all()
    assert np.abs(frame["sprung_acceleration"].to_numpy()).max() > 0.0


@pytest.mark.parametrize("road_type", sorted(EXAMPLES))
def test_unknown_key_is_refused(campaign, road_type):
    text = _one_line_error(campaign, EXAMPLES[road_type] + "\nheigth = 0.05")
    assert "unknown key 'heigth'" in text
    for p in ROADS[road_type].parameters():
        assert p.name in text  # the known keys are listed


BOUNDED = [
    (road_type, p.name, p.limit.hi * 10)
    for road_type, cls in ROADS.items()
    for p in cls.parameters()
    if p.limit is not None
]


@pytest.mark.parametrize(("road_type", "key", "value"), BOUNDED)
def test_out_of_bounds_values_name_file_and_key(campaign, road_type, key, value):
    lines = [line for line in EXAMPLES[road_type].splitlines() if not line.startswith(key)]
    text = _one_line_error(campaign, "\n".join([*lines, f"{key} = {value!r}"]))
    assert f"{key} must be " in text and "within" in text, text


@pytest.mark.parametrize(
    ("road_type", "edit", "expect"),
    [
        ("iso8608", ("seed = 3", "seed = -1"), "seed must be an integer >= 0, found -1"),
        ("iso8608", ("seed = 3", "seed = 2.5"), "seed must be an integer >= 0, found 2.5"),
        ("iso8608", ('road_class = "C"', 'road_class = "Z"'), "road_class must be one of A, B"),
        ("iso8608", ('road_class = "C"\n', ""), "missing required key 'road_class'"),
        ("iso8608", ("fade_in = 1.0", "fade_in = -1.0"), "fade_in must be >= 0, found -1"),
        ("trapezoidal_bump", ("rounded = true", "rounded = 1"), "rounded must be true or false"),
        ("trapezoidal_bump", ("height = 0.04", "height = 0.0"), "height must be within"),
        ("profile", ('file = "road.csv"', 'file = "none.csv"'), "profile file 'none.csv' not"),
    ],
)
def test_wrong_values_name_file_and_key(campaign, road_type, edit, expect):
    text = _one_line_error(campaign, EXAMPLES[road_type].replace(*edit))
    assert expect in text, text


def test_a_dip_is_a_negative_height(campaign):
    manifest = load_manifest(_campaign(campaign, ROAD_BLOCK.replace("0.05", "-0.05")))
    assert manifest.road_model == HalfSineBump(height=-0.05, length=0.4)


# ------------------------------------------------------------------ declarations, describe()
@pytest.mark.parametrize("road_type", sorted(ROADS))
def test_declarations_label_every_key_and_describe_names_them(road_type):
    cls = ROADS[road_type]
    text = cls.describe()
    assert isinstance(text, str) and text.strip()
    assert not re.search(r"[<>&]", text), "plain text: the template escapes it"
    assert cls.parameters(), road_type
    for p in cls.parameters():
        assert p.quantity and p.label.startswith(p.quantity), p
        if p.kind == "number":
            assert p.unit and p.limit is not None, p
        if p.kind == "choice":
            assert p.choices, p
        named = p.symbol or p.quantity
        assert named in text, (road_type, p.name, named)


def test_report_rows_take_the_road_types_labels():
    rows = views.parameter_rows(
        {"type": "trapezoidal_bump", "height": 0.05, "ramp_length": 0.1, "plateau_length": 0.0}
    )
    assert [(r["label"], r["unit"]) for r in rows] == [
        ("type", ""),
        ("plateau height H", "m"),
        ("ramp length R", "m"),
        ("plateau length P", "m"),
    ]
    iso = views.parameter_rows({"type": "iso8608", "road_class": "C", "length": 300.0})
    assert [(r["label"], r["unit"]) for r in iso][1:] == [
        ("ISO 8608 road class", ""),
        ("profile length L", "m"),
    ]


@pytest.fixture(scope="module")
def comparison():
    return make_comparison(default_specs()[:1], with_full_car=False, title="one run")


def _road_section(html: str) -> str:
    start = html.index("<h3>Road</h3>")
    return html[start : html.index("<h3>Processing</h3>", start)]


@pytest.mark.parametrize(
    "road",
    [
        {"type": "trapezoidal_bump", "height": 0.05, "ramp_length": 0.1, "plateau_length": 0.2},
        {"type": "iso8608", "road_class": "D", "length": 300.0, "seed": 1},
        {"type": "profile", "file": "road.csv"},
    ],
)
def test_method_section_describes_the_road_used(comparison, road):
    html = render_method(dataclasses.replace(comparison, road=road))
    section = _road_section(html)
    assert HALF_SINE_FORMULA not in html
    assert ROADS[road["type"]].describe() in section
    for p in ROADS[road["type"]].parameters():
        if p.name in road:
            assert p.label in section


def test_method_section_of_a_half_sine_bump(comparison):
    section = _road_section(render_method(comparison))
    assert HALF_SINE_FORMULA in section
    assert "bump height H" in section and "bump length L" in section


# -------------------------------------------------------- a new road type: one class, one line
@dataclasses.dataclass(frozen=True)
class StepRoad(Road):
    """A kerb: a step of height H (for the test, smoothed over a ramp of length R)."""

    height: float = dataclasses.field(metadata=declare("kerb height", "H", "m", signed=True))
    ramp: float = dataclasses.field(default=0.02, metadata=declare("ramp length", "R", "m"))

    NAME: ClassVar[str] = "kerb"

    def __post_init__(self) -> None:
        check_declared(self)

    @classmethod
    def describe(cls) -> str:
        return "A kerb of height H, reached over a straight ramp of length R: r(t) = h(Vt)."

    @property
    def extent(self) -> float:
        return self.ramp

    @property
    def end_height(self) -> float:
        return self.height

    @property
    def max_step_length(self) -> float:
        return self.ramp / 100.0

    @property
    def resolve_length(self) -> None:
        return None

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (0.0, self.ramp)

    def elevation(self, x: np.ndarray) -> np.ndarray:
        return self.height * np.clip(np.asarray(x, dtype=float) / self.ramp, 0.0, 1.0)

    def slope(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return np.where((x >= 0) & (x < self.ramp), self.height / self.ramp, 0.0)


def test_a_new_road_type_needs_only_its_class_and_a_registry_entry(
    campaign, comparison, monkeypatch
):
    registry = {**ROADS, StepRoad.NAME: StepRoad}
    render_module = importlib.import_module("validate.report.render")  # not the function
    for module in (sections_module, views, render_module):  # the one registry, seen by each
        monkeypatch.setattr(module, "ROADS", registry)
    manifest = load_manifest(_campaign(campaign, 'type = "kerb"\nheight = 0.08'))
    assert manifest.road_model == StepRoad(height=0.08)
    frame = simulate(manifest.quarter_car, manifest.road_model, 20.0, fs=1000.0, duration=1.0)
    assert np.isfinite(frame.to_numpy()).all()
    assert "ramp must be > 0" in _one_line_error(campaign, 'type = "kerb"\nheight = 0.08\nramp = 0')
    road = {"type": "kerb", **manifest.road.params}
    section = _road_section(render_method(dataclasses.replace(comparison, road=road)))
    assert StepRoad.describe() in section and "kerb height H" in section


# --------------------------------------------------------------------- iso8608 end to end
def test_iso8608_is_selectable_in_campaign_toml(campaign):
    road = (
        'type = "iso8608"\nroad_class = "C"\nlength = 2000.0\nspacing = 0.05\nseed = 3\n'
        "fade_in = 0.0"
    )
    manifest = load_manifest(_campaign(campaign, road))
    model = manifest.road_model
    assert isinstance(model, ISO8608Road)
    assert (model.road_class, model.length, model.spacing, model.seed, model.fade_in) == (
        "C",
        2000.0,
        0.05,
        3,
        0.0,
    )
    assert (model.n_min, model.n_max) == (0.011, 2.83)  # the declared defaults
    assert manifest.road.params == {
        "road_class": "C",
        "length": 2000.0,
        "spacing": 0.05,
        "seed": 3,
        "fade_in": 0.0,
    }
    _, h = model.profile
    # r.m.s. of the ISO 8608 PSD G_d(n0) (n/n0)^-2 over the band: G_d(n0) n0² (1/n1 - 1/n2)
    gd, n0, n1, n2 = ISO8608_GD_N0["C"], 0.1, 0.011, 2.83
    assert np.std(h) == pytest.approx(math.sqrt(gd * n0**2 * (1 / n1 - 1 / n2)), rel=0.05)
    # and the profile's own G_d(n0) (waviness 2) lies inside class C: 128e-6 .. 512e-6 m^3
    f, pxx = scipy.signal.welch(h, fs=1 / 0.05, nperseg=8192)
    band = (f >= 0.05) & (f <= 2.0)
    fit = np.exp(np.mean(np.log(pxx[band] * (f[band] / n0) ** 2)))
    assert gd / 2 < fit < gd * 2
    assert fit == pytest.approx(gd, rel=0.15)


def test_iso8608_classes_scale_by_two_in_rms(campaign):
    rms = {}
    for road_class in ("A", "E"):
        road = f'type = "iso8608"\nroad_class = "{road_class}"\nlength = 1000.0\nfade_in = 0.0'
        _, h = load_manifest(_campaign(campaign, road)).road_model.profile
        rms[road_class] = np.std(h)
    ratio = math.sqrt(ISO8608_GD_N0["E"] / ISO8608_GD_N0["A"])  # 4 classes: 2^4 = 16
    assert rms["E"] / rms["A"] == pytest.approx(ratio, rel=1e-9)  # same seed, same phases
