"""Real-world recordings: a phone's messy CSV log, gaps, windows of a long drive, reader keys
on every format. Synthetic files written here (tests/_loggers.py) reproduce each defect;
what validate stores is compared with the truth they were made from or with an independent
computation written in the test."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps

from _files import nvgate_text, uff58_dict, write_text, write_uff
from _loggers import (
    PHONE_RUN,
    G,
    android_times,
    read_phone_csv_by_hand,
    road_vertical,
    rotation,
    write_phone_csv,
)
from conftest import MANIFEST_HEAD
from validate.campaign import Store, ingest
from validate.campaign.record_checks import record_warnings
from validate.campaign.recording import read_recording
from validate.campaign.run_keys import ReaderKeys
from validate.cli import main
from validate.errors import FormatError, ManifestError
from validate.model import QuarterCarParams


def _campaign(root: Path, runs: str) -> Path:
    (root / "raw").mkdir(parents=True, exist_ok=True)
    (root / "campaign.toml").write_text(MANIFEST_HEAD + runs, encoding="utf-8")
    return root


def _stored(campaign: Path, run_id: str):
    with Store(campaign).connect() as con:
        record = Store(campaign).versions(con, run_id)[-1]
    return record, record.selected.load()


def _band(x: np.ndarray, fs: float) -> np.ndarray:
    sos = sps.butter(4, [0.5, 20.0], btype="bandpass", fs=fs, output="sos")
    return sps.sosfiltfilt(sos, x)


def _flat_top_axes(sensor: np.ndarray, level: float = 2.0, run: int = 3) -> set[str]:
    """Axes holding ``run`` or more consecutive samples at +-level (the test's own count)."""
    found = set()
    for name, column in zip(("gFx", "gFy", "gFz"), sensor.T, strict=True):
        at = np.abs(column) >= level
        edges = np.diff(np.concatenate([[0], at.astype(int), [0]]))
        if (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1) >= run).any():
            found.add(name)
    return found


def test_a_phone_log_ingests_as_the_vertical_acceleration(tmp_path):
    """`;`, decimal commas, clock times past midnight, irregular ~200 Hz, a tilted sensor
    that brakes and turns, +-2 g clipping: the stored vertical equals an independent
    projection within 0.5-20 Hz, with mean 0."""
    campaign = _campaign(tmp_path / "c", PHONE_RUN)
    truth = write_phone_csv(campaign / "raw" / "phone.csv")
    raw_bytes = (campaign / "raw" / "phone.csv").read_bytes()
    ingest(campaign)
    record, stored = _stored(campaign, "phone")
    assert (record.channel, stored.fs, stored.unit) == ("vertical", 200.0, "m/s^2")
    assert (campaign / "raw" / "phone.csv").read_bytes() == raw_bytes

    # the test's own projection: its own parser, gravity from the first 5 s (steady driving)
    t, values = read_phone_csv_by_hand(campaign / "raw" / "phone.csv")
    up = values[t < 5.0].mean(axis=0)
    up /= np.linalg.norm(up)
    reference = np.interp(stored.time, t, values @ up)
    reference -= reference.mean()
    correlation = np.corrcoef(_band(stored.data, 200.0), _band(reference, 200.0))[0, 1]
    assert correlation >= 0.99
    assert abs(stored.data.mean()) < 0.05
    assert stored.duration == pytest.approx(t[-1], abs=0.01)  # midnight passed, 40 s long

    # the estimated direction is the true one (the plain mean, tilted by the manoeuvres, is not)
    direction = np.array(stored.history[-1].params["direction"])
    true_up = truth["R"] @ [0.0, 0.0, 1.0]
    assert np.degrees(np.arccos(direction @ true_up)) < 0.5
    plain = values.mean(axis=0) / np.linalg.norm(values.mean(axis=0))
    assert np.degrees(np.arccos(plain @ true_up)) > 1.5

    # resampling recorded with the original step statistics
    (resampled,) = [s for s in stored.history if s.name == "resample_irregular"]
    steps = resampled.params["original_steps"]
    assert steps["min"] == pytest.approx(np.diff(t).min(), abs=1e-6)
    assert steps["max"] == pytest.approx(np.diff(t).max(), abs=1e-6)
    assert steps["median"] == pytest.approx(np.median(np.diff(t)), abs=1e-6)

    # clipping at +-2 g: the axes the test finds flat, and the warnings the run will carry
    assert set(stored.meta["saturation"]["channels"]) == _flat_top_axes(truth["sensor"])
    warnings = record_warnings(stored, QuarterCarParams.seed_table_5_1())
    assert any(w.startswith("saturation: flat tops") for w in warnings)
    assert any(w.startswith("resampled from irregular time stamps to 200 Hz") for w in warnings)
    assert not any("Nyquist" in w for w in warnings)  # 200 Hz resolves the 10 Hz wheel hop


