"""Campaign calibration on synthetic runs generated from KNOWN quarter-car parameters that
differ from the manifest's start values (Table 5.1): recovery, intervals, identifiability,
convergence, bad input, and the files written."""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from _campaigns import BUMP, HEAD
from _files import nvgate_text, write_text
from validate.campaign import ingest, load_manifest
from validate.campaign.calibrate import (
    PARAMETERS,
    calibrate,
    summary_lines,
    write_calibrated_toml,
)
from validate.campaign.compare import compare
from validate.errors import CampaignError, ValidateError
from validate.model import QuarterCarParams, simulate

START = QuarterCarParams.seed_table_5_1()  # what HEAD's [vehicle] says
TRUTH = replace(START, suspension_stiffness=17000.0, suspension_damping=600.0)
FS = 1024.0
UPSAMPLE = 16


def truth_record(
    params: QuarterCarParams,
    speed_kmh: float,
    *,
    bump_time: float,
    duration: float,
    rng: np.random.Generator,
    noise: float,
    fs: float = FS,
) -> np.ndarray:
    """The quarter car's sprung acceleration with the bump met at ``bump_time`` (the model
    sampled at UPSAMPLE·fs and picked at the nearest fine instant), plus white noise."""
    fine = fs * UPSAMPLE
    a = simulate(params, BUMP, speed_kmh, fs=fine, duration=duration)
    a = a["sprung_acceleration"].to_numpy()
    n = round(duration * fs)
    k = np.round((np.arange(n) / fs - bump_time) * fine).astype(int)
    out = np.zeros(n)
    inside = (k >= 0) & (k < a.size)
    out[inside] = a[k[inside]]
    return out + noise * rng.standard_normal(n)


def synthetic_campaign(
    root: Path,
    speeds: list[float],
    *,
    params: QuarterCarParams = TRUTH,
    seed: int = 1,
    noise: float = 0.1,
    duration: float = 4.5,
    fs: float = FS,
    quiet: bool = False,
    extra: str = "",
    trigger: bool = False,
) -> Path:
    """Write and ingest a campaign of runs generated from ``params`` at random onsets; the
    manifest holds the Table 5.1 values. ``quiet`` adds a run without any event; ``trigger``
    gives each run its onset as ``bump_time`` (the common time origin of the ISO 18571
    rating)."""
    rng = np.random.default_rng(seed)
    raw = root / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    text = HEAD.format(wheelbase=2.85, height=BUMP.height) + extra
    records = []
    for k, v in enumerate(speeds):  # each onset drawn before its record's noise, as ever
        onset = float(rng.uniform(1.0, 1.5))
        data = truth_record(
            params, v, bump_time=onset, duration=duration, rng=rng, noise=noise, fs=fs
        )
        records.append((f"v{k}_{v:g}", v, data, onset if trigger else None))
    if quiet:
        records.append(
            ("quiet", speeds[0], noise * rng.standard_normal(round(duration * fs)), None)
        )
    for run_id, v, data, onset in records:
        write_text(raw / f"{run_id}.txt", nvgate_text([data / 9.80665], fs=fs))
        text += f'\n[[runs]]\nid = "{run_id}"\nspeed_kmh = {v}\nfile = "raw/{run_id}.txt"\n'
        if onset is not None:
            text += f"bump_time = {onset!r}\n"
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    ingest(root)
    return root


