"""Input uncertainty of a campaign (issue 17): the propagated u_input against an independent
Monte Carlo of the quarter car's Newtonian equations, the linear and nonlinear cases, the
manifest's [uncertainty] table, from = "calibrated", and the campaign end to end (V&V 20,
results.json, the report, ``validate uncertainty``)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from _campaigns import HEAD, LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign import ingest, load_manifest
from validate.campaign.compare import compare
from validate.campaign.input_uncertainty import PeakCase, peak_model
from validate.cli import main
from validate.errors import CampaignError, ManifestError
from validate.propagation import UncertainInput, propagate

FS = 1024.0
PRE, POST = 0.1, 0.8
PROCESSING = f"""
[processing]
chain = []
window_pre = {PRE}
window_post = {POST}
max_lag_s = 0.15
"""
SPEED = 30.0
# (name, value, relative u): five inputs, normal
DECLARED = (
    ("sprung_mass", 378.25, 0.05),
    ("suspension_stiffness", 14900.0, 0.10),
    ("suspension_damping", 475.0, 0.10),
    ("tire_stiffness", 150000.0, 0.05),
    ("height", 0.05, 0.04),
)


def _manifest(root: Path, extra: str = "", height: float = 0.05, window_post: float = POST):
    root.mkdir(parents=True, exist_ok=True)
    processing = PROCESSING.replace(f"window_post = {POST}", f"window_post = {window_post}")
    text = HEAD.format(wheelbase=2.85, height=height) + processing + extra
    text += '\n[[runs]]\nid = "a"\nspeed_kmh = 30\nfile = "a.txt"\n'
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    return load_manifest(root)


def _inputs(scale: float = 1.0) -> list[UncertainInput]:
    return [
        UncertainInput(name=n, label=n, unit="", value=v, u=scale * r * v) for n, v, r in DECLARED
    ]


def _case(tire: str = "linear") -> PeakCase:
    return PeakCase(run_id="a", speed_kmh=SPEED, fs=FS, samples=round((PRE + POST) * FS), tire=tire)


def _monte_carlo_peaks(x: np.ndarray) -> np.ndarray:
    """max |a_s| over [0, POST) sampled at FS for each row of (m_s, k_s, b_s, k_t, H): the
    Newtonian quarter car m_s x_s'' = -k_s (x_s - x_u) - b_s (x_s' - x_u'),
    m_u x_u'' = k_s (x_s - x_u) + b_s (x_s' - x_u') - k_t (x_u - r), r = H sin(pi V t / L) on
    [0, L/V], integrated by classical RK4 (8 steps per sample) for all rows at once."""
    ms, ks, bs, kt, h = x.T
    mu, length, v = 38.42, 0.4, SPEED / 3.6
    sub = 8
    dt = 1.0 / (FS * sub)

    def road(t: float) -> np.ndarray:
        return h * math.sin(math.pi * v * t / length) if t <= length / v else 0.0 * h

    def deriv(t: float, s: np.ndarray) -> np.ndarray:
        xs, vs, xu, vu = s
        fs_ = ks * (xs - xu) + bs * (vs - vu)
        return np.array([vs, -fs_ / ms, vu, (fs_ - kt * (xu - road(t))) / mu])

    s = np.zeros((4, x.shape[0]))
    peak = np.zeros(x.shape[0])
    n = round(POST * FS)
    for k in range(n):
        t = k / FS
        a = deriv(t, s)[1]
        peak = np.maximum(peak, np.abs(a))
        for j in range(sub):
            tj = t + j * dt
            k1 = deriv(tj, s)
            k2 = deriv(tj + dt / 2, s + dt / 2 * k1)
            k3 = deriv(tj + dt / 2, s + dt / 2 * k2)
            k4 = deriv(tj + dt, s + dt * k3)
            s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return peak


def test_u_input_of_the_peak_matches_an_independent_monte_carlo(tmp_path):
    manifest = _manifest(tmp_path / "c")
    inputs = _inputs()
    (ours,) = propagate(peak_model(manifest, [_case()], inputs), inputs, ["a"])
    rng = np.random.default_rng(2026)
    values = np.array([p.value for p in inputs])
    u = np.array([p.u for p in inputs])
    draws = values + u * rng.standard_normal((3000, len(inputs)))
    mc = _monte_carlo_peaks(draws)
    nominal = _monte_carlo_peaks(values[None, :])[0]
    assert ours.nominal == pytest.approx(nominal, rel=1e-4)  # the same model, two solvers
    assert ours.u_input == pytest.approx(float(mc.std(ddof=1)), rel=0.05)


def test_a_nearly_linear_case_first_order_and_sampling_agree(tmp_path):
    manifest = _manifest(tmp_path / "c")
    inputs = _inputs(scale=0.1)  # 0.5-1 %: the peak is linear over the range
    (out,) = propagate(peak_model(manifest, [_case()], inputs), inputs, ["a"])
    assert abs(out.u_first_order - out.u_sampling) <= 0.02 * out.u_sampling
    assert not out.nonlinear and not out.warnings


def test_the_unilateral_tire_makes_a_nonlinear_response_and_the_warning_fires(tmp_path):
    """At 15 km/h the 50 mm bump throws the wheel off the road. With the linear tire the peak
    is smooth in k_t (first order and sampling agree); with the unilateral tire the peak sits
    where the flight's landing takes over, its slope in k_t is nearly zero at the nominal
    value and the sampling u_input is several times the first-order one: the warning fires."""
    manifest = _manifest(tmp_path / "c", window_post=0.4)
    inputs = [
        UncertainInput(
            name="tire_stiffness",
            label="k_t",
            unit="N/m",
            value=150000.0,
            u=22500.0,
            dist="lognormal",
        )
    ]
    fs = 512.0
    cases = {
        tire: PeakCase(
            run_id="a", speed_kmh=15.0, fs=fs, samples=round((PRE + 0.4) * fs), tire=tire
        )
        for tire in ("linear", "unilateral")
    }
    (linear,) = propagate(peak_model(manifest, [cases["linear"]], inputs), inputs, ["a"])
    assert not linear.nonlinear and not linear.warnings
    unilateral = peak_model(manifest, [cases["unilateral"]], inputs)
    # few points: each is an event-detecting solution of the contact
    (out,) = propagate(unilateral, inputs, ["a"], n_start=16, n_max=32)
    assert out.nonlinear and out.u_sampling > 2 * out.u_first_order
    assert any("nonlinear" in w for w in out.warnings)


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ("wheelbase = 0.01", "unknown key 'wheelbase'"),
        ("colour = 1", "unknown key 'colour'"),
        ('height = "12 mm"', "expected a number, a percentage"),
        ('height = "150%"', r"must lie in \(0 %, 100 %\)"),
        ("height = -0.002", "must be > 0"),
        ('height = { u = 0.002, dist = "cauchy" }', "dist must be one of normal, uniform"),
        ('height = { dist = "normal" }', "missing required key 'u'"),
        ('speed = "guessed"', 'or "measured"'),
        ('from = "thin air"', 'from must be "calibrated"'),
        ("", "is empty"),
    ],
)
def test_bad_uncertainty_tables_are_refused(tmp_path, table, match):
    with pytest.raises(ManifestError, match=match) as err:
        _manifest(tmp_path / "c", f"\n[uncertainty]\n{table}\n")
    assert "campaign.toml: [uncertainty]" in str(err.value)


def test_a_lognormal_of_a_negative_value_is_refused_naming_the_manifest(tmp_path):
    """Was: "uncertain input height: a lognormal needs a value > 0", no file named."""
    from validate.campaign.input_uncertainty import uncertain_inputs

    manifest = _manifest(
        tmp_path / "c", '\n[uncertainty]\nheight = { u = 0.002, dist = "lognormal" }\n', -0.03
    )
    with pytest.raises(CampaignError, match="a lognormal needs a value > 0") as err:
        uncertain_inputs(manifest, [])
    assert str(err.value).startswith(f"{manifest.path}: [uncertainty] ")


def test_a_good_table_parses_every_form(tmp_path):
    spec = _manifest(
        tmp_path / "c",
        '\n[uncertainty]\nsuspension_damping = "10%"\nheight = { u = 0.002, dist = "uniform" }'
        '\nsprung_mass = 10\nspeed = "measured"\n',
    ).uncertainty
    assert spec is not None and spec.speed == "measured"
    by_name = {d.name: d for d in spec.parameters}
    assert by_name["suspension_damping"].standard(475.0) == pytest.approx(47.5)
    assert by_name["height"].dist == "uniform" and by_name["height"].standard(0.05) == 0.002
    assert by_name["sprung_mass"].standard(378.25) == 10.0


CALIBRATED = """
[vehicle]
sprung_mass = 378.25
unsprung_mass = 38.42
suspension_stiffness = {ks}
suspension_damping = 475.0
tire_stiffness = 150000.0