def test_uneven_stamps_without_resample_name_the_line_and_suggest_it(tmp_path):
    path = tmp_path / "phone.csv"
    write_phone_csv(path, seconds=3.0)
    keys = ReaderKeys(time_format="%H:%M:%S:%f", unit="g")
    with pytest.raises(FormatError, match=r"phone\.csv: line \d+: uneven time step.*resample"):
        read_recording(path, keys)


@pytest.mark.parametrize(
    "keys",
    [ReaderKeys(), ReaderKeys(end=2.5), ReaderKeys(resample=100.0), ReaderKeys(start=0.5)],
    ids=["whole", "window before it", "resampled", "window from 0.5 s"],
)
def test_time_that_goes_back_anywhere_in_the_file_is_refused_naming_the_line(tmp_path, keys):
    """A logger that appended a second session to its file. Was: the rows after the jump
    (the whole second session) left out without a word, exit 0, whether or not a window
    lay before it; with a stamp back below the first one, a message about a window."""
    path = tmp_path / "log.csv"
    first = [f"{k / 100:.2f},0.1" for k in range(300)]
    second = [f"{k / 100:.2f},5.0" for k in range(100)]
    path.write_text("time [s],az [m/s^2]\n" + "\n".join(first + second) + "\n")
    with pytest.raises(
        FormatError, match=r"log\.csv: line 302: the time goes back from 2\.990 s .* to 0\.000 s"
    ):
        read_recording(path, keys)


