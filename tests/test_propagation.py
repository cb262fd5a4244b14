"""validate.propagation against closed forms: linear models, correlations, distributions,
a nonlinear response, first-order Sobol' indices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from validate.errors import ProcessingError
from validate.propagation import (
    NONLINEAR_TOLERANCE,
    UncertainInput,
    first_order_indices,
    propagate,
    sensitivity_coefficients,
)


def _inputs(*spec: tuple[str, float, float, str]) -> list[UncertainInput]:
    return [UncertainInput(name=n, label=n, unit="", value=v, u=u, dist=d) for n, v, u, d in spec]  # type: ignore[arg-type]


def test_linear_model_both_methods_give_the_closed_form() -> None:
    a = np.array([2.0, -3.0, 0.5])
    inputs = _inputs(
        ("x1", 1.0, 0.1, "normal"), ("x2", 5.0, 0.2, "normal"), ("x3", 2.0, 1.0, "normal")
    )
    expected = math.sqrt(sum((ai * p.u) ** 2 for ai, p in zip(a, inputs, strict=True)))
    (out,) = propagate(lambda x: x @ a, inputs, ["S"])
    assert out.nominal == pytest.approx(float(a @ [1.0, 5.0, 2.0]))
    assert out.u_first_order == pytest.approx(expected, rel=1e-9)
    assert out.u_sampling == pytest.approx(expected, rel=0.02)
    assert not out.nonlinear and out.settled and not out.warnings
    assert [b.sensitivity for b in out.budget] == pytest.approx(list(a), rel=1e-9)
    assert [b.contribution for b in out.budget] == pytest.approx([0.2, 0.6, 0.5])
    assert sum(b.share for b in out.budget) == pytest.approx(1.0)
    # additive model: the first-order Sobol' index is the variance share
    for b in out.budget:
        assert b.sobol_first == pytest.approx(b.share, abs=0.1)


def test_correlated_inputs_follow_the_law_of_propagation() -> None:
    inputs = _inputs(("x1", 0.0, 1.0, "normal"), ("x2", 0.0, 2.0, "normal"))
    rho = -0.6
    corr = np.array([[1.0, rho], [rho, 1.0]])
    expected = math.sqrt(1.0 + 4.0 + 2 * rho * 1.0 * 2.0)  # GUM eq. (13)
    (out,) = propagate(lambda x: x[:, 0] + x[:, 1], inputs, ["S"], correlation=corr)
    assert out.u_first_order == pytest.approx(expected, rel=1e-9)
    assert out.u_sampling == pytest.approx(expected, rel=0.03)


@pytest.mark.parametrize("relative", [0.05, 0.5, 0.9])
@pytest.mark.parametrize("dist", ["normal", "uniform", "lognormal"])
def test_each_distribution_has_the_declared_standard_uncertainty(dist: str, relative) -> None:
    """Mean ``value``, standard deviation ``u``, whatever the distribution. Was: a lognormal
    had its median at the value and a standard deviation u sqrt(1 + (u/x)^2): 35 % above the
    declared u at 90 %, and a linear model flagged nonlinear (the tester's identity model)."""
    (p,) = _inputs(("x", 10.0, 10.0 * relative, dist))
    z = np.random.default_rng(2).standard_normal(400_000)
    values = p.from_standard_normal(z)
    assert values.mean() == pytest.approx(10.0, rel=5e-3)
    assert values.std() == pytest.approx(10.0 * relative, rel=1e-2)
    if dist == "lognormal":
        assert np.all(values > 0)
    if dist == "uniform":
        half = math.sqrt(3) * 10.0 * relative
        assert values.min() > 10 - half and values.max() < 10 + half
    if relative == 0.05:  # the sampling estimate of u on a linear model, and no flag
        (out,) = propagate(lambda x: x[:, 0], [p], ["S"], n_start=1024, n_max=1024)
        assert out.u_sampling == pytest.approx(0.5, rel=0.01) and not out.nonlinear


def test_a_nonlinear_response_is_flagged() -> None:
    """S = x² at x = 0: the first-order estimate is 0, the sampling one 2^{1/2} u²."""
    inputs = _inputs(("x", 0.0, 0.3, "normal"))
    (out,) = propagate(lambda x: x[:, 0] ** 2, inputs, ["S"])
    assert out.u_first_order == pytest.approx(0.0, abs=1e-12)
    assert out.u_sampling == pytest.approx(math.sqrt(2) * 0.09, rel=0.15)  # a heavy tail
    assert out.nonlinear
    assert any(f"{100 * NONLINEAR_TOLERANCE:.0f} %" in w for w in out.warnings)


def test_sampling_doubles_until_it_settles_and_says_when_it_does_not() -> None:
    inputs = _inputs(("x", 0.0, 1.0, "normal"), ("y", 0.0, 1.0, "normal"))
    (smooth,) = propagate(lambda x: x[:, 0] + 0.1 * x[:, 1], inputs, ["S"])
    assert smooth.settled and smooth.samples in (64, 128)
    (rough,) = propagate(
        lambda x: np.sign(np.sin(40 * x[:, 0])), inputs, ["S"], rel_tol=1e-6, n_max=256
    )
    assert not rough.settled and rough.samples == 256
    assert "still moved" in rough.warnings[0]


def test_several_outputs_and_the_budget_keeps_only_what_each_depends_on() -> None:
    inputs = _inputs(("a", 1.0, 0.1, "normal"), ("b", 1.0, 0.1, "normal"))
    s1, s2 = propagate(lambda x: np.column_stack([x[:, 0], 3 * x[:, 1]]), inputs, ["S1", "S2"])
    assert [b.name for b in s1.budget] == ["a"] and [b.name for b in s2.budget] == ["b"]
    assert s2.u_first_order == pytest.approx(0.3)


def test_sensitivities_are_central_differences() -> None:
    inputs = _inputs(("x", 2.0, 0.5, "normal"))
    nominal, c = sensitivity_coefficients(lambda x: x**3, inputs)
    h = 0.05
    assert nominal[0] == pytest.approx(8.0)
    assert c[0, 0] == pytest.approx(((2 + h) ** 3 - (2 - h) ** 3) / (2 * h))


def test_same_seed_same_numbers() -> None:
    inputs = _inputs(("x", 1.0, 0.2, "normal"), ("y", 1.0, 0.2, "uniform"))
    f = lambda x: np.exp(x[:, 0]) * x[:, 1]  # noqa: E731
    first, again = propagate(f, inputs, ["S"])[0], propagate(f, inputs, ["S"])[0]
    assert first.u_sampling == again.u_sampling


def test_first_order_indices_of_a_product_and_of_noise() -> None:
    rng = np.random.default_rng(3)
    x = rng.standard_normal((4096, 3))
    y = x[:, 0] + 2 * x[:, 1]  # x3 does nothing
    s = first_order_indices(x, y)
    assert s == pytest.approx([0.2, 0.8, 0.0], abs=0.04)
    assert np.isnan(first_order_indices(x, np.ones(4096))).all()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"correlation": np.array([[1.0, 2.0], [2.0, 1.0]])}, "not positive definite"),
        ({"correlation": np.eye(3)}, "symmetric"),
    ],
)
def test_bad_correlations_are_refused(kwargs: dict, match: str) -> None:
    inputs = _inputs(("x", 1.0, 0.1, "normal"), ("y", 1.0, 0.1, "normal"))
    with pytest.raises(ProcessingError, match=match):
        propagate(lambda x: x.sum(axis=1), inputs, ["S"], **kwargs)


