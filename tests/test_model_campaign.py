"""A campaign whose model is a bond graph ([model] bond_graph, issue 14 item 5): the built-in
quarter-car graph compares exactly like the built-in quarter car, a seat model is validated on
a seat channel end to end (report, V&V input uncertainty over the graph's parameters), and bad
[model] sections are refused with one line."""

from __future__ import annotations

import shutil
import tomllib
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from _campaigns import FS, LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.bondgraph import load_bond_graph
from validate.campaign import ingest, load_manifest
from validate.campaign.calibrate import calibrate, write_calibrated_toml
from validate.campaign.compare import compare
from validate.errors import ManifestError, ValidateError
from validate.model import HalfSineBump, simulate
from validate.report import render
from validate.signal import Signal

SEAT = files("validate") / "examples" / "models" / "quarter_car_seat.toml"
SPEEDS = (30, 40)


def _runs(record) -> list[dict]:
    """One run per speed, the bump met at 1.0 s, with that trigger (every metric assessed)."""
    rng = np.random.default_rng(14)
    return [{"id": f"v{v}", "nominal": v, "data": record(v, rng), "bump_time": 1.0} for v in SPEEDS]


def _quarter_car_record(speed, rng):
    return model_record(speed, bump_time=1.0, duration=3.5, rng=rng, height=LOW_BUMP_HEIGHT)


def _seat_record(speed, rng):
    graph = load_bond_graph(Path(str(SEAT)))
    bump = HalfSineBump(height=LOW_BUMP_HEIGHT, length=0.4)
    a = simulate(graph, bump, speed, fs=FS, duration=2.5)["seat_acceleration"].to_numpy()
    out = np.zeros(round(3.5 * FS))
    start = round(1.0 * FS)
    out[start : start + a.size] = a
    return out + 0.02 * rng.standard_normal(out.size)


def test_the_builtin_quarter_car_graph_compares_like_the_quarter_car(tmp_path):
    plain = write_campaign(tmp_path / "plain", _runs(_quarter_car_record), height=LOW_BUMP_HEIGHT)
    graph = write_campaign(
        tmp_path / "graph",
        _runs(_quarter_car_record),
        height=LOW_BUMP_HEIGHT,
        extra='\n[model]\nbond_graph = "builtin:quarter-car"\n',
    )
    ingest(plain)
    ingest(graph)
    a, b = compare(plain), compare(graph)
    assert b.model == "bond graph quarter-car" and a.model == "quarter car"
    for ra, rb in zip(a.runs, b.runs, strict=True):
        assert rb.compared.peak.simulated_peak == pytest.approx(
            ra.compared.peak.simulated_peak, rel=1e-9
        )
        for key in ("iso18571", "sprague_geers_c", "nrmse", "correlation"):
            assert rb.compared.metrics[key] == pytest.approx(ra.compared.metrics[key], rel=1e-6)
    html = render(b)
    assert 'data-model="bond-graph"' in html and "d(p_I3) = SE2" in html
    assert "bond graph quarter-car at the driven speeds, mean (m/s²)" in html  # the trend table


@pytest.mark.parametrize("name", ["quarter-car", "quarter-car-unilateral"])
def test_a_builtin_quarter_car_graph_takes_the_vehicle_table(tmp_path, name):
    """``[vehicle]`` values are compiled into the built-in quarter-car graphs, as into the
    default model, under ``[model.parameters]``. Was: the graph's own Table 5.1 values were
    simulated (K6 = 14900), while the report listed the manifest's k_s = 22350 as the model."""
    stiffer = write_campaign(
        tmp_path / "c",
        _runs(_quarter_car_record),
        height=LOW_BUMP_HEIGHT,
        extra=f'\n[model]\nbond_graph = "builtin:{name}"\n',
    )
    manifest = stiffer / "campaign.toml"
    text = manifest.read_text(encoding="utf-8")
    assert "suspension_stiffness = 14900.0" in text
    manifest.write_text(
        text.replace("suspension_stiffness = 14900.0", "suspension_stiffness = 22350.0")
    )
    graph = load_manifest(stiffer).model.graph
    assert graph is not None and graph.parameters["K6"] == 22350.0
    assert graph.parameters["M3"] == load_manifest(stiffer).quarter_car.sprung_mass
    manifest.write_text(manifest.read_text() + "\n[model.parameters]\nK6 = 20000.0\n")
    assert load_manifest(stiffer).model.graph.parameters["K6"] == 20000.0


