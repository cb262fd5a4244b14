"""``[model] tire`` reaches every simulation a comparison makes, not only the runs' own.

Was: the runs were compared with the unilateral tire, but the numerical uncertainty of the V&V 20
check, the references' model values and the trend simulated the linear tire, which pulls the
wheel down where the chosen tire leaves the road.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from _campaigns import FS, model_record, write_campaign
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.manifest import load_manifest
from validate.campaign.simulated import conditioned_peak
from validate.errors import ModelError
from validate.model import HalfSineBump, QuarterCarParams, simulate

SIMULATIONS = ("simulate", "simulate_sweep", "simulated_signal")
"""The functions through which the campaign package simulates a vehicle."""

CAMPAIGN = Path(__file__).resolve().parents[1] / "src" / "validate" / "campaign"

SHORT = "\n[processing]\nwindow_post = 1.0\n"
"""A compared window of 1 s: it holds the lift-off, and the event-driven runs stay short."""

REFERENCE = """
[[reference]]
source = "like"
speed_kmh = 30
value = "3.0"
kind = "measured"
quantity = "conditioned_peak"
"""


def _calls_without_a_tire(source: str) -> list[str]:
    """The simulation calls in ``source`` that do not name their tire, as ``line name()``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call):
            continue
        name = getattr(node.func, "id", getattr(node.func, "attr", ""))
        if name in SIMULATIONS and "unilateral_tire" not in {k.arg for k in node.keywords}:
            found.append(f"{node.lineno} {name}()")
    return found


def test_every_simulation_of_a_comparison_names_its_tire():
    """The property that would have caught the whole class: a simulation that leaves the tire
    to the default simulates the linear one, whatever the manifest says."""
    files = sorted(CAMPAIGN.glob("*.py"))
    assert len(files) > 20
    calls = [f"{f.name}:{c}" for f in files for c in _calls_without_a_tire(f.read_text("utf-8"))]
    assert calls == []
    source = "simulate(p, r, 30, fs=1)\nm.simulate_sweep(p, r, [30], unilateral_tire=True)\n"
    assert _calls_without_a_tire(source + "simulated_signal(p, m, 30)") == [
        "1 simulate()",
        "3 simulated_signal()",
    ]


def _peak(manifest, speed: float, fs: float, *, unilateral: bool) -> float:
    """The conditioned peak over the compared window of the campaign's quarter car over its
    road, simulated here with the tire asked for (the chain applied by ``conditioned_peak``)."""
    duration = manifest.processing["window_post"]
    frame = simulate(
        manifest.quarter_car,
        manifest.road_model,
        speed,
        fs=fs,
        duration=duration,
        unilateral_tire=unilateral,
    )
    acceleration = frame["sprung_acceleration"].to_numpy()
    return conditioned_peak(
        acceleration, manifest, fs, speed_kmh=speed, model="quarter_car", duration=duration
    )


@pytest.fixture(scope="module")
def lifting(tmp_path_factory):
    """Two passes at 30 km/h over the 5 cm bump, where the linear tire would leave the road,
    compared with the unilateral tire: (comparison, manifest) ('auto' simulates the same rows:
    test_auto_simulates_the_unilateral_tire_away_from_the_runs; the linear tire's references
    and trend: tests/test_compare.py)."""
    base = tmp_path_factory.mktemp("tires")
    runs = [
        {
            "id": f"v30-{k}",
            "nominal": 30,
            "data": model_record(30.0, bump_time=1.6, duration=4.0, rng=rng),
        }
        for k, rng in enumerate(np.random.default_rng(s) for s in (4, 5))
    ]
    model = '\n[model]\ntire = "unilateral"\n' + SHORT
    root = write_campaign(base / "c", runs, extra=REFERENCE + model)
    ingest(root)
    return compare(root), load_manifest(root)


