"""The modes of a run as metrics: the fast (decimated) identification against damped sinusoids
of known frequency and damping, its standard uncertainties against a Monte Carlo spread, the
body mode and wheel hop of both windows against the truths they were made from, and the notes
(never a value) where the data do not determine a mode."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import signal as sps

from validate.campaign.compare_run import free_decay_start
from validate.campaign.manifest import NO_MODEL
from validate.campaign.results import SpeedEstimate
from validate.metric_table import METRICS, MetricInput, evaluate_metrics, failed_criteria
from validate.model import HalfSineBump, QuarterCarParams, simulate, state_space
from validate.modes import (
    MAX_RESIDUAL,
    Mode,
    free_decay_modes,
    identify_modes,
    model_modes,
)
from validate.modes.identify import _Projection

FS = 2048.0
BODY = (1.0, 0.10)  # f_n (Hz), damping ratio
HOP = (10.0, 0.08)
MODEL = (Mode(frequency_hz=1.05, damping_ratio=0.12), Mode(frequency_hz=10.4, damping_ratio=0.1))


def decay(t: np.ndarray, *modes: tuple[float, float, float, float]) -> np.ndarray:
    """Sum of A exp(-ζ ω_n t) cos(ω_d t + φ) for (f_n, ζ, A, φ), zero before t = 0."""
    x = np.zeros_like(t)
    for fn, zeta, amp, phi in modes:
        wn = 2 * math.pi * fn
        x += amp * np.exp(-zeta * wn * t) * np.cos(wn * math.sqrt(1 - zeta**2) * t + phi)
    return np.where(t >= 0, x, 0.0)


def noise(x: np.ndarray, share: float, seed: int, resonant_hz: float | None = None) -> np.ndarray:
    """Gaussian noise of r.m.s. ``share * rms(x)``; white, or resonant at ``resonant_hz``
    (Q = 5: the same resonance still excited by a rough road)."""
    e = np.random.default_rng(seed).standard_normal(x.size)
    if resonant_hz is not None:
        e = sps.lfilter(*sps.iirpeak(resonant_hz, 5.0, FS), e)
    return e * share * np.sqrt(np.mean(x**2)) / np.std(e)


def test_decimated_fit_finds_known_modes_in_noise():
    """Two damped sinusoids of known f_n and ζ at 40 dB: the fast fit (5 fmax) recovers them to
    1 % and 5 %, each within 4 of its standard uncertainties."""
    t = np.arange(int(3.0 * FS)) / FS
    x = decay(t, (*BODY, 1.0, 0.3), (*HOP, 0.8, -1.0))
    for seed in range(3):
        fit = identify_modes(x + noise(x, 0.01, seed), FS, start=0.0, decimated=True, n_real=1)
        body, hop = fit.modes
        for mode, (fn, zeta) in ((body, BODY), (hop, HOP)):
            assert mode.frequency_hz == pytest.approx(fn, rel=0.01)
            assert mode.damping_ratio == pytest.approx(zeta, rel=0.05)
            assert abs(mode.frequency_hz - fn) < 4 * mode.frequency_u_hz
            assert abs(mode.damping_ratio - zeta) < 4 * mode.damping_u
        assert "at 157.5 Hz" in fit.method  # q = 13: 2048 Hz / 13


@pytest.mark.parametrize("resonant", [False, True])
def test_uncertainty_matches_the_monte_carlo_spread(resonant):
    """u(f_n), u(ζ) against the spread of 40 fits (5 % noise, 2 s). White noise: within a factor
    of 1.6 either way. Noise resonant at the wheel hop (the road still exciting it): the hop's
    u within the same bounds (a correlation-time correction was 2 times low there); the body
    mode's never below 0.7 of its spread (conservative)."""
    t = np.arange(int(2.0 * FS)) / FS
    x = decay(t, (*BODY, 1.0, 0.3), (*HOP, 0.8, -1.0))
    est, unc = [], []
    for seed in range(40):
        e = noise(x, 0.05, seed, HOP[0] if resonant else None)
        body, hop = identify_modes(x + e, FS, start=0.0, decimated=True).modes
        est.append([body.frequency_hz, body.damping_ratio, hop.frequency_hz, hop.damping_ratio])
        unc.append([body.frequency_u_hz, body.damping_u, hop.frequency_u_hz, hop.damping_u])
    ratio = np.median(unc, axis=0) / np.std(est, axis=0, ddof=1)
    assert np.all(ratio[2:] > 1 / 1.6) and np.all(ratio[2:] < 1.6), ratio
    assert np.all(ratio[:2] > 0.7), ratio
    if not resonant:
        assert np.all(ratio[:2] < 1.6), ratio


