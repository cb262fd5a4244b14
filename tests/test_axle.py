"""Axle-hit delay by a two-copy least-squares fit."""

from __future__ import annotations

import numpy as np
import pytest

from validate.axle import two_hit_delay
from validate.errors import ProcessingError

FS = 1000.0


def _pulse(n: int, start: float) -> np.ndarray:
    t = np.arange(n) / FS - start
    return np.where(t >= 0, np.exp(-6 * t) * np.sin(2 * np.pi * 9 * t), 0.0)


@pytest.mark.parametrize("delay", [0.2, 0.3173, 0.45])
def test_delay_of_two_overlapping_copies(delay):
    n = 2000
    template = _pulse(n, 0.1)
    measured = 1.2 * template + 0.5 * _pulse(n, 0.1 + delay)
    measured += 0.005 * np.random.default_rng(0).standard_normal(n)
    result = two_hit_delay(measured, template, FS, wheelbase=2.85, expected_delay=delay * 1.1)
    assert result.delay_s == pytest.approx(delay, abs=0.3 / FS)
    assert result.speed_kmh == pytest.approx(3.6 * 2.85 / delay, rel=2e-3)
    assert result.front_gain == pytest.approx(1.2, rel=0.02)
    assert result.rear_gain == pytest.approx(0.5, rel=0.05)
    assert result.rear_seen


def test_single_hit_is_not_a_rear_hit():
    n = 2000
    template = _pulse(n, 0.1)
    measured = template + 0.005 * np.random.default_rng(1).standard_normal(n)
    result = two_hit_delay(measured, template, FS, wheelbase=2.85, expected_delay=0.3)
    assert not result.rear_seen


def test_bad_input():
    with pytest.raises(ProcessingError, match="equal length"):
        two_hit_delay(np.zeros(10), np.zeros(11), FS, wheelbase=2.85, expected_delay=0.3)
    with pytest.raises(ProcessingError, match="must be > 0"):
        two_hit_delay(np.zeros(10), np.zeros(10), FS, wheelbase=0.0, expected_delay=0.3)
    with pytest.raises(ProcessingError, match="too short"):
        two_hit_delay(np.ones(100), np.ones(100), FS, wheelbase=2.85, expected_delay=0.3)


def test_delay_uncertainty_matches_the_spread_over_noise():
    """The delay's standard uncertainty from the fit's curvature (with the residual's
    correlation time) against the spread of the estimate over 200 noise realisations of
    low-passed (correlated) noise at 5 % of the peak: within 30 %."""
    from scipy import signal as sps

    from validate.model import HalfSineBump, QuarterCarParams, simulate

    fs, wheelbase, v_kmh = 1024.0, 2.85, 30.0
    tau = wheelbase / (v_kmh / 3.6)
    frame = simulate(
        QuarterCarParams.seed_table_5_1(),
        HalfSineBump(height=0.05, length=0.4),
        v_kmh,
        fs=fs,
        duration=2.5,
    )
    s = frame["sprung_acceleration"].to_numpy()
    n = s.size
    f = np.fft.rfftfreq(2 * n, 1 / fs)  # a fractional delay, exact for the band-limited copy
    rear = np.fft.irfft(np.fft.rfft(np.r_[s, np.zeros(n)]) * np.exp(-2j * np.pi * f * tau))[:n]
    sos = sps.butter(4, 20.0, fs=fs, output="sos")
    estimates, predicted = [], []
    for seed in range(200):
        noise = sps.sosfiltfilt(sos, np.random.default_rng(seed).standard_normal(n))
        noise *= 0.05 * np.max(np.abs(s)) / np.std(noise)
        fit = two_hit_delay(s + 0.7 * rear + noise, s, fs, wheelbase=wheelbase, expected_delay=tau)
        estimates.append(fit.delay_s)
        predicted.append(fit.delay_std_s)
    spread = float(np.std(estimates))
    assert np.mean(predicted) == pytest.approx(spread, rel=0.3)
    assert abs(np.mean(estimates) - tau) < 0.2 * spread  # unbiased
    assert fit.speed_std_kmh == pytest.approx(fit.speed_kmh * fit.delay_std_s / fit.delay_s)


def test_a_rear_hit_of_another_shape_than_the_copy_is_not_seen():
    """The rear hit arrives through the body as a slower oscillation, not as a delayed copy
    of the front response: the two-copy fit explains less than it leaves unexplained, and the delay
    it finds is not used (was: used, with an uncertainty far below its error)."""
    n = 2000
    template = _pulse(n, 0.1)
    t = np.arange(n) / FS - 0.4
    heave = np.where(t >= 0, 0.4 * np.exp(-2 * t) * np.sin(2 * np.pi * 4.0 * t), 0.0)
    measured = template + heave + 0.005 * np.random.default_rng(3).standard_normal(n)
    result = two_hit_delay(measured, template, FS, wheelbase=2.85, expected_delay=0.3)
    # the copy's gain and share pass the older tests: only the misfit refuses it
    assert result.rear_gain > 0.1 * result.front_gain and not result.at_search_limit
    assert result.misfit > result.explained - result.explained_single > 0.01
    assert not result.rear_seen
