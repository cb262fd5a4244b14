"""A record that cannot give the compared quantity in the compared window makes the run
``outside_validity``, never a pass (its own warning says the peaks cannot be compared).

Was: saturation, clipping at the input range and a rate below the wheel-hop mode were
warnings only; a run whose measured peak was cut passed its peak-error criterion and
`validate report` exited 0.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from _campaigns import FS, HEAD, LOW_BUMP_HEIGHT, model_record, write_campaign
from _files import nvgate_text, write_text
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.record_checks import record_limits
from validate.model import QuarterCarParams
from validate.signal import Signal

G = 9.80665
CRITERIA = "\n[acceptance]\npeak_error_max = 0.5\n"


@pytest.fixture(scope="module")
def record() -> np.ndarray:
    """Passes its criterion when uncut: the quarter car's own response over the low bump."""
    return model_record(
        30.0, bump_time=1.5, duration=4.0, rng=np.random.default_rng(5), height=LOW_BUMP_HEIGHT
    )


def _run(root: Path, data: np.ndarray, range_peak: float | None = None):
    write_campaign(
        root, [{"id": "v30", "nominal": 30, "data": data}], height=LOW_BUMP_HEIGHT, extra=CRITERIA
    )
    if range_peak is not None:  # the analyzer's declared input range (RangePeak is in SI)
        write_text(root / "raw" / "v30.txt", nvgate_text([data / G], fs=FS, range_peak=range_peak))
    ingest(root)
    (run,) = compare(root).runs
    return run


def test_an_uncut_record_passes(tmp_path, record):
    run = _run(tmp_path / "c", record)
    assert run.verdict == "pass" and run.compared.record_limits == ()


def test_a_flat_top_inside_the_compared_window_is_outside_validity(tmp_path, record):
    top = float(np.max(np.abs(record)))
    run = _run(tmp_path / "c", np.clip(record, -0.8 * top, 0.8 * top))
    assert run.verdict == "outside_validity"
    (limit,) = run.compared.record_limits
    assert "saturates at" in limit and "inside the compared window" in limit
    assert any(w.startswith("saturation: flat tops") for w in run.warnings)


def test_a_flat_top_away_from_the_compared_window_leaves_the_run_valid(tmp_path, record):
    """A sensor that saturated elsewhere in the drive (here 0.3 s into the record, 1.2 s
    before the bump) says nothing about the compared peak: warned, still compared."""
    top = float(np.max(np.abs(record)))
    spiked = record.copy()
    spiked[600:605] = 3.0 * top
    run = _run(tmp_path / "c", spiked)
    assert run.verdict == "pass" and run.compared.record_limits == ()
    assert any(w.startswith("saturation: flat tops") for w in run.warnings)


@pytest.mark.parametrize(("fraction", "verdict"), [(0.9, "outside_validity"), (1.5, "pass")])
def test_samples_at_the_declared_input_range(tmp_path, record, fraction, verdict):
    """An NVGate RangePeak below the record's peak: the samples at it are clipped, inside the
    window; a range above the peak clips nothing."""
    top = float(np.max(np.abs(record)))
    clipped = np.clip(record, -0.9 * top, 0.9 * top) if fraction < 1 else record
    run = _run(tmp_path / "c", clipped, range_peak=fraction * top)
    assert run.verdict == verdict
    if verdict == "outside_validity":
        (limit,) = run.compared.record_limits
        assert "samples at the input range inside the compared window" in limit