[calibration]
parameters = ["suspension_stiffness", "suspension_damping"]
std_log = [0.05, 0.1]
correlation = [[1.0, -0.5], [-0.5, 1.0]]
"""


def test_from_calibrated_takes_the_fitted_covariance(tmp_path):
    from validate.campaign.input_uncertainty import uncertain_inputs

    manifest = _manifest(tmp_path / "c", '\n[uncertainty]\nfrom = "calibrated"\nheight = "2%"\n')
    (manifest.root / "calibrated.toml").write_text(CALIBRATED.format(ks=14900.0))
    inputs, corr, missing = uncertain_inputs(manifest, [])
    assert [p.name for p in inputs] == ["suspension_stiffness", "suspension_damping", "height"]
    assert [p.dist for p in inputs][:2] == ["lognormal", "lognormal"]
    # a fit's sigma of ln(value) is about the fitted value: its median, sigma_ln as fitted
    assert [p.from_standard_normal(np.zeros(1))[0] for p in inputs[:2]] == [14900.0, 475.0]
    assert [p.sigma_ln for p in inputs[:2]] == pytest.approx([0.05, 0.1])
    assert inputs[0].sigma_ln == pytest.approx(0.05) and inputs[1].sigma_ln == pytest.approx(0.1)
    assert corr is not None and corr[0, 1] == -0.5 and corr[2, 2] == 1.0 and corr[0, 2] == 0.0
    assert not missing
    (manifest.root / "calibrated.toml").write_text(CALIBRATED.format(ks=16000.0))
    with pytest.raises(CampaignError, match="paste its \\[vehicle\\]"):
        uncertain_inputs(manifest, [])
    # a parameter the fit held changed since (was: the old covariance used without a word)
    held = CALIBRATED.format(ks=14900.0).replace(
        "tire_stiffness = 150000.0", "tire_stiffness = 2.5e5"
    )
    (manifest.root / "calibrated.toml").write_text(held)
    with pytest.raises(CampaignError, match="was fitted with tire_stiffness = 250000; calibrate"):
        uncertain_inputs(manifest, [])
    (manifest.root / "calibrated.toml").unlink()
    with pytest.raises(CampaignError, match="validate calibrate --write"):
        uncertain_inputs(manifest, [])


def _campaign(root: Path, extra: str) -> Path:
    rng = np.random.default_rng(17)
    runs = [
        {
            "id": f"v{speed}{tag}",
            "nominal": speed,
            "data": model_record(
                speed * scale, bump_time=1.0, duration=3.5, rng=rng, height=LOW_BUMP_HEIGHT
            ),
        }
        for speed in (30, 40)
        for tag, scale in (("a", 1.0), ("b", 1.03))
    ]
    write_campaign(root, runs, height=LOW_BUMP_HEIGHT, extra=extra)
    ingest(root)
    return root


UNCERTAINTY = '\n[uncertainty]\nsuspension_damping = "10%"\nheight = 0.001\nspeed = "2%"\n'


@pytest.fixture(scope="module")
def declared(tmp_path_factory):
    root = _campaign(tmp_path_factory.mktemp("declared") / "c", UNCERTAINTY)
    return root, compare(root)


def test_the_campaign_puts_u_input_into_the_vv20_check(declared):
    _, result = declared
    inputs = result.input_uncertainty
    assert inputs is not None and inputs.samples >= 64
    for group in result.groups:
        u, p = group.uncertainty, group.input_uncertainty
        assert u is not None and p is not None
        # the nominal point is the comparison's own S: the same simulations, exactly
        assert p.nominal == pytest.approx(group.simulated_peak, rel=1e-9)
        assert u.u_input == p.u_sampling > 0
        assert u.u_val == pytest.approx(math.sqrt(u.u_num**2 + u.u_input**2 + u.u_d**2))
        assert {b.name for b in p.budget} >= {"suspension_damping", "height"}
        speeds = {b.name for b in p.budget if b.name.startswith("speed:")}
        assert speeds == {f"speed:{r}" for r in group.run_ids}  # only its own runs' speeds
    for run in result.runs:
        assert inputs.runs[run.run_id].nominal == pytest.approx(
            run.compared.peak.simulated_peak, rel=1e-9
        )


def test_results_json_and_the_report_carry_the_budget(declared, tmp_path):
    from validate.campaign.results import results_files
    from validate.report import render

    _, result = declared
    doc = json.loads(results_files(result)["results.json"])
    group = doc["groups"][0]
    assert group["u_input_assessed"] and group["u_input"] > 0
    assert {row["name"] for row in group["input_budget"]} >= {"suspension_damping", "height"}
    assert doc["input_uncertainty"]["samples"] == result.input_uncertainty.samples
    html = render(result)
    assert 'class="budget"' in html and "Input uncertainty budget of S" in html
    assert "suspension damping b_s" in html and 'data-u-input="not-assessed"' not in html


def test_without_a_table_u_input_is_said_not_assessed(tmp_path):
    from _report_fixture import make_comparison
    from validate.campaign.results import results_files
    from validate.report import render

    result = make_comparison(with_full_car=False)  # built without [uncertainty]
    assert result.input_uncertainty is None
    doc = json.loads(results_files(result)["results.json"])
    assert doc["input_uncertainty"] is None
    assert doc["groups"][0]["u_input"] is None and not doc["groups"][0]["u_input_assessed"]
    assert 'data-u-input="not-assessed"' in render(result)
    # nothing declared: one error line before anything is compared
    root = tmp_path / "c"
    _manifest(root)
    assert main(["uncertainty", str(root), "-q"]) == 2


def test_the_uncertainty_command(declared, capsys):
    from validate.campaign.uncertainty_summary import uncertainty_lines

    root, result = declared
    assert main(["uncertainty", str(root), "-q", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [g["u_input"] for g in doc["groups"]] == pytest.approx(
        [g.input_uncertainty.u_input for g in result.groups]
    )
    text = "\n".join(uncertainty_lines(result))
    assert "S at 30 km/h" in text and "suspension_damping" in text and "speed:v30a" in text


def test_each_peak_is_computed_once_for_all_rows_that_need_it(tmp_path, monkeypatch):
    """A row that moves one run's speed leaves the other run's peak as it was: the model
    computes each (model values, run, speed) once, those sharing the model values in one
    sweep, and gives what the model evaluated row by row gives."""
    import validate.campaign.input_uncertainty as module

    manifest = _manifest(tmp_path / "c")
    cases = [_case(), dataclasses.replace(_case(), run_id="b", speed_kmh=40.0)]
    speeds = [
        UncertainInput(name=f"speed:{c.run_id}", label="V", unit="km/h", value=c.speed_kmh, u=0.5)
        for c in cases
    ]
    inputs = _inputs()[:2] + speeds
    x0 = np.array([p.value for p in inputs])
    rows = np.tile(x0, (5, 1))
    rows[1, 2] += 0.1  # run a's speed
    rows[2, 2] -= 0.1
    rows[3, 3] += 0.1  # run b's speed
    rows[4, 0] *= 1.01  # the sprung mass: both runs
    swept: list[list[float]] = []
    real = module.simulate_sweep

    def spy(params, road, speeds_kmh, **kw):
        swept.append(list(speeds_kmh))
        return real(params, road, speeds_kmh, **kw)

    monkeypatch.setattr(module, "simulate_sweep", spy)
    y = peak_model(manifest, cases, inputs)(rows)
    assert sorted(len(s) for s in swept) == [2, 5]  # 7 simulations, not 10
    swept.clear()
    one_by_one = np.vstack([peak_model(manifest, cases, inputs)(row[None]) for row in rows])
    assert len(swept) == 5
    np.testing.assert_allclose(y, one_by_one, rtol=1e-12, atol=0)
    assert y[1, 1] == y[0, 1] and y[1, 0] != y[0, 0]


def test_worker_processes_give_the_same_propagation(declared, monkeypatch):
    """With jobs = 2 the value sets go to a worker process and this one (proved by their
    pids), each whole in one of them, and the propagation is the same to the last bit."""
    import os

    import validate.campaign.input_uncertainty as module
    from validate.campaign.compare import _speed_groups
    from validate.campaign.manifest import load_manifest

    root, result = declared
    manifest = load_manifest(root)
    runs = list(result.runs)
    groups = _speed_groups(runs)
    serial = module.input_uncertainty(manifest, runs, groups)
    pids: list[set[int]] = []
    shared_results = module.shared_results

    def with_pids(local, fn, calls, *, pool, jobs):
        assert fn is module._worker_peaks and pool is not None  # one pool for every batch
        found: set[int] = set()
        pids.append(found)

        def here(k):
            found.add(os.getpid())
            return local(k)

        for index, (pid, peaks) in shared_results(
            lambda k: (os.getpid(), here(k)), _peaks_and_pid, calls, pool=pool, jobs=jobs
        ):
            found.add(pid)
            yield index, peaks

    monkeypatch.setattr(module, "shared_results", with_pids)
    parallel = module.input_uncertainty(manifest, runs, groups, jobs=2)
    workers = set().union(*pids) - {os.getpid()}
    assert pids and len(workers) == 1  # the same worker for every batch
    assert any(os.getpid() in found for found in pids)  # and this process too
    assert _same(parallel, serial)


def _peaks_and_pid(*args):
    import os

    import validate.campaign.input_uncertainty as module

    return os.getpid(), module._worker_peaks(*args)


def _same(a, b) -> bool:
    """Equal to the last bit, NaN equal to NaN, through dataclasses, mappings and sequences."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            _same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