def test_a_seat_model_is_validated_on_the_seat_channel(tmp_path):
    root = tmp_path / "seat"
    (root / "models").mkdir(parents=True)
    shutil.copy(str(SEAT), root / "models" / "seat.toml")
    extra = (
        '\n[model]\nbond_graph = "models/seat.toml"\noutput = "seat_acceleration"\n'
        '\n[uncertainty]\nR17 = "20%"\nK16 = "10%"\n'
    )
    write_campaign(root, _runs(_seat_record), height=LOW_BUMP_HEIGHT, extra=extra)
    text = (root / "campaign.toml").read_text(encoding="utf-8")
    head, tail = text.split("[vehicle]", 1)
    text = head + "[vehicle]\nwheelbase = 2.85\n" + tail[tail.index("\n[road]") :]
    (root / "campaign.toml").write_text(  # with a bond graph [vehicle] may hold only this
        text.replace('file = "raw/', 'location = "seat"\nfile = "raw/'), encoding="utf-8"
    )
    ingest(root)
    result = compare(root)
    for run in result.runs:
        assert run.compared is not None
        assert abs(run.compared.metrics["peak_error_rel"]) < 0.02  # the model made the data
        assert run.compared.simulated.meta["model"] == "quarter-car-seat"
    budget = {b.name for g in result.groups for b in g.input_uncertainty.budget}
    assert budget == {"R17", "K16"}
    html = render(result)
    assert "bond graph quarter-car-seat" in html and "d(p_I14) = K16*q_C16" in html
    assert "Quarter car (two masses" not in html  # no [vehicle]: no quarter car to show
    with pytest.raises(ValidateError, match="name the graph's parameters to fit"):
        calibrate(root)  # the quarter car's default parameters mean nothing to a graph


def test_calibrate_fits_a_bond_graphs_parameters(tmp_path):
    """The seat records were made with R17 = 900 N s/m; started at 600 the fit returns it, and
    calibrated.toml holds [model.parameters] ready to paste (with the [calibration] table)."""
    root = tmp_path / "seat"
    (root / "models").mkdir(parents=True)
    shutil.copy(str(SEAT), root / "models" / "seat.toml")
    extra = (
        '\n[model]\nbond_graph = "models/seat.toml"\noutput = "seat_acceleration"\n'
        "\n[model.parameters]\nR17 = 600.0\n"
    )
    write_campaign(root, _runs(_seat_record), height=LOW_BUMP_HEIGHT, extra=extra)
    ingest(root)
    result = calibrate(root, params=["R17"])
    fitted = result.parameter("R17")
    assert fitted.value == pytest.approx(900.0, rel=0.01)  # the records' own value
    assert fitted.identified and fitted.ci95[1] - fitted.ci95[0] < 0.05 * fitted.value
    assert result.metrics_after.peak_error_mean_abs < result.metrics_before.peak_error_mean_abs
    path = write_calibrated_toml(result, root)
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    assert doc["model"]["parameters"]["R17"] == pytest.approx(fitted.value, rel=1e-6)
    assert doc["model"]["parameters"]["K16"] == 45000.0 and "vehicle" not in doc
    assert doc["calibration"]["parameters"] == ["R17"]
    with pytest.raises(ValidateError, match="valid parameters: M3, M9"):
        calibrate(root, params=["suspension_damping"])