def test_the_limits_of_a_stored_signal():
    """record_limits on signals made here: the rate, a flat top not located (a record stored
    before flat tops were), and a channel that is not an acceleration."""
    seed = QuarterCarParams.seed_table_5_1()
    data = np.sin(np.arange(400) / 7.0)
    ok = Signal(data=data, fs=200.0, unit="m/s^2")
    assert record_limits(ok, seed, 0.5, 1.5) == ()
    slow = Signal(data=data, fs=20.0, unit="m/s^2")  # Nyquist 10 Hz < the wheel hop's 10.4
    (limit,) = record_limits(slow, seed, 0.5, 1.5)
    assert "Nyquist frequency 10 Hz is below the model's wheel-hop frequency 10.4 Hz" in limit
    assert record_limits(slow, None, 0.5, 1.5) == ()  # no model with modes: not checked
    old = Signal(
        data=data,
        fs=200.0,
        unit="m/s^2",
        meta={"saturation": {"channels": {"az": {"level": 1.0, "runs": 1, "samples": 4}}}},
    )
    (limit,) = record_limits(old, seed, 0.5, 1.5)
    assert "(where: not stored)" in limit
    located = Signal(
        data=data,
        fs=200.0,
        unit="m/s^2",
        meta={"saturation": {"channels": {"az": {"level": 1.0, "times": [[1.9, 1.95]]}}}},
    )
    assert record_limits(located, seed, 0.5, 1.5) == ()
    assert len(record_limits(located, seed, 0.5, 1.92)) == 1
    (limit,) = record_limits(Signal(data=data, fs=200.0, unit="m/s"), seed, 0.5, 1.5)
    assert "'m/s' (velocity), not an acceleration as the model's output" in limit
    # a bond graph may compare a displacement with a displacement channel, and not with an
    # acceleration (was: its displacement in m compared with an m/s^2 channel, and passed)
    shifted = Signal(data=data, fs=200.0, unit="m")
    travel = ("suspension_deflection", "displacement")
    assert record_limits(shifted, seed, 0.5, 1.5, compared=travel) == ()
    (limit,) = record_limits(ok, seed, 0.5, 1.5, compared=travel)
    assert "'m/s^2' (acceleration), not a displacement as the model's output" in limit
    assert record_limits(ok, seed, 0.5, 1.5, compared=("sensor_acceleration", None)) == ()


def test_a_graph_output_of_another_quantity_than_the_channel_is_outside_validity(tmp_path, record):
    """The trust tester's case: a bond graph's suspension travel (m) compared with the
    acceleration channel. Was: a pass of its criterion, the simulated peak 99 % low."""
    write_campaign(
        tmp_path / "c",
        [{"id": "v30", "nominal": 30, "data": record}],
        height=LOW_BUMP_HEIGHT,
        extra='\n[model]\nbond_graph = "builtin:quarter-car"\noutput = "suspension_deflection"\n'
        "\n[acceptance]\ncorrelation_min = 0.5\n",
    )
    ingest(tmp_path / "c")
    (run,) = compare(tmp_path / "c").runs
    assert run.verdict == "outside_validity"
    (limit,) = run.compared.record_limits
    assert "not a displacement as the model's output 'suspension_deflection' is" in limit


def test_a_conversion_the_reader_doubts_is_a_warning_of_the_run():
    """An NVGate Coef_A that contradicts the track's unit (the file's coefficient is used).
    Was: the reader's note was kept in the metadata and said nowhere, the peak 9.8x off."""
    from validate.campaign.record_checks import record_warnings

    note = "Coef_A 1 differs from 1/9.80665 expected for unit 'g'; the file's own coefficient"
    raw = Signal(data=np.zeros(8), fs=200.0, unit="m/s^2", meta={"conversion_warning": note})
    assert f"unit conversion: {note}" in record_warnings(raw, None)
    assert not any(
        "unit conversion" in w
        for w in record_warnings(Signal(data=np.zeros(8), fs=200.0, unit="m/s^2"), None)
    )


def test_a_run_whose_record_cannot_give_the_quantity_stays_out_of_every_aggregate(tmp_path):
    """Was: a clipped run (outside_validity) was pooled into its speed group: n = 4, the mean
    and sigma of the measured peaks, the V&V 20 check (``within`` where three sound runs are
    needed), the verdict box's mean |peak error| and the overview's all took its cut peak."""
    from validate.report.overview import campaign_row
    from validate.report.views import campaign_metrics

    root = _three_sound_runs_and_a_cut_one(tmp_path / "c", 0.6)
    comparison = compare(root)
    by_id = {r.run_id: r for r in comparison.runs}
    assert by_id["v30d"].verdict == "outside_validity" and by_id["v30d"].compared.record_limits
    assert [r.aggregated for r in comparison.runs] == [True, True, True, False]
    (group,) = comparison.groups
    peaks = [by_id[k].compared.metrics["measured_peak"] for k in ("v30a", "v30b", "v30c")]
    assert group.run_ids == ("v30a", "v30b", "v30c") and len(group.measured_peaks) == 3
    assert group.measured_peak_mean == pytest.approx(np.mean(peaks), rel=1e-12)
    errors = [abs(by_id[k].compared.metrics["peak_error_rel"]) for k in ("v30a", "v30b", "v30c")]
    (peak_error,) = [m for m in campaign_metrics(comparison, {}) if m["col"] == "peak_error_rel"]
    assert peak_error["n"] == 3 and peak_error["mean"] == pytest.approx(np.mean(errors))
    (mean,) = [m for m in campaign_row(comparison, link="c").means if m.column == "peak_error_rel"]
    assert mean.runs == 3 and mean.mean == pytest.approx(np.mean(errors))


