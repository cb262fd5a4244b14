"""Campaign comparison on synthetic runs from a known model: lags, speeds, metrics, files."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from _campaigns import FS, model_record, write_campaign
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.results import RESULT_COLUMNS
from validate.comfort import COMFORT_AXES, comfort_label
from validate.errors import CampaignError

METRICS = [
    "measured_peak",
    "simulated_peak",
    "peak_error_rel",
    "rmse",
    "nrmse",
    "correlation",
    "theil_u",
    "sprague_geers_c",
    "russell_c",
    "lag_s",
    "a_w_measured",
    "a_w_simulated",
    "vdv_measured",
    "vdv_simulated",
]


@pytest.fixture(scope="module")
def two_hit_campaign(tmp_path_factory):
    """Runs 3-4 % faster than nominal with both axle hits, random onsets, noise."""
    rng = np.random.default_rng(2024)
    runs, truth = [], {}
    for run_id, nominal, factor in [
        ("v20", 20, 1.03),
        ("v30", 30, 0.97),
        ("v40a", 40, 1.04),
        ("v40b", 40, 1.035),
    ]:
        speed = nominal * factor
        bump = rng.uniform(2.0, 3.0)
        data = model_record(speed, bump_time=bump, duration=7.0, rng=rng, rear=0.7)
        runs.append({"id": run_id, "nominal": nominal, "data": data})
        truth[run_id] = (speed, bump)
    root = write_campaign(
        tmp_path_factory.mktemp("c") / "two-hit",
        runs,
        extra='\n[processing]\nspeed_source = "measured"\n',
    )
    ingest(root)
    return root, truth, compare(root)


def test_lags_and_speeds_recovered(two_hit_campaign):
    _, truth, result = two_hit_campaign
    for run in result.runs:
        speed, bump = truth[run.run_id]
        assert run.row["bump_time_s"] == pytest.approx(bump, abs=1e-3), run.run_id
        assert run.speed_measured_kmh == pytest.approx(speed, rel=0.01), run.run_id
        u = run.speed.measured_u_kmh
        assert 0 < u < 0.01 * speed and run.row["speed_measured_u_kmh"] == u
        assert run.speed_used_kmh == run.speed_measured_kmh


def test_every_metric_column_filled(two_hit_campaign):
    _, _, result = two_hit_campaign
    table = result.table
    assert list(table.columns) == list(RESULT_COLUMNS)
    assert table["run_id"].tolist() == ["v20", "v30", "v40a", "v40b"]
    assert table[METRICS].notna().all().all()
    # no trigger: the ISO 18571 rating (it holds the phase score E_P) is not assessed
    assert table[["iso18571", "iso18571_grade"]].isna().all().all()
    assert table["passed"].isna().all()  # no acceptance criteria
    group = next(g for g in result.groups if g.speed_kmh == 40)
    assert group.run_ids == ("v40a", "v40b")
    assert group.measured_peak_std is not None and group.corridor is not None
    assert 0 <= group.simulation_inside <= 1
    assert group.uncertainty.n == 2
    # the trend plots the group where it was driven: the mean of the measured speeds
    driven = table.set_index("run_id").loc[["v40a", "v40b"], "speed_measured_kmh"].mean()
    assert group.driven_speed_kmh == pytest.approx(driven)
    assert group.driven_speed_kmh > 40.5  # the runs were 3-4 % fast


def test_results_files(two_hit_campaign, tmp_path):
    _, _, result = two_hit_campaign
    csv_path, json_path = result.save(tmp_path / "out")
    table = pd.read_csv(csv_path)
    assert list(table.columns) == list(RESULT_COLUMNS)
    np.testing.assert_allclose(table["measured_peak"], result.table["measured_peak"], rtol=1e-9)
    doc = json.loads(json_path.read_text())
    assert doc["campaign"] == "synthetic"
    assert [r["run_id"] for r in doc["runs"]] == ["v20", "v30", "v40a", "v40b"]
    assert doc["runs"][0]["iso18571_grade"] is None  # no trigger: not assessed
    assert doc["runs"][0]["passed"] is None
    groups = {g["speed_kmh"]: g for g in doc["groups"]}
    assert groups[40.0]["n"] == 2 and groups[40.0]["vv20_verdict"] == "inconclusive"
    # two repeats: u_D has 1 dof, u_num (exact) adds a little: k = t_0.975(nu_eff) near 12.7
    assert 1.0 <= groups[40.0]["dof"] < 1.2
    assert groups[40.0]["coverage_factor"] == pytest.approx(
        scipy.stats.t.ppf(0.975, groups[40.0]["dof"])
    )
    assert groups[20.0]["vv20_verdict"] is None  # one run: no V&V 20 check


def test_model_against_itself_scores_perfectly(tmp_path):
    rng = np.random.default_rng(5)
    runs = [
        {
            "id": f"r{k}",
            "nominal": v,
            "data": model_record(v, bump_time=2.0 + 0.123 * k, duration=6.0, rng=rng, noise=0.0),
            "bump_time": 2.0 + 0.123 * k,  # the trigger: the rating needs the common origin
        }
        for k, v in enumerate((20, 35))
    ]
    root = write_campaign(
        tmp_path / "same",
        runs,
        extra="\n[acceptance]\npeak_error_max = 0.01\niso18571_min = 0.94\n",
    )
    ingest(root)
    result = compare(root)
    for run in result.runs:
        assert abs(run.row["peak_error_rel"]) < 1e-3
        assert run.row["sprague_geers_c"] < 0.01
        assert run.row["iso18571"] > 0.97 and run.row["iso18571_grade"] == "excellent"
        assert run.passed is True and run.failures == ()
        assert run.speed_measured_kmh is None  # one hit only: no speed from the data
        assert abs(run.row["bump_time_s"] - (2.0 + 0.123 * int(run.run_id[1]))) < 2e-4


def test_failing_criteria_and_a_run_without_event(tmp_path):
    rng = np.random.default_rng(6)
    good = model_record(30, bump_time=2.5, duration=6.0, rng=rng) * 1.5  # 50 % too strong
    quiet = 0.02 * rng.standard_normal(int(6 * FS))
    root = write_campaign(
        tmp_path / "mixed",
        [
            {"id": "strong", "nominal": 30, "data": good},
            {"id": "quiet", "nominal": 30, "data": quiet},
        ],
        extra="\n[acceptance]\npeak_error_max = 0.15\n",
    )
    ingest(root)
    result = compare(root)
    strong, silent = result.runs
    assert strong.passed is False
    assert strong.failures and "peak error" in strong.failures[0]
    assert strong.row["peak_error_rel"] == pytest.approx(1 / 1.5 - 1, abs=0.02)
    assert silent.compared is None and silent.passed is None
    assert any("no event found above the noise floor" in w for w in silent.warnings)
    row = result.table.set_index("run_id").loc["quiet"]
    assert pd.isna(row["measured_peak"]) and "no event found" in row["warnings"]
    assert len(result.groups) == 1  # the silent run is not in the speed group


def test_not_ingested(tmp_path):
    rng = np.random.default_rng(7)
    root = write_campaign(
        tmp_path / "new",
        [{"id": "a", "nominal": 30, "data": model_record(30, bump_time=2, duration=5, rng=rng)}],
    )
    with pytest.raises(CampaignError, match="nothing ingested yet"):
        compare(root)


def test_parallel_runs_give_identical_results(two_hit_campaign, tmp_path):
    root, _, serial = two_hit_campaign
    parallel = compare(root, jobs=2)
    one = serial.save(tmp_path / "one")[1].read_text().splitlines()
    two = parallel.save(tmp_path / "two")[1].read_text().splitlines()
    # byte for byte, apart from the one timestamp field
    assert [x for x in one if '"created_at"' not in x] == [
        x for x in two if '"created_at"' not in x
    ]
    again = compare(root).save(tmp_path / "again")[1].read_text().splitlines()
    assert [x for x in one if '"created_at"' not in x] == [
        x for x in again if '"created_at"' not in x
    ]
    with pytest.raises(CampaignError, match="jobs must be >= 1"):
        compare(root, jobs=0)


def test_calibrated_parameters_compared_side_by_side(tmp_path):
    import shutil

    from validate.report import render

    rng = np.random.default_rng(8)
    runs = [
        {
            "id": f"r{k}",
            "nominal": v,
            "data": model_record(v, bump_time=2.0 + 0.2 * k, duration=5.0, rng=rng),
        }
        for k, v in enumerate((25, 45))
    ]
    root = write_campaign(tmp_path / "nominal", runs)
    stiff = write_campaign(tmp_path / "stiff", runs)
    manifest = (stiff / "campaign.toml").read_text()
    (stiff / "campaign.toml").write_text(
        manifest.replace("suspension_stiffness = 14900.0", "suspension_stiffness = 18000.0")
    )
    (root / "calibrated.toml").write_text(
        "# from validate calibrate\n[vehicle]\nsprung_mass = 378.25\nunsprung_mass = 38.42\n"
        "suspension_stiffness = 18000.0\nsuspension_damping = 475.0\n"
        "tire_stiffness = 150000.0\nwheelbase = 2.85\n"
    )
    for folder in (root, stiff):
        ingest(folder)
    result = compare(root)
    expected = compare(stiff).table  # the same runs with the stiffer spring in campaign.toml
    assert result.calibrated is not None
    assert result.calibrated.vehicle["suspension_stiffness"] == 18000.0
    pd.testing.assert_series_equal(
        result.calibrated.table["peak_error_rel"], expected["peak_error_rel"]
    )
    assert not np.allclose(result.table["peak_error_rel"], expected["peak_error_rel"])
    html = render(result)
    assert 'id="calibration"' in html and "calibrated.toml" in html
    doc = json.loads(result.save(tmp_path / "out")[1].read_text())
    assert len(doc["calibrated"]["runs"]) == 2
    shutil.rmtree(stiff)
    (root / "calibrated.toml").write_text("[vehicle]\nsprung_mass = -1\n")
    with pytest.raises(CampaignError, match=r"calibrated\.toml: \[vehicle\]"):
        compare(root)


def test_references_get_the_models_error(tmp_path):
    """Each [[reference]] gets (model - reference)/reference with the model's conditioned peak
    at its speed, computed here independently (simulate, the default chain, max |a|); only a
    reference defined like the compared quantity is like-for-like."""
    from validate.chain import apply_chain
    from validate.model import HalfSineBump, QuarterCarParams, simulate
    from validate.signal import Signal

    rng = np.random.default_rng(21)
    record = model_record(30.0, bump_time=1.5, duration=4.0, rng=rng)
    extra = """