@pytest.mark.parametrize(
    ("model", "match"),
    [
        ('bond_graph = "builtin:quarter-car"\noutput = "seat_acceleration"', "output 'seat_"),
        ('bond_graph = "builtin:quarter-car"\ntire = "unilateral"', "models its own contact"),
        ('bond_graph = "builtin:quarter-car"\n[model.parameters]\nK99 = 1.0', "unknown"),
        ('bond_graph = "../elsewhere.toml"', "leaves the campaign folder"),
        ('bond_graph = "builtin:tricycle"', "tricycle"),
        ('output = "sprung_acceleration"', "needs bond_graph"),
        # what every run would fail on is refused with the manifest (was: each run
        # not_compared, exit 1, and calibrate blamed "no event found in any record")
        ('bond_graph = "builtin:quarter-car"\n[model.parameters]\nK6 = 0.0', "no static equi"),
        ('bond_graph = "models/still.toml"', "no road input, so the bump moves nothing"),
    ],
)
def test_bad_model_sections_are_refused(tmp_path, model, match):
    models = tmp_path / "c" / "models"
    models.mkdir(parents=True)
    graph = (files("validate") / "bondgraph" / "models" / "quarter_car.toml").read_text()
    road = 'SF10 = { type = "Sf", input = "road" }'
    assert road in graph
    (models / "still.toml").write_text(graph.replace(road, 'SF10 = { type = "Sf", flow = 0.0 }'))
    root = write_campaign(
        tmp_path / "c", _runs(_quarter_car_record)[:1], extra=f"\n[model]\n{model}\n"
    )
    with pytest.raises(ManifestError, match=match) as err:
        load_manifest(root)
    assert "[model]" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("tire", ["", "-unilateral"])
def test_the_rate_is_checked_against_the_graphs_own_wheel_hop_linear_or_not(tmp_path, tire):
    """Was: a nonlinear graph's wheel hop was not checked (the [vehicle] quarter car's or
    none): a 32 Hz record passed against the tester's 31.6 Hz wheel hop (K11 = 1.5e6). About
    rest the unilateral tire is in contact: the same modes as the linear graph's."""
    from validate.campaign.compare_run import _rate_model
    from validate.campaign.record_checks import highest_natural_frequency, nyquist_shortfall

    extra = f'\n[model]\nbond_graph = "builtin:quarter-car{tire}"\n[model.parameters]\n'
    root = write_campaign(
        tmp_path / "c", _runs(_quarter_car_record)[:1], extra=extra + "K11 = 1.5e6\n"
    )
    manifest = load_manifest(root)
    m_s, m_us, k_s, k_t = 378.25, 38.42, 14900.0, 1.5e6
    # the two-mass model's eigenfrequencies, undamped (the damping moves them by < 1 %)
    trace, det = k_s / m_s + (k_s + k_t) / m_us, k_s * k_t / (m_s * m_us)
    hop = np.sqrt((trace + np.sqrt(trace**2 - 4 * det)) / 2) / (2 * np.pi)
    f_max = highest_natural_frequency(_rate_model(manifest))
    assert f_max == pytest.approx(hop, rel=0.01) and 31 < f_max < 32.5
    for fs, short in ((32.0, True), (100.0, False)):
        record = Signal(data=np.zeros(64), fs=fs, name="a", unit="m/s^2")
        assert (nyquist_shortfall(record, _rate_model(manifest)) is not None) is short


def test_model_check_lines_describe_the_graph():
    from validate.bondgraph.summary import summary_lines

    lines = summary_lines(load_bond_graph(Path(str(SEAT))))
    text = "\n".join(lines)
    assert "states (6): p_I3, q_C6, p_I9, q_C11, p_I14, q_C16" in text
    assert "SF10 (0 m behind the front axle)" in text
    assert "d(p_I14) = K16*q_C16 + R17*(p_I3/M3 - p_I14/M14) + SE13" in text
    # at rest the cushion carries the seat's weight, the tire the body's and the seat's
    assert (
        "effort of C16 = 882.598" in text and "effort of C11 = 4968.74" in text
    )  # (M3 + M9 + M14) g


