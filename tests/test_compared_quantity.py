"""A bond graph's output may be another quantity than an acceleration (a suspension travel in
m, a force, a pitch acceleration in rad/s²): the run is compared in that quantity's unit, every
label says so, and ISO 2631-1, which weights accelerations, is not evaluated on it.

Was: a suspension travel compared with a displacement channel got an "a_w" of 0.0035 "m/s²"
and a VDV (ISO 2631-1 applied to metres), every figure and table said m/s², and the run warned
"channel unit is 'm', not m/s^2" though metres were right; a full car's pitch acceleration
(rad/s²) was taken for a vertical one and compared with an m/s² channel.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from _campaigns import FS, HEAD, LOW_BUMP_HEIGHT
from _files import nvgate_text, write_text
from validate.bondgraph import load_bond_graph
from validate.bondgraph.parse import parse_document, parse_text
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.record_checks import pair_quantity
from validate.errors import ModelError
from validate.model import HalfSineBump, simulate
from validate.report.format import quantity_label, spectrum_unit
from validate.report.render import render
from validate.units import si_unit


def _travel_campaign(root: Path, output: str = "suspension_deflection") -> Path:
    """One run whose channel (in m) holds the quarter-car graph's own suspension travel over
    the low bump, met at 1.5 s, with a little noise: a correct tool finds it near perfect."""
    graph = load_bond_graph("builtin:quarter-car")
    bump = HalfSineBump(height=LOW_BUMP_HEIGHT, length=0.4)
    travel = simulate(graph, bump, 30.0, fs=FS, duration=4.0)["suspension_deflection"]
    n, start = int(4.0 * FS), int(1.5 * FS)
    data = np.zeros(n)
    data[start:] = travel.to_numpy()[: n - start]
    data += 1e-5 * np.random.default_rng(1).standard_normal(n)
    (root / "raw").mkdir(parents=True)
    write_text(root / "raw" / "v30.txt", nvgate_text([data], fs=FS, units=["m"]))
    text = HEAD.format(wheelbase=2.85, height=LOW_BUMP_HEIGHT)
    text += f'\n[model]\nbond_graph = "builtin:quarter-car"\noutput = "{output}"\n'
    text += "\n[acceptance]\npeak_error_max = 0.05\n"
    text += '\n[[runs]]\nid = "v30"\nspeed_kmh = 30\nfile = "raw/v30.txt"\nbump_time = 1.5\n'
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    ingest(root)
    return root


@pytest.fixture(scope="module")
def travel(tmp_path_factory):
    return compare(_travel_campaign(tmp_path_factory.mktemp("travel") / "c"))


def test_a_displacement_is_compared_in_metres_without_iso_2631(travel):
    (run,) = travel.runs
    assert (travel.compared_quantity, travel.compared_unit, run.unit) == (
        "displacement",
        "m",
        "m",
    )
    assert run.verdict == "pass"
    values = run.compared.metrics.values
    assert abs(values["peak_error_rel"]) < 0.01
    assert 0.01 < values["measured_peak"] < 0.05  # metres of travel over a 2 cm bump
    comfort = [k for k in values if k.startswith(("a_w", "vdv"))]
    assert comfort and all(values[k] is None for k in comfort)
    assert any(
        "ride comfort not evaluated: ISO 2631-1 weights accelerations, and this run compares a "
        "displacement" in w
        for w in run.warnings
    )
    assert not any("channel unit" in w for w in run.warnings)


def test_the_files_and_the_uncertainty_summary_say_metres(travel):
    import json

    from validate.campaign.results import results_files

    doc = json.loads(results_files(travel)["results.json"])
    assert doc["compared"] == {
        "output": "suspension_deflection",
        "quantity": "displacement",
        "unit": "m",
    }
    from validate.campaign.results import summary_html

    assert "measured peak (m)" in summary_html(travel)


def test_every_label_of_a_displacement_report_says_metres(travel):
    page = render(travel)
    text = re.sub(r"<[^>]+>", " ", page)
    assert "measured peak (m)" in text and "simulated peak (m)" in text  # summary, run table
    assert "RMSE (m)" in text
    assert "Peak displacement vs speed" in text
    assert "Peak |displacement| against speed" in text
    assert "displacement (m)" in page  # the run figures' axes (SVG text)
    assert "residual M − S (m)" in text or "M − S (m)" in page
    assert "|X(f)| (m s)" in page
    # m/s² is left only where the report speaks of gravity and of the spectrum of an
    # acceleration in the method section
    others = [text[max(0, m.start() - 60) : m.end()] for m in re.finditer("m/s²", text)]
    assert len(others) == 2, others
    assert all("9.80665" in o or "m/s for" in o for o in others), others


def test_pair_quantity_is_the_channels_unless_the_model_says_otherwise():
    assert pair_quantity(("x", None), "m/s^2") == "acceleration"
    assert pair_quantity(("x", "displacement"), "m") == "displacement"
    assert pair_quantity(("x", "acceleration"), "m") != "acceleration"  # ISO 2631 refuses it
    assert pair_quantity(("x", "displacement"), "m/s^2") != "acceleration"


def test_a_quantity_with_its_article():
    from validate.units import a_quantity

    assert [a_quantity(q) for q in ("acceleration", "displacement", "angular acceleration")] == [
        "an acceleration",
        "a displacement",
        "an angular acceleration",
    ]


def test_units_of_the_labels():
    assert [si_unit(q) for q in ("acceleration", "displacement", "force", "unknown")] == [
        "m/s^2",
        "m",
        "N",
        "",
    ]
    assert quantity_label("m/s^2") == "acceleration (m/s²)"
    assert quantity_label("rad/s^2") == "angular acceleration (rad/s²)"
    assert quantity_label("furlong") == "value (furlong)"
    # |X(f)| = |Δt Σ x_n e^(−j2πfnΔt)| is in the signal's unit times a second
    assert [spectrum_unit(u) for u in ("m/s^2", "m/s", "m", "N")] == ["m/s", "m", "m s", "N s"]


def test_a_pitch_acceleration_is_angular_and_not_compared_with_a_vertical_channel():
    graph = load_bond_graph("builtin:full-car")
    assert graph.output_quantity("pitch_acceleration") == "angular acceleration"
    assert graph.output_quantity("roll_acceleration") == "angular acceleration"
    assert graph.output_quantity("body_acceleration_cg") == "acceleration"
    from validate.campaign.record_checks import record_limits
    from validate.signal import Signal

    channel = Signal(data=np.zeros(400), fs=200.0, unit="m/s^2")
    pitch = ("pitch_acceleration", graph.output_quantity("pitch_acceleration"))
    (limit,) = record_limits(channel, None, 0.5, 1.5, compared=pitch)
    assert "not an angular acceleration as the model's output 'pitch_acceleration' is" in limit
    gyro = Signal(data=np.zeros(400), fs=200.0, unit="rad/s^2")
    assert record_limits(gyro, None, 0.5, 1.5, compared=("p", "angular acceleration")) == ()


GRAPH = """
[bond_graph]
name = "mass"
[parameters]
m = 2.0
k = 100.0
[elements]
SF = {{ type = "Sf", input = "road" }}
C1 = {{ type = "C", stiffness = "k" }}
I1 = {{ type = "I", inertia = "m" }}
J = {{ type = "1" }}
J0 = {{ type = "0" }}
[bonds]
list = [["SF", "J0"], ["J0", "C1"], ["J0", "J"], ["J", "I1"]]
[outputs]
{outputs}
"""


def _spec(outputs: str):
    text = GRAPH.format(outputs=outputs)
    return parse_document(parse_text(text, "m.toml"), source="m.toml")


@pytest.mark.parametrize(
    ("outputs", "error"),
    [
        ('a = { value = "acceleration:I1", unit = "g" }', "unit 'g' is not an SI unit it knows"),
        ('a = { value = "acceleration:I1", units = "m" }', "unknown key(s) units (value, unit)"),
        ('a = { unit = "m" }', "must be a string like"),
        ("a = 3", "must be a string like"),
    ],
)
def test_an_output_table_is_checked(outputs, error):
    with pytest.raises(ModelError, match=re.escape(error)):
        _spec(outputs)


def test_a_declared_unit_decides_the_quantity():
    spec = _spec('a = { value = "acceleration:I1", unit = "rad/s2" }')
    assert spec.outputs[0].unit == "rad/s^2"


def test_a_run_of_another_quantity_says_both_units(tmp_path):
    """A campaign of suspension travel with one accelerometer channel by mistake: that run is
    outside_validity, and its values say which unit is whose. Was: the model's metres
    labelled with the channel's m/s^2 (reviewer)."""
    from _campaigns import model_record

    root = _travel_campaign(tmp_path / "c")
    acc = model_record(
        30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(5), height=LOW_BUMP_HEIGHT
    )
    write_text(root / "raw" / "v30b.txt", nvgate_text([acc], fs=FS, units=["m/s^2"]))
    text = (root / "campaign.toml").read_text()
    text += '\n[[runs]]\nid = "v30b"\nspeed_kmh = 30\nfile = "raw/v30b.txt"\nbump_time = 1.5\n'
    (root / "campaign.toml").write_text(text)
    ingest(root)
    comparison = compare(root)
    good, wrong = comparison.runs
    assert (good.unit, wrong.unit) == ("m", "m/s^2 measured, m simulated")
    assert wrong.verdict == "outside_validity" and comparison.compared_unit == "m"
    page = re.sub(r"<[^>]+>", " ", render(comparison))
    assert "simulated peak (m/s² measured, m simulated)" in page  # the run's own table
    assert "1.925  (m/s² measured, m simulated)" in page  # its summary cells