WINDOW = "\n[processing]\nwindow_post = {post}\n"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """Three runs from TRUTH and one without an event."""
    root = tmp_path_factory.mktemp("cal") / "truth"
    return synthetic_campaign(
        root, [20, 35, 50], quiet=True, extra=WINDOW.format(post=2.0), trigger=True
    )


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Two short runs from TRUTH (the ISO 18571 metrics before and after cost little)."""
    root = tmp_path_factory.mktemp("cal") / "small"
    return synthetic_campaign(root, [25, 45], seed=2, duration=4.0, extra=WINDOW.format(post=1.5))


@pytest.fixture(scope="module")
def two_param(campaign):
    calls = []
    result = calibrate(campaign, progress=lambda i, cost: calls.append((i, cost)))
    return result, calls


def test_two_parameters_recovered_inside_their_intervals(two_param):
    result, _ = two_param
    assert result.converged and result.status > 0
    for name in ("suspension_stiffness", "suspension_damping"):
        p = result.parameter(name)
        truth = getattr(TRUTH, name)
        assert p.start == getattr(START, name)
        assert p.value == pytest.approx(truth, rel=0.02), name
        lo, hi = p.ci95
        assert lo < truth < hi, (name, p.ci95)
        assert hi - lo < 0.05 * p.value  # informative, not vacuous
        assert p.identified and not p.at_bound
        assert p.std_log > p.std_log_white  # correlated residual: wider than the white estimate
    assert result.correlation.shape == (2, 2)
    assert abs(result.correlation[0, 1]) < 0.95
    assert result.cost_after < 0.05 * result.cost_before
    assert result.metrics_after.peak_error_mean_abs < result.metrics_before.peak_error_mean_abs
    assert result.metrics_after.iso18571_mean > result.metrics_before.iso18571_mean
    assert result.metrics_after.runs == 3
    assert result.vehicle["suspension_stiffness"] == result.parameter("suspension_stiffness").value
    assert result.vehicle["sprung_mass"] == START.sprung_mass
    assert not any("identified" in w or "correlated" in w for w in result.warnings)


def test_run_without_event_is_skipped_with_a_warning(two_param):
    result, _ = two_param
    assert result.skipped == ("quiet",)
    assert [r.run_id for r in result.runs] == ["v0_20", "v1_35", "v2_50"]
    assert any("'quiet' left out of the fit" in w and "no event" in w for w in result.warnings)


def test_progress_evaluations_and_lags(two_param):
    result, calls = two_param
    assert [i for i, _ in calls] == list(range(1, len(calls) + 1))
    assert len(calls) == result.iterations >= 2
    assert calls[-1][1] == pytest.approx(result.cost_after, rel=1e-6)
    assert result.evaluations >= result.iterations * 2  # a residual + 2 FD columns each
    for run in result.runs:
        assert abs(run.lag_s - run.lag_start_s) < 0.01
        assert run.rms_after < run.rms_before
        # what is left is the noise through the 20 Hz low-pass: 0.1 * sqrt(2 * 20 / fs)
        assert run.rms_after == pytest.approx(0.1 * math.sqrt(40 / FS), rel=0.25)
        assert run.rear_gain is None or abs(run.rear_gain) < 0.05  # no rear hit in the data


def test_start_residual_is_the_reports_comparison(campaign, two_param):
    """Same chain, same speed, same alignment: the cost at the start is the report's."""
    result, _ = two_param
    report = compare(campaign)
    runs = [r.compared for r in report.runs if r.compared is not None]
    cost = sum(0.5 * float(np.sum((r.measured.data - r.simulated.data) ** 2)) for r in runs)
    assert result.cost_before == pytest.approx(cost, rel=1e-4)
    table = report.table.dropna(subset=["peak_error_rel"])
    assert result.metrics_before.peak_error_mean_abs == pytest.approx(
        table["peak_error_rel"].abs().mean(), rel=1e-9
    )
    assert result.metrics_before.iso18571_mean == pytest.approx(table["iso18571"].mean())


def test_json_dict(two_param):
    result, _ = two_param
    doc = result.to_json_dict()
    text = json.dumps(doc, allow_nan=False)
    assert set(doc) >= {"parameters", "correlation", "cost_before", "cost_after", "warnings"}
    assert set(doc["parameters"]) == {"suspension_stiffness", "suspension_damping"}
    k = doc["parameters"]["suspension_stiffness"]
    assert set(k) >= {"start", "value", "ci95"} and len(k["ci95"]) == 2
    assert doc["correlation"]["suspension_stiffness"]["suspension_stiffness"] == 1.0
    assert doc["converged"] is True and doc["nfev"] == result.evaluations
    assert json.loads(text)["metrics_after"]["runs"] == 3


def test_summary_lines(two_param):
    result, _ = two_param
    lines = summary_lines(result)
    assert lines[0].startswith("calibration of synthetic: 3 runs")
    assert any(line.strip().startswith("suspension_damping") for line in lines)
    assert any(line.strip() == "converged" for line in lines)
    assert any(line.startswith("warning: run 'quiet'") for line in lines)


