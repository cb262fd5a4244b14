"""Resource and plausibility limits (issue 12, property e): every size or number taken from
input is checked against a stated limit in :mod:`validate.limits` before anything is
allocated, with a one-line error naming the file, the place, the value and the limit.

Each case was a traceback, a MemoryError, a LinAlgError or a silent run before; the CLI cases
go through ``validate.cli.main`` (exit code 2, one line on stderr), the library cases check
the exception type.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _files import nvgate_text, write_text
from conftest import MANIFEST_HEAD, RUNS
from validate import limits
from validate.axle import two_hit_delay
from validate.campaign import load_manifest
from validate.chain import apply_chain, validate_chain
from validate.cli import main
from validate.errors import FormatError, ManifestError, ModelError, ProcessingError
from validate.events import detect_events, event_peaks
from validate.io import read
from validate.model import (
    HalfSineBump,
    ISO8608Road,
    QuarterCarParams,
    RoadProfile,
    TrapezoidalBump,
    peak_table,
    simulate,
    simulate_sweep,
)
from validate.processing import lowpass, resample, resample_ratio
from validate.signal import Signal

TESTS = Path(__file__).parent
_spec = importlib.util.spec_from_file_location(
    "make_corpus", TESTS.parent / "tools" / "make_corpus.py"
)
corpus = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(corpus)

PARAMS = QuarterCarParams.seed_table_5_1()
BUMP = HalfSineBump(height=0.05, length=0.4)


def _one_line_error(capsys, rc: int, *needles: str) -> str:
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


# ------------------------------------------------------------------------ manifest numbers
def _vehicle(key: str, value: str):
    return lambda t: t.replace(
        "tire_stiffness = 150000.0\n", f"tire_stiffness = 150000.0\n{key} = {value}\n"
    )


def _road(text: str):
    return lambda t: t.replace('type = "half_sine_bump"\nheight = 0.05\nlength = 0.4', text)


def _processing(text: str):
    return lambda t: t + f"\n[processing]\n{text}\n"


_CHAIN = '[{ step = "lowpass", cutoff = 20.0 }, { step = "resample", %s }]'

MANIFEST_CASES = {
    "wheelbase 1e308": (_vehicle("wheelbase", "1e308"), "[vehicle]: wheelbase must be within"),
    "wheelbase 1e-300": (_vehicle("wheelbase", "1e-300"), "[vehicle]: wheelbase must be within"),
    "sprung_mass 1e-300": (
        lambda t: t.replace("sprung_mass = 378.25", "sprung_mass = 1e-300"),
        "[vehicle]: sprung_mass must be within 0.01 .. 1e+06 kg, found 1e-300",
    ),
    "tire_stiffness 1e308": (
        lambda t: t.replace("tire_stiffness = 150000.0", "tire_stiffness = 1e308"),
        "[vehicle]: tire_stiffness must be within",
    ),
    "length 1e308": (
        _road('type = "half_sine_bump"\nheight = 0.05\nlength = 1e308'),
        "[road]: length must be within 0.0001 .. 10000 m, found 1e+308",
    ),
    "length 1e-300": (
        _road('type = "half_sine_bump"\nheight = 0.05\nlength = 1e-300'),
        "[road]: length must be within",
    ),
    "height 1e308": (
        _road('type = "half_sine_bump"\nheight = 1e308\nlength = 0.4'),
        "[road]: height must be within 0.0001 .. 10 m, found 1e+308",
    ),
    "height 1e-300": (
        _road('type = "half_sine_bump"\nheight = 1e-300\nlength = 0.4'),
        "[road]: height must be within",
    ),
    "ramp_length 1e308": (
        _road(
            'type = "trapezoidal_bump"\nheight = 0.05\nramp_length = 1e308\nplateau_length = 0.1'
        ),
        "[road]: ramp_length must be within",
    ),
    "plateau_length 1e-300": (
        _road(
            'type = "trapezoidal_bump"\nheight = 0.05\nramp_length = 0.1\nplateau_length = 1e-300'
        ),
        "[road]: plateau_length must be 0 or within",
    ),
    "speed_kmh 1e308": (
        lambda t: t.replace("speed_kmh = 30.0", "speed_kmh = 1e308"),
        "[[runs]] #2 (id 'v30'): speed_kmh must be within 0.1 .. 400 km/h, found 1e+308",
    ),
    "speed_kmh 1e-300": (
        lambda t: t.replace("speed_kmh = 30.0", "speed_kmh = 1e-300"),
        "[[runs]] #2 (id 'v30'): speed_kmh must be within",
    ),
    "window_pre 1e6": (
        _processing("window_pre = 1e6"),
        "[processing]: window_pre must be 0 or within",
    ),
    "window_post 1e6": (
        _processing("window_post = 1e6"),
        "[processing]: window_post must be within",
    ),
    "max_lag_s 1e6": (_processing("max_lag_s = 1e6"), "[processing]: max_lag_s must be within"),
    "window sum": (
        _processing("window_pre = 20.0\nwindow_post = 30.0\nmax_lag_s = 20.0"),
        "window_pre + window_post + max_lag_s = 70 s, above the limit of 60 s",
    ),
    "lowpass cutoff 1e-300": (
        _processing('chain = [{ step = "lowpass", cutoff = 1e-300 }]'),
        "chain step 1 (lowpass): cutoff must be within 0.0001 .. 5e+06 Hz, found 1e-300",
    ),
    "resample max_denominator 0": (
        _processing("chain = " + _CHAIN % "fs = 1024.0, max_denominator = 0"),
        "chain step 2 (resample) max_denominator: expected an integer from 1 to 1000000, found 0",
    ),
    "resample max_denominator -5": (
        _processing("chain = " + _CHAIN % "fs = 1024.0, max_denominator = -5"),
        "max_denominator: expected an integer from 1 to 1000000, found -5",
    ),
    "resample max_denominator x": (
        _processing("chain = " + _CHAIN % 'fs = 1024.0, max_denominator = "x"'),
        "max_denominator: expected an integer from 1 to 1000000, found 'x'",
    ),
    "resample fs 1e9": (
        _processing("chain = " + _CHAIN % "fs = 1e9"),
        "chain step 2 (resample): fs must be within 0.001 .. 1e+07 Hz, found 1e+09",
    ),
    "full car track 1e-300": (
        lambda t: t + '\n[full_car]\npreset = "xuv500"\ntrack = 1e-300\n',
        "[full_car]: track must be within 0.01 .. 100 m",
    ),
    "full car cg_to_front 1e308": (
        lambda t: t + '\n[full_car]\npreset = "xuv500"\ncg_to_front = 1e308\n',
        "[full_car]: cg_to_front must be within",
    ),
    "reference speed 1e308": (
        lambda t: (
            t + '\n[[reference]]\nsource = "x"\nspeed_kmh = 1e308\nvalue = 1.0\nkind = "measured"\n'
        ),
        "[[reference]] #1: speed_kmh must be within",
    ),
}
for _key in (
    "lookback",
    "hit_separation",
    "pre",
    "post",
    "quiet",
    "min_separation",
    "threshold_factor",
    "min_ratio",
    "end_factor",
    "hit_prominence",
):
    for _value in ("1e308", "1e-300"):
        MANIFEST_CASES[f"detection {_key} {_value}"] = (
            _processing(f"detection = {{ {_key} = {_value} }}"),
            f"[processing] detection: {_key} must be 0 or within",
        )


@pytest.mark.parametrize("case", sorted(MANIFEST_CASES))
def test_manifest_numbers_outside_limits(campaign, capsys, case):
    edit, expect = MANIFEST_CASES[case]
    manifest = campaign / "campaign.toml"
    manifest.write_text(edit(MANIFEST_HEAD + RUNS), encoding="utf-8")
    rc = main(["ingest", str(campaign)])
    _one_line_error(capsys, rc, str(manifest), expect)
    with pytest.raises(ManifestError):
        load_manifest(campaign)


PROFILES = {
    "height 1e308": ("distance,height\n0,0\n0.2,1e308\n0.4,0\n", "point 2 has height 1e+308 m"),
    "distance 1e308": ("distance,height\n0,0\n0.2,0.05\n1e308,0\n", "distance 1e+308 m is beyond"),
    "spacing 1e-300": (
        "distance,height\n0,0\n1e-300,0.05\n0.4,0\n",
        "points 1 and 2 are 1e-300 m apart, closer than the limit of 0.0001 m",
    ),
}


@pytest.mark.parametrize("case", sorted(PROFILES))
def test_profile_numbers_outside_limits(campaign, capsys, case):
    text, expect = PROFILES[case]
    (campaign / "road.csv").write_text(text)
    manifest = campaign / "campaign.toml"
    manifest.write_text(_road('type = "profile"\nfile = "road.csv"')(MANIFEST_HEAD + RUNS))
    rc = main(["ingest", str(campaign)])
    _one_line_error(capsys, rc, str(manifest), "[road]: road profile in", "road.csv", expect)


def test_limits_admit_real_settings(campaign):
    """The limits refuse typos and corrupt values, not real campaigns."""
    text = _vehicle("wheelbase", "2.85")(MANIFEST_HEAD + RUNS) + textwrap.dedent(
        """
        [processing]
        chain = [{ step = "highpass", cutoff = 0.05 }, { step = "lowpass", cutoff = 30.0 },
                 { step = "resample", fs = 102400.0, max_denominator = 1000000 }]
        window_pre = 0.0
        window_post = 40.0
        max_lag_s = 5.0
        [processing.detection]
        lookback = 0.0
        hit_separation = 0.5
        hit_prominence = 1.0
        threshold_factor = 0.0
        """
    )
    (campaign / "campaign.toml").write_text(text.replace("speed_kmh = 30.0", "speed_kmh = 0.1"))
    manifest = load_manifest(campaign)
    assert manifest.wheelbase == 2.85
    assert manifest.processing["window_post"] == 40.0


# ---------------------------------------------------------------------------- simulation
@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["--duration", "1e7", "--fs", "1e10"], "simulation fs must be within 0.001 .. 1e+07 Hz"),
        (["--duration", "1e4", "--fs", "1e6"], "above the limit of 268435456 (2 GiB"),
        (["--duration", "1e6", "--fs", "1000"], "duration must be at most 86400 s"),
        (["--fs", "1e-300"], "simulation fs must be within"),
    ],
)
def test_simulate_cli_refuses_huge_runs(capsys, argv, expect):
    rc = main(["simulate", "--speed", "20", *argv])
    _one_line_error(capsys, rc, "validate simulate: error:", expect)


@pytest.mark.parametrize("speed", ["1e308", "1e-300"])
def test_simulate_cli_refuses_speeds(capsys, speed):
    rc = main(["simulate", "--speed", speed])
    _one_line_error(capsys, rc, "speed must be within 0.1 .. 400 km/h")


def test_simulation_entry_points_check_size_before_allocating():
    kwargs = {"fs": 1e6, "duration": 1e4}
    for call in (
        lambda: simulate(PARAMS, BUMP, 20.0, **kwargs),
        lambda: simulate(PARAMS, BUMP, 20.0, unilateral_tire=True, **kwargs),
        lambda: simulate_sweep(PARAMS, BUMP, [20.0, 30.0], **kwargs),
        lambda: peak_table(PARAMS, BUMP, [20.0], **kwargs),
    ):
        with pytest.raises(ModelError, match="above the limit of"):
            call()
    # within the limit for one output, but not for the 3 outputs of 600 speeds
    with pytest.raises(ModelError, match=r"600 speed\(s\) x 3 output\(s\)"):
        peak_table(PARAMS, BUMP, np.full(600, 30.0), fs=1e5, duration=2.0)


@pytest.mark.parametrize("speed", [1e308, 1e-300, 1000.0])
def test_simulate_refuses_speeds(speed):
    with pytest.raises(ModelError, match="speed must be within"):
        simulate(PARAMS, BUMP, speed, fs=1000.0, duration=1.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: HalfSineBump(height=0.05, length=1e308),
        lambda: HalfSineBump(height=1e308, length=0.4),
        lambda: HalfSineBump(height=-1e-300, length=0.4),
        lambda: TrapezoidalBump(height=0.05, ramp_length=1e-300, plateau_length=0.0),
        lambda: TrapezoidalBump(height=0.05, ramp_length=0.1, plateau_length=1e308),
        lambda: RoadProfile(distance=[0.0, 1e-300, 1.0], height=[0.0, 0.0, 0.0]),
        lambda: RoadProfile(distance=[0.0, 1e308], height=[0.0, 0.0]),
        lambda: RoadProfile(distance=[0.0, 1.0], height=[0.0, -1e308]),
        lambda: ISO8608Road("C", length=1e4, spacing=1e-300),
        lambda: ISO8608Road("C", length=1e308, spacing=0.05),
    ],
)
def test_roads_refuse_sizes_outside_limits(make):
    with pytest.raises(ModelError, match=r"limit|must be (0 or )?within"):
        make()


# ------------------------------------------------------------------ processing and events
def test_chain_validation_refuses_bad_steps():
    for step, expect in [
        ({"step": "lowpass", "cutoff": 1e-300}, "cutoff must be within"),
        ({"step": "highpass", "cutoff": 1e308}, "cutoff must be within"),
        ({"step": "bandpass", "low": 30.0, "high": 10.0}, "expected low < high"),
        ({"step": "lowpass", "cutoff": 20.0, "order": 100}, "integer from 1 to 12"),
        ({"step": "resample", "fs": 1e9}, "fs must be within"),
        ({"step": "resample", "fs": 1e3, "max_denominator": 0}, "integer from 1 to 1000000"),
        ({"step": "resample", "fs": 1e3, "max_denominator": -5}, "integer from 1 to 1000000"),
        ({"step": "resample", "fs": 1e3, "max_denominator": "x"}, "integer from 1 to 1000000"),
        ({"step": "resample", "fs": 1e3, "max_denominator": 2.5}, "integer from 1 to 1000000"),
        ({"step": "resample", "fs": 1e3, "max_denominator": 10**9}, "integer from 1 to 1000000"),
    ]:
        with pytest.raises(ProcessingError, match=expect):
            validate_chain([step])


def test_filter_corner_far_below_the_rate_is_refused_not_singular():
    signal = Signal(data=np.random.default_rng(1).standard_normal(4000), fs=1e6)
    with pytest.raises(ProcessingError, match=r"below 1e-07 x fs"):
        apply_chain(signal, [{"step": "lowpass", "cutoff": 1e-3}])  # LinAlgError before
    # a 0.05 Hz high-pass on 102.4 kHz data is real and still designed
    data = np.random.default_rng(2).standard_normal(4096)
    assert np.all(np.isfinite(lowpass(data, 102_400.0, 0.05 * 1000)))


@pytest.mark.parametrize("fs", [1e300, 1e-300])
def test_sampling_rate_outside_limits_is_refused(fs):
    with pytest.raises(ProcessingError, match=r"outside the limits 0.001 .. 1e\+07 Hz"):
        lowpass(np.zeros(100), fs, 1.0)


def test_resample_checks_its_ratio_and_result_size():
    with pytest.raises(ProcessingError, match="max_denominator"):
        resample_ratio(1000.0, 1024.0, max_denominator=0)  # ValueError from fractions before
    with pytest.raises(ProcessingError, match="above the limit of 1000000"):
        resample_ratio(1e-3, 1e7)
    with pytest.raises(ProcessingError, match="the result would hold 10000000000 values"):
        resample(np.zeros(10_000), 1.0, 1e6)  # an 80 GB result before


@pytest.mark.parametrize(
    "key", ["lookback", "hit_separation", "pre", "post", "quiet", "min_separation"]
)
@pytest.mark.parametrize("value", [1e308, 1e-300])
def test_detection_parameters_outside_limits(key, value):
    x = np.zeros(1000)
    x[500] = 1.0
    with pytest.raises(ProcessingError, match=f"detect_events: {key} must be 0 or within"):
        detect_events(x, 1000.0, **{key: value})


def test_event_peaks_resolution_checked_before_the_spectrum():
    with pytest.raises(ProcessingError, match="above the limit"):
        event_peaks(np.sin(np.arange(100.0)), 1000.0, resolution=1e-300)


@pytest.mark.parametrize("delay", [float("inf"), 1e308])
def test_axle_delay_refuses_huge_delays(delay):
    with pytest.raises(ProcessingError):
        two_hit_delay(np.ones(100), np.ones(100), 1000.0, wheelbase=2.85, expected_delay=delay)


# ------------------------------------------------------------------------------- readers
def _nvgate(tmp_path, *, fs="2048", npts=24, tracks=1, name="x.txt") -> Path:
    columns = [np.linspace(0.0, 1.0, 24)] * tracks
    text = nvgate_text(columns, npts=npts)
    text = text.replace("Sampling_frequency\t2.048000000e+03", f"Sampling_frequency\t{fs}")
    return write_text(tmp_path / name, text)


@pytest.mark.parametrize("fs", ["1e300", "1e-300"])
def test_nvgate_sampling_rate_outside_limits(tmp_path, capsys, fs):
    path = _nvgate(tmp_path, fs=fs)
    rc = main(["inspect", str(path)])
    _one_line_error(capsys, rc, str(path), "track 1: Sampling_frequency must be within 0.001")
    with pytest.raises(FormatError):
        read(path)


@pytest.mark.parametrize("chunked_above", [None, 0])
def test_nvgate_point_count_beyond_the_limit(tmp_path, capsys, monkeypatch, chunked_above):
    """10^12 points declared in a small file: refused before the 7 TiB table is allocated
    (the chunked parser of files above 256 MB allocated it from the declared count)."""
    if chunked_above is not None:
        monkeypatch.setattr("validate.io._common.CHUNKED_ABOVE_BYTES", chunked_above)
    path = _nvgate(tmp_path, npts=10**12)
    rc = main(["inspect", str(path)])
    _one_line_error(capsys, rc, str(path), "track 1: Number_of_points", "above the limit")


def test_nvgate_point_count_beyond_the_file(tmp_path, monkeypatch):
    monkeypatch.setattr("validate.io._common.CHUNKED_ABOVE_BYTES", 0)
    path = _nvgate(tmp_path, npts=10**9)
    with pytest.raises(FormatError, match=r"declares 1000000000 values, but the file \(\d+ bytes"):
        read(path)


def test_nvgate_recording_longer_than_a_day(tmp_path):
    path = write_text(tmp_path / "slow.txt", nvgate_text([np.zeros(100)], fs=1e-3))
    with pytest.raises(FormatError, match=r"track 1: 100 points at 0.001 Hz: 100000 s, above"):
        read(path)


def _uff(tmp_path, record7: dict) -> Path:
    fields = {"ord": 4, "n": 24, "even": 1, "t0": 0.0, "inc": 1.0 / 1024, "z": 0.0, **record7}
    lines = corpus.uff_ascii(corpus.WAVE[:24], double=True).decode().split("\n")
    lines[8] = (
        f"{fields['ord']:10d}{fields['n']:10d}{fields['even']:10d}{fields['t0']:13.5e}"
        f"{fields['inc']:13.5e}{fields['z']:13.5e}"
    )
    path = tmp_path / "x.uff"
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize(
    ("record7", "expect"),
    [
        ({"inc": 1e-300}, "must be within 0.001 .. 1e+07 Hz, found 1e+300"),
        ({"inc": 1e300}, "must be within 0.001 .. 1e+07 Hz, found 1e-300"),
        ({"t0": 1e300}, "record 7 abscissa minimum (start time) must be within ±1e+10 s"),
        ({"n": 999_999_999}, "record 7: the point count declares 999999999 values, but the"),
        ({"n": 9_999_999_999}, "record 7: the point count would hold 9999999999 values"),
    ],
)
def test_uff_record_7_outside_limits(tmp_path, capsys, record7, expect):
    path = _uff(tmp_path, record7)
    rc = main(["inspect", str(path)])
    _one_line_error(capsys, rc, str(path), "dataset 1 (type 58)", expect)


@pytest.mark.parametrize(
    ("times", "expect"),
    [
        ([0.0, 1e-300, 2e-300], "the sampling rate of the time column must be within"),
        ([0.0, 1e300, 2e300], "found 1e-300"),
        ([1e11, 1e11 + 1, 1e11 + 2], "the first time must be within ±1e+10 s"),
    ],
)
def test_csv_time_column_outside_limits(tmp_path, capsys, times, expect):
    path = tmp_path / "x.csv"
    path.write_text("time [s],acc [m/s^2]\n" + "".join(f"{t!r},{k}\n" for k, t in enumerate(times)))
    rc = main(["inspect", str(path)])
    _one_line_error(capsys, rc, str(path), expect)


def test_csv_milliseconds_read_as_seconds(tmp_path):
    """A 100-s recording at 1 kHz whose time column is in ms but labelled s: 1e5 s."""
    path = tmp_path / "x.csv"
    path.write_text("time [s],acc [g]\n" + "".join(f"{k},{k % 7}\n" for k in range(100_001)))
    with pytest.raises(FormatError, match="the time column: 100000 s, above the limit of 86400"):
        read(path)


# ---------------------------------------------- the table a short-lined file would become
_BUDGET = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
from validate.errors import ValidateError
from validate.io import read
try:
    read(sys.argv[1], format=sys.argv[2])
except ValidateError as exc:
    print("refused:", exc)
"""