@pytest.mark.slow
def test_the_references_and_the_trend_simulate_the_chosen_tire(lifting):
    comparison, manifest = lifting
    assert {r.compared.extras.tire for r in comparison.runs} == {"unilateral"}
    (reference,) = comparison.references
    expected = _peak(manifest, 30.0, FS, unilateral=True)
    assert reference.model_value == pytest.approx(expected, rel=1e-9)
    linear = _peak(manifest, 30.0, FS, unilateral=False)
    assert abs(linear - expected) > 0.05 * expected  # the two tires differ here
    trend = comparison.trend
    for k in (0, len(trend) // 2, len(trend) - 1):
        speed = float(trend["speed_kmh"].iloc[k])
        value = float(trend["quarter_car"].iloc[k])
        assert value == pytest.approx(_peak(manifest, speed, FS, unilateral=True), rel=1e-9)


def test_the_numerical_uncertainty_is_the_runs_tires(lifting):
    """u_num = |peak at fs − peak at 2 fs| of the run's own model, its tire included."""
    comparison, manifest = lifting
    (group,) = comparison.groups
    speed = comparison.runs[0].speed_used_kmh
    expected = abs(
        _peak(manifest, speed, FS, unilateral=True)
        - _peak(manifest, speed, 2 * FS, unilateral=True)
    )
    assert group.uncertainty.u_num == pytest.approx(expected, rel=1e-6, abs=1e-12)


def test_a_sweep_with_the_unilateral_tire_is_one_simulation_per_speed():
    """simulate_sweep's rows are simulate's columns for the unilateral tire too, and a speed
    at which the wheel leaves the road differs from the linear sweep."""
    from validate.model import simulate_sweep

    params, bump = QuarterCarParams.seed_table_5_1(), HalfSineBump(height=0.05, length=0.4)
    speeds = [12.0, 30.0]
    rows = simulate_sweep(params, bump, speeds, fs=FS, duration=1.5, unilateral_tire=True)
    linear = simulate_sweep(params, bump, speeds, fs=FS, duration=1.5)
    for row, speed in zip(rows, speeds, strict=True):
        frame = simulate(params, bump, speed, fs=FS, duration=1.5, unilateral_tire=True)
        np.testing.assert_array_equal(row, frame["sprung_acceleration"].to_numpy())
    assert np.max(np.abs(rows[1] - linear[1])) > 1.0
    with pytest.raises(ModelError, match="unknown output 'pitch'"):
        simulate_sweep(
            params, bump, speeds, fs=FS, duration=1.5, output="pitch", unilateral_tire=True
        )


def test_every_built_in_bond_graph_has_its_tires_checked():
    """A built-in model's tire contact is checked, one tire or four: its outputs tire_force
    or tire_force_<corner> are the efforts of its tire C elements (was: the full car names
    them tire_force_fl ... tire_force_rr, and its contact was never checked)."""
    from validate.bondgraph import BUILTIN_MODELS, builtin_bond_graph
    from validate.campaign.compared_model import _tires

    found = {name: _tires(builtin_bond_graph(name)) for name in BUILTIN_MODELS}
    assert {name: len(t) for name, t in found.items()} == {
        "quarter-car": 1,
        "quarter-car-unilateral": 1,
        "full-car": 4,
    }
    assert all(element.kind == "C" for tires in found.values() for _, element in tires)
    assert [e.unilateral for _, e in found["quarter-car-unilateral"]] == [True]


def _graph_campaign(root: Path, runs: list[dict], model: str) -> Path:
    write_campaign(root, runs, extra=model + "\n[acceptance]\npeak_error_max = 0.5\n" + SHORT)
    text = (root / "campaign.toml").read_text(encoding="utf-8")
    head, tail = text.split("[vehicle]", 1)
    text = head + "[vehicle]\nwheelbase = 2.85\n" + tail[tail.index("\n[road]") :]
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    ingest(root)
    return root


def test_the_full_car_graph_leaving_the_road_is_outside_validity(tmp_path):
    """builtin:full-car over the 5 cm bump: its linear tires would leave the road inside the
    compared window, so the run is outside_validity (was: pass, 'tire contact not checked')."""
    record = model_record(30.0, bump_time=1.6, duration=4.0, rng=np.random.default_rng(4))
    model = '\n[model]\nbond_graph = "builtin:full-car"\noutput = "sensor_acceleration"\n'
    root = _graph_campaign(tmp_path / "c", [{"id": "v30", "nominal": 30, "data": record}], model)
    (run,) = compare(root).runs
    assert run.verdict == "outside_validity"
    assert not any("tire contact not checked" in w for w in run.warnings)
    lift = run.compared.extras.lift_off
    assert lift.lifted and len(lift.corners) == 4 and lift.corner in {"fl", "fr", "rl", "rr"}
    assert 3000.0 < lift.static_load < 5000.0  # a corner's weight, the graph's equilibrium


def test_a_unilateral_tire_graph_with_repeated_runs_is_compared(tmp_path):
    """builtin:quarter-car-unilateral, two runs at one speed: the V&V 20 check's u_num comes
    from the graph itself (was: exit 2, the quarter car's unilateral_tire option passed to a
    graph)."""
    rng = np.random.default_rng(6)
    runs = [
        {
            "id": f"v30{k}",
            "nominal": 30,
            "data": model_record(30.0, bump_time=1.6, duration=4.0, rng=rng),
        }
        for k in "ab"
    ]
    model = '\n[model]\nbond_graph = "builtin:quarter-car-unilateral"\n'
    root = _graph_campaign(tmp_path / "c", runs, model)
    comparison = compare(root)
    assert {r.compared.extras.tire for r in comparison.runs} == {"unilateral"}
    assert {r.verdict for r in comparison.runs} <= {"pass", "fail"}
    (group,) = comparison.groups
    assert 0.0 <= group.uncertainty.u_num < 0.05


def test_the_trend_simulates_the_unilateral_tire_only_where_the_wheel_may_leave(
    tmp_path, monkeypatch
):
    """The trend's unilateral rows: an event-driven run at each speed where the linear tire's
    force comes near zero, the linear sweep elsewhere (the two are one model while the wheel
    is on the road): equal to a unilateral simulation at every speed, to the 1e-6 by which the
    linear sweep's exact discretisation (the road input interpolated between samples) and the
    event-driven run's integration of the road itself differ."""
    import validate.campaign.compare as module
    from validate.campaign.manifest import load_manifest

    run = {"id": "v30", "nominal": 30, "data": np.zeros(4096)}
    root = write_campaign(tmp_path / "c", [run], height=0.03)  # lifts at higher speeds only
    manifest = load_manifest(root)
    grid = np.array([10.0, 25.0, 40.0, 55.0, 70.0])
    calls: list[int] = []
    real = module.simulate_sweep

    def spy(params, road, speeds, **kw):
        if kw.get("unilateral_tire"):
            calls.append(len(speeds))
        return real(params, road, speeds, **kw)

    monkeypatch.setattr(module, "simulate_sweep", spy)
    swept = module._swept_peaks(manifest, manifest.quarter_car, grid, FS, unilateral_tire=True)
    assert calls and 0 < calls[0] < len(grid)  # some speeds lift, some do not
    each = [_peak(manifest, float(v), FS, unilateral=True) for v in grid]
    np.testing.assert_allclose(swept, each, rtol=2e-6)
    linear = module._swept_peaks(manifest, manifest.quarter_car, grid, FS, unilateral_tire=False)
    assert not np.allclose(swept, linear, rtol=1e-3)


@pytest.mark.parametrize(
    ("tire", "away"), [("linear", False), ("unilateral", True), ("auto", True)]
)
def test_auto_simulates_the_unilateral_tire_away_from_the_runs(tmp_path, tire, away):
    """Away from a run (the trend, the references) 'auto' simulates the unilateral tire, as
    'unilateral' does: auto keeps the linear tire only where it stays on the road over the
    compared window, and there the two are one model (the trend test above shows it)."""
    from validate.campaign.compare import _may_leave_road
    from validate.campaign.manifest import load_manifest

    run = {"id": "v30", "nominal": 30, "data": np.zeros(4096)}
    root = write_campaign(tmp_path / "c", [run], extra=f'\n[model]\ntire = "{tire}"\n')
    assert _may_leave_road(load_manifest(root)) is away