[[reference]]
source = "like"
speed_kmh = 30
value = "3.0"
kind = "measured"
quantity = "conditioned_peak"

[[reference]]
source = "thesis"
speed_kmh = 40
value = 3.25
kind = "measured"
quantity = "peak |a|, unfiltered, strut top"
"""
    root = write_campaign(
        tmp_path / "c", [{"id": "v30", "nominal": 30, "data": record}], extra=extra
    )
    ingest(root)
    result = compare(root)
    like, other = result.references
    for ref, speed in ((like, 30.0), (other, 40.0)):
        frame = simulate(
            QuarterCarParams.seed_table_5_1(),
            HalfSineBump(height=0.05, length=0.4),
            speed,
            fs=FS,
            duration=2.5,
        )
        sim = Signal(data=frame["sprung_acceleration"].to_numpy(), fs=FS)
        chain = [{"step": "detrend", "method": "constant"}, {"step": "lowpass", "cutoff": 20.0}]
        peak = float(np.max(np.abs(apply_chain(sim, chain).data)))
        assert ref.model_value == pytest.approx(peak, rel=0.01)
        assert ref.error_rel == pytest.approx((peak - ref.value) / ref.value, rel=0.02)
    assert like.like_for_like and not other.like_for_like


def test_a_reference_in_another_unit_is_compared_in_m_s2():
    """``0.1064 g`` is 1.0434 m/s²: its model error is the m/s² reference's, and it is
    like-for-like. Was: the value taken as m/s² whatever its unit (model +879 %). A unit that
    is no acceleration's gives no error and no point on the m/s² axis."""
    from validate.campaign.results import Reference

    common = dict(source="s", speed_kmh=20.0, kind="measured", model_value=1.05)
    in_g = Reference(**common, value=0.1064, text="0.1064", unit="g")
    in_si = Reference(**common, value=1.0434, text="1.0434")
    assert in_g.value_si == pytest.approx(1.0434, rel=1e-4)
    assert in_g.error_rel == pytest.approx(in_si.error_rel, abs=1e-4)
    assert abs(in_g.error_rel) < 0.01
    travel = Reference(**common, value=12.0, text="12", unit="mm")
    assert travel.value_si is None and travel.error_rel is None