def _run_with_budget(path: Path, fmt: str, limit: int = 3 << 29) -> str:
    """Read ``path`` in a child process whose address space is capped at ``limit`` bytes
    (1.5 GiB: the interpreter with numpy, scipy and pandas takes about 0.6)."""
    done = subprocess.run(
        [sys.executable, "-c", _BUDGET.format(limit=limit), str(path), fmt],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_short_lines_are_not_padded_to_a_huge_table(tmp_path):
    """A 1 MB CSV of one-value lines under a 2000-column header: pandas padded it to a
    1.6 GB table (and took 40 s for 200 000 lines) before the short line was named."""
    path = tmp_path / "wide.csv"
    header = "time [s]," + ",".join(f"c{i} [g]" for i in range(1999))
    path.write_text(header + "\n" + ",".join(["0"] * 2000) + "\n" + "1\n" * 100_000)
    out = _run_with_budget(path, "csv")
    assert "refused:" in out and "line 3: expected 2000 values, found 1" in out


def test_nvgate_short_lines_are_not_padded_to_a_huge_table(tmp_path):
    tracks = 700
    text = nvgate_text([np.zeros(1)] * tracks, npts=1)
    path = write_text(tmp_path / "many.txt", text + "0\n" * 200_000)
    out = _run_with_budget(path, "nvgate")
    assert "refused:" in out and "most lines are short or blank" in out


# --------------------------------------------------------------- property: readers' headers
_HOSTILE_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 5e-324, 1e300, 1e308, 2.0**31, 1e7, 1e-3, 1.1e7]),
    st.floats(min_value=1e-320, max_value=1e-200),
    st.floats(min_value=1e200, max_value=1e308),
)
_HOSTILE_COUNTS = st.one_of(
    st.integers(0, 48),
    st.integers(0, 10**15),
    st.sampled_from([2**31, 2**31 + 1, 10**12, 9_999_999_999, 999_999_999]),
)


