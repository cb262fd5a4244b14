"""Propagation of input uncertainty through a model after ASME V&V 20-2009, section 4.

A model output S = f(x) depends on uncertain inputs x_1 … x_d (masses, stiffnesses, the speed,
the bump's height). Two estimates of its standard uncertainty u_input are made and both are
reported, as the standard recommends:

* **Sensitivity coefficients** (V&V 20 4.3, GUM 5.1.2): central differences
  :math:`c_i = (f(x + h_i e_i) - f(x - h_i e_i)) / 2h_i` with :math:`h_i = 0.1\\,u(x_i)`, then
  :math:`u_{input}^2 = \\sum_{ij} c_i c_j r_{ij} u(x_i) u(x_j)` (the law of propagation of
  uncertainty, first order). Each input's contribution is :math:`|c_i| u(x_i)`.
* **Sampling** (V&V 20 4.4, GUM Supplement 1): scrambled Sobol' points (seeded,
  :class:`scipy.stats.qmc.Sobol`) mapped to each input's distribution, correlated through a
  Gaussian copula when a correlation matrix is given; the sample standard deviation of S is
  u_input. N starts at :data:`SAMPLES_START` and doubles until two successive estimates
  agree to ``rel_tol`` (:data:`SETTLE_TOLERANCE`, 5 %), at most :data:`SAMPLES_MAX`.

The sampling result is the one used for u_val (it holds for a nonlinear response); where the
two disagree by more than :data:`NONLINEAR_TOLERANCE` (20 %) a warning says the response is
nonlinear over the inputs' range. From the same samples, each input's first-order Sobol' index
:math:`S_i = \\mathrm{Var}(E[S\\mid x_i]) / \\mathrm{Var}(S)` is estimated by binning
(the correlation ratio, a "given data" estimator: no further model runs).

``f`` takes a batch: an ``(N, d)`` array of input rows (physical units) and returns an
``(N, m)`` array of m outputs, so a vectorised model evaluates the whole design at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from validate.errors import ProcessingError

if TYPE_CHECKING:
    from scipy.stats import qmc
# scipy.stats is imported where it is used: it costs ~0.5 s, and the manifest's checks (so
# `validate status`) import this module

FloatArray = NDArray[np.float64]

__all__ = [
    "DISTRIBUTIONS",
    "INPUT_COVERAGE_FACTOR",
    "NONLINEAR_TOLERANCE",
    "SAMPLES_MAX",
    "SAMPLES_START",
    "SETTLE_TOLERANCE",
    "STEP_FRACTION",
    "BudgetRow",
    "Distribution",
    "Model",
    "OutputUncertainty",
    "UncertainInput",
    "first_order_indices",
    "propagate",
    "sensitivity_coefficients",
]

Distribution = Literal["normal", "uniform", "lognormal"]
DISTRIBUTIONS: tuple[Distribution, ...] = ("normal", "uniform", "lognormal")
"""Distributions an input may be given (``normal`` by default)."""

SAMPLES_START = 32
"""Sampling starts with this many Sobol' points (a power of two) and doubles."""

SAMPLES_MAX = 1024
"""Sampling stops here even when the estimate has not settled (said in a warning)."""

NONLINEAR_TOLERANCE = 0.20
"""First-order and sampling estimates of u_input farther apart than this (relative to the
sampling one): the response is nonlinear over the inputs' range, a warning says so."""

SETTLE_TOLERANCE = 0.05
"""Sampling stops when a doubling of N moves every output's u_input by at most this fraction."""

INPUT_COVERAGE_FACTOR = 1.959963984540054
"""k of the 95 % band of the model's output alone (u_input is a Type B estimate: ν = ∞):
``scipy.stats.norm.ppf(0.975)``, to the last bit (tested)."""

STEP_FRACTION = 0.1
"""Central-difference step as a fraction of each input's standard uncertainty."""


