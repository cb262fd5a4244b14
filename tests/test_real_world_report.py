"""A 5 Hz phone record with Unix time and a GPS speed column, through ``validate report``: the
speed used is the GPS mean over the event (invalid fixes skipped), and the report says that
5 Hz cannot resolve the quarter car's wheel hop."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal as sps

from _loggers import G, iphone_times
from conftest import MANIFEST_HEAD
from validate.cli import main

HUMP_HEIGHT, HUMP_LENGTH, BUMP_AT, DRIVEN = 0.06, 3.0, 20.0, 6.0  # m, m, s, m/s

RUN = """
[[runs]]
id = "iphone"
speed_kmh = 30
file = "raw/iphone.csv"
channel = "accelerationZ"
time_column = "loggingTime"
time_format = "unix"
unit = "g"
resample = 100.0
speed_channel = "locationSpeed"
speed_unit = "m/s"
"""


def _body_acceleration(t: np.ndarray) -> np.ndarray:
    """The seed's eq. 2.3 quarter car (times s^2: acceleration) over a half-sine hump at
    ``DRIVEN`` m/s, by scipy's lsim at 1 kHz, read at the stamps ``t``."""
    ms, mu, ks, bs, kt = 378.25, 38.42, 14900.0, 475.0, 150000.0
    num = np.polymul([kt * bs, kt * ks], [1.0, 0.0, 0.0])
    den = [ms * mu, (ms + mu) * bs, (ms + mu) * ks + ms * kt, bs * kt, ks * kt]
    fine = np.arange(0.0, t[-1] + 1.0, 0.001)
    s = (fine - BUMP_AT) * DRIVEN
    road = np.where((s >= 0) & (s <= HUMP_LENGTH), HUMP_HEIGHT * np.sin(np.pi * s / HUMP_LENGTH), 0)
    _, response, _ = sps.lsim((num, den), road, fine)
    return np.interp(t, fine, response)


def test_a_5_hz_unix_record_with_gps_speed_through_the_report(tmp_path, capsys):
    rng = np.random.default_rng(12)
    campaign = tmp_path / "campaign"
    (campaign / "raw").mkdir(parents=True)
    head = MANIFEST_HEAD.replace("height = 0.05\nlength = 0.4", "height = 0.06\nlength = 3.0")
    (campaign / "campaign.toml").write_text(head + RUN, encoding="utf-8")
    t = iphone_times(rng, 40.0)
    acc = _body_acceleration(t) + rng.normal(0.0, 0.03, t.size)
    speed = np.where((t > 12.0) & (t < 32.0), DRIVEN, 11.0) + rng.normal(0.0, 0.05, t.size)
    speed[rng.random(t.size) < 0.15] = -1.0  # no GPS fix
    lines = ["loggingTime,accelerationX,accelerationZ,locationSpeed"]
    for ti, a, v in zip(t, acc, speed, strict=True):
        lines.append(f"{1492638964.5 + ti:.3f},0.01,{a / G - 1.0:.5f},{v:.2f}")
    (campaign / "raw" / "iphone.csv").write_text("\n".join(lines) + "\n")

    out = tmp_path / "report"
    assert main(["report", "--quiet", "--allow-fail", str(campaign), "--out", str(out)]) == 0
    capsys.readouterr()
    (row,) = json.loads((out / "results.json").read_text())["runs"]
    # the GPS mean around the hump (the event lies inside 18-26 s), invalid fixes left out
    near = (t > 18.0) & (t < 26.0) & (speed >= 0)
    expected = 3.6 * speed[near].mean()
    assert row["speed_measured_kmh"] == pytest.approx(expected, abs=0.15)
    assert row["speed_used_kmh"] == row["speed_measured_kmh"]
    assert row["speed_measured_u_kmh"] > 0  # the channel's spread over the event
    assert abs(row["speed_used_kmh"] - 3.6 * DRIVEN) < 0.3  # not 30 km/h nominal
    warnings = row["warnings"]
    assert "Nyquist frequency 2.5 Hz is below the model's highest natural frequency" in warnings
    assert "(the wheel-hop mode), which this rate cannot resolve" in warnings
    assert "resampled from irregular time stamps to 100 Hz (steps 100 to 300 ms" in warnings
    invalid = int(np.count_nonzero(speed < 0))
    assert f"speed channel 'locationSpeed': {invalid} of {t.size} values invalid" in warnings
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "which this rate cannot resolve: the peaks cannot be compared" in html
    # the peaks cannot be compared, so the run is not a pass, whatever the criteria say
    assert row["verdict"] == "outside_validity"
    assert "Outside the record's validity" in html
    assert "below the model&#39;s wheel-hop frequency" in html
    assert main(["report", "--quiet", str(campaign), "--out", str(out)]) == 1
