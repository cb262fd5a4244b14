"""Tests of validate.sensor: the digital chain against the analogue responses written out
here, the AC coupling's step response, causality, and the checks of a sensor spec."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal as sps

from validate.errors import ProcessingError, ValidateError
from validate.sensor import SensorSpec, sensor_design, sensor_filter, sensor_response

AC = SensorSpec(coupling="AC", ac_corner_hz=0.5)


def h_ac(f, fc):
    """First-order high-pass H(j2 pi f) = j (f/fc) / (1 + j f/fc)."""
    r = 1j * np.asarray(f) / fc
    return r / (1 + r)


def butterworth_magnitude(f, fa, n):
    """|H| of the n-th order Butterworth low-pass: 1 / sqrt(1 + (f/fa)^(2n))."""
    return 1 / np.sqrt(1 + (np.asarray(f) / fa) ** (2 * n))


def digital_response(design, f):
    return sps.sosfreqz(design.sos, worN=f, fs=design.fs)[1] * design.gain


def steady_state(spec, fs, f, periods=40):
    """Amplitude ratio and phase (deg) of a sine after ``sensor_filter``, by a least-squares
    fit of cos/sin over the last ten periods (the start transient has died out)."""
    n = round(periods * fs / f)
    t = np.arange(n) / fs
    y = sensor_filter(np.sin(2 * np.pi * f * t), fs, spec)
    tail = t >= t[-1] - 10 / f
    basis = np.column_stack([np.sin(2 * np.pi * f * t[tail]), np.cos(2 * np.pi * f * t[tail])])
    a, b = np.linalg.lstsq(basis, y[tail], rcond=None)[0]
    return math.hypot(a, b), math.degrees(math.atan2(b, a))


# --------------------------------------------------------------------------------------------
# the AC coupling
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("fs", "fc"), [(1024.0, 0.5), (4096.0, 0.5), (512.0, 2.0)])
def test_ac_coupling_matches_the_analytic_high_pass(fs, fc):
    spec = SensorSpec(coupling="AC", ac_corner_hz=fc)
    f = np.geomspace(0.1 * fc, fs / 10, 400)
    hd = digital_response(sensor_design(fs, spec), f)
    ha = h_ac(f, fc)
    np.testing.assert_allclose(np.abs(hd), np.abs(ha), rtol=0.005)
    assert np.max(np.abs(np.angle(hd / ha, deg=True))) < 0.5
    # at the corner exactly: -3 dB and +45 degrees (the prewarped corner)
    at_fc = digital_response(sensor_design(fs, spec), np.array([fc]))[0]
    assert abs(at_fc) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    assert math.degrees(np.angle(at_fc)) == pytest.approx(45.0, abs=1e-7)


@pytest.mark.parametrize("f", [0.05, 0.5, 2.0, 20.0])
def test_ac_coupling_on_a_sine_through_sensor_filter(f):
    fs = 1024.0
    gain, phase = steady_state(AC, fs, f)
    ha = h_ac(f, 0.5)
    assert gain == pytest.approx(abs(ha), rel=0.005)
    assert phase == pytest.approx(math.degrees(np.angle(ha)), abs=0.5)


@pytest.mark.parametrize("fs", [2048.0, 4096.0])
def test_ac_step_response_is_the_analogue_exponential(fs):
    t = np.arange(int(5.0 * fs)) / fs
    y = sensor_filter(np.ones_like(t), fs, AC)
    np.testing.assert_allclose(y, np.exp(-t * 2 * math.pi * 0.5), rtol=0, atol=1e-3)


def test_the_filter_is_causal_and_not_zero_phase():
    fs = 1000.0
    x = np.zeros(4000)
    x[2000] = 1.0
    spec = SensorSpec(coupling="AC", ac_corner_hz=0.5, antialias_hz=40.0)
    y = sensor_filter(x, fs, spec)
    assert np.all(y[:2000] == 0.0)
    assert y[2000] != 0.0
    # the low-pass delays: the impulse response peaks after the impulse
    assert np.argmax(np.abs(y)) > 2000
    # phase lag at the anti-alias corner: 4th-order Butterworth -180 deg, AC ~ +0.7 deg
    h = digital_response(sensor_design(fs, spec), np.array([40.0]))[0]
    assert np.angle(h, deg=True) == pytest.approx(-180.0 + math.degrees(math.atan(0.5 / 40)), abs=1)


# --------------------------------------------------------------------------------------------
# the anti-alias low-pass and the whole chain
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("order", [1, 2, 4, 8])
@pytest.mark.parametrize("ratio", [4.0, 25.6])
def test_antialias_is_minus_3_db_at_its_corner(order, ratio):
    fs = 2048.0
    fa = fs / ratio
    spec = SensorSpec(coupling="DC", antialias_hz=fa, antialias_order=order)
    h = digital_response(sensor_design(fs, spec), np.array([fa]))[0]
    assert 20 * math.log10(abs(h)) == pytest.approx(-3.0103, abs=1e-3)
    assert abs(h) == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_antialias_on_a_sine_at_its_corner():
    fs = 10240.0
    spec = SensorSpec(coupling="DC", antialias_hz=400.0)
    gain, _ = steady_state(spec, fs, 400.0, periods=80)
    assert gain == pytest.approx(1 / math.sqrt(2), rel=1e-3)


def test_sensor_response_matches_the_formulas():
    spec = SensorSpec(
        coupling="AC", ac_corner_hz=0.5, antialias_hz=100.0, antialias_order=3, sensitivity=1.2
    )
    f = np.geomspace(0.01, 1000.0, 300)
    h = sensor_response(f, spec)
    np.testing.assert_allclose(
        np.abs(h), 1.2 * np.abs(h_ac(f, 0.5)) * butterworth_magnitude(f, 100.0, 3), rtol=1e-12
    )
    # a 3rd-order Butterworth: -135 degrees at its corner
    lp = sensor_response(
        np.array([100.0]),
        dataclasses.replace(spec, ac_corner_hz=None, coupling="DC", sensitivity=1.0),
    )
    assert np.angle(lp[0], deg=True) == pytest.approx(-135.0)
    np.testing.assert_allclose(sensor_response(-f, spec), np.conj(h))
    # against scipy's analogue Butterworth, independently of the formula in the module
    za, pa, ka = sps.butter(3, 2 * math.pi * 100.0, analog=True, output="zpk")
    ref = sps.freqs_zpk(za, pa, ka, 2 * math.pi * f)[1] * h_ac(f, 0.5) * 1.2
    np.testing.assert_allclose(h, ref, rtol=1e-10)


@pytest.mark.parametrize(("ratio", "bound"), [(100.0, 1e-3), (25.6, 0.01), (10.0, 0.05)])
def test_design_error_is_reported_and_shrinks_with_the_rate(ratio, bound):
    fs = 1000.0
    spec = SensorSpec(coupling="AC", ac_corner_hz=0.5, antialias_hz=fs / ratio)
    design = sensor_design(fs, spec)
    f = np.linspace(0.01, fs / 4, 5000)
    worst = np.max(np.abs(digital_response(design, f) - sensor_response(f, spec)))
    assert design.max_error == pytest.approx(worst, rel=0.05)
    assert design.max_error < bound
    assert "bilinear" in design.method and "prewarped" in design.method


def test_tolerance_refuses_a_poor_match():
    spec = SensorSpec(coupling="AC", ac_corner_hz=0.5, antialias_hz=400.0)
    x = np.zeros(100)
    with pytest.raises(ProcessingError, match="sample faster"):
        sensor_filter(x, 1024.0, spec, tolerance=0.01)
    sensor_filter(x, 10240.0, spec, tolerance=0.01)


@pytest.mark.parametrize("sensitivity", [1.0, 0.97])
def test_dc_without_antialias_is_the_identity_times_sensitivity(sensitivity):
    x = np.random.default_rng(0).normal(size=500)
    spec = SensorSpec(coupling="DC", sensitivity=sensitivity)
    assert spec.is_identity
    np.testing.assert_array_equal(sensor_filter(x, 100.0, spec), x * sensitivity)
    assert sensor_design(100.0, spec).max_error == 0.0


def test_sensitivity_scales_the_filtered_output():
    x = np.random.default_rng(1).normal(size=500)
    y1 = sensor_filter(x, 100.0, AC)
    y2 = sensor_filter(x, 100.0, dataclasses.replace(AC, sensitivity=1.05))
    np.testing.assert_allclose(y2, 1.05 * y1, rtol=1e-14)


def test_spec_helpers():
    spec = SensorSpec(
        coupling="ac", ac_corner_hz=0.5, sensitivity=2.0, sensitivity_uncertainty=0.04
    )
    assert spec.coupling == "AC"
    assert spec.relative_uncertainty == pytest.approx(0.02)
    assert spec.to_dict() == {
        "coupling": "AC",
        "ac_corner_hz": 0.5,
        "antialias_hz": None,
        "antialias_order": 4,
        "sensitivity": 2.0,
        "sensitivity_uncertainty": 0.04,
    }
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.sensitivity = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------------------------------
# invalid specs
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"coupling": "ICP"}, "coupling"),
        ({"coupling": None}, "coupling"),
        ({"coupling": "AC"}, "ac_corner_hz"),
        ({"coupling": "AC", "ac_corner_hz": 0.0}, "ac_corner_hz"),
        ({"coupling": "AC", "ac_corner_hz": -0.5}, "ac_corner_hz"),
        ({"coupling": "AC", "ac_corner_hz": math.nan}, "ac_corner_hz"),
        ({"coupling": "DC", "ac_corner_hz": 0.5}, "ac_corner_hz"),
        ({"coupling": "DC", "antialias_hz": 0.0}, "antialias_hz"),
        ({"coupling": "DC", "antialias_hz": "fast"}, "antialias_hz"),
        ({"coupling": "AC", "ac_corner_hz": 5.0, "antialias_hz": 2.0}, "antialias_hz"),
        ({"coupling": "DC", "antialias_order": 0}, "antialias_order"),
        ({"coupling": "DC", "antialias_order": 4.0}, "antialias_order"),
        ({"coupling": "DC", "sensitivity": 0.0}, "sensitivity"),
        ({"coupling": "DC", "sensitivity_uncertainty": -0.1}, "sensitivity_uncertainty"),
    ],
)
def test_invalid_spec_names_the_field(kwargs, field):
    with pytest.raises(ProcessingError) as err:
        SensorSpec(**kwargs)
    message = str(err.value)
    assert message.startswith(f"sensor {field}:")
    assert "\n" not in message
    assert isinstance(err.value, ValidateError) and isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        (SensorSpec(coupling="AC", ac_corner_hz=600.0), "ac_corner_hz"),
        (SensorSpec(coupling="DC", antialias_hz=512.0), "antialias_hz"),
        (SensorSpec(coupling="AC", ac_corner_hz=0.5, antialias_hz=800.0), "antialias_hz"),
    ],
)
def test_corner_at_or_above_nyquist_names_the_field(spec, field):
    with pytest.raises(ProcessingError, match=f"^sensor {field}: .*Nyquist"):
        sensor_filter(np.zeros(10), 1024.0, spec)


@pytest.mark.parametrize(
    ("x", "fs", "needle"),
    [
        (np.r_[0.0, np.nan], 100.0, "finite"),
        (np.zeros(10), 0.0, "> 0 Hz"),
        (np.zeros(10), -1.0, "> 0 Hz"),
    ],
)
def test_bad_samples_or_rate(x, fs, needle):
    with pytest.raises(ProcessingError, match=needle):
        sensor_filter(x, fs, AC)
