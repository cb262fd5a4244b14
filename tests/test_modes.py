"""Tests of validate.modes: damped-sinusoid identification on signals with known modes, the
model's modes against the 2-DOF eigenproblem written out here, and the transient spectra
against Parseval and closed-form Fourier transforms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from validate.errors import ProcessingError, ValidateError
from validate.model import HalfSineBump, QuarterCarParams, simulate, state_space
from validate.modes import ModalFit, Mode, identify_modes, model_modes
from validate.sensor import SensorSpec, sensor_filter
from validate.spectra import energy_spectral_density, fourier_magnitude

BODY = (1.2, 0.25)  # Hz, damping ratio: a car's body mode
WHEEL_HOP = (10.5, 0.3)


def damped(t, modes):
    """Sum of A exp(-zeta wn t) cos(wd t + phi) for (f_n, zeta, A, phi) in ``modes``."""
    x = np.zeros_like(t)
    for fn, zeta, amp, phi in modes:
        wn = 2 * math.pi * fn
        x += amp * np.exp(-zeta * wn * t) * np.cos(wn * math.sqrt(1 - zeta**2) * t + phi)
    return x


def with_noise(x, snr_db, seed):
    """``x`` plus white Gaussian noise at the given SNR (signal r.m.s. over noise r.m.s.)."""
    rng = np.random.default_rng(seed)
    sigma = np.sqrt(np.mean(x**2)) * 10 ** (-snr_db / 20)
    return x + rng.normal(0.0, sigma, x.size)


# --------------------------------------------------------------------------------------------
# identification on synthetic decays
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fs", [512.0, 4096.0])
@pytest.mark.parametrize("seed", range(4))
def test_two_modes_in_noise_at_40_db(fs, seed):
    t = np.arange(int(5.0 * fs)) / fs
    truth = [(*BODY, 1.0, 0.3), (*WHEEL_HOP, 0.8, -1.0)]
    fit = identify_modes(with_noise(damped(t, truth), 40.0, seed), fs, start=0.0)
    assert isinstance(fit, ModalFit)
    assert len(fit.modes) == 2
    for mode, (fn, zeta, amp, phi) in zip(fit.modes, truth, strict=True):
        assert mode.frequency_hz == pytest.approx(fn, rel=0.01)
        assert mode.damping_ratio == pytest.approx(zeta, rel=0.05)
        assert mode.amplitude == pytest.approx(amp, rel=0.05)
        assert mode.phase == pytest.approx(phi, abs=0.05)
    # a correct fit leaves the noise: residual r.m.s. = 10^(-40/20) of the signal's
    assert fit.residual_rms == pytest.approx(0.01, rel=0.1)
    assert fit.n_samples == t.size
    assert (fit.start, fit.end) == (0.0, pytest.approx(5.0))


def test_modes_are_sorted_by_frequency_whatever_their_order_of_strength():
    fs = 1000.0
    t = np.arange(4000) / fs
    fit = identify_modes(damped(t, [(8.0, 0.05, 1.0, 0.0), (2.0, 0.1, 0.2, 1.0)]), fs, start=0.0)
    assert [round(m.frequency_hz, 6) for m in fit.modes] == [2.0, 8.0]


def test_a_single_mode_is_exact_without_noise():
    fs = 2000.0
    t = np.arange(1200) / fs
    fit = identify_modes(damped(t, [(5.0, 0.05, 2.0, 0.7)]), fs, n_modes=1, start=0.0)
    (mode,) = fit.modes
    assert mode.frequency_hz == pytest.approx(5.0, rel=1e-9)
    assert mode.damping_ratio == pytest.approx(0.05, rel=1e-9)
    assert mode.amplitude == pytest.approx(2.0, rel=1e-9)
    assert mode.phase == pytest.approx(0.7, abs=1e-9)
    assert mode.damped_frequency_hz == pytest.approx(5.0 * math.sqrt(1 - 0.05**2))
    assert mode.decay_rate == pytest.approx(0.05 * 2 * math.pi * 5.0)
    assert fit.residual_rms < 1e-9


def test_asking_for_more_modes_than_the_signal_holds_returns_the_real_one():
    fs = 2000.0
    t = np.arange(1200) / fs
    x = with_noise(damped(t, [(5.0, 0.05, 1.0, 0.0)]), 40.0, 0)
    modes = identify_modes(x, fs, n_modes=2, start=0.0).modes
    near = [m for m in modes if abs(m.frequency_hz - 5.0) < 0.5]
    assert len(near) == 1
    assert near[0].frequency_hz == pytest.approx(5.0, rel=0.01)
    assert near[0].damping_ratio == pytest.approx(0.05, rel=0.05)


def test_modes_outside_the_band_are_dropped():
    fs = 1000.0
    t = np.arange(3000) / fs
    x = damped(t, [(*BODY, 1.0, 0.0), (*WHEEL_HOP, 1.0, 0.0)])
    (mode,) = identify_modes(x, fs, start=0.0, fmax=5.0).modes
    assert mode.frequency_hz == pytest.approx(BODY[0], rel=1e-3)


def test_default_start_is_the_largest_peak():
    fs = 500.0
    t = np.arange(2000) / fs
    x = np.where(t >= 0.5, damped(t - 0.5, [(2.0, 0.1, 1.0, 0.0)]), 0.0)
    fit = identify_modes(x, fs, n_modes=1, t0=10.0)
    assert fit.start == pytest.approx(10.5)
    assert fit.modes[0].frequency_hz == pytest.approx(2.0, rel=1e-6)
    assert fit.modes[0].phase == pytest.approx(0.0, abs=1e-6)


def test_noise_alone_gives_no_mode_or_a_poor_fit():
    fs = 500.0
    x = np.random.default_rng(3).normal(size=2000)
    fit = identify_modes(x, fs)
    assert fit.residual_rms > 0.9


# --------------------------------------------------------------------------------------------
# the model's modes
# --------------------------------------------------------------------------------------------
def two_dof_matrices(p):
    """M, C, K of the two-mass quarter car (x = [x_s, x_us]), written out by hand."""
    m = np.diag([p.sprung_mass, p.unsprung_mass])
    ks, bs, kt = p.suspension_stiffness, p.suspension_damping, p.tire_stiffness
    k = np.array([[ks, -ks], [-ks, ks + kt]])
    c = np.array([[bs, -bs], [-bs, bs]])
    return m, c, k


def test_model_modes_undamped_match_det_k_minus_w2_m():
    p = QuarterCarParams.seed_table_5_1()
    undamped = QuarterCarParams(**{**p.to_dict(), "suspension_damping": 0.0})
    m, _, k = two_dof_matrices(undamped)
    # det(K - w^2 M) = 0: m_s m_us w^4 - (k_s m_us + (k_s + k_t) m_s) w^2 + k_s k_t = 0
    a2 = m[0, 0] * m[1, 1]
    a1 = -(k[0, 0] * m[1, 1] + k[1, 1] * m[0, 0])
    a0 = k[0, 0] * k[1, 1] - k[0, 1] ** 2
    w2 = np.sort(np.roots([a2, a1, a0]).real)
    for w, mat in zip(w2, [k - x * m for x in w2], strict=True):
        assert abs(np.linalg.det(mat)) < 1e-6 * np.abs(k).max() ** 2
        assert w > 0
    modes = model_modes(state_space(undamped))
    assert [m_.frequency_hz for m_ in modes] == pytest.approx(np.sqrt(w2) / (2 * math.pi))
    assert [m_.damping_ratio for m_ in modes] == pytest.approx([0.0, 0.0], abs=1e-12)


def test_model_modes_match_the_companion_matrix_of_the_2_dof_system():
    p = QuarterCarParams.seed_table_5_1()
    m, c, k = two_dof_matrices(p)
    minv = np.linalg.inv(m)
    companion = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -minv @ c]])
    lam = np.linalg.eigvals(companion)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    modes = model_modes(state_space(p))
    assert len(modes) == 2
    for mode, v in zip(modes, lam, strict=True):
        assert mode.frequency_hz == pytest.approx(abs(v) / (2 * math.pi), rel=1e-10)
        assert mode.damping_ratio == pytest.approx(-v.real / abs(v), rel=1e-9)
        assert mode.amplitude is None and mode.phase is None
    # Table 5.1: body bounce near 1 Hz and wheel hop near 10 Hz, both lightly damped
    assert modes[0].frequency_hz == pytest.approx(0.954, abs=1e-3)
    assert modes[1].frequency_hz == pytest.approx(10.415, abs=1e-3)
    # the same from a bare A matrix
    assert model_modes(state_space(p).A) == modes


def test_model_modes_leave_out_real_eigenvalues():
    a = np.array([[-1.0, 0.0, 0.0], [0.0, -0.2, -4.0], [0.0, 4.0, -0.2]])
    (mode,) = model_modes(a)
    assert mode.frequency_hz == pytest.approx(math.hypot(0.2, 4.0) / (2 * math.pi))
    assert mode.damping_ratio == pytest.approx(0.2 / math.hypot(0.2, 4.0))


# --------------------------------------------------------------------------------------------
# the simulated quarter car, identified
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def quarter_car():
    p = QuarterCarParams.seed_table_5_1()
    return p, model_modes(state_space(p))


@pytest.mark.parametrize("speed_kmh", [20.0, 50.0])
def test_simulated_free_response_gives_the_model_modes(quarter_car, speed_kmh):
    p, reference = quarter_car
    fs = 1024.0
    bump = HalfSineBump(height=0.05, length=0.4)
    a = simulate(p, bump, speed_kmh, fs=fs, duration=5.0)["sprung_acceleration"].to_numpy()
    leaves = bump.length / (speed_kmh / 3.6)  # the wheel leaves the bump: free response
    x = with_noise(a[int(leaves * fs) :], 40.0, 1)
    fit = identify_modes(x, fs, start=0.0)
    body, hop = fit.modes
    assert body.frequency_hz == pytest.approx(reference[0].frequency_hz, rel=0.01)
    assert body.damping_ratio == pytest.approx(reference[0].damping_ratio, rel=0.03)
    assert hop.frequency_hz == pytest.approx(reference[1].frequency_hz, rel=0.01)
    assert hop.damping_ratio == pytest.approx(reference[1].damping_ratio, rel=0.05)


def test_ac_coupled_response_needs_the_real_term(quarter_car):
    """The AC coupling's high-pass adds a real pole to the decay: one real exponential in the
    fit takes it up (its rate is the corner, 2 pi f_c), without it the body mode is biased."""
    p, reference = quarter_car
    fs = 1024.0
    bump = HalfSineBump(height=0.05, length=0.4)
    a = simulate(p, bump, 30.0, fs=fs, duration=6.0)["sprung_acceleration"].to_numpy()
    y = sensor_filter(a, fs, SensorSpec(coupling="AC", ac_corner_hz=0.5))
    start = bump.length / (30.0 / 3.6)
    fit = identify_modes(y, fs, start=start, n_real=1)
    for mode, ref in zip(fit.modes, reference, strict=True):
        assert mode.frequency_hz == pytest.approx(ref.frequency_hz, rel=1e-4)
        assert mode.damping_ratio == pytest.approx(ref.damping_ratio, rel=1e-3)
    assert fit.nuisance_rates == pytest.approx((2 * math.pi * 0.5,), rel=1e-3)
    biased = identify_modes(y, fs, start=start).modes[0]
    assert abs(biased.damping_ratio / reference[0].damping_ratio - 1) > 0.02


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("x", "fs", "kwargs", "needle"),
    [
        (np.ones(10), 1000.0, {"start": 0.0}, "give a longer decay"),
        (np.r_[np.ones(500), np.nan, np.ones(500)], 1000.0, {}, "sample 500 is nan"),
        (np.r_[np.ones(500), np.inf], 1000.0, {}, "finite"),
        (np.ones(1000), 0.0, {}, "fs: sampling frequency must be finite and > 0"),
        (np.ones(1000), -5.0, {}, "> 0 Hz"),
        (np.ones(1000), 1000.0, {"n_modes": 0}, "n_modes"),
        (np.ones(1000), 1000.0, {"n_modes": 2.5}, "n_modes"),
        (np.ones(1000), 1000.0, {"n_real": -1}, "n_real"),
        (np.ones(1000), 50.0, {}, "fmax"),
        (np.ones(1000), 1000.0, {"fmin": 5.0, "fmax": 2.0}, "fmin < fmax"),
        (np.ones(1000), 1000.0, {"start": 3.0}, "start < end"),
        (np.ones(1000), 1000.0, {"start": 0.5, "end": 3.0}, "outside the signal"),
        (np.zeros(1000), 1000.0, {"start": 0.0}, "only zeros"),
        (np.ones((10, 10)), 1000.0, {}, "1-D"),
    ],
)
def test_bad_input_raises_a_one_line_processing_error(x, fs, kwargs, needle):
    with pytest.raises(ProcessingError, match="identify modes") as err:
        identify_modes(x, fs, **kwargs)
    assert needle in str(err.value)
    assert "\n" not in str(err.value)
    assert isinstance(err.value, ValidateError) and isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    ("a", "needle"),
    [(np.ones((2, 3)), "square"), (np.array([[np.nan]]), "NaN"), ("abc", "square")],
)
def test_model_modes_bad_matrix(a, needle):
    with pytest.raises(ProcessingError, match=needle):
        model_modes(a)


# --------------------------------------------------------------------------------------------
# transient spectra
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1001, 1024])
@pytest.mark.parametrize("resolution", [None, 0.05])
def test_esd_satisfies_parseval(n, resolution):
    fs = 256.0
    t = np.arange(n) / fs
    x = with_noise(damped(t, [(*BODY, 3.0, 0.2), (*WHEEL_HOP, 2.0, 1.0)]), 30.0, 5)
    esd = energy_spectral_density(x, fs, resolution=resolution)
    energy = np.sum(x**2) / fs
    assert np.sum(esd.value) * esd.bin_spacing_hz == pytest.approx(energy, rel=1e-9)
    assert esd.unit == "(m/s^2)^2*s/Hz"
    assert esd.quantity == "energy spectral density"
    assert esd.resolution_hz == pytest.approx(fs / n)
    if resolution is not None:
        assert esd.bin_spacing_hz <= resolution
        assert esd.frequency[1] == pytest.approx(esd.bin_spacing_hz)


def test_fourier_magnitude_of_a_damped_sinusoid_matches_its_transform():
    """x(t) = exp(-sigma t) cos(wd t), t >= 0, has X(w) = (s + sigma)/((s + sigma)^2 + wd^2)
    at s = j w; a rectangular window over the decayed record reproduces it (to the Riemann
    sum's O(dt) error), with no window gain to divide out."""
    fs = 2048.0
    fn, zeta = BODY
    t = np.arange(int(20.0 * fs)) / fs
    x = damped(t, [(fn, zeta, 1.0, 0.0)])
    spec = fourier_magnitude(x, fs)
    sigma = zeta * 2 * math.pi * fn
    wd = 2 * math.pi * fn * math.sqrt(1 - zeta**2)
    s = 2j * math.pi * spec.frequency
    exact = np.abs((s + sigma) / ((s + sigma) ** 2 + wd**2))
    band = spec.frequency < 20.0
    # the Riemann sum adds x(0) dt / 2 = 1/(2 fs) to the trapezoidal value
    np.testing.assert_allclose(spec.value[band], exact[band], atol=1.0 / fs)
    assert spec.unit == "m/s"
    assert spec.quantity == "fourier magnitude"
    assert spec.tail_ratio < 1e-6


def test_tail_ratio_flags_a_truncated_response():
    fs = 256.0
    t = np.arange(256) / fs  # one second of a decay that lasts several
    spec = fourier_magnitude(damped(t, [(1.0, 0.05, 1.0, 0.0)]), fs)
    assert spec.tail_ratio > 0.5


def test_spectrum_units_follow_the_signal_unit():
    x = np.r_[0.0, 1.0, 0.5, 0.0]
    assert fourier_magnitude(x, 10.0, unit="m/s").unit == "m"
    assert fourier_magnitude(x, 10.0, unit="N").unit == "N*s"
    assert energy_spectral_density(x, 10.0, unit="N").unit == "(N)^2*s/Hz"


@pytest.mark.parametrize(
    ("x", "fs", "kwargs", "needle"),
    [
        (np.ones(1), 100.0, {}, "at least 2"),
        (np.r_[1.0, np.nan, 2.0], 100.0, {}, "finite"),
        (np.ones(10), 0.0, {}, "> 0 Hz"),
        (np.ones(10), 100.0, {"resolution": 0.0}, "resolution"),
    ],
)
@pytest.mark.parametrize("func", [fourier_magnitude, energy_spectral_density])
def test_spectra_bad_input(func, x, fs, kwargs, needle):
    with pytest.raises(ProcessingError, match=needle):
        func(x, fs, **kwargs)


def test_results_are_frozen():
    mode = Mode(frequency_hz=1.0, damping_ratio=0.1)
    with pytest.raises(AttributeError):
        mode.frequency_hz = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        Mode(1.0, 0.1)  # type: ignore[misc]
