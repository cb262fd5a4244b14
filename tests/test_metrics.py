"""Tests of validate.metrics: error metrics, Sprague & Geers, Russell, alignment, repeats."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import stats

from validate.errors import ProcessingError, ValidateError
from validate.metrics import (
    Corridor,
    align,
    correlation,
    corridor,
    effective_dof,
    error_metrics,
    fraction_inside,
    iso18571,
    nrmse,
    peak_error,
    rmse,
    russell,
    sprague_geers,
    theil_u,
    validation_uncertainty,
)

# --------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture
def pulse_pair() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(2000) / 1000.0
    m = np.exp(-5 * t) * np.sin(2 * np.pi * 3 * t)
    c = 1.1 * np.exp(-4.5 * t) * np.sin(2 * np.pi * 3.1 * t + 0.05)
    return m, c


def damped_pulse(t: np.ndarray) -> np.ndarray:
    """Damped oscillation starting at t = 0 (zero before), like a wheel over a bump."""
    tt = np.clip(t, 0.0, None)
    return np.where(t >= 0, np.exp(-6 * tt) * np.sin(2 * np.pi * 8 * tt), 0.0)


# --------------------------------------------------------------------------------------------
# peak and error metrics


def test_peak_error_hand_example() -> None:
    got = peak_error([0.0, 1.0, -3.0, 2.0], [0.0, 3.3, 1.0, 0.0], fs=10.0)
    assert got.measured_peak == 3.0
    assert got.simulated_peak == 3.3
    assert got.measured_peak_time_s == pytest.approx(0.2)
    assert got.simulated_peak_time_s == pytest.approx(0.1)
    assert got.absolute_error == pytest.approx(0.3)
    assert got.relative_error == pytest.approx(0.1)
    assert got.time_difference_s == pytest.approx(-0.1)  # simulated peak is early


def test_peak_error_frozen() -> None:
    got = peak_error([1.0, 2.0], [1.0, 2.0], fs=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        got.relative_error = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        type(got)(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # keyword-only


def test_error_metrics_hand_values() -> None:
    m = [0.0, 1.0, 2.0, 3.0]
    c = [1.0, 0.0, 3.0, 2.0]  # errors +1, -1, +1, -1
    assert rmse(m, c) == pytest.approx(1.0)
    assert nrmse(m, c) == pytest.approx(1.0 / 3.0)
    # Pearson by hand: means 1.5 and 1.5; deviations m: -1.5 -.5 .5 1.5, c: -.5 -1.5 1.5 .5
    num = 0.75 + 0.75 + 0.75 + 0.75
    den = math.sqrt(5.0 * 5.0)
    assert correlation(m, c) == pytest.approx(num / den)
    # Theil: rms error 1 / (rms c + rms m), both rms = sqrt(14/4)
    assert theil_u(m, c) == pytest.approx(1.0 / (2 * math.sqrt(3.5)))
    combined = error_metrics(m, c)
    assert combined.rmse == rmse(m, c)
    assert combined.nrmse == nrmse(m, c)
    assert combined.correlation == correlation(m, c)
    assert combined.theil_u == theil_u(m, c)


def test_theil_bounds(pulse_pair: tuple[np.ndarray, np.ndarray]) -> None:
    m, _ = pulse_pair
    assert theil_u(m, m) == 0.0
    assert theil_u(m, -m) == pytest.approx(1.0)
    assert theil_u(m, np.zeros_like(m)) == pytest.approx(1.0)
    assert correlation(m, 2 * m + 1) == pytest.approx(1.0)
    assert correlation(m, -m) == pytest.approx(-1.0)


# --------------------------------------------------------------------------------------------
# Sprague & Geers and Russell


def test_identical_signals_give_zero_errors(pulse_pair: tuple[np.ndarray, np.ndarray]) -> None:
    m, _ = pulse_pair
    sg = sprague_geers(m, m)
    ru = russell(m, m)
    assert (sg.magnitude, sg.phase, sg.comprehensive) == (0.0, 0.0, 0.0)
    assert (ru.magnitude, ru.phase, ru.comprehensive) == (0.0, 0.0, 0.0)
    iso = iso18571(m, m, 1000.0)
    assert iso.overall == pytest.approx(1.0)
    assert iso.grade == "excellent"


@pytest.mark.parametrize("k", [0.25, 0.9, 1.0, 1.3, 4.0])
def test_scale_factor_closed_forms(k: float, pulse_pair: tuple[np.ndarray, np.ndarray]) -> None:
    m, _ = pulse_pair
    sg = sprague_geers(m, k * m)
    assert sg.magnitude == pytest.approx(k - 1, abs=1e-12)
    assert sg.phase == pytest.approx(0.0, abs=1e-12)
    assert sg.comprehensive == pytest.approx(abs(k - 1), abs=1e-12)
    ru = russell(m, k * m)
    m_r = (k * k - 1) / k
    assert ru.magnitude == pytest.approx(math.copysign(math.log10(1 + abs(m_r)), m_r), abs=1e-12)
    assert ru.phase == pytest.approx(0.0, abs=1e-12)


def test_opposite_sign_has_phase_one(pulse_pair: tuple[np.ndarray, np.ndarray]) -> None:
    m, _ = pulse_pair
    assert sprague_geers(m, -m).phase == pytest.approx(1.0)


def test_sprague_geers_and_russell_hand_example() -> None:
    m = [1.0, 2.0, 3.0, 2.0, 1.0]
    c = [1.0, 2.0, 2.0, 2.0, 1.0]
    psi_mm = (1 * 1 + 2 * 2 + 3 * 3 + 2 * 2 + 1 * 1) / 5  # 19/5
    psi_cc = (1 * 1 + 2 * 2 + 2 * 2 + 2 * 2 + 1 * 1) / 5  # 14/5
    psi_mc = (1 * 1 + 2 * 2 + 3 * 2 + 2 * 2 + 1 * 1) / 5  # 16/5
    assert (psi_mm, psi_cc, psi_mc) == pytest.approx((3.8, 2.8, 3.2))
    mag = math.sqrt(14 / 19) - 1  # -0.141605
    phase = math.acos(16 / math.sqrt(19 * 14)) / math.pi  # 0.062111
    sg = sprague_geers(m, c)
    assert sg.magnitude == pytest.approx(mag, rel=1e-12)
    assert sg.magnitude == pytest.approx(-0.141605, abs=1e-6)
    assert sg.phase == pytest.approx(0.062111, abs=1e-6)
    assert sg.phase == pytest.approx(phase, rel=1e-10)
    assert sg.comprehensive == pytest.approx(math.sqrt(mag**2 + phase**2), rel=1e-10)
    m_r = (psi_cc - psi_mm) / math.sqrt(psi_cc * psi_mm)  # = -5 / sqrt(266)
    assert m_r == pytest.approx(-5 / math.sqrt(266))
    rm = -math.log10(1 + 5 / math.sqrt(266))  # -0.116133
    assert rm == pytest.approx(-0.116133, abs=1e-6)
    ru = russell(m, c)
    assert ru.magnitude == pytest.approx(rm, rel=1e-12)
    assert ru.phase == pytest.approx(phase, rel=1e-10)
    assert ru.comprehensive == pytest.approx(math.sqrt(math.pi / 4 * (rm**2 + phase**2)))


def test_unrelated_white_noise() -> None:
    rng = np.random.default_rng(42)
    a, b = rng.standard_normal(20_000), rng.standard_normal(20_000)
    # correlation of independent noises ~ N(0, 1/sqrt(N)) = 0.007
    assert abs(correlation(a, b)) < 0.03
    sg = sprague_geers(a, b)
    assert sg.phase == pytest.approx(0.5, abs=0.01)
    assert abs(sg.magnitude) < 0.03  # equal variances
    assert russell(a, b).phase == sg.phase


_finite = st.integers(-1000, 1000).map(lambda v: v / 16)


@settings(max_examples=80, deadline=None)
@given(
    st.integers(2, 40).flatmap(
        lambda n: st.tuples(
            st.lists(_finite, min_size=n, max_size=n), st.lists(_finite, min_size=n, max_size=n)
        )
    ),
    st.floats(1e-3, 1e3).flatmap(lambda a: st.sampled_from([a, -a])),
)
def test_sprague_geers_invariant_to_common_scaling(
    pair: tuple[list[float], list[float]], scale: float
) -> None:
    m, c = np.array(pair[0]), np.array(pair[1])
    assume(np.any(m != 0) and np.any(c != 0))
    a, b = sprague_geers(m, c), sprague_geers(scale * m, scale * c)
    assert b.magnitude == pytest.approx(a.magnitude, rel=1e-9, abs=1e-12)
    assert b.phase == pytest.approx(a.phase, rel=1e-9, abs=1e-12)
    assert 0.0 <= a.phase <= 1.0
    assert a.magnitude >= -1.0
    # Russell's magnitude is antisymmetric in (m, c)
    assert russell(c, m).magnitude == pytest.approx(-russell(m, c).magnitude, abs=1e-12)


# --------------------------------------------------------------------------------------------
# bad input shared by the pair metrics

PAIR_FUNCS = {
    "rmse": rmse,
    "nrmse": nrmse,
    "correlation": correlation,
    "theil_u": theil_u,
    "error_metrics": error_metrics,
    "sprague_geers": sprague_geers,
    "russell": russell,
    "peak_error": lambda m, c: peak_error(m, c, 100.0),
    "iso18571": lambda m, c: iso18571(m, c, 10_000.0),
}
BAD = {
    "length": ([1.0, 2.0, 3.0] * 4, [1.0, 2.0, 3.0] * 4 + [1.0], "same length"),
    "nan": ([1.0, math.nan, 3.0] * 4, [1.0, 2.0, 3.0] * 4, "NaN"),
    "inf": ([1.0, 2.0, 3.0] * 4, [1.0, -math.inf, 3.0] * 4, "NaN/inf"),
    "empty": ([], [], "at least"),
    "2-D": ([[1.0, 2.0]] * 6, [[1.0, 2.0]] * 6, "1-D"),
    "text": (["a", "b"] * 6, [1.0, 2.0] * 6, "numbers"),
}


@pytest.mark.parametrize("case", sorted(BAD))
@pytest.mark.parametrize("func", sorted(PAIR_FUNCS))
def test_bad_input_raises(func: str, case: str) -> None:
    m, c, match = BAD[case]
    with pytest.raises(ProcessingError, match=match) as info:
        PAIR_FUNCS[func](m, c)
    assert isinstance(info.value, ValidateError)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("func", ["sprague_geers", "russell", "iso18571", "peak_error", "nrmse"])
def test_all_zero_reference_is_undefined(func: str) -> None:
    with pytest.raises(ProcessingError, match=r"all zero|constant"):
        PAIR_FUNCS[func]([0.0] * 12, [1.0, 2.0] * 6)


@pytest.mark.parametrize("func", ["sprague_geers", "russell"])
def test_all_zero_simulation_is_undefined(func: str) -> None:
    with pytest.raises(ProcessingError, match="simulated signal is all zero"):
        PAIR_FUNCS[func]([1.0, 2.0] * 6, [0.0] * 12)


def test_too_short_for_correlation() -> None:
    with pytest.raises(ProcessingError, match="at least 2"):
        correlation([1.0], [2.0])
    with pytest.raises(ProcessingError, match="constant"):
        correlation([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(ProcessingError, match="all zero"):
        theil_u([0.0, 0.0], [0.0, 0.0])


# --------------------------------------------------------------------------------------------
# alignment


@pytest.mark.parametrize(
    ("fs", "true_start_samples", "estimate_offset"),
    [(1000.0, 812.37, 23), (1000.0, 640.5, -31), (2048.0, 1500.73, 40), (2048.0, 999.18, -12)],
)
def test_align_recovers_fractional_lag(
    fs: float, true_start_samples: float, estimate_offset: int
) -> None:
    rng = np.random.default_rng(int(fs) + estimate_offset)
    n_meas = int(3.0 * fs)
    t_meas = np.arange(n_meas) / fs
    true_start_s = true_start_samples / fs
    measured = 9.0 * damped_pulse(t_meas - true_start_s) + 0.3 * rng.standard_normal(n_meas)
    simulated = 10.0 * damped_pulse(np.arange(int(0.8 * fs)) / fs)
    onset = round(true_start_samples) + estimate_offset
    got = align(measured, simulated, fs, onset_index=onset, max_lag_s=0.05)
    assert got.start_time_s == pytest.approx(true_start_s, abs=1e-3)
    assert got.lag_s == pytest.approx(true_start_s - onset / fs, abs=1e-3)
    assert got.start_index == pytest.approx(onset + got.lag_samples)
    assert got.lag_s == pytest.approx(got.lag_samples / fs)
    assert not got.at_search_limit
    assert got.correlation > 0.9
    assert got.measured.shape == got.simulated.shape == got.time.shape
    assert got.measured.size == simulated.size
    assert np.array_equal(got.simulated, simulated)
    # the measured window starts at the aligned start: it matches the clean pulse there
    clean = 9.0 * damped_pulse(got.time + got.start_time_s - true_start_s)
    assert np.sqrt(np.mean((got.measured - clean) ** 2)) < 0.45


def test_align_noise_free_is_sub_sample_accurate() -> None:
    fs = 1000.0
    t = np.arange(3000) / fs
    true_start = 1.23456
    measured = damped_pulse(t - true_start)
    simulated = damped_pulse(np.arange(600) / fs)
    got = align(measured, simulated, fs, onset_index=1200, max_lag_s=0.1)
    assert got.start_time_s == pytest.approx(true_start, abs=2e-4)
    assert np.max(np.abs(got.measured - got.simulated)) < 0.05


def test_align_flags_lag_outside_search_range() -> None:
    fs = 1000.0
    t = np.arange(3000) / fs
    measured = damped_pulse(t - 1.5)
    simulated = damped_pulse(np.arange(500) / fs)
    got = align(measured, simulated, fs, onset_index=1400, max_lag_s=0.02)
    assert got.at_search_limit  # true lag +100 samples, searched only ±20
    assert abs(got.lag_samples) == 20


def test_align_shortens_window_at_end_of_record() -> None:
    fs = 1000.0
    measured = damped_pulse(np.arange(1000) / fs - 0.7)
    simulated = damped_pulse(np.arange(600) / fs)
    got = align(measured, simulated, fs, onset_index=700, max_lag_s=0.01)
    assert got.measured.size == got.simulated.size < 600
    assert got.start_index + got.measured.size - 1 <= measured.size - 1


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"onset_index": 5000, "max_lag_s": 0.01}, "onset_index"),
        ({"onset_index": -1, "max_lag_s": 0.01}, "onset_index"),
        ({"onset_index": 10, "max_lag_s": -0.01}, "max_lag_s"),
        ({"onset_index": 10, "max_lag_s": math.nan}, "max_lag_s"),
        ({"onset_index": 998, "max_lag_s": 0.0}, "fewer than 4"),
    ],
)
def test_align_bad_arguments(kwargs: dict, match: str) -> None:
    measured = damped_pulse(np.arange(1000) / 1000.0 - 0.3)
    simulated = damped_pulse(np.arange(300) / 1000.0)
    with pytest.raises(ProcessingError, match=match):
        align(measured, simulated, 1000.0, **kwargs)


def test_align_bad_signals() -> None:
    good = np.sin(np.arange(100.0))
    with pytest.raises(ProcessingError, match="constant"):
        align(good, np.ones(20), 100.0, onset_index=10, max_lag_s=0.05)
    with pytest.raises(ProcessingError, match="NaN"):
        align(np.r_[good, np.nan], good[:20], 100.0, onset_index=10, max_lag_s=0.05)
    with pytest.raises(ProcessingError, match="at least 4"):
        align(good, good[:2], 100.0, onset_index=10, max_lag_s=0.05)
    with pytest.raises(ProcessingError, match="fs"):
        align(good, good[:20], 0.0, onset_index=10, max_lag_s=0.05)


# --------------------------------------------------------------------------------------------
# repeated runs


def test_corridor_hand_values() -> None:
    band = corridor([[1.0, 2.0, 3.0], [3.0, 4.0, 7.0]], k=2.0)
    assert isinstance(band, Corridor)
    assert np.allclose(band.mean, [2.0, 3.0, 5.0])
    # ddof = 1: s = |a - b| / sqrt(2)
    assert np.allclose(band.std, [math.sqrt(2), math.sqrt(2), 2 * math.sqrt(2)])
    assert np.allclose(
        band.lower, [2 - 2 * math.sqrt(2), 3 - 2 * math.sqrt(2), 5 - 4 * math.sqrt(2)]
    )
    assert np.allclose(
        band.upper, [2 + 2 * math.sqrt(2), 3 + 2 * math.sqrt(2), 5 + 4 * math.sqrt(2)]
    )
    assert band.n_runs == 2
    assert band.k == 2.0
    # inside, on the edge (inclusive), outside
    sim = [2.0, 3 + 2 * math.sqrt(2), 100.0]
    assert band.fraction_inside(sim) == pytest.approx(2 / 3)
    assert fraction_inside(band, sim) == band.fraction_inside(sim)


def test_corridor_of_a_2d_array() -> None:
    x = np.arange(12.0).reshape(4, 3)
    band = corridor(x, k=1.0)
    assert np.allclose(band.std, np.std(x, axis=0, ddof=1))
    assert band.fraction_inside(band.mean) == 1.0


@pytest.mark.parametrize(
    ("histories", "match"),
    [
        ([[1.0, 2.0]], "at least 2"),
        ([[1.0, 2.0], [1.0]], "one non-empty length"),
        ([[1.0, math.nan], [1.0, 2.0]], "NaN"),
        ([[], []], "non-empty"),
    ],
)
def test_corridor_bad_input(histories: list, match: str) -> None:
    with pytest.raises(ProcessingError, match=match):
        corridor(histories)


def test_corridor_fraction_inside_bad_length() -> None:
    band = corridor([[1.0, 2.0], [2.0, 3.0]])
    with pytest.raises(ProcessingError, match="expected 2 samples"):
        band.fraction_inside([1.0, 2.0, 3.0])


def test_validation_uncertainty_hand_values() -> None:
    got = validation_uncertainty(11.0, [9.0, 10.0, 11.0], u_num=0.3, u_input=0.4)
    assert got.measured_mean == 10.0
    assert got.measured_std == pytest.approx(1.0)
    assert got.n == 3
    assert got.error == pytest.approx(1.0)
    assert got.u_d == pytest.approx(1 / math.sqrt(3))
    u_val = math.sqrt(0.09 + 0.16 + 1 / 3)
    assert got.u_val == pytest.approx(u_val)
    # Welch-Satterthwaite by hand: only u_D has finite dof (n - 1 = 2)
    nu = u_val**4 / ((1 / 3) ** 2 / 2)
    assert got.dof == pytest.approx(nu)
    k = stats.t.ppf(0.975, nu)
    assert got.k == pytest.approx(k)
    assert got.expanded == pytest.approx(k * u_val)
    assert got.within and got.verdict == "within"
    assert got.model_error_interval == pytest.approx((1 - k * u_val, 1 + k * u_val))
    far = validation_uncertainty(13.0, [9.0, 10.0, 11.0], u_num=0.3, u_input=0.4)
    assert not far.within and far.verdict == "exceeds"
    fixed = validation_uncertainty(12.0, [9.0, 10.0, 11.0], u_input=1.0, k=3.0)
    assert fixed.k == 3.0 and fixed.coverage is None and fixed.within


def test_two_repeats_are_inconclusive_with_the_t_factor_of_one_dof() -> None:
    """n = 2: one degree of freedom, k = t_0.975(1) = 12.71 (GUM Annex G), and whatever the
    numbers the V&V 20 verdict is inconclusive."""
    got = validation_uncertainty(5.0, [1.0, 1.1])
    assert got.dof == pytest.approx(1.0)
    assert got.k == pytest.approx(12.706204736174705)
    assert got.verdict == "inconclusive"


@given(
    u=st.lists(st.floats(1e-3, 10.0), min_size=1, max_size=4),
    nu=st.lists(st.floats(1.0, 50.0), min_size=4, max_size=4),
)
def test_effective_dof_bounds(u: list[float], nu: list[float]) -> None:
    """nu_eff lies between the smallest nu_i and their sum (GUM G.4), and equals nu for one
    term."""
    terms = list(zip(u, nu, strict=False))
    got = effective_dof(terms)
    assert min(n for _, n in terms) * (1 - 1e-12) <= got <= sum(n for _, n in terms) * (1 + 1e-12)
    assert effective_dof(terms[:1]) == pytest.approx(terms[0][1])


def test_exact_terms_give_the_normal_factor() -> None:
    got = validation_uncertainty(1.0, [1.0, 1.0, 1.0], u_input=0.1)  # u_D = 0
    assert math.isinf(got.dof)
    assert got.k == pytest.approx(stats.norm.ppf(0.975))


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((1.0, [1.0]), {}, "at least 2"),
        ((math.nan, [1.0, 2.0]), {}, "NaN"),
        ((1.0, [1.0, math.inf]), {}, "NaN"),
        ((1.0, [1.0, 2.0]), {"u_num": -0.1}, "u_num"),
        ((1.0, [1.0, 2.0]), {"u_input": math.nan}, "u_input"),
        ((1.0, [1.0, 2.0]), {"k": -1.0}, "k must"),
        ((1.0, [1.0, 2.0]), {"coverage": 1.0}, "coverage"),
        ((1.0, [1.0, 2.0]), {"dof_input": 0.0}, "dof_input"),
    ],
)
def test_validation_uncertainty_bad_input(args: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(ProcessingError, match=match):
        validation_uncertainty(*args, **kwargs)