def test_window_end_at_the_rear_axle(tmp_path):
    """Was: the quarter car's window held the rear-axle hit it cannot produce. With
    window_end = "rear_axle" the metrics window ends wheelbase/V after the bump (V measured),
    and the model scores better on the part it models."""
    rng = np.random.default_rng(31)
    speed = 30.0 * 1.02
    record = model_record(speed, bump_time=2.0, duration=6.0, rng=rng, rear=0.7)
    runs = [{"id": "v30", "nominal": 30, "data": record, "bump_time": 2.0}]
    head = '\n[processing]\nspeed_source = "measured"\n'
    full = write_campaign(tmp_path / "full", runs, extra=head)
    front = write_campaign(tmp_path / "front", runs, extra=head + 'window_end = "rear_axle"\n')
    for root in (full, front):
        ingest(root)
    (a,), (b,) = compare(full).runs, compare(front).runs
    window = b.compared.measured
    rear_s = 2.85 / (b.speed_measured_kmh / 3.6)
    assert window.t0 + window.npts / window.fs == pytest.approx(rear_s, abs=1.5 / window.fs)
    assert b.compared.simulated.npts == window.npts
    assert a.compared.measured.npts > window.npts
    assert b.compared.metrics["iso18571"] > a.compared.metrics["iso18571"]
    assert b.compared.metrics["sprague_geers_c"] < a.compared.metrics["sprague_geers_c"]