def test_two_channels_of_one_name_are_refused_where_a_run_would_pick_one(tmp_path):
    """An analyzer set up with two tracks named alike. Was: ``validate.read`` gave the last
    track for both (and for the first when asked for by name). Asked for by name, the name is
    refused; read whole, each track is itself; the track of another name is read as before."""
    import validate

    rng = np.random.default_rng(4)
    tracks = [rng.normal(0, 1, 256), rng.normal(5, 1, 256), rng.normal(9, 1, 256)]
    nvgate = tmp_path / "dup.txt"
    write_text(nvgate, nvgate_text(tracks, fs=256.0, names=["Input 1", "Input 1", "Input 2"]))
    csv = tmp_path / "dup.csv"
    csv.write_text(
        "time [s],acc [g],acc [g]\n" + "".join(f"{k / 100},{k % 3},{k % 5}\n" for k in range(50))
    )
    for path, name in ((nvgate, "Input 1"), (csv, "acc")):
        with pytest.raises(FormatError, match=rf"{path.name}: channel name '{name}' appears 2"):
            validate.read(path, channel=name)
    first, second, other = validate.read(nvgate)
    np.testing.assert_allclose(first.data, tracks[0] * G, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(second.data, tracks[1] * G, rtol=1e-5)
    a, b = validate.read(csv)
    assert a.data[:5].tolist() == pytest.approx([k % 3 * G for k in range(5)])
    assert b.data[:5].tolist() == pytest.approx([k % 5 * G for k in range(5)])
    (other,) = validate.read(nvgate, channel="Input 2")
    np.testing.assert_allclose(other.data, tracks[2] * G, rtol=1e-5)


def test_a_resampling_grid_too_large_names_the_file_and_the_time_format(tmp_path):
    """Nanosecond stamps read as milliseconds: 30 s of log span 347 days. Was: "resample to
    100 Hz: the grid would hold ..." with neither the file nor the run named."""
    path = tmp_path / "ns.csv"
    t = np.arange(3000) * 0.01
    path.write_text(
        "time,az [m/s^2]\n" + "".join(f"{int(1.7e18 + x * 1e9)},{np.sin(x):.4f}\n" for x in t)
    )
    with pytest.raises(
        FormatError,
        match=r"ns\.csv: resample to 100 Hz over the 2\.99\d+e\+07 s the time stamps span "
        r"\(time_format 'ms': right for them\?\): the grid would hold",
    ):
        read_recording(path, ReaderKeys(time_format="ms", resample=100.0))


def _gap_csv(path: Path, gap_at: float = 12.0, gap: float = 5.0) -> np.ndarray:
    """A logger (ms time stamps, a `timestamp` column) that paused for ``gap`` s."""
    rng = np.random.default_rng(3)
    t = android_times(rng, 30.0)
    t = np.where(t > gap_at, t + gap, t)
    acc = road_vertical(t, (4.0, 20.0), hop=8.0) / G
    text = "timestamp,acc\n" + "".join(
        f"{1492638964500 + round(1000 * ti)},{a:.5f}\n" for ti, a in zip(t, acc, strict=True)
    )
    path.write_text(text)
    return t


GAP_RUN = """
[[runs]]
id = "gap"
speed_kmh = 30
file = "raw/gap.csv"
time_format = "ms"
unit = "g"
resample = 200.0
"""


def test_a_gap_is_refused_naming_it_and_a_window_that_avoids_it_ingests(tmp_path, capsys):
    campaign = _campaign(tmp_path / "c", GAP_RUN)
    t = _gap_csv(campaign / "raw" / "gap.csv")
    k = int(np.flatnonzero(np.diff(t) > 5.0)[0])
    assert main(["ingest", "--quiet", str(campaign)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"gap.csv: line {k + 3}: a gap of {t[k + 1] - t[k]:.3f} s in the time stamps" in err
    assert f"after {t[k]:.3f} s from the first sample" in err
    assert not (campaign / ".validate" / "catalog.sqlite").exists()  # nothing stored
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + GAP_RUN + "start = 17.5\nend = 34.0\n", encoding="utf-8"
    )
    assert main(["ingest", "--quiet", str(campaign)]) == 0
    record, stored = _stored(campaign, "gap")
    assert record.reader_options is not None and '"start":17.5' in record.reader_options
    first = t[t >= 17.5][0]
    origin = 1492638964.5  # milliseconds since 1970 stay the record's own time, in s
    assert stored.t0 == pytest.approx(origin + first, abs=1e-3)
    assert stored.t0 + stored.duration == pytest.approx(origin + 34.0, abs=0.01)
    assert [s.name for s in stored.history] == ["window", "resample_irregular"]
    # the first part alone ingests too: the gap lies after its end
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + GAP_RUN + "end = 11.0\n", encoding="utf-8"
    )
    assert main(["ingest", "--quiet", str(campaign)]) == 0
    assert _stored(campaign, "gap")[0].version == 2


def test_a_phone_that_slid_in_its_holder_is_refused_naming_where(tmp_path, capsys):
    """Was: one gravity direction for the whole log, and a vertical wrong by 1 - cos(40°) =
    23 % after the slide, with nothing said. Now the reader names the stretch whose axes
    point elsewhere, and a window on one side of it ingests."""
    campaign = _campaign(tmp_path / "c", PHONE_RUN)
    truth = write_phone_csv(campaign / "raw" / "phone.csv", slid=(26.0, 40.0))
    assert main(["ingest", "--quiet", str(campaign)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "phone.csv: the sensor's mount is not fixed" in err
    assert err.rstrip().endswith("(run 'phone')")  # several runs may read one file
    start, end = (float(v) for v in err.split("from ")[1].split(" s (")[0].split(" to "))
    before, after = (start, end) == (0.0, 25.0), 25.0 <= start <= 26.0 and end >= 39.0
    assert before or after  # the blocks on one side of the slide
    assert not (campaign / ".validate" / "catalog.sqlite").exists()
    (campaign / "campaign.toml").write_text(
        MANIFEST_HEAD + PHONE_RUN + "end = 25.5\n", encoding="utf-8"
    )
    assert main(["ingest", "--quiet", str(campaign)]) == 0
    _, stored = _stored(campaign, "phone")
    t = stored.t0 - stored.t0 + np.arange(stored.npts) / stored.fs
    expected = np.interp(t, truth["t"], truth["vertical"])
    assert np.corrcoef(_band(stored.data, stored.fs), _band(expected, stored.fs))[0, 1] > 0.99


def test_a_timestamp_column_that_is_not_first_and_units_per_column(tmp_path):
    t = np.arange(0, 2.0, 0.01)
    path = tmp_path / "log.csv"
    path.write_text(
        "sample;timestamp;acc_g;acc_ms2\n"
        + "".join(
            f"{k};{1492638964.5 + ti:.3f};{np.sin(ti):.6f};{2 * np.cos(ti):.6f}\n".replace(".", ",")
            for k, ti in enumerate(t)
        )
    )
    keys = ReaderKeys(
        time_column="timestamp",
        time_format="unix",
        units=(("acc_g", "g"), ("acc_ms2", "m/s^2"), ("sample", "")),
    )
    recording = read_recording(path, keys, format="csv")
    acc_g, acc_ms2 = recording.signal("acc_g"), recording.signal("acc_ms2")
    assert acc_g.fs == 100.0 and acc_g.t0 == 0.0
    np.testing.assert_allclose(acc_g.data, np.sin(t) * G, atol=1e-5)
    np.testing.assert_allclose(acc_ms2.data, 2 * np.cos(t), atol=1e-6)
    assert acc_g.meta["first_stamp"] == "2017-04-19 21:56:04.500"
    with pytest.raises(FormatError, match="first column 'sample' is not a time but 'timestamp'"):
        read_recording(path, ReaderKeys(time_format="unix", unit="g"))  # found by the sniffer
    with pytest.raises(FormatError, match=r"no column 'gFx' \(units\).*'sample'"):
        read_recording(path, ReaderKeys(time_column="timestamp", units=(("gFx", "g"),)))
    with pytest.raises(FormatError, match=r"line 2: time '1492638964,500' does not match"):
        read_recording(path, ReaderKeys(time_column="timestamp", time_format="%H:%M:%S"))


def _tilted_tracks(seconds: float = 30.0, fs: float = 512.0) -> dict[str, np.ndarray]:
    t = np.arange(int(seconds * fs)) / fs
    vertical = road_vertical(t, (5.0, 20.0), hop=8.0)
    R = rotation(-20.0, 25.0)
    xyz = R @ np.stack([np.zeros_like(t), np.zeros_like(t), G + vertical])
    speed = 40.0 + 10.0 * t / seconds  # km/h, rising
    return {"t": t, "vertical": vertical, "xyz": xyz, "speed": speed}


def test_an_nvgate_file_with_three_axes_and_a_speed_track(tmp_path):
    truth = _tilted_tracks()
    x, y, z = truth["xyz"] / G
    path = write_text(
        tmp_path / "drive.txt",
        nvgate_text(
            [x, y, z, truth["speed"]],
            fs=512.0,
            units=["g", "g", "g", "km/h"],
            coef_a=[1 / G, 1 / G, 1 / G, 3.6],
            names=["ax", "ay", "az", "speed"],
        ),
    )
    keys = ReaderKeys(axes=("ax", "ay", "az"), speed_channel="speed", start=2.0, end=25.0)
    recording = read_recording(path, keys)
    assert recording.channels == ("ax", "ay", "az", "speed", "vertical")
    vertical = recording.signal("vertical")
    assert vertical.t0 == pytest.approx(2.0) and vertical.duration == pytest.approx(23.0, abs=0.01)
    inside = (truth["t"] >= 2.0) & (truth["t"] <= 25.0)
    expected = truth["vertical"][inside] - truth["vertical"][inside].mean()
    np.testing.assert_allclose(vertical.data, expected, atol=2e-5)
    speed = recording.speed
    assert speed is not None and speed.original_unit == "km/h" and speed.invalid == 0
    mean = 3.6 * speed.mean(10.0, 12.0)
    assert mean == pytest.approx(
        truth["speed"][(truth["t"] >= 10) & (truth["t"] < 12)].mean(), abs=0.1
    )
    with pytest.raises(FormatError, match=r"drive\.txt: time_format is for CSV files"):
        read_recording(path, ReaderKeys(time_format="unix"))
    with pytest.raises(FormatError, match=r"drive\.txt: resample is for CSV files"):
        read_recording(path, ReaderKeys(resample=100.0))
    with pytest.raises(FormatError, match=r"axes names 'aq', which the file does not hold"):
        read_recording(path, ReaderKeys(axes=("ax", "ay", "aq")))


def test_a_uff_file_with_three_channels_gives_the_vertical(tmp_path):
    truth = _tilted_tracks(seconds=12.0, fs=1024.0)
    sets = [
        uff58_dict(axis, fs=1024.0, name=name)
        for name, axis in zip(("acc x", "acc y", "acc z"), truth["xyz"], strict=True)
    ]
    path = write_uff(tmp_path / "three.uff", sets)
    recording = read_recording(path, ReaderKeys(axes=("acc x", "acc y", "acc z")))
    vertical = recording.signal("vertical")
    np.testing.assert_allclose(
        vertical.data, truth["vertical"] - truth["vertical"].mean(), atol=1e-3
    )
    assert vertical.history[-1].name == "vertical"


def _drive_csv(path: Path) -> list[tuple[float, float]]:
    """A 100 s drive at 200 Hz over three bumps at three speeds, a GPS speed column with
    missing fixes (-1); returns (bump time, speed km/h)."""
    rng = np.random.default_rng(8)
    t = np.arange(0.0, 100.0, 0.005)
    passes = [(20.0, 20.0), (50.0, 35.0), (80.0, 50.0)]
    acc = road_vertical(t, tuple(b for b, _ in passes), hop=6.0) * 0.05 + rng.normal(
        0, 0.02, t.size
    )
    for tb, _ in passes:
        s = np.clip(t - tb, 0.0, None)
        acc += (t >= tb) * 6.0 * np.exp(-2.0 * s) * np.sin(2 * np.pi * 1.4 * s)
    speed = np.interp(t, [0, 35, 65, 100], [20 / 3.6, 35 / 3.6, 50 / 3.6, 50 / 3.6])
    speed = np.where(t < 35, 20 / 3.6, speed)
    speed = np.where((t >= 35) & (t < 65), 35 / 3.6, speed)
    speed = np.where(t >= 65, 50 / 3.6, speed)
    speed = np.round(speed, 1)
    speed[rng.random(t.size) < 0.1] = -1.0
    path.write_text(
        "t [s],acc [m/s^2],gps_speed [m/s]\n"
        + "".join(f"{a:.3f},{b:.5f},{c:.1f}\n" for a, b, c in zip(t, acc, speed, strict=True))
    )
    return passes


def test_validate_events_lists_the_passes_of_a_long_drive(tmp_path, capsys):
    path = tmp_path / "drive.csv"
    passes = _drive_csv(path)
    assert main(["events", str(path), "--speed-channel", "gps_speed", "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["channel"] == "acc" and len(doc["events"]) == 3
    for event, (bump, kmh) in zip(doc["events"], passes, strict=True):
        assert event["onset"] == pytest.approx(bump, abs=0.1)
        assert event["end"] > event["onset"] + 0.5
        assert event["dominant_frequency"] == pytest.approx(1.4, abs=0.3)
        assert event["speed_kmh"] == pytest.approx(kmh, abs=0.2)
    assert main(["events", str(path), "--speed-channel", "gps_speed"]) == 0
    out = capsys.readouterr().out
    assert "3 event(s)" in out and "times in s from the first sample" in out
    assert main(["inspect", str(path), "--speed-channel", "gps_speed", "--start", "40"]) == 0
    out = capsys.readouterr().out
    assert "speed channel 'gps_speed' (m/s)" in out and "window: start=40.0" in out


def test_inspect_takes_the_reader_keys_as_flags(tmp_path, capsys):
    path = tmp_path / "phone.csv"
    write_phone_csv(path, seconds=6.0)
    flags = ["--time-format", "%H:%M:%S:%f", "--unit", "g", "--axes", "gFx,gFy,gFz"]
    assert main(["inspect", str(path), *flags, "--resample", "100", "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    names = [c["name"] for c in doc["channels"]]
    assert names == ["gFx", "gFy", "gFz", "vertical"]
    assert doc["channels"][3]["fs"] == 100.0
    assert [s["name"] for s in doc["channels"][3]["history"]] == ["resample_irregular", "vertical"]
    assert main(["inspect", str(path), *flags, "--resample", "100"]) == 0
    steps = [line for line in capsys.readouterr().out.splitlines() if ": fs=" in line]
    assert len(steps) == 1 and steps[0].startswith("every channel: resample_irregular: fs=100.0")
    assert main(["inspect", str(path), *flags]) == 2  # no --resample: uneven steps
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "uneven time step" in err and "--resample FS" in err
    assert main(["inspect", str(path), "--time-format", "%H:%b"]) == 2
    assert "directive %b is not supported" in capsys.readouterr().err
    # a flag's value refused names the file and the flags as typed (was: the manifest's keys)
    for bad, said in [
        (["--start", "8", "--end", "4"], "--end (4 s) must be after --start (8 s)"),
        (["--resample", "0"], "--resample must be > 0"),
        (["--max-gap", "-1"], "--max-gap must be > 0"),
        (["--speed-unit", "m/s"], "--speed-unit needs --speed-channel"),
    ]:
        assert main(["inspect", str(path), *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"phone.csv: {said}" in err


@pytest.mark.parametrize(
    ("keys", "problem"),
    [
        ('axes = ["x", "y", "z"]', "axes build the channel 'vertical': set channel = 'vertical'"),
        ('channel = "vertical"\naxes = ["x", "x", "z"]', "axes must name three different"),
        ("resample = -5.0", "resample must be > 0"),
        ("resample = 1e9", "resample must be > 0 and within"),
        ("max_gap = 0", "max_gap must be > 0"),
        ("start = 5.0\nend = 2.0", "end (2 s) must be after start (5 s)"),
        ('speed_unit = "m/s"', "speed_unit needs speed_channel"),
        ('speed_channel = "v"\nspeed_unit = "g"', "speed_unit 'g' is not a speed"),
        ('time_format = "%H:%Q"', "directive %Q is not supported"),
        ('units = "g"', "units must be a table"),
        ("resampel = 200.0", "unknown key 'resampel'"),
    ],
)
def test_bad_reader_keys_in_the_manifest(tmp_path, keys, problem):
    from validate.campaign import load_manifest

    run = '\n[[runs]]\nid = "r"\nspeed_kmh = 30\nfile = "raw/r.csv"\n' + keys + "\n"
    campaign = _campaign(tmp_path / "c", run)
    with pytest.raises(ManifestError) as info:
        load_manifest(campaign)
    message = str(info.value)
    assert message.startswith(str(campaign / "campaign.toml")) and "[[runs]] #1" in message
    assert problem in message


@pytest.mark.parametrize("fmt", ["nvgate", "uff"])
def test_speed_unit_is_the_unit_of_a_speed_channel_whose_file_gives_none(tmp_path, fmt):
    """Was: an NVGate track without Unit, or a UFF channel labelled NONE, named by
    speed_channel with speed_unit = "km/h" was refused as "not a speed: set speed_unit". Now
    speed_unit is its unit; a file that gives another unit is still refused."""
    fs, seconds = 256.0, 6.0
    t = np.arange(int(fs * seconds)) / fs
    speed_kmh = 30.0 + 2.0 * t  # as written in the file, km/h
    acc = np.sin(2 * np.pi * 1.5 * t)
    if fmt == "nvgate":
        text = nvgate_text([acc, speed_kmh], fs=fs, units=["m/s²", ""], names=["acc", "v"])
        path = write_text(tmp_path / "drive.txt", text)
    else:
        sets = [
            uff58_dict(acc, fs=fs, name="acc"),
            uff58_dict(speed_kmh, fs=fs, unit="NONE", name="v"),
        ]
        path = write_uff(tmp_path / "drive.uff", sets)
    with pytest.raises(FormatError, match="not a speed: set speed_unit"):
        read_recording(path, ReaderKeys(speed_channel="v"))
    recording = read_recording(path, ReaderKeys(speed_channel="v", speed_unit="km/h"))
    speed = recording.speed
    assert speed is not None and speed.original_unit == "km/h"
    inside = (t >= 2.0) & (t < 4.0)
    assert 3.6 * speed.mean(2.0, 4.0) == pytest.approx(speed_kmh[inside].mean(), rel=1e-3)
    assert recording.channels == ("acc", "v")
    assert read_recording(path, ReaderKeys(speed_channel="v", speed_unit="m/s")).speed.mean(
        2.0, 4.0
    ) == pytest.approx(speed_kmh[inside].mean(), rel=1e-3)


def test_a_speed_unit_that_contradicts_the_file_is_refused(tmp_path):
    t = np.arange(512) / 256.0
    text = nvgate_text([np.sin(t), 30.0 + t], fs=256.0, units=["m/s²", "km/h"], names=["acc", "v"])
    path = write_text(tmp_path / "drive.txt", text)
    with pytest.raises(FormatError, match=r"drive\.txt: speed_unit is 'm/s' but the file gives"):
        read_recording(path, ReaderKeys(speed_channel="v", speed_unit="m/s"))
    assert read_recording(path, ReaderKeys(speed_channel="v", speed_unit="km/h")).speed


def test_events_print_the_channels_unit_and_mi_h_is_a_speed(tmp_path, capsys):
    """``validate events`` labels its threshold and peaks with the channel's unit (was: m/s^2
    whatever it was); ``mi/h`` is mph (was: "not a speed")."""
    from validate.units import to_si

    assert to_si("mi/h").scale == to_si("mph").scale == 0.44704
    t = np.arange(0, 20, 0.005)
    v = np.where(abs(t - 8) < 0.2, 30 * np.sin(2 * np.pi * 8 * t), 0.0)
    v += 0.01 * np.random.default_rng(0).standard_normal(t.size)
    path = tmp_path / "v.csv"
    path.write_text(
        "time [s],vel [m/s]\n" + "".join(f"{x:.4f},{y:.5f}\n" for x, y in zip(t, v, strict=True))
    )
    assert main(["events", str(path)]) == 0
    out = capsys.readouterr().out
    assert "event(s) above" in out and " m/s (noise floor" in out and "peak [m/s]" in out
    assert "m/s^2" not in out