@pytest.mark.slow
def test_one_worker_pool_compares_the_runs_and_propagates(declared, tmp_path, pool_sizes):
    """Was: the input uncertainty opened a pool of its own while the comparison's was alive
    (during a fleet, 4 processes on 2 cores, 2 of them idle). Now one pool of `jobs` workers
    per command does both, in compare() and across the campaigns of a fleet; the
    results are those of jobs = 1."""
    import shutil

    from validate.campaign.compare import prepare
    from validate.campaign.fleet import compare_fleet

    root, serial = declared
    other = tmp_path / "other"
    shutil.copytree(root, other)
    text = (other / "campaign.toml").read_text(encoding="utf-8")
    (other / "campaign.toml").write_text(
        text.replace('name = "synthetic"', 'name = "other"'), encoding="utf-8"
    )
    pools = pool_sizes
    parallel = compare(root, jobs=2)
    assert pools == [1]  # jobs = 2: this process and one worker
    assert _same(parallel.input_uncertainty, serial.input_uncertainty)
    pools.clear()
    done = dict((k, c) for k, c, _ in compare_fleet([prepare(root), prepare(other)], jobs=2))
    assert pools == [1] and sorted(done) == [0, 1]
    for comparison in done.values():
        assert _same(comparison.input_uncertainty, serial.input_uncertainty)