def test_model_commands(tmp_path, capsys):
    import xml.etree.ElementTree as ET

    from validate.cli import main

    assert main(["model", "check", str(SEAT)]) == 0
    assert "states (6)" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"  # two flow sources on one 1-junction: a causal conflict
    bad.write_text(
        '[bond_graph]\nname = "bad"\n[elements]\nA = { type = "Sf", flow = 1.0 }\n'
        'B = { type = "Sf", flow = 2.0 }\nj = { type = "1" }\n'
        '[bonds]\nlist = [["A", "j"], ["B", "j"]]\n'
        '[outputs]\nf = "flow:A"\n'
    )
    assert main(["model", "check", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.toml" in err and "j" in err
    svg = tmp_path / "seat.svg"
    assert main(["model", "draw", str(SEAT), "--out", str(svg)]) == 0
    root = ET.fromstring(svg.read_text(encoding="utf-8"))
    assert root.tag.endswith("svg") and root.find("{http://www.w3.org/2000/svg}title") is not None
    out = tmp_path / "seat.csv"
    code = main(["simulate", "--model", str(SEAT), "--speed", "30", "--out", str(out)])
    assert code == 0
    header = out.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[:3] == ["speed_kmh", "time", "seat_acceleration"]


@pytest.mark.slow
def test_worker_processes_compare_with_the_graph_they_are_given(tmp_path):
    """Was: a worker reloaded the graph from its file, so `validate calibrate --jobs 2` on a
    bond-graph campaign would have compared the fitted model with the start one. The workers
    now receive the graph's parameters: jobs = 2 equals jobs = 1 for a changed graph, and the
    change shows (it is not the file's graph that was compared)."""
    from dataclasses import replace

    from validate.campaign.compare import compare_runs, ingested_runs

    root = write_campaign(
        tmp_path / "g",
        _runs(_quarter_car_record),
        height=LOW_BUMP_HEIGHT,
        extra='\n[model]\nbond_graph = "builtin:quarter-car"\n',
    )
    ingest(root)
    manifest = load_manifest(root)
    changed = replace(
        manifest,
        model=replace(manifest.model, graph=manifest.model.graph.with_parameters({"R7": 900.0})),
    )
    tasks, _ = ingested_runs(changed)
    serial = compare_runs(changed, tasks, jobs=1)
    parallel = compare_runs(changed, tasks, jobs=2)
    file_graph = compare_runs(manifest, tasks[:1], jobs=1)
    assert [r.row for r in parallel] == [r.row for r in serial]
    peak = serial[0].compared.peak.simulated_peak
    assert peak != pytest.approx(file_graph[0].compared.peak.simulated_peak, rel=1e-3)


@pytest.mark.parametrize(
    ("curve", "pulls"),
    [
        ("[[-1.0, 0.0], [0.0, 0.0], [1.0, 150000.0]]", False),  # the tester's: pushes only
        ("[[-1.0, 0.0], [0.0, 0.0], [0.01, 1500.0], [1.0, 300000.0]]", False),  # progressive
        ("[[-1.0, -150000.0], [1.0, 150000.0]]", True),  # a linear spring written as a curve
        ("[[-1.0, 10.0], [0.0, 0.0], [1.0, 150000.0]]", False),  # pushes on both sides
        ("[[0.0, 0.0], [1.0, 150000.0]]", True),  # extrapolated below 0 with its slope
    ],
)
def test_a_tire_curve_that_cannot_pull_is_a_tire_that_can_leave_the_road(tmp_path, curve, pulls):
    """Was: only `unilateral = true` counted, so a tire written as a curve with no force in
    extension, which simulates the same contact loss, read as a linear tire lifting off:
    outside_validity where builtin:quarter-car-unilateral passes."""
    from validate.campaign.compared_model import cannot_pull, model_tire

    text = (files("validate") / "bondgraph" / "models" / "quarter_car_unilateral.toml").read_text()
    tire = 'C11  = { type = "C", stiffness = "K11", unilateral = true }'
    assert tire in text
    models = tmp_path / "c" / "models"
    models.mkdir(parents=True)
    (models / "tire.toml").write_text(
        text.replace(tire, f'C11 = {{ type = "C", curve = {curve} }}')
    )
    extra = '\n[model]\nbond_graph = "models/tire.toml"\n'
    root = write_campaign(tmp_path / "c", _runs(_quarter_car_record)[:1], extra=extra)
    manifest = load_manifest(root)
    graph = manifest.model.graph
    (element,) = [e for e in graph.spec.elements if e.name == "C11"]
    rest = graph.equilibrium().efforts["C11"]
    assert rest > 0  # compressed by the weights at rest
    assert cannot_pull(element, rest) is not pulls
    assert model_tire(manifest, None) == ("linear" if pulls else "unilateral")


def test_simulate_with_a_campaign_uses_its_models_parameters(tmp_path, capsys):
    """Was: `simulate --model FILE --params CAMPAIGN` took only the campaign's road and ran
    the file's own values, while the campaign's report simulated its [model.parameters]."""
    from validate.cli import main

    models = tmp_path / "c" / "models"
    models.mkdir(parents=True)
    graph_file = models / "car.toml"
    graph_file.write_text(
        (files("validate") / "bondgraph" / "models" / "quarter_car.toml").read_text()
    )
    extra = '\n[model]\nbond_graph = "models/car.toml"\n[model.parameters]\nK6 = 30000.0\n'
    root = write_campaign(
        tmp_path / "c", _runs(_quarter_car_record)[:1], extra=extra, height=LOW_BUMP_HEIGHT
    )
    out = tmp_path / "runs.csv"
    argv = ["simulate", "--model", str(graph_file), "--params", str(root), "--speed", "20"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "with its [model.parameters]" in capsys.readouterr().out
    bump = HalfSineBump(height=LOW_BUMP_HEIGHT, length=0.4)
    peaks = {}
    for k6 in (14900.0, 30000.0):
        frame = simulate(
            load_bond_graph(graph_file, parameters={"K6": k6}), bump, 20.0, fs=1000.0, duration=3.0
        )
        peaks[k6] = float(np.max(np.abs(frame["sprung_acceleration"])))
    written = np.loadtxt(out, delimiter=",", skiprows=1, usecols=2)  # sprung_acceleration
    assert float(np.max(np.abs(written))) == pytest.approx(peaks[30000.0], rel=1e-9)
    assert abs(peaks[30000.0] - peaks[14900.0]) > 0.1 * peaks[14900.0]  # the test can tell


LEVER = """\
[bond_graph]
name = "lever"
[parameters]
M3 = 378.25
M9 = 38.42
n = 0.6                 # lever ratio; the wheel rates n^2*K6 and n^2*R7 do not depend on it
K6 = "14900.0 / n**2"
R7 = "475.0 / n**2"
K11 = 150000.0
[elements]
SE2  = { type = "Se", effort = "-M3 * g" }
SE8  = { type = "Se", effort = "-M9 * g" }
I3   = { type = "I", inertia = "M3" }
C6   = { type = "C", stiffness = "K6" }
R7   = { type = "R", resistance = "R7" }
I9   = { type = "I", inertia = "M9" }
C11  = { type = "C", stiffness = "K11" }
SF10 = { type = "Sf", input = "road" }
TF1  = { type = "TF", modulus = "n" }
s1   = { type = "1" }
u1   = { type = "1" }
d0   = { type = "0" }
r1   = { type = "1" }
r2   = { type = "1" }
t0   = { type = "0" }
[bonds]
list = [
  ["SE2", "s1"], ["s1", "I3"], ["d0", "s1"],
  ["SE8", "u1"], ["u1", "d0"], ["d0", "r1"], ["r1", "TF1"], ["TF1", "r2"],
  ["r2", "C6"], ["r2", "R7"],
  ["t0", "u1"], ["u1", "I9"], ["SF10", "t0"], ["t0", "C11"],
]
[outputs]
sprung_acceleration = "acceleration:I3"
tire_force = "effort:C11"
"""
"""A quarter car whose suspension acts through a lever of ratio n, with its rates written as
n-independent wheel rates: the runs barely inform n (the tester's graph)."""


def test_calibrating_a_parameter_the_runs_barely_inform_says_so(tmp_path):
    """Was: an OverflowError traceback (exit 1): e^(1.96 sigma) of its 95 % interval
    overflowed, sigma being in the hundreds."""
    models = tmp_path / "c" / "models"
    models.mkdir(parents=True)
    (models / "lever.toml").write_text(LEVER)
    extra = '\n[model]\nbond_graph = "models/lever.toml"\n'
    root = write_campaign(
        tmp_path / "c", _runs(_quarter_car_record), extra=extra, height=LOW_BUMP_HEIGHT
    )
    ingest(root)
    result = calibrate(root, params=["n"])
    (n,) = result.parameters
    assert not n.identified and n.ci95[1] > 100 * n.value
    assert any(w.startswith("n ") for w in result.warnings)  # not identified, or at a bound


def test_a_graphs_lift_off_names_the_remedy_a_graph_has(tmp_path):
    """Was: "choose [model] tire = 'unilateral' or 'auto'", which a graph campaign refuses."""
    extra = '\n[model]\nbond_graph = "builtin:quarter-car"\n'
    root = write_campaign(tmp_path / "c", _runs(_quarter_car_record)[:1], extra=extra)
    ingest(root)  # over the 5 cm bump the linear tire would leave the road
    (run,) = compare(root).runs
    (assumption,) = run.compared.extras.assumptions
    assert assumption.endswith("(give the graph's tire C unilateral = true)")
