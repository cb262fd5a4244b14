"""campaign.toml parsing: every mistake named with its file and place."""

from __future__ import annotations

import pytest

from conftest import MANIFEST_HEAD, RUNS
from validate.campaign import load_manifest
from validate.errors import ManifestError


def test_valid_manifest(campaign):
    manifest = load_manifest(campaign)
    assert manifest.name == "test-campaign"
    assert manifest.vehicle["sprung_mass"] == 378.25
    assert manifest.road.type == "half_sine_bump"
    assert manifest.road.params == {"height": 0.05, "length": 0.4}
    assert [r.id for r in manifest.runs] == ["v20", "v30", "v40"]
    assert manifest.runs[0].channel == "Input 1"
    assert manifest.runs[2].speed_kmh == 40.0
    assert manifest.runs[1].path == (campaign / "raw" / "run_30.uff").resolve()
    assert load_manifest(campaign / "campaign.toml").name == "test-campaign"


def _write(campaign, text):
    (campaign / "campaign.toml").write_text(text, encoding="utf-8")
    return campaign


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (
            lambda t: t.replace('name = "test-campaign"', 'name = "Test Campaign"'),
            r"\[campaign\]: name 'Test Campaign' must match",
        ),
        (
            lambda t: t.replace("tire_stiffness = 150000.0", "tire_stifness = 150000.0"),
            r"\[vehicle\]: unknown key 'tire_stifness'",
        ),
        (
            lambda t: t.replace("tire_stiffness = 150000.0\n", ""),
            r"\[vehicle\]: missing required key 'tire_stiffness'",
        ),
        (
            lambda t: t.replace("sprung_mass = 378.25", 'sprung_mass = "heavy"'),
            r"\[vehicle\]: sprung_mass must be a number, found 'heavy'",
        ),
        (
            lambda t: t.replace("sprung_mass = 378.25", "sprung_mass = -1.0"),
            r"\[vehicle\]: sprung_mass must be > 0, found -1",
        ),
        (
            lambda t: t.replace('type = "half_sine_bump"', 'type = "pothole"'),
            r"\[road\]: unknown type 'pothole'",
        ),
        (
            lambda t: t.replace("speed_kmh = 30.0", 'speed_kmh = "30"'),
            r"\[\[runs\]\] #2 \(id 'v30'\): speed_kmh must be a number",
        ),
        (
            lambda t: t.replace('id = "v30"', 'id = "v20"'),
            r"\[\[runs\]\] #2 \(id 'v20'\): duplicate run id 'v20' \(first used by run #1\)",
        ),
        (
            lambda t: t.replace('file = "raw/run_30.uff"', 'file = "../outside.uff"'),
            r"#2 \(id 'v30'\): file '../outside.uff' leaves the campaign folder",
        ),
        (
            lambda t: t.replace('file = "raw/run_30.uff"', 'file = "/etc/passwd"'),
            r"#2 \(id 'v30'\): file '/etc/passwd' is absolute",
        ),
        (
            lambda t: t.replace('channel = "Input 1"', 'chanel = "Input 1"'),
            r"#1 \(id 'v20'\): unknown key 'chanel'",
        ),
        (
            lambda t: t + "\n[acceptance]\npeak_eror_max = 0.15\n",
            r"\[acceptance\]: unknown key .peak_eror_max.",
        ),
        (lambda t: t.replace("[road]", "[road"), r"not valid TOML: .*line"),
        (
            lambda t: t.replace('file = "raw/run_30.uff"\n', ""),
            r"#2 \(id 'v30'\): missing required key 'file'",
        ),
        (
            lambda t: (
                t.replace("format", "format") + '\n[[runs]]\nid = "x"\nspeed_kmh = 5\n'
                'file = "raw/run_40.csv"\nformat = "wav"\n'
            ),
            r"#4 \(id 'x'\): format 'wav' is not one of",
        ),
    ],
)
def test_bad_manifests(campaign, edit, expect):
    path = _write(campaign, edit(MANIFEST_HEAD + RUNS))
    with pytest.raises(ManifestError, match=expect) as info:
        load_manifest(path)
    assert str(info.value).startswith(str(campaign / "campaign.toml"))


def test_missing_manifest(tmp_path):
    with pytest.raises(ManifestError, match="no campaign manifest here"):
        load_manifest(tmp_path)


def test_no_runs(campaign):
    _write(campaign, "runs = []\n" + MANIFEST_HEAD)
    with pytest.raises(ManifestError, match=r"\[\[runs\]\]: expected at least one"):
        load_manifest(campaign)