def _three_sound_runs_and_a_cut_one(root: Path, fraction: float) -> Path:
    """Three runs of the quarter car at 30 km/h, and v30d: the first one clipped at
    ``fraction`` of its peak (a record limit); ingested."""
    rng = np.random.default_rng(11)
    sound = [
        model_record(30.0, bump_time=1.5, duration=4.0, rng=rng, height=LOW_BUMP_HEIGHT)
        for _ in range(3)
    ]
    top = float(np.max(np.abs(sound[0])))
    cut = np.clip(sound[0], -fraction * top, fraction * top)
    runs = [
        {"id": f"v30{k}", "nominal": 30, "data": d}
        for k, d in zip("abcd", [*sound, cut], strict=True)
    ]
    write_campaign(root, runs, height=LOW_BUMP_HEIGHT, extra=CRITERIA)
    ingest(root)
    return root


def test_calibration_leaves_out_a_run_whose_record_cannot_give_the_quantity(tmp_path):
    """Was: a run clipped at 30 % of its peak entered the fit: k_s 13993 N/m with a 95 %
    interval [13494, 14510] that missed the true 14900, no warning (the reviewer's case)."""
    from validate.campaign.calibrate import calibrate

    root = _three_sound_runs_and_a_cut_one(tmp_path / "c", 0.3)
    result = calibrate(root)
    assert any(w.startswith("run 'v30d' left out of the fit: ") for w in result.warnings)
    stiffness = result.parameter("suspension_stiffness")
    assert stiffness.ci95[0] < 14900.0 < stiffness.ci95[1]
    assert result.metrics_before.runs == 3


def _with_gps(root: Path, record: np.ndarray, coef_a: float, kmh: float = 30.0) -> Path:
    """A 30 km/h run whose NVGate file holds a GPS track ``gps`` in km/h at 16 Hz, read with
    ``Coef_A = coef_a`` (3.6 is the one km/h implies: m/s = value / 3.6)."""
    write_campaign(
        root, [{"id": "v30", "nominal": 30, "data": record}], height=LOW_BUMP_HEIGHT, extra=CRITERIA
    )
    manifest = root / "campaign.toml"
    manifest.write_text(manifest.read_text() + 'speed_channel = "gps"\n')
    fv, n = 16.0, record.size
    gps = np.full(round(n / FS * fv), kmh)
    head = (
        f"Sampling_frequency\t{FS:.5e}\nNumber_of_tracks\t2\nNumber_of_points\t{n}\n"
        f"Track\t1\nName\taz\nMagnitude\tAcceleration\nUnit\tg\nCoef_A\t{1 / G:.9e}\n"
        "Coef_B\t0\nType\tANALOG\nCoupling\tAC\n"
        "Track\t2\nName\tgps\nMagnitude\tSpeed\nUnit\tkm/h\n"
        f"Coef_A\t{coef_a}\nCoef_B\t0\nType\tANALOG\nCoupling\tDC\n"
        f"Sampling_frequency\t{fv:.5e}\nNumber_of_points\t{gps.size}\nEND_INFO\nBEGIN_DATA\n"
    )
    rows = [
        f"{record[i] / G:.7e}\t{gps[i]:.3f}" if i < gps.size else f"{record[i] / G:.7e}\t"
        for i in range(n)
    ]
    write_text(root / "raw" / "v30.txt", head + "\n".join(rows) + "\n")
    ingest(root)
    return root


