"""Tests of validate.events: bump-event detection, axle hits, peaks."""

from __future__ import annotations

import numpy as np
import pytest

from validate.errors import ProcessingError, ValidateError
from validate.events import (
    detect_events,
    detect_signal_events,
    event_peaks,
    interpolate_peak,
    passes,
    peaks_of_events,
)
from validate.signal import Signal

FS = 1000.0


def hit(t, t_on, amp, f=10.0, zeta=0.3, f_body=1.5, zeta_body=0.25, body=0.05):
    """Damped wheel-hop plus a little body mode, at rest before ``t_on`` (a causal hit)."""
    tau = t - t_on
    out = np.zeros_like(t)
    m = tau >= 0
    w, wb = 2 * np.pi * f, 2 * np.pi * f_body
    out[m] = amp * np.exp(-zeta * w * tau[m]) * np.sin(w * tau[m])
    out[m] += body * amp * np.exp(-zeta_body * wb * tau[m]) * np.sin(wb * tau[m])
    return out


def recording(seed, hits=(), T=12.0, sigma=0.05, tone=0.3, f_tone=31.7):
    """Road noise, a steady engine tone, and the given (onset, amplitude) hits."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(T * FS)) / FS
    x = rng.normal(0.0, sigma, t.size)
    x += tone * np.sin(2 * np.pi * f_tone * t + rng.uniform(0, 2 * np.pi))
    for t_on, amp in hits:
        x += hit(t, t_on, amp)
    return x


@pytest.mark.parametrize("seed", range(8))
def test_two_axle_hits_one_passage_and_onsets(seed):
    rng = np.random.default_rng(100 + seed)
    on, gap = 4.0 + rng.uniform(0, 1), rng.uniform(0.25, 0.45)
    x = recording(seed, hits=((on, 5.0), (on + gap, 3.0)))
    det = detect_events(x, FS)
    assert len(det.events) == 1
    ev = det.events[0]
    assert len(ev.hits) == 2
    assert abs(ev.onset - on) < 5e-3
    assert abs(ev.hits[0].onset - on) < 5e-3
    # second hit on the first's tail: measured within 7.5 ms (see the report)
    assert abs(ev.hits[1].onset - (on + gap)) < 8e-3
    assert ev.hit_intervals[0] == pytest.approx(gap, abs=8e-3)
    assert ev.window[0] < ev.onset < ev.peak_time < ev.end <= ev.window[1]
    assert det.threshold > det.noise_floor


@pytest.mark.parametrize("seed", range(4))
def test_axle_hits_resolved_as_events_when_asked(seed):
    on = 5.0
    x = recording(seed, hits=((on, 5.0), (on + 0.3, 3.0)))
    det = detect_events(x, FS, min_separation=0.15)
    assert len(det.events) == 2
    assert abs(det.events[0].onset - on) < 5e-3
    assert abs(det.events[1].onset - (on + 0.3)) < 8e-3
    assert det.events[0].end <= det.events[1].onset


def test_two_passages_far_apart():
    x = recording(1, hits=((3.0, 5.0), (3.4, 3.0), (8.0, 4.0), (8.4, 2.5)))
    det = detect_events(x, FS)
    assert len(det.events) == 2
    assert [len(e.hits) for e in det.events] == [2, 2]


def test_an_events_ringing_tail_is_no_pass_of_its_own():
    """Was: `validate report` warned "2 events found" for one pass whose ringing the detector
    cut off as a second event, while `validate events` listed one pass. Both now count
    passes: an event starting less than PASS_MERGE_S after the previous one ends is its tail."""
    from validate.events import PASS_MERGE_S, Event

    def event(onset, end):
        return Event(onset=onset, end=end, peak_time=onset, peak=1.0, window=(onset, end), hits=())

    bump, tail, next_pass = event(10.0, 12.6), event(12.6, 13.0), event(20.0, 21.0)
    assert passes([bump, tail, next_pass]) == [(bump, tail), (next_pass,)]
    late = event(12.6 + PASS_MERGE_S, 13.0 + PASS_MERGE_S)
    assert passes([bump, late]) == [(bump,), (late,)]
    x = recording(1, hits=((3.0, 5.0), (3.4, 3.0), (8.0, 4.0), (8.4, 2.5)))
    assert len(passes(detect_events(x, FS).events)) == 2


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tone", [0.0, 0.3, 1.0])
def test_nothing_in_noise_and_engine_tone(seed, tone):
    det = detect_events(recording(seed, tone=tone), FS)
    assert det.events == ()
    assert not det.detected
    assert det.noise_floor > 0
    assert det.threshold > det.noise_floor


def test_nothing_in_a_nearly_pure_tone():
    det = detect_events(recording(0, sigma=1e-5, tone=1.0), FS)
    assert det.events == ()


def test_signal_wrapper_uses_t0():
    x = recording(2, hits=((5.0, 5.0),))
    det = detect_signal_events(Signal(data=x, fs=FS, t0=100.0))
    assert abs(det.events[0].onset - 105.0) < 5e-3


def test_interpolate_peak_exact_for_parabola():
    i = np.arange(7.0)
    y = 3.0 - (i - 2.7) ** 2
    d, v = interpolate_peak(y, 3)
    assert d == pytest.approx(-0.3)
    assert v == pytest.approx(3.0)


def test_half_sine_peak_at_10_samples_per_pulse_random_phase():
    rng = np.random.default_rng(7)
    T = 10 / FS
    worst = 0.0
    for _ in range(200):
        t_start = 0.1 + rng.uniform(0, 1 / FS)
        t = np.arange(400) / FS
        x = np.where(
            (t >= t_start) & (t <= t_start + T), 2.0 * np.sin(np.pi * (t - t_start) / T), 0
        )
        pk = event_peaks(x, FS)
        worst = max(worst, abs(pk.max_abs / 2.0 - 1))
        assert pk.max_abs_time == pytest.approx(t_start + T / 2, abs=0.05 / FS)
    assert worst < 5e-3
    # without interpolation the worst case is 1 - cos(pi/20) = 1.2 %


def test_event_peaks_values_and_dominant_frequency():
    t = np.arange(3000) / FS
    x = hit(t, 1.0, 4.0, f=12.0, zeta=0.05, body=0.0)
    pk = event_peaks(x, FS, window=(0.9, 2.5), onset=1.0)
    # closed form of the damped sine's first maximum
    wd = 2 * np.pi * 12.0
    zw = 0.05 * wd
    t_max = np.arctan(wd / zw) / wd
    assert pk.positive == pytest.approx(4.0 * np.exp(-zw * t_max) * np.sin(wd * t_max), rel=1e-4)
    assert pk.time_from_onset == pytest.approx(t_max, abs=2e-4)
    assert pk.negative < 0
    assert pk.peak_to_peak == pytest.approx(pk.positive - pk.negative)
    assert pk.dominant_frequency == pytest.approx(12.0, abs=0.2)


def test_peaks_of_events():
    x = recording(3, hits=((4.0, 5.0), (4.3, 3.0)))
    det = detect_events(x, FS)
    (pk,) = peaks_of_events(x, FS, det)
    assert pk.max_abs == pytest.approx(det.events[0].peak, rel=1e-9)
    assert pk.dominant_frequency == pytest.approx(10.0, abs=1.5)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: detect_events([], FS), "at least 3"),
        (lambda: detect_events([0.0, np.inf, 1.0, 2.0], FS), "finite"),
        (lambda: detect_events(np.zeros(100), 0.0), "> 0"),
        (lambda: detect_events(np.zeros(100), FS, min_separation=-1.0), "min_separation"),
        (lambda: event_peaks(np.zeros(100), FS, window=(0.5, 2.0)), "outside"),
        (lambda: event_peaks(np.zeros(100), FS, fmin=600.0), "empty"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValidateError, match=match):
        call()


def test_processing_error_is_value_error():
    with pytest.raises(ValueError):
        detect_events(np.zeros(2), FS)
    assert issubclass(ProcessingError, ValidateError)


def test_dominant_frequency_is_the_peak_of_the_analytic_fourier_transform():
    """A decayed damped sine x = exp(-σt) sin(ω_d t) has |X(f)| = ω_d / |(j2πf + σ)² + ω_d²|,
    whose peak lies at ω_n sqrt(1 - 2ζ²), not at the damped frequency (9.06 vs 9.54 Hz at
    ζ = 0.3): the dominant frequency is that peak (rectangular window over the whole decay),
    to a tenth of the zero-padded bin spacing. Its resolution is 1/T and the response has
    decayed (tail ratio near 0)."""
    fn, zeta = 10.0, 0.3
    sigma, wd = zeta * 2 * np.pi * fn, 2 * np.pi * fn * np.sqrt(1 - zeta**2)
    t = np.arange(4000) / FS
    pk = event_peaks(np.exp(-sigma * t) * np.sin(wd * t), FS, resolution=0.05)
    f = np.linspace(5.0, 15.0, 200_001)
    s = 2j * np.pi * f
    analytic = f[np.argmax(wd / np.abs((s + sigma) ** 2 + wd**2))]
    assert analytic == pytest.approx(fn * np.sqrt(1 - 2 * zeta**2), abs=1e-4)
    assert pk.dominant_frequency == pytest.approx(analytic, abs=0.005)
    assert abs(pk.dominant_frequency - wd / (2 * np.pi)) > 0.4
    assert pk.frequency_resolution == pytest.approx(FS / t.size)
    assert pk.dominant_frequency_u == pytest.approx(0.5 * FS / t.size)
    assert pk.tail_ratio < 1e-6


def test_dominant_frequency_ignores_the_baseline():
    """An offset under the event (the median of the window) is not a spectral peak at fmin."""
    t = np.arange(3000) / FS
    x = 2.0 + hit(t, 0.5, 4.0, f=12.0, zeta=0.05, body=0.0)
    assert event_peaks(x, FS).dominant_frequency == pytest.approx(12.0, abs=0.2)