SECTIONS = """
[full_car]
preset = "xuv500"
anti_roll_front = 0.0
anti_roll_rear = 0.0
sensor = [1.17, 0.77]

[processing]
chain = [{ step = "detrend", method = "linear" }, { step = "lowpass", cutoff = 25.0 }]
speed_source = "measured"
window_post = 3.0

[acceptance]
peak_error_max = 0.15
iso18571_min = 0.8

[[reference]]
source = "Thesis Table 6.1"
speed_kmh = 20
value = "2.40"
kind = "measured"

[[reference]]
source = "Thesis Table 6.2"
speed_kmh = 20
value = 2.7153
kind = "simulated"
"""


def test_analysis_sections(campaign):
    _write(campaign, MANIFEST_HEAD + RUNS + SECTIONS)
    manifest = load_manifest(campaign)
    assert manifest.full_car.params.sprung_mass == 1513.0
    assert manifest.full_car.params.anti_roll_front == 0.0
    assert manifest.full_car.sensor == (1.17, 0.77)
    assert manifest.wheelbase == pytest.approx(1.17 + 1.68)
    assert manifest.processing["chain"][1] == {"step": "lowpass", "cutoff": 25.0}
    assert manifest.processing["speed_source"] == "measured"
    assert manifest.processing["window_post"] == 3.0
    assert manifest.processing["max_lag_s"] == 0.15  # default kept
    assert manifest.acceptance == {"peak_error_max": 0.15, "iso18571_min": 0.8}
    first, second = manifest.references
    assert (first.text, first.value, first.kind) == ("2.40", 2.4, "measured")
    assert (second.text, second.value) == ("2.7153", 2.7153)


def test_defaults_without_sections(campaign):
    manifest = load_manifest(campaign)
    assert manifest.full_car is None and manifest.wheelbase is None
    assert manifest.acceptance == {} and manifest.references == ()
    assert [s["step"] for s in manifest.processing["chain"]] == ["detrend", "lowpass"]


@pytest.mark.parametrize(
    ("edit", "expect"),
    [
        (
            lambda t: t.replace('{ step = "lowpass", cutoff = 25.0 }', '{ step = "smooth" }'),
            r"\[processing\] chain: .*smooth",
        ),
        (lambda t: t.replace("cutoff = 25.0", "cutoff = -1.0"), r"\[processing\] chain: "),
        (
            lambda t: t.replace('speed_source = "measured"', 'speed_source = "gps"'),
            r"\[processing\]: speed_source must be",
        ),
        (
            lambda t: t.replace(
                'speed_source = "measured"', 'speed_source = "measured"\ncomfort_weighting = "Wc"'
            ),
            r"\[processing\]: comfort_weighting must be one of 'auto', 'Wk', 'Wd', found 'Wc'",
        ),
        (
            lambda t: t.replace('preset = "xuv500"', 'preset = "tesla"'),
            r"\[full_car\]: preset 'tesla' is not known",
        ),
        (
            lambda t: t.replace("sensor = [1.17, 0.77]", "sensor = [1.17]"),
            r"\[full_car\]: sensor must be \[x, y\]",
        ),
        (lambda t: t.replace('preset = "xuv500"\n', ""), r"\[full_car\]: missing sprung_mass"),
        (
            lambda t: t.replace("iso18571_min = 0.8", "iso18571_min = 8"),
            r"\[acceptance\]: iso18571_min must be <= 1",
        ),
        (
            lambda t: t.replace('kind = "simulated"', 'kind = "guessed"'),
            r"\[\[reference\]\] #2: kind must be 'measured' or 'simulated'",
        ),
        (
            lambda t: t.replace('value = "2.40"', 'value = "two"'),
            r"\[\[reference\]\] #1: value 'two' is not a number",
        ),
        (
            lambda t: t.replace("anti_roll_front = 0.0", "anti_roll_front = -5.0"),
            r"\[full_car\]: anti_roll_front must be >= 0",
        ),
    ],
)
def test_bad_analysis_sections(campaign, edit, expect):
    path = _write(campaign, edit(MANIFEST_HEAD + RUNS + SECTIONS))
    with pytest.raises(ManifestError, match=expect):
        load_manifest(path)


def test_model_validation_errors_name_the_section(campaign):
    _write(
        campaign,
        (MANIFEST_HEAD + RUNS)
        .replace("length = 0.4", "length = 0.4\n")
        .replace('type = "half_sine_bump"', 'type = "trapezoidal_bump"')
        .replace("length = 0.4", "ramp_length = 0.1\nplateau_length = 0.0"),
    )
    manifest = load_manifest(campaign)
    assert manifest.road.type == "trapezoidal_bump"
    _write(
        campaign,
        (MANIFEST_HEAD + RUNS).replace(
            'type = "half_sine_bump"\nheight = 0.05\nlength = 0.4',
            'type = "profile"\nfile = "raw/road.csv"',
        ),
    )
    with pytest.raises(ManifestError, match=r"\[road\]: profile file 'raw/road.csv' not found"):
        load_manifest(campaign)