def test_the_trend_band_stands_at_the_speeds_s_was_simulated_at(declared):
    """Was: at the mean driven (measured) speed, which with speed_source = "nominal" put the
    model's band beside its own curve (the tester's 50 km/h group, 4 km/h off)."""
    from validate.report.campaign_figures import input_band

    _, result = declared
    band = input_band(result)
    assert len(band) == len(result.groups) == 2
    by_id = {r.run_id: r for r in result.runs}
    for (speed, s, u), group in zip(band, result.groups, strict=True):
        assert speed == pytest.approx(np.mean([by_id[i].speed_used_kmh for i in group.run_ids]))
        assert s == group.simulated_peak and u == group.input_uncertainty.u_input
    # runs driven 4 km/h faster than simulated (speed_source = "nominal"): the band stays
    faster = [
        dataclasses.replace(g, driven_speed_kmh=g.driven_speed_kmh + 4) for g in result.groups
    ]
    assert input_band(dataclasses.replace(result, groups=tuple(faster))) == band


@pytest.mark.parametrize("key", ["length", "spacing", "n_min", "n_max", "fade_in"])
def test_what_only_picks_a_random_roads_realisation_is_no_uncertain_input(tmp_path, key):
    """Was: `length = "1%"` on an ISO 8608 road was propagated: another length draws another
    road (the elevation at 10 m moved from 4.01 to 4.70 mm for 500 -> 505 m), which the budget
    read as a 36 % share and a nonlinear response (the tester's c10)."""
    from validate.campaign.uncertainty_spec import uncertainty_keys

    assert key not in uncertainty_keys("iso8608")
    assert {"height", "length"} <= set(uncertainty_keys("half_sine_bump"))
    root = tmp_path / "c"
    root.mkdir()
    text = HEAD.format(wheelbase=2.85, height=0.05).split("[road]")[0]
    text += '[road]\ntype = "iso8608"\nroad_class = "A"\n'
    text += f'\n[uncertainty]\n{key} = "1%"\n[[runs]]\nid = "a"\nspeed_kmh = 30\nfile = "a.txt"\n'
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    with pytest.raises(ManifestError, match=f"unknown key '{key}'"):
        load_manifest(root)