def _field(draw: st.DrawFn, valid: object, hostile: st.SearchStrategy) -> object:
    """Often the valid value (so that valid files are read too), else a hostile one."""
    return draw(hostile) if draw(st.sampled_from((False, True, False))) else valid


@st.composite
def hostile_files(draw: st.DrawFn) -> tuple[str, bytes]:
    kind = draw(st.sampled_from(["nvgate", "uff", "csv"]))
    values = corpus.WAVE[:24]
    if kind == "nvgate":
        tracks = draw(st.integers(1, 3))
        data = corpus.nvgate([values] * tracks).decode("latin-1")
        fs = _field(draw, corpus.FS_NVGATE, _HOSTILE_NUMBERS)
        npts = _field(draw, 24, _HOSTILE_COUNTS)
        data = data.replace(f"{corpus.FS_NVGATE:.9e}", format(fs, ".6e"), 1)
        data = data.replace("Number_of_points\t24", f"Number_of_points\t{npts}", 1)
        return kind, data.encode("latin-1")
    if kind == "uff":
        lines = corpus.uff_ascii(values, double=True).decode().split("\n")
        n = _field(draw, 24, _HOSTILE_COUNTS)
        inc = _field(draw, 1.0 / corpus.FS_UFF, _HOSTILE_NUMBERS)
        t0 = _field(draw, 0.0, _HOSTILE_NUMBERS)
        lines[8] = f"{4:10d}{min(n, 9_999_999_999):10d}{1:10d}{t0:13.5e}{inc:13.5e}{0.0:13.5e}"
        return kind, "\n".join(lines).encode()
    step = _field(draw, 1e-3, _HOSTILE_NUMBERS)
    t0 = _field(draw, 0.0, _HOSTILE_NUMBERS)
    rows = [(t0 + k * step, v, v) for k, v in enumerate(values)]
    text = "time [s],a [m/s^2],b [g]\n" + "".join(f"{t!r},{a},{b}\n" for t, a, b in rows)
    return kind, text.encode()