def test_window_end_at_the_rear_axle_needs_the_wheelbase(tmp_path):
    from validate.campaign import load_manifest
    from validate.errors import ManifestError

    root = write_campaign(
        tmp_path / "c",
        [{"id": "v30", "nominal": 30, "data": np.zeros(64)}],
        extra='\n[processing]\nwindow_end = "rear_axle"\n',
    )
    manifest = root / "campaign.toml"
    manifest.write_text(manifest.read_text().replace("wheelbase = 2.85\n", ""))
    with pytest.raises(ManifestError, match="needs the wheelbase"):
        load_manifest(root)


def test_comfort_only_where_iso_2631_applies(tmp_path):
    """Was: a_w with Annex C labels at the strut top. A run whose sensor is at the strut gets
    no ISO 2631-1 figures (and says why); at the seat, or not stated, it does."""
    rng = np.random.default_rng(41)
    record = model_record(30.0, bump_time=1.5, duration=4.0, rng=rng)
    runs = [{"id": "v30", "nominal": 30, "data": record}]
    root = write_campaign(tmp_path / "c", runs)
    manifest = root / "campaign.toml"
    text = manifest.read_text()
    results = {}
    for location in ("strut", "seat", None):
        extra = f'location = "{location}"\n' if location else ""
        manifest.write_text(text + extra)
        ingest(root)
        (run,) = compare(root).runs
        results[location] = run
    strut = results["strut"]
    assert strut.compared.comfort is None and strut.compared.metrics["a_w_measured"] is None
    assert any("ISO 2631-1 (5.3)" in w and "strut" in w for w in strut.warnings)
    for location in ("seat", None):
        assert results[location].compared.metrics["a_w_measured"] > 0
        assert results[location].location == (location or "")
    manifest.write_text(text + 'location = "dashboard"\n')
    from validate.errors import ManifestError

    with pytest.raises(ManifestError, match="location 'dashboard' is not one of seat"):
        compare(root)