def test_a_speed_channel_far_from_nominal_is_not_used_and_its_doubtful_unit_is_said(
    tmp_path, record
):
    """Was: a GPS track in km/h read with Coef_A 1 (3.6 times too fast: 108 km/h for a 30 km/h
    pass) was simulated at, -65 % and FAIL, while the reader's doubt about Coef_A was kept in
    the track's metadata only (the tester's 15-minute drive)."""
    (good,) = compare(_with_gps(tmp_path / "good", record, 3.6)).runs
    assert good.speed.method == "speed channel"
    assert good.speed_used_kmh == pytest.approx(30.0, abs=0.01)
    (bad,) = compare(_with_gps(tmp_path / "bad", record, 1.0)).runs
    assert bad.speed.method != "speed channel" and bad.speed_used_kmh == 30.0
    assert bad.verdict == "pass"
    said = "; ".join(bad.warnings)
    assert "speed channel 'gps': unit conversion: Coef_A 1 differs" in said
    assert "speed channel: 108.0 km/h over the event, 3.60 times the nominal 30 km/h" in said
    # a logger writing 0 before its first fix: ignored too (was: ZeroDivisionError, the whole
    # campaign's report lost; the reviewer's case)
    (still,) = compare(_with_gps(tmp_path / "zero", record, 3.6, kmh=0.0)).runs
    assert still.speed_used_kmh == 30.0 and still.verdict == "pass"
    assert any(w.startswith("speed channel: 0.0 km/h over the event") for w in still.warnings)


def _clipped_csv(root: Path, record: np.ndarray, level: float, keys: str) -> Path:
    """A CSV logger's record (m/s^2) of a car answering 30 % more than the model, cut at
    +-``level`` by its sensor, then 3 mm/s^2 of noise: no exactly flat top."""
    data = np.clip(1.3 * record, -level, level)
    data = data + 0.003 * np.random.default_rng(7).standard_normal(data.size)
    (root / "raw").mkdir(parents=True)
    t = np.arange(data.size) / FS
    rows = "".join(f"{ti:.7f},{v:.6f}\n" for ti, v in zip(t, data, strict=True))
    (root / "raw" / "r.csv").write_text("time [s],acc [m/s2]\n" + rows, encoding="utf-8")
    manifest = HEAD.format(wheelbase=2.85, height=LOW_BUMP_HEIGHT) + CRITERIA.replace("0.5", "0.05")
    manifest += f'\n[[runs]]\nid = "r"\nspeed_kmh = 30\nfile = "raw/r.csv"\n{keys}'
    (root / "campaign.toml").write_text(manifest, encoding="utf-8")
    ingest(root)
    return root


def test_a_peak_cut_at_a_declared_input_range_is_outside_validity(tmp_path, record):
    """The recordings tester's case: a sensor saturating at 1.7 m/s^2 (the true peak 2.5)
    under analyzer noise, in a CSV file that declares no range. With the range declared
    (input_range), the run is outside_validity; was: no way to say it, and the run passed
    its 5 % criterion at -2 % (the cut peak near the model's)."""
    level = 1.7
    (run,) = compare(
        _clipped_csv(tmp_path / "c", record, level, 'input_range = "1.7 m/s^2"\n')
    ).runs
    assert run.verdict == "outside_validity"
    (limit,) = run.compared.record_limits
    assert "samples at the input range inside the compared window" in limit
    assert run.raw.meta["range_peak"] == pytest.approx(level)
    # in g, as a datasheet gives it: the same level
    (run,) = compare(
        _clipped_csv(tmp_path / "g", record, level, f'input_range = "{level / G!r} g"\n')
    ).runs
    assert run.verdict == "outside_validity"


@pytest.mark.parametrize(
    ("keys", "error"),
    [
        ('input_range = "2"\n', "input_range must be a number and a unit, such as '2 g'"),
        ('input_range = "2 furlongs"\n', "input_range must be a number and a unit"),
        ('input_range = "0 g"\n', "input_range must be > 0"),
        (
            'input_range = "2 km/h"\n',
            "input_range '2 km/h' is a velocity, and channel 'acc' is in 'm/s^2'",
        ),
    ],
)
def test_an_input_range_is_checked(tmp_path, record, keys, error):
    from validate.errors import ValidateError

    with pytest.raises(ValidateError, match=re.escape(error)):
        _clipped_csv(tmp_path / "c", record, 1.7, keys)