def test_analytic_jacobian_matches_finite_differences():
    """The variable projection's Jacobian (Golub & Pereyra) against central differences of the
    residual it differentiates."""
    t = np.arange(600) / 300.0
    y = decay(t, (*BODY, 1.0, 0.3), (*HOP, 0.8, -1.0)) + 0.2 * np.exp(-0.7 * t)
    y += noise(y, 0.05, 1)
    theta = np.array([0.7, 6.2, 5.1, 62.0, 0.9])  # σ, ω_d per mode, then a real rate
    jac = _Projection(t, y, theta, 4).jacobians()[0]
    h = 1e-6 * np.maximum(np.abs(theta), 1.0)
    for k in range(theta.size):
        up, down = theta.copy(), theta.copy()
        up[k] += h[k]
        down[k] -= h[k]
        fd = (_Projection(t, y, up, 4).residual - _Projection(t, y, down, 4).residual) / (2 * h[k])
        np.testing.assert_allclose(jac[:, k], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def _pair(seconds: float, noise_kw: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Measured and simulated decays of known modes on a time base from -0.25 s, the free
    decay fitted from 0 (a decay without a step there, which a low-pass would smear): the
    simulation's f_n 5 % and ζ 20 % higher; ``noise_kw`` for :func:`noise` on the measured
    side."""
    t = np.arange(int((seconds + 0.25) * FS)) / FS
    m = decay(t, (*BODY, 1.0, 0.3), (*HOP, 0.8, -1.0))
    s = decay(
        t,
        (BODY[0] * 1.05, BODY[1] * 1.2, 1.0, 0.3),
        (HOP[0] * 1.05, HOP[1] * 1.2, 0.8, -1.0),
    )
    if noise_kw:
        m = m + noise(m, **noise_kw)
    return m, s


def test_errors_are_the_simulations_against_the_measurement():
    """Both windows identified over the same interval; (S - M)/M of f_n and ζ against the
    truths they were made from (+5 %, +20 %), with the model's eigenvalues named alongside."""
    m, s = _pair(3.0, {"share": 0.01, "seed": 4})
    modes = free_decay_modes(m, s, FS, start=0.0, t0=-0.25, model=MODEL)
    assert (modes.start, modes.end) == (0.0, pytest.approx(3.0, abs=1 / FS))
    assert modes.split_hz == pytest.approx(math.sqrt(1.05 * 10.4))
    for pair, truth, model in ((modes.body, BODY, MODEL[0]), (modes.wheel_hop, HOP, MODEL[1])):
        assert pair.model == model
        assert pair.note == ""
        assert pair.measured.frequency_hz == pytest.approx(truth[0], rel=0.01)
        assert pair.measured.damping_ratio == pytest.approx(truth[1], rel=0.05)
        assert pair.simulated.frequency_hz == pytest.approx(1.05 * truth[0], rel=1e-3)
        assert pair.simulated.damping_ratio == pytest.approx(1.2 * truth[1], rel=1e-3)
        assert pair.frequency_error == pytest.approx(0.05, abs=0.01)
        assert pair.damping_error == pytest.approx(0.2, abs=0.07)
        assert 0 < pair.frequency_error_u < 0.01 and 0 < pair.damping_error_u < 0.07
    # the fit starts from the model's modes as well: named in the method
    assert "body mode below 3.3 Hz" in modes.method


def test_a_short_decay_leaves_the_body_mode_unresolved():
    """A window of 0.6 s holds 0.6 periods of the 1 Hz body mode: no value, a note; the wheel
    hop (6 periods) is identified. A criterion on the missing error fails, and says why."""
    m, s = _pair(0.6, {"share": 0.01, "seed": 2})
    modes = free_decay_modes(m, s, FS, start=0.0, t0=-0.25, model=MODEL)
    body, hop = modes.pairs
    assert body.measured.frequency_hz is None and body.measured.damping_ratio is None
    assert "not resolved" in body.measured.note and "0.6" in body.measured.note
    assert body.frequency_error is None and "not resolved" in body.note
    assert hop.measured.frequency_hz == pytest.approx(HOP[0], rel=0.01)
    pair = MetricInput(measured=m, simulated=s, fs=FS, t0=-0.25, free_decay_start=0.0)
    results, warnings = evaluate_metrics(dataclasses.replace(pair, model_modes=MODEL))
    assert warnings == ()
    assert results["body_damping_error"] is None
    assert results["wheel_hop_frequency_error"] == pytest.approx(0.05, abs=0.01)
    (failure,) = failed_criteria(results.values, {"body_damping_error_max": 0.3}, results.notes)
    assert failure.startswith("|body mode damping error| not computed: measured: not resolved")
    assert failed_criteria(results.values, {"wheel_hop_frequency_error_max": 0.1}) == ()


def test_a_window_still_excited_gives_frequencies_but_no_damping():
    """Noise resonant at the wheel hop at 60 % of the window's r.m.s. (the road still exciting
    the car): the fit leaves more than MAX_RESIDUAL unexplained, so no damping ratio (it would
    read too little decay); the frequencies are kept."""
    m, s = _pair(3.0, {"share": 0.6, "seed": 3, "resonant_hz": HOP[0]})
    measured = free_decay_modes(m, s, FS, start=0.0, t0=-0.25, model=MODEL).wheel_hop.measured
    assert measured.damping_ratio is None and measured.frequency_hz is not None
    assert "damping not determined" in measured.note
    assert f"at most {MAX_RESIDUAL:.0%}" in measured.note


@pytest.mark.parametrize(
    ("start", "note"),
    [(None, "not known"), (3.5, "after the window's end at 3 s")],
)
def test_no_free_decay_no_values(start, note):
    m, s = _pair(3.0)
    modes = free_decay_modes(m, s, FS, start=start, t0=-0.25, model=MODEL)
    assert modes.start is None and note in modes.note
    for pair in modes.pairs:
        assert pair.frequency_error is None and note in pair.note
        assert pair.measured.frequency_hz is None and pair.simulated.damping_ratio is None


def test_every_mode_metric_reads_its_pair():
    """The metric table's mode columns are the identified values and errors, one per quantity
    and side, each with a criterion on the error only."""
    m, s = _pair(1.5, {"share": 0.01, "seed": 5})
    pair = MetricInput(measured=m, simulated=s, fs=FS, t0=-0.25, free_decay_start=0.0)
    results, _ = evaluate_metrics(dataclasses.replace(pair, model_modes=MODEL))
    modes = results.results["modes"]
    mode_metrics = [mt for mt in METRICS if mt.family == "modes"]
    assert len(mode_metrics) == 12
    for mt in mode_metrics:
        key, _, rest = mt.column.partition("_frequency_")
        if not rest:
            key, _, rest = mt.column.partition("_damping_")
        pair_ = getattr(modes, key)
        quantity = "frequency" if "_frequency_" in mt.column else "damping"
        side = rest.removesuffix("_hz")
        expected = (
            getattr(pair_, f"{quantity}_error")
            if side == "error"
            else getattr(
                getattr(pair_, side), "frequency_hz" if quantity == "frequency" else "damping_ratio"
            )
        )
        assert results[mt.column] == expected
        assert (mt.criterion is not None) == (side == "error")


def test_free_decay_starts_after_the_last_wheel_and_the_landing():
    """Front wheel off the bump at L/V; with the rear hit inside the window, (wheelbase + L)/V
    at the speed driven; after a lift-off, not before the tire is back on the road."""
    params = QuarterCarParams.seed_table_5_1()
    low, high = HalfSineBump(height=0.02, length=0.4), HalfSineBump(height=0.05, length=0.4)
    speed = SpeedEstimate(nominal_kmh=30.0, measured_kmh=31.0, used_kmh=30.0, method="axle hits")
    for bump in (low, high):
        frame = simulate(params, bump, 30.0, fs=1024.0, duration=2.0)
        manifest = SimpleNamespace(
            road_model=bump, wheelbase=2.85, quarter_car=params, model=NO_MODEL
        )
        rear = (2.85 + 0.4) / (31.0 / 3.6)
        starts = (
            free_decay_start(manifest, speed, frame, 2.5),
            free_decay_start(manifest, speed, frame, 0.3),
        )
        if bump is low:  # no lift-off
            assert starts == (pytest.approx(rear), pytest.approx(0.4 / (30 / 3.6)))
        else:
            from validate.model import tire_lift_off

            landing = tire_lift_off(frame, params).intervals[-1][1]
            assert landing > 0.4 / (30 / 3.6)
            assert starts == (pytest.approx(max(rear, landing)), pytest.approx(landing))


def test_the_quarter_car_simulation_recovers_its_eigenvalues():
    """The fast fit on the quarter car's own free response gives its eigenvalues (the check the
    report shows beside the errors): f_n to 0.5 %, ζ to 3 %."""
    params = QuarterCarParams.seed_table_5_1()
    eigen = model_modes(state_space(params))
    a = simulate(params, HalfSineBump(height=0.02, length=0.4), 30.0, fs=FS, duration=3.0)
    x = a["sprung_acceleration"].to_numpy()
    modes = free_decay_modes(x, x, FS, start=0.4 / (30 / 3.6), model=eigen)
    for pair in modes.pairs:
        assert pair.simulated.frequency_hz == pytest.approx(pair.model.frequency_hz, rel=5e-3)
        assert pair.simulated.damping_ratio == pytest.approx(pair.model.damping_ratio, rel=0.03)
        assert pair.frequency_error == 0.0