@settings(
    max_examples=int(os.environ.get("VALIDATE_LIMITS_EXAMPLES", "120")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(hostile_files())
def check_hostile_headers(tmp_dir: str, case: tuple[str, bytes]) -> None:
    """Run in the budget-limited child: each file is a valid Signal list or a FormatError."""
    kind, data = case
    path = Path(tmp_dir) / f"hostile.{kind}"
    path.write_bytes(data)
    try:
        signals = read(path, format=kind)
    except FormatError:
        return
    for s in signals:
        assert isinstance(s, Signal)
        assert s.fs in limits.SAMPLE_RATE_HZ
        assert 1 <= s.npts <= limits.MAX_SAMPLES
        assert abs(s.t0) <= limits.MAX_ABS_START_S
        assert s.duration <= limits.MAX_DURATION_S
        assert np.all(np.isfinite(s.data))


_PROPERTY = """
import resource, sys, tempfile, warnings
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
warnings.simplefilter("error")
sys.path.insert(0, {tests!r})
import test_limits
with tempfile.TemporaryDirectory() as tmp:
    test_limits.check_hostile_headers(tmp)
print("ok")
"""


@pytest.mark.slow
def test_readers_on_hostile_headers_stay_within_the_budget():
    """Property: NVGate, UFF and CSV headers with random huge, tiny, subnormal, infinite or
    NaN rates, point counts and start times give either valid signals within the limits or
    a FormatError: never another exception, never a warning, and never an allocation
    beyond the child's 1.5 GiB address space."""
    script = _PROPERTY.format(limit=3 << 29, tests=str(TESTS))
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
        env=env,
        cwd=TESTS,
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), (
        done.stdout[-3000:] + done.stderr[-6000:]
    )


def test_limits_are_documented():
    """Each limit is declared once, with a docstring giving its reason (for the README)."""
    source = Path(limits.__file__).read_text()
    for name in limits.__all__:
        if name.isupper():
            assert f"{name} = " in source
            after = source.split(f"{name} = ", 1)[1].split("\n", 1)[1]
            assert after.lstrip().startswith('"""'), name
    assert limits.SAMPLE_RATE_HZ.text() == "0.001 .. 1e+07 Hz"