@pytest.mark.parametrize(
    ("where", "gap", "verdict"),
    [
        (1.5, 0.3, "outside_validity"),
        ("peak", 0.03, "outside_validity"),  # under half a wheel-hop period, on the peak
        (0.4, 0.3, "pass"),
        (3.2, 0.06, "pass"),
    ],
)
def test_a_pause_the_resampling_fills_inside_the_event_is_outside_validity(
    tmp_path, record, where, gap, verdict
):
    """0.3 s of samples missing in a logger's irregular stamps (under max_gap, so accepted),
    resampled: over the bump the record does not hold its peak. Was: interpolated across,
    the model's own record failed at +183 %, with a warning on the step statistics only.
    Before the compared window, or a 60 ms stall in its quiet end (1.7 s after the bump),
    the pause changes nothing (was: any stall in the window refused a good run)."""
    t = np.arange(record.size) / FS
    if where == "peak":
        where = float(t[np.argmax(np.abs(record))])
    keep = np.abs(t - where) > gap / 2
    rows = "".join(f"{ti:.7f},{v:.6f}\n" for ti, v in zip(t[keep], record[keep], strict=True))
    root = tmp_path / "c"
    (root / "raw").mkdir(parents=True)
    (root / "raw" / "r.csv").write_text("time [s],acc [m/s2]\n" + rows, encoding="utf-8")
    manifest = HEAD.format(wheelbase=2.85, height=LOW_BUMP_HEIGHT) + CRITERIA
    manifest += '\n[[runs]]\nid = "r"\nspeed_kmh = 30\nfile = "raw/r.csv"\nresample = 2048.0\n'
    (root / "campaign.toml").write_text(manifest, encoding="utf-8")
    ingest(root)
    (run,) = compare(root).runs
    assert run.verdict == verdict
    limits = run.compared.record_limits
    if verdict == "pass":
        assert limits == ()
    else:
        (limit,) = limits
        assert re.search(rf"a pause of {gap:.2f}\d s in the time stamps at [\d.]+ s, inside", limit)
        assert "filled in by the resampling" in limit


def test_a_bump_too_early_in_the_record_says_so(tmp_path):
    """Was: "align: onset_index must be a sample index in [0, 6144), found -340"."""
    data = model_record(
        30.0, bump_time=0.1, duration=3.0, rng=np.random.default_rng(2), height=LOW_BUMP_HEIGHT
    )
    root = write_campaign(
        tmp_path / "c", [{"id": "v30", "nominal": 30, "data": data}], height=LOW_BUMP_HEIGHT
    )
    ingest(root)
    (run,) = compare(root).runs
    assert run.verdict == "not_compared"
    assert any(
        re.fullmatch(
            r"not compared: the compared window would start 0\.\d\d s before the record: the "
            r"event leaves less than window_pre = 0\.25 s of record before it \(lower "
            r"window_pre, or record longer before the bump\)",
            w,
        )
        for w in run.warnings
    ), run.warnings


@pytest.mark.parametrize(
    ("ratio", "slip"), [(1 / G, "1/9.807 of"), (1000.0, "1000 times"), (1.02, None), (0.5, None)]
)
def test_a_conversion_off_by_a_unit_slip_is_outside_validity(ratio, slip):
    """An NVGate Coef_A of 1 on a track in g (the data in g read as m/s^2). Was: a warning,
    and the run, 9.8x off, failed as if the model were wrong. A coefficient a few % off (a
    sensor's calibration) stays a warning."""
    ok = Signal(data=np.zeros(400), fs=200.0, unit="m/s^2", meta={"conversion_ratio": ratio})
    limits = record_limits(ok, None, 0.5, 1.5)
    if slip is None:
        assert limits == ()
    else:
        (limit,) = limits
        assert f"the file's conversion coefficient is {slip} the one its unit implies" in limit


def test_the_nvgate_reader_keeps_the_ratio_of_a_coefficient_off_its_unit(tmp_path):
    import validate

    path = tmp_path / "r.txt"
    write_text(path, nvgate_text([np.zeros(64)], fs=2048.0, coef_a=[1.0]))  # a g track
    (signal,) = validate.read(path)
    assert signal.meta["conversion_ratio"] == pytest.approx(G)