@dataclass(frozen=True, kw_only=True)
class UncertainInput:
    """One uncertain input of the model.

    Attributes
    ----------
    name : str
        Key (``suspension_damping``, ``height``, ``speed:v20a``).
    label : str
        What it is, for the report (``suspension damping b_s``).
    unit : str
        Unit of ``value`` and ``u`` (SI, km/h for a speed).
    value : float
        Best estimate: the value the nominal simulation uses.
    u : float
        Standard uncertainty, > 0, in ``unit``.
    dist : {"normal", "uniform", "lognormal"}
        ``normal``: mean ``value``, standard deviation ``u``. ``uniform``: the interval
        ``value ± √3·u`` (standard deviation u). ``lognormal``: ``ln x`` normal with
        :math:`\\sigma_{\\ln} = \\sqrt{\\ln(1 + (u/value)^2)}` and median
        :math:`value / \\sqrt{1 + (u/value)^2}`, so that its mean is ``value`` and its
        standard deviation ``u`` (was: median ``value``, standard deviation
        :math:`u\\sqrt{1 + (u/value)^2}`, 35 % above u at u/value = 90 %), for a positive
        quantity known to a relative accuracy.
    source : str
        Where ``u`` comes from (``declared``, ``declared 10%``, ``axle-hit fit``,
        ``calibration``).
    """

    name: str
    label: str
    unit: str
    value: float
    u: float
    dist: Distribution = "normal"
    source: str = "declared"
    median: bool = False
    """A ``lognormal`` about its median ``value`` (a log-parameter fit's σ_ln about the fitted
    value, ``u = value·sqrt(exp(σ_ln²) − 1)``); else its mean is ``value`` and its standard
    deviation ``u``."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.value) and math.isfinite(self.u) and self.u > 0):
            msg = f"uncertain input {self.name}: expected a finite value and u > 0, found {self}"
            raise ProcessingError(msg)
        if self.dist not in DISTRIBUTIONS:
            msg = f"uncertain input {self.name}: dist {self.dist!r} is not one of {DISTRIBUTIONS}"
            raise ProcessingError(msg)
        if self.dist == "lognormal" and self.value <= 0:
            msg = f"uncertain input {self.name}: a lognormal needs a value > 0, found {self.value}"
            raise ProcessingError(msg)

    @property
    def sigma_ln(self) -> float:
        """σ of ``ln x`` for ``lognormal``: :math:`\\sqrt{\\ln(1 + (u/value)^2)}`."""
        return math.sqrt(math.log1p((self.u / self.value) ** 2))

    def from_standard_normal(self, z: FloatArray) -> FloatArray:
        """Values of this input for standard-normal scores ``z`` (the inverse-CDF mapping)."""
        if self.dist == "normal":
            return self.value + self.u * z
        if self.dist == "uniform":
            from scipy import stats

            return self.value + math.sqrt(3.0) * self.u * (2.0 * stats.norm.cdf(z) - 1.0)
        centre = (
            self.value if self.median else self.value / math.sqrt(1 + (self.u / self.value) ** 2)
        )
        return centre * np.exp(self.sigma_ln * z)


@dataclass(frozen=True, kw_only=True)
class BudgetRow:
    """One input's line in the uncertainty budget of one output.

    Attributes
    ----------
    name, label, unit, value, u, dist, source
        As :class:`UncertainInput`.
    sensitivity : float
        :math:`c_i = \\partial S / \\partial x_i` (output unit per input unit).
    contribution : float
        :math:`|c_i|\\,u(x_i)`, in the output's unit.
    share : float
        :math:`c_i^2 u_i^2 / \\sum_k c_k^2 u_k^2`: the input's share of the first-order
        variance (correlation terms left out of the shares).
    sobol_first : float or None
        First-order Sobol' index from the samples (None when the output does not vary).
    """

    name: str
    label: str
    unit: str
    value: float
    u: float
    dist: str
    source: str
    sensitivity: float
    contribution: float
    share: float
    sobol_first: float | None


@dataclass(frozen=True, kw_only=True)
class OutputUncertainty:
    """The input uncertainty of one model output, by both methods of V&V 20 section 4.

    Attributes
    ----------
    output : str
        Name of the output.
    nominal : float
        f at the best estimates.
    u_first_order : float
        From the sensitivity coefficients (with the correlations).
    u_sampling : float
        Sample standard deviation over ``samples`` Sobol' points.
    u_input : float
        The one used for u_val: ``u_sampling``.
    samples : int
        N of the sampling estimate.
    settled : bool
        The last doubling changed the estimate by at most the tolerance.
    change : float
        Relative change of the sampling estimate over the last doubling.
    nonlinear : bool
        ``|u_first_order − u_sampling| > NONLINEAR_TOLERANCE · u_sampling``.
    budget : tuple of BudgetRow
        One row per input the output depends on (a non-zero sensitivity).
    warnings : tuple of str
        Not settled, nonlinear.
    """

    output: str
    nominal: float
    u_first_order: float
    u_sampling: float
    u_input: float
    samples: int
    settled: bool
    change: float
    nonlinear: bool
    budget: tuple[BudgetRow, ...]
    warnings: tuple[str, ...]


Model = Callable[[FloatArray], FloatArray]
"""A batched model: ``(N, d)`` input rows → ``(N, m)`` outputs."""


def _evaluate(f: Model, x: FloatArray, m: int | None = None) -> FloatArray:
    y = np.asarray(f(x), dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    if y.shape[0] != x.shape[0] or (m is not None and y.shape[1] != m):
        msg = f"propagate: the model returned shape {y.shape} for {x.shape[0]} input rows"
        raise ProcessingError(msg)
    if not np.all(np.isfinite(y)):
        msg = "propagate: the model returned NaN or inf for some inputs"
        raise ProcessingError(msg)
    return y


def sensitivity_coefficients(
    f: Model, inputs: Sequence[UncertainInput], *, step_fraction: float = STEP_FRACTION
) -> tuple[FloatArray, FloatArray]:
    """Nominal outputs and first-order sensitivity coefficients by central differences.

    Parameters
    ----------
    f : callable
        Batched model, ``(N, d) -> (N, m)``.
    inputs : sequence of UncertainInput
        The d inputs, in the column order of ``f``.
    step_fraction : float
        :math:`h_i = \\text{step\\_fraction} \\cdot u(x_i)`.

    Returns
    -------
    nominal : ndarray, shape (m,)
        :math:`f(x_0)`.
    c : ndarray, shape (m, d)
        :math:`c_{ki} = (f_k(x_0 + h_i e_i) - f_k(x_0 - h_i e_i)) / (2 h_i)`, one batch of
        2d + 1 model rows.
    """
    x0 = np.array([p.value for p in inputs], dtype=np.float64)
    d = x0.size
    h = step_fraction * np.array([p.u for p in inputs], dtype=np.float64)
    rows = np.tile(x0, (2 * d + 1, 1))
    for i in range(d):
        rows[1 + 2 * i, i] += h[i]
        rows[2 + 2 * i, i] -= h[i]
    y = _evaluate(f, rows)
    c = (y[1::2] - y[2::2]).T / (2.0 * h)
    return y[0], c


def _scores(sampler: qmc.Sobol, n: int, chol: NDArray[np.floating[Any]] | None) -> FloatArray:
    from scipy import stats

    q = np.clip(sampler.random(n), 1e-12, 1.0 - 1e-12)
    z = np.asarray(stats.norm.ppf(q), dtype=np.float64)
    return z if chol is None else z @ chol.T


def _values(inputs: Sequence[UncertainInput], z: FloatArray) -> FloatArray:
    return np.column_stack([p.from_standard_normal(z[:, i]) for i, p in enumerate(inputs)])


def first_order_indices(
    x: FloatArray, y: FloatArray, *, bins: int | None = None, iid: bool = True
) -> FloatArray:
    """First-order Sobol' indices from given samples (the binned correlation ratio).

    Parameters
    ----------
    x : ndarray, shape (N, d)
        Input samples.
    y : ndarray, shape (N,)
        Output samples.
    bins : int, optional
        Equal-count bins per input; default :math:`\\max(4, \\lfloor\\sqrt N\\rfloor)`.
    iid : bool
        The samples are independent draws: the between-bin variance's bias is removed. For
        scrambled Sobol' points (``iid=False``, as :func:`propagate` draws) the bins are
        stratified already and the raw ratio is the estimate: the correction, made for iid
        draws, took 0.1 off every index at N = 64 (an additive model's 0.308 read 0.21, its
        0.077 read 0; measured over 100 seeds, the raw ratio gives 0.29-0.31 and 0.08).

    Returns
    -------
    ndarray, shape (d,)
        :math:`\\hat S_i = \\sum_b n_b(\\bar y_b - \\bar y)^2 / \\sum_j (y_j - \\bar y)^2`,
        with ``iid`` the bias of the between-bin variance removed,
        :math:`\\hat S_i - (B-1)/(N-B)\\,(1 - \\hat S_i)`, clipped to [0, 1]; NaN when y is
        constant.

    References
    ----------
    .. [1] E. Plischke, "An effective algorithm for computing global sensitivity indices
       (EASI)", Reliability Engineering & System Safety 95 (2010) 354-360.
    """
    n, d = x.shape
    total = float(np.sum((y - y.mean()) ** 2))
    if total <= 0:
        return np.full(d, np.nan)
    b = bins or max(4, math.isqrt(n))
    out = np.empty(d)
    for i in range(d):
        groups = np.array_split(y[np.argsort(x[:, i], kind="stable")], b)
        between = sum(g.size * (g.mean() - y.mean()) ** 2 for g in groups)
        s = between / total
        if iid:
            s -= (b - 1) / (n - b) * (1.0 - s)
        out[i] = min(1.0, max(0.0, s))
    return out


def propagate(
    f: Model,
    inputs: Sequence[UncertainInput],
    outputs: Sequence[str],
    *,
    correlation: FloatArray | None = None,
    seed: int = 20,
    rel_tol: float = SETTLE_TOLERANCE,
    n_start: int = SAMPLES_START,
    n_max: int = SAMPLES_MAX,
) -> tuple[OutputUncertainty, ...]:
    """u_input of every output of a batched model, by sensitivities and by sampling.

    Parameters
    ----------
    f : callable
        Batched model, ``(N, d) -> (N, m)``, columns in the order of ``inputs``.
    inputs : sequence of UncertainInput
        The d uncertain inputs.
    outputs : sequence of str
        Names of the m outputs.
    correlation : ndarray, optional
        (d, d) correlation matrix of the inputs (identity when None), applied to the normal
        scores (a Gaussian copula): exact for normal and lognormal inputs.
    seed : int
        Seed of the scrambled Sobol' sequence: the same inputs give the same numbers.
    rel_tol : float
        Stop doubling N when the estimate of every output moved by at most this fraction.
    n_start, n_max : int
        First and largest N (powers of two).

    Returns
    -------
    tuple of OutputUncertainty
        One per output, in order.

    Raises
    ------
    ProcessingError
        No inputs, a correlation matrix of the wrong shape or not positive definite, or a
        model that returns NaN, inf or the wrong shape.
    """
    if not inputs:
        msg = "propagate: no uncertain inputs"
        raise ProcessingError(msg)
    d = len(inputs)
    chol = None
    r = np.eye(d)
    if correlation is not None:
        r = np.asarray(correlation, dtype=np.float64)
        if r.shape != (d, d) or not np.allclose(r, r.T) or not np.allclose(np.diag(r), 1.0):
            msg = (
                f"propagate: the correlation matrix must be symmetric ({d}x{d}) with unit diagonal"
            )
            raise ProcessingError(msg)
        try:
            chol = np.linalg.cholesky(r)
        except np.linalg.LinAlgError:
            msg = "propagate: the correlation matrix is not positive definite"
            raise ProcessingError(msg) from None
    nominal, c = sensitivity_coefficients(f, inputs)
    m = nominal.size
    if len(outputs) != m:
        msg = f"propagate: {len(outputs)} output names for {m} model outputs"
        raise ProcessingError(msg)
    u = np.array([p.u for p in inputs])
    cu = c * u
    u_first = np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", cu, r, cu), 0.0))

    from scipy.stats import qmc

    sampler = qmc.Sobol(d, scramble=True, seed=seed)
    z = _scores(sampler, n_start, chol)
    x = _values(inputs, z)
    y = _evaluate(f, x, m)
    previous = y.std(axis=0, ddof=1)
    change = np.full(m, np.inf)
    while x.shape[0] < n_max:
        z_new = _scores(sampler, x.shape[0], chol)
        x_new = _values(inputs, z_new)
        x = np.vstack([x, x_new])
        y = np.vstack([y, _evaluate(f, x_new, m)])
        current = y.std(axis=0, ddof=1)
        scale = np.where(current > 0, current, 1.0)
        change = np.abs(current - previous) / scale
        previous = current
        if np.all(change <= rel_tol):
            break
    u_sample = y.std(axis=0, ddof=1)
    results = []
    for k, name in enumerate(outputs):
        sobol = first_order_indices(x, y[:, k], iid=False)  # scrambled Sobol' points
        variance = cu[k] ** 2
        total = float(variance.sum())
        budget = tuple(
            BudgetRow(
                name=p.name,
                label=p.label,
                unit=p.unit,
                value=p.value,
                u=p.u,
                dist=p.dist,
                source=p.source,
                sensitivity=float(c[k, i]),
                contribution=float(abs(cu[k, i])),
                share=float(variance[i] / total) if total > 0 else 0.0,
                sobol_first=None if math.isnan(sobol[i]) else float(sobol[i]),
            )
            for i, p in enumerate(inputs)
            if c[k, i] != 0
        )
        u_s, u_f = float(u_sample[k]), float(u_first[k])
        nonlinear = abs(u_f - u_s) > NONLINEAR_TOLERANCE * u_s if u_s > 0 else u_f > 0
        settled = bool(change[k] <= rel_tol)
        warnings = []
        if not settled:
            warnings.append(
                f"{name}: the sampling estimate of u_input still moved by "
                f"{100 * change[k]:.0f} % at N = {x.shape[0]} (limit {100 * rel_tol:.0f} %)"
            )
        if nonlinear:
            warnings.append(
                f"{name}: first-order u_input {u_f:.3g} and sampling u_input {u_s:.3g} differ "
                f"by more than {100 * NONLINEAR_TOLERANCE:.0f} %: the response is nonlinear "
                "over the inputs' range (the sampling value is used)"
            )
        results.append(
            OutputUncertainty(
                output=name,
                nominal=float(nominal[k]),
                u_first_order=u_f,
                u_sampling=u_s,
                u_input=u_s,
                samples=int(x.shape[0]),
                settled=settled,
                change=float(change[k]),
                nonlinear=bool(nonlinear),
                budget=budget,
                warnings=tuple(warnings),
            )
        )
    return tuple(results)