def test_a_trigger_places_the_window_and_the_phase_is_assessed(tmp_path):
    """[[runs]] bump_time from an independent trigger: the window starts there (no lag search)
    and the phase metrics are scored; a trigger 20 ms late shows up as a phase error that the
    cross-correlation alignment would have removed."""
    rng = np.random.default_rng(51)
    bump = 1.6
    record = model_record(30.0, bump_time=bump, duration=4.0, rng=rng)
    runs = [{"id": "v30", "nominal": 30, "data": record}]
    results = {}
    for name, trigger in (("fit", None), ("exact", bump), ("late", bump + 0.02)):
        root = write_campaign(tmp_path / name, runs)
        if trigger is not None:
            manifest = root / "campaign.toml"
            manifest.write_text(manifest.read_text() + f"bump_time = {trigger}\n")
        ingest(root)
        (results[name],) = compare(root).runs
    fit, exact, late = results["fit"].compared, results["exact"].compared, results["late"].compared
    assert fit.metrics["iso18571_phase"] is None  # not assessed after a correlation fit
    assert exact.windows.bump_time_s == pytest.approx(bump, abs=1 / FS)
    assert late.windows.bump_time_s == pytest.approx(bump + 0.02, abs=1 / FS)
    assert exact.metrics["peak_time_diff_s"] == pytest.approx(0.0, abs=2 / FS)
    # the window starts 20 ms late: the measured peak comes 20 ms early relative to the model
    assert late.metrics["peak_time_diff_s"] == pytest.approx(0.02, abs=2 / FS)
    assert late.metrics["iso18571_phase"] < exact.metrics["iso18571_phase"]
    assert late.metrics["sprague_geers_p"] > 5 * exact.metrics["sprague_geers_p"]
    assert not any("search limit" in w for w in results["exact"].warnings)


@pytest.mark.parametrize(
    ("location", "axis", "weighting", "k"),
    [
        ("seat", "z", "Wk", 1.0),
        ("seat", "x", "Wd", 1.0),
        ("", "", "Wk", 1.0),  # not stated: the seat surface's z
        ("seat", "x", "Wk", None),
        ("", "y", "Wk", None),
        ("floor", "x", "Wk", 0.25),  # the feet: W_k on every axis (was: warned of)
        ("floor", "x", "Wd", None),  # (was: passed)
        ("floor", "z", "Wk", 0.4),
        ("backrest", "z", "Wd", 0.4),  # the seat-back: W_d on y and z (was: warned of)
        ("backrest", "z", "Wk", None),  # (was: passed)
        ("backrest", "x", "Wd", None),  # W_c, not implemented
        ("seat", "x", "auto", 1.0),  # auto (the default): Table 1's, W_d here
        ("floor", "y", "auto", 0.25),
        ("backrest", "z", "auto", 0.4),
        ("backrest", "x", "auto", None),  # W_c
        ("", "", "auto", 1.0),
    ],
)
def test_the_weighting_and_k_follow_the_place_and_the_axis(tmp_path, location, axis, weighting, k):
    """ISO 2631-1 Table 1 (and Table 2 for W_c) gives the weighting of each axis at the seat
    surface, the seat-back and the feet, 8.2.2 the factor k of each for comfort. Another
    weighting gives no comfort figures (was: a warning, with the figures filled in, and only
    the axis was looked at: W_k on z, W_d on x and y whatever the place)."""
    record = model_record(30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(61))
    extra = f'\n[processing]\ncomfort_weighting = "{weighting}"\n'
    root = write_campaign(
        tmp_path / "c", [{"id": "v30", "nominal": 30, "data": record}], extra=extra
    )
    manifest = root / "campaign.toml"
    keys = (f'location = "{location}"\n' if location else "") + (
        f'axis = "{axis}"\n' if axis else ""
    )
    manifest.write_text(manifest.read_text() + keys)
    ingest(root)
    (run,) = compare(root).runs
    comfort = run.compared.metrics.results["comfort"]
    if k is None:
        assert comfort is None and run.row["a_w_measured"] is None
        assert any("ISO 2631-1 Table" in w and "weights the" in w for w in run.warnings)
    else:
        expected = COMFORT_AXES[(location or "seat", axis or "z")][0]
        assert comfort.measured.weighting == expected == comfort.simulated.weighting
        assert comfort.measured.k == k and run.row["a_w_measured"] == comfort.measured.a_w
        assert comfort.measured.comfort == comfort_label(k * comfort.measured.a_w)
        assert not any("Table 1" in w for w in run.warnings)