def test_calibrated_toml_beside_the_manifest(campaign, two_param, tmp_path):
    result, _ = two_param
    before = (campaign / "campaign.toml").read_bytes()
    path = write_calibrated_toml(result, campaign / "campaign.toml")
    assert path == campaign / "calibrated.toml"
    assert (campaign / "campaign.toml").read_bytes() == before
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# calibrated.toml")
    assert "suspension_damping: 475 -> " in text and "95 % interval [" in text
    vehicle = tomllib.loads(text)["vehicle"]
    assert set(vehicle) == {*PARAMETERS, "wheelbase"}
    assert vehicle["suspension_stiffness"] == pytest.approx(
        result.parameter("suspension_stiffness").value, rel=1e-6
    )
    assert vehicle["tire_stiffness"] == START.tire_stiffness
    # the [vehicle] table drops into a manifest as it is
    manifest = (campaign / "campaign.toml").read_text(encoding="utf-8")
    head, rest = manifest.split("[vehicle]", 1)
    body = rest[rest.index("\n[road]") :]
    new = tmp_path / "campaign.toml"
    new.write_text(head + text[text.index("[vehicle]") :] + body, encoding="utf-8")
    loaded = load_manifest(new)
    assert loaded.quarter_car.suspension_damping == pytest.approx(
        result.parameter("suspension_damping").value, rel=1e-6
    )
    # [calibration]: the fit's covariance, which [uncertainty] from = "calibrated" propagates
    table = tomllib.loads(text)["calibration"]
    fitted = [p for p in result.parameters if p.identified]
    assert table["parameters"] == [p.name for p in fitted]
    assert table["std_log"] == pytest.approx([p.std_log for p in fitted], rel=1e-6)
    assert table["correlation"][0][1] == pytest.approx(float(result.correlation[0, 1]), abs=1e-6)
    from validate.campaign.input_uncertainty import uncertain_inputs

    (tmp_path / "calibrated.toml").write_text(text, encoding="utf-8")
    new.write_text(
        new.read_text(encoding="utf-8") + '\n[uncertainty]\nfrom = "calibrated"\n',
        encoding="utf-8",
    )
    inputs, corr, _ = uncertain_inputs(load_manifest(new), [])
    assert [p.sigma_ln for p in inputs] == pytest.approx(table["std_log"], rel=1e-9)
    assert corr is not None and corr[0, 1] == table["correlation"][0][1]


def test_three_parameters_with_sprung_mass(tmp_path):
    truth = replace(TRUTH, sprung_mass=420.0)
    root = synthetic_campaign(
        tmp_path / "mass", [20, 35, 50], params=truth, seed=3, extra=WINDOW.format(post=2.0)
    )
    names = ("sprung_mass", "suspension_stiffness", "suspension_damping")
    result = calibrate(root, params=names)
    assert result.converged
    for name in names:
        p = result.parameter(name)
        assert p.value == pytest.approx(getattr(truth, name), rel=0.02), name
        assert p.ci95[0] < getattr(truth, name) < p.ci95[1], (name, p.ci95)
        assert p.identified
    assert result.correlation.shape == (3, 3)


def test_five_parameters_cannot_all_be_identified(small):
    """Scaling every mass, stiffness and damping by one factor leaves the acceleration as it
    is: the data cannot fix all five, and the result must say so rather than print tight
    intervals."""
    result = calibrate(small, params=PARAMETERS, max_nfev=20)
    assert any("singular" in w for w in result.warnings)
    for p in result.parameters:
        assert not p.identified, p.name
        assert math.isnan(p.ci95[0]) and math.isnan(p.ci95[1])
    doc = result.to_json_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["parameters"]["tire_stiffness"]["ci95"] == [None, None]
    assert doc["parameters"]["tire_stiffness"]["identified"] is False
    # the response is still fitted: the cost falls to the noise
    assert result.cost_after < 0.05 * result.cost_before


def test_weakly_informed_parameters_are_flagged(tmp_path):
    """Unsprung mass and tire stiffness from the body's acceleration low-passed at 5 Hz
    (below the wheel hop) in heavy noise: the data hardly inform them, and only as a
    combination, while stiffness and damping stay well determined."""
    root = synthetic_campaign(
        tmp_path / "weak",
        [20, 30],
        seed=4,
        noise=0.3,
        duration=5.0,
        extra=WINDOW.format(post=1.5) + 'chain = [{ step = "detrend", method = "constant" }, '
        '{ step = "lowpass", cutoff = 5.0, order = 4 }]\n',
    )
    names = ("suspension_stiffness", "suspension_damping", "unsprung_mass", "tire_stiffness")
    result = calibrate(root, params=names)
    assert result.converged
    for name in ("unsprung_mass", "tire_stiffness"):
        assert not result.parameter(name).identified, name
        assert any(w.startswith(f"{name} is not identified") for w in result.warnings), name
    assert any(
        "unsprung_mass and tire_stiffness are strongly correlated" in w for w in result.warnings
    )
    for name in ("suspension_stiffness", "suspension_damping"):
        p = result.parameter(name)
        assert p.identified, name
        assert p.ci95[0] < getattr(TRUTH, name) < p.ci95[1], (name, p.ci95)
        assert p.value == pytest.approx(getattr(TRUTH, name), rel=0.05)