def test_a_speed_simulated_away_from_its_estimate_counts_the_distance(tmp_path):
    """speed = "measured" with speed_source = "nominal": the run is simulated at the nominal
    speed, so the speed's error is the estimate's u and its distance from the estimate
    together. Was: the estimate's u alone (the tester's 50 km/h run, 46.86 +- 0.66 measured,
    read as +- 0.66 about 50)."""
    from validate.campaign.input_uncertainty import uncertain_inputs

    rng = np.random.default_rng(23)
    data = model_record(30.0 * 1.04, bump_time=1.0, duration=4.0, rng=rng, rear=0.7)
    root = write_campaign(
        tmp_path / "c",
        [{"id": "v30", "nominal": 30, "data": data}],
        extra='\n[uncertainty]\nspeed = "measured"\n',
    )
    ingest(root)
    (run,) = compare(root).runs
    assert run.speed_used_kmh == 30.0 and run.speed.measured_kmh == pytest.approx(31.2, abs=0.2)
    (speed,) = uncertain_inputs(load_manifest(root), [run])[0]
    estimate = run.speed.measured_u_kmh
    assert speed.value == 30.0
    assert speed.u == pytest.approx(math.hypot(estimate, 30.0 - run.speed.measured_kmh))
    assert speed.u > 1.0 > 5 * estimate and "simulated -1.2 km/h from it" in speed.source


def test_a_table_whose_inputs_cannot_be_propagated_says_why(tmp_path):
    """Was: "no [uncertainty] table" (the report, and `validate uncertainty`'s error) when
    the table declared only speeds the runs had no estimate for (the tester's c9)."""
    from validate.campaign.uncertainty_summary import uncertainty_lines
    from validate.report.render import render_group

    root = _campaign(tmp_path / "c", '\n[uncertainty]\nspeed = "measured"\n')
    result = compare(root)
    assert result.input_uncertainty is None
    assert "has no standard uncertainty" in result.input_uncertainty_note
    with pytest.raises(CampaignError, match="nothing declared in \\[uncertainty\\] could be prop"):
        uncertainty_lines(result)
    html = str(render_group(result, result.groups[0], {}, 1))
    assert "could be propagated (speed of run" in html and "has no <code>" not in html
    plain = compare(_campaign(tmp_path / "plain", ""))
    assert plain.input_uncertainty is None and plain.input_uncertainty_note == ""