def test_a_model_returning_nan_or_bad_inputs_are_refused() -> None:
    inputs = _inputs(("x", 1.0, 0.1, "normal"))
    with pytest.raises(ProcessingError, match="NaN or inf"):
        propagate(lambda x: np.full(x.shape[0], np.nan), inputs, ["S"])
    with pytest.raises(ProcessingError, match="no uncertain inputs"):
        propagate(lambda x: x, [], ["S"])
    with pytest.raises(ProcessingError, match="u > 0"):
        UncertainInput(name="x", label="x", unit="", value=1.0, u=0.0)
    with pytest.raises(ProcessingError, match="lognormal needs a value > 0"):
        UncertainInput(name="x", label="x", unit="", value=-1.0, u=0.1, dist="lognormal")


def test_the_coverage_factor_is_the_normal_quantile():
    from scipy import stats

    from validate.propagation import INPUT_COVERAGE_FACTOR

    assert float(stats.norm.ppf(0.975)) == INPUT_COVERAGE_FACTOR


def test_the_sobol_indices_of_an_additive_model_are_its_variance_shares() -> None:
    """Was: the estimator's correction for iid draws, applied to propagate's scrambled Sobol'
    points, took ~0.1 off each index at N = 64: 0.308, 0.308, 0.308, 0.077 read 0.21, 0.20,
    0.20, 0.00 (the tester's four-input model). Over seeds they are now unbiased."""
    a = np.array([1.0, 1.0, 1.0, 0.5])
    exact = a**2 / np.sum(a**2)
    inputs = _inputs(*((f"x{k}", 0.0, 1.0, "normal") for k in range(4)))
    found = []
    for seed in range(40):
        (out,) = propagate(lambda x: x @ a, inputs, ["S"], seed=seed, n_start=64, n_max=64)
        found.append([b.sobol_first for b in out.budget])
    mean = np.mean(found, axis=0)
    np.testing.assert_allclose(mean, exact, atol=0.03)
    assert np.all(mean > 0.05)