def test_fit_that_does_not_converge_says_so(small):
    result = calibrate(small, max_nfev=2)
    assert result.converged is False and result.status == 0
    assert any("did not converge" in w for w in result.warnings)
    assert any("did not converge" in line for line in summary_lines(result))
    assert result.to_json_dict()["converged"] is False


def test_value_at_a_bound_is_flagged(small):
    result = calibrate(small, bounds={"suspension_damping": (300.0, 520.0)})
    damping = result.parameter("suspension_damping")
    assert damping.at_bound and not damping.identified
    assert damping.value == pytest.approx(520.0, rel=1e-3)
    assert any("suspension_damping ended at its bound" in w for w in result.warnings)


def test_unknown_parameter(small):
    with pytest.raises(ValidateError, match="'spring_rate'") as info:
        calibrate(small, params=("suspension_stiffness", "spring_rate"))
    for name in PARAMETERS:
        assert name in str(info.value)


def test_bounds_that_exclude_the_start(small):
    with pytest.raises(ValidateError, match=r"suspension_damping.*exclude its start value 475"):
        calibrate(small, bounds={"suspension_damping": (500.0, 900.0)})
    with pytest.raises(ValidateError, match="tire_stiffness, which is not fitted"):
        calibrate(small, bounds={"tire_stiffness": (1e5, 2e5)})
    with pytest.raises(ValidateError, match="0 < lo < hi"):
        calibrate(small, bounds={"suspension_damping": (900.0, 100.0)})


def test_campaign_without_ingested_runs(tmp_path):
    root = tmp_path / "new"
    (root / "raw").mkdir(parents=True)
    rng = np.random.default_rng(9)
    data = truth_record(TRUTH, 30, bump_time=1.0, duration=4.0, rng=rng, noise=0.05)
    write_text(root / "raw" / "a.txt", nvgate_text([data / 9.80665], fs=FS))
    text = (
        HEAD.format(wheelbase=2.85, height=BUMP.height)
        + '\n[[runs]]\nid = "a"\nspeed_kmh = 30\nfile = "raw/a.txt"\n'
    )
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    with pytest.raises(CampaignError, match="nothing ingested"):
        calibrate(root)


@pytest.mark.parametrize("tire", ["unilateral", "auto"])
def test_a_tire_the_fit_does_not_simulate_is_refused(tmp_path, tire):
    """The fit simulates the linear quarter car: with another tire its residual would not be
    the report's, so it refuses before any work."""
    root = tmp_path / "c"
    (root / "raw").mkdir(parents=True)
    text = (
        HEAD.format(wheelbase=2.85, height=BUMP.height)
        + f'\n[model]\ntire = "{tire}"\n'
        + '\n[[runs]]\nid = "a"\nspeed_kmh = 30\nfile = "raw/a.txt"\n'
    )
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    with pytest.raises(CampaignError, match=f"tire = '{tire}'"):
        calibrate(root)


def test_campaign_where_no_run_has_an_event(tmp_path):
    root = synthetic_campaign(tmp_path / "silent", [30], noise=0.05)
    rng = np.random.default_rng(10)
    write_text(
        root / "raw" / "v0_30.txt", nvgate_text([0.05 * rng.standard_normal(4608) / 9.8], fs=FS)
    )
    ingest(root)
    with pytest.raises(CampaignError, match="no run can be compared"):
        calibrate(root)