def test_the_trend_sweep_equals_one_simulation_per_speed(two_hit_campaign):
    """The trend's peaks come from one sweep per curve; each equals the peak of its own
    simulation through the sensor and the chain (the path a run's simulation takes)."""
    from validate.campaign.compare import _conditioned_peak, _swept_peaks
    from validate.campaign.manifest import load_manifest

    root, _, result = two_hit_campaign
    manifest = load_manifest(root)
    grid = np.array([17.0, 29.5, 44.0])
    swept = _swept_peaks(manifest, manifest.compared_model, grid, FS, unilateral_tire=False)
    one_by_one = [
        _conditioned_peak(manifest, manifest.compared_model, v, FS, unilateral_tire=False)
        for v in grid
    ]
    np.testing.assert_allclose(swept, one_by_one, rtol=1e-12)
    trend = result.trend
    assert len(trend) == 41 and np.isfinite(trend["quarter_car"]).all()
    # too few samples on the bump at 2000 km/h: NaN there, the other speeds still computed
    mixed = _swept_peaks(
        manifest, manifest.compared_model, np.array([30.0, 2000.0]), FS, unilateral_tire=False
    )
    assert np.isfinite(mixed[0]) and np.isnan(mixed[1])


def test_the_iso_figure_says_the_rating_is_not_assessed_without_a_trigger(two_hit_campaign):
    """Was: its caption printed R and its grade from the ISO 18571 result (with E_P = 1)
    where the metric table and the verdict said not assessed (the reviewer's case)."""
    from validate.report import figure_text

    _, _, result = two_hit_campaign
    text = " ".join(figure_text.iso(result.runs[0]).values())
    assert "overall rating R not assessed: the time origin is fit" in text
    assert "rating R =" not in text


@pytest.mark.parametrize(
    ("given", "joint", "compared"),
    [(1.5, False, True), (1.52, False, True), (3.0, False, False), (1.5, True, True)],
)
def test_a_trigger_must_meet_a_detected_event(tmp_path, given, joint, compared):
    """Was: the window was placed at any bump_time, so one given in another time base (from
    the first sample of a record whose time stamps start at 1.5 s) failed ISO 18571 silently
    (the tester's long drive). Now a trigger farther than max_lag_s from every detected onset
    makes the run not_compared, saying so."""
    record = model_record(30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(8))
    if joint:  # a small joint 0.5 s before the bump starts the event: the bump is its 2nd hit
        record += 0.3 * model_record(
            30.0, bump_time=1.0, duration=4.0, rng=np.random.default_rng(9), noise=0.0
        )
    runs = [{"id": "v30", "nominal": 30, "data": record, "bump_time": given}]
    root = write_campaign(tmp_path / "c", runs)
    ingest(root)
    (run,) = compare(root).runs
    if joint:  # the event starts at the joint, and the trigger meets its second hit
        (event,) = run.detected.detection.events
        assert len(event.hits) == 2 and abs(event.onset - 1.0) < abs(event.onset - given)
    assert (run.compared is not None) is compared
    if not compared:
        assert run.verdict == "not_compared"
        assert "bump_time = 3 s is +1.5" in run.warnings[-1]
        assert "give it in the file's own time stamps" in run.warnings[-1]