def test_cli(small, capsys):
    import json

    from validate.cli import main

    assert main(["calibrate", "--quiet", "--json", "--write", str(small)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"parameters", "correlation", "cost_before", "cost_after", "warnings"}
    for name in ("suspension_stiffness", "suspension_damping"):
        entry = doc["parameters"][name]
        lo, hi = entry["ci95"]
        assert lo <= entry["value"] <= hi
        assert entry["value"] == pytest.approx(getattr(TRUTH, name), rel=0.02)
    assert doc["written"] == str(small / "calibrated.toml")
    assert (small / "campaign.toml").read_text().count("suspension_stiffness = 14900.0") == 1
    assert main(["calibrate", str(small), "--params", "suspension_stiffness"]) == 0
    assert "suspension_stiffness" in capsys.readouterr().out
    assert main(["calibrate", str(small), "--params", "spring_rate"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("validate calibrate: error: ") and "spring_rate" in err
    (small / "calibrated.toml").unlink()


@pytest.mark.slow
def test_parallel_comparisons_give_the_same_fit(small):
    serial = calibrate(small, max_nfev=20)
    parallel = calibrate(small, max_nfev=20, jobs=2)
    assert serial.to_json_dict() == parallel.to_json_dict()


def test_start_residual_is_the_reports_comparison_with_a_resampling_chain(tmp_path):
    """The fit simulates like compare_run (at the record's rate, then the chain, then the
    analysis rate), so with a chain that resamples its start cost is still the report's.
    Was: the fit simulated at the conditioned rate, so its windows went through the chain
    at another rate than the report's."""
    chain = (
        '\n[processing]\nwindow_post = 1.5\nchain = [{ step = "detrend", method = "constant" },'
        ' { step = "lowpass", cutoff = 20.0 }, { step = "resample", fs = 512.0 }]\n'
    )
    root = synthetic_campaign(tmp_path / "rs", [25, 45], seed=3, duration=4.0, extra=chain)
    report = compare(root)
    runs = [r.compared for r in report.runs if r.compared is not None]
    assert runs and all(r.measured.fs == 1024.0 for r in runs)  # 512 Hz, then the analysis rate
    cost = sum(0.5 * float(np.sum((r.measured.data - r.simulated.data) ** 2)) for r in runs)
    result = calibrate(root, max_nfev=2)
    assert result.cost_before == pytest.approx(cost, rel=1e-6)


def test_a_new_calibration_keeps_the_one_it_replaces(campaign, two_param):
    """calibrate --write replaces calibrated.toml (a manifest may depend on it, with
    [uncertainty] from = "calibrated"), so the one it replaces is kept beside it; a file of
    that name that validate did not write is never replaced."""
    from validate.errors import OutputError

    result, _ = two_param
    path = write_calibrated_toml(result, campaign)
    with path.open("a", encoding="utf-8") as fh:
        fh.write("# a reviewer's note\n")
    first = path.read_bytes()
    write_calibrated_toml(result, campaign)
    previous = campaign / "calibrated.previous.toml"
    assert previous.read_bytes() == first
    assert b"reviewer" not in path.read_bytes()
    path.write_text("[vehicle]\nsprung_mass = 300.0\n")  # written by hand
    with pytest.raises(OutputError, match="was not written by validate"):
        write_calibrated_toml(result, campaign)
    assert path.read_text() == "[vehicle]\nsprung_mass = 300.0\n"
    assert previous.read_bytes() == first


def test_a_strongly_correlated_pair_keeps_its_covariance_for_the_uncertainty(tmp_path, monkeypatch):
    """A pair the runs determine only together (|r| above the limit) is not identified, but
    its σ and correlation are what [uncertainty] from = "calibrated" needs: calibrated.toml
    keeps them. Was: dropped, so u_input read 29 % low with not_assessed empty (the
    tester's unsprung mass and tire stiffness at r = 0.973). Here the limit is lowered to
    0.9 to make this campaign's r = 0.93 pair such a one."""
    import validate.campaign.calibrate as calibrate_module

    monkeypatch.setattr(calibrate_module, "CORRELATION_LIMIT", 0.9)
    root = synthetic_campaign(tmp_path / "c", [20, 35, 50], extra=WINDOW.format(post=2.0))
    result = calibrate(root, params=["unsprung_mass", "tire_stiffness", "suspension_damping"])
    pair = [result.parameter(n) for n in ("unsprung_mass", "tire_stiffness")]
    assert all(not p.identified and p.determined for p in pair)
    assert any("strongly correlated" in w for w in result.warnings)
    doc = tomllib.loads(write_calibrated_toml(result, root / "campaign.toml").read_text())
    kept = doc["calibration"]["parameters"]
    assert kept == ["unsprung_mass", "tire_stiffness", "suspension_damping"]
    assert doc["calibration"]["correlation"][0][1] == pytest.approx(result.correlation[0, 1])
