"""Modal identification from a free decay, and the model's modes.

Pure functions on arrays:

- :func:`identify_modes`: natural frequency, damping ratio, amplitude and phase of the
  damped sinusoids in a free decay (matrix pencil, then a variable-projection least-squares
  refinement);
- :func:`model_modes`: the same quantities from the eigenvalues of a state matrix.

The spectra of a whole transient (rectangular window) are in :mod:`validate.spectra`.

References
----------
Y. Hua, T. K. Sarkar, "Matrix pencil method for estimating parameters of exponentially
damped/undamped sinusoids in noise", IEEE Trans. Acoust., Speech, Signal Process. 38(5)
(1990) 814-824.
T. K. Sarkar, O. Pereira, "Using the matrix pencil method to estimate the parameters of a
sum of complex exponentials", IEEE Antennas Propag. Mag. 37(1) (1995) 48-55.
G. H. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection method
and its applications", Inverse Problems 19(2) (2003) R1-R26.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import optimize as spo
from scipy import signal as sps

from validate.errors import ProcessingError
from validate.model import StateSpace
from validate.processing import check_array, check_fs, check_number, time_to_index

__all__ = [
    "ModalFit",
    "Mode",
    "identify_modes",
    "model_modes",
]

FloatArray = NDArray[np.float64]

_PENCIL_OVERSAMPLING = 10.0
"""The pencil stage runs at about this many times ``fmax`` (decimated, anti-aliased)."""
_PENCIL_MAX_SAMPLES = 4000
"""Longest decimated record the pencil stage uses (about 13 s at 300 Hz)."""
_PENCIL_MAX_L = 300
"""Largest pencil parameter L (columns of the Hankel matrix)."""
_EXTRA_ORDERS = (0, 2, 4, 8)
"""Extra pencil orders tried as starting points (noise, out-of-band content)."""


@dataclass(frozen=True, kw_only=True)
class Mode:
    """One mode: ``A exp(-ζ ω_n t) cos(ω_d t + φ)``, ``ω_d = ω_n sqrt(1 - ζ²)``.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency ``f_n = ω_n / 2π``, Hz.
    damping_ratio : float
        Viscous damping ratio ζ (0 undamped, 1 critical).
    amplitude : float or None
        Amplitude A at the start of the fitted window, in the signal's unit; None for a
        model mode (an eigenvalue has no amplitude).
    phase : float or None
        Phase φ at the start of the fitted window, rad in (-π, π]; None for a model mode.
    """

    frequency_hz: float
    damping_ratio: float
    amplitude: float | None = None
    phase: float | None = None

    @property
    def damped_frequency_hz(self) -> float:
        """Damped natural frequency ``f_d = f_n sqrt(1 - ζ²)``, Hz."""
        return self.frequency_hz * math.sqrt(max(0.0, 1.0 - self.damping_ratio**2))

    @property
    def decay_rate(self) -> float:
        """Decay rate ``σ = ζ ω_n``, 1/s: the envelope is ``exp(-σ t)``."""
        return self.damping_ratio * 2.0 * math.pi * self.frequency_hz


@dataclass(frozen=True, kw_only=True)
class ModalFit:
    """Modes identified from a free decay.

    Attributes
    ----------
    modes : tuple of Mode
        The modes inside ``[fmin, fmax]`` with ζ < 1, sorted by frequency (may hold fewer
        than asked for: none, if nothing oscillates in the band).
    residual_rms : float
        ``rms(x - fit) / rms(x)`` over the fitted window (0: a perfect fit; about 10^(-SNR/20)
        for a correct fit to a signal with white noise).
    start, end : float
        The fitted window ``[start, end)`` in the signal's time base, s.
    n_samples : int
        Samples in the window.
    nuisance_rates : tuple of float
        Decay rates (1/s) of the real exponentials fitted alongside (``n_real``); 0 is an
        offset.
    method : str
        How the fit was made, for the processing history.
    """

    modes: tuple[Mode, ...]
    residual_rms: float
    start: float
    end: float
    n_samples: int
    nuisance_rates: tuple[float, ...]
    method: str


# --------------------------------------------------------------------------------------------
# identification
# --------------------------------------------------------------------------------------------
def identify_modes(
    x: Any,
    fs: float,
    *,
    n_modes: int = 2,
    start: float | None = None,
    end: float | None = None,
    t0: float = 0.0,
    fmin: float = 0.3,
    fmax: float = 30.0,
    n_real: int = 0,
) -> ModalFit:
    """Fit a sum of exponentially damped sinusoids to a free decay.

    Parameters
    ----------
    x : array_like
        Samples, e.g. the sprung acceleration in m/s².
    fs : float
        Sampling frequency, Hz.
    n_modes : int
        Number of damped sinusoids (1 to 8): 2 for a quarter car's body and wheel-hop modes.
    start, end : float, optional
        Window ``[start, end)`` in the time base ``t = t0 + i/fs``. ``start`` defaults to the
        largest peak ``argmax |x|``; after a bump, give the time the wheel leaves it (the
        response is free only then). ``end`` defaults to the end of the signal.
    t0 : float
        Time of the first sample, s.
    fmin, fmax : float
        Band of natural frequencies reported, Hz, ``0 <= fmin < fmax < fs/2``. ``fmax`` also
        sets the rate of the pencil stage (about ``10 fmax``).
    n_real : int
        Real exponentials ``B exp(-σ t)`` fitted alongside and not reported (0 to 4): 1 for
        an AC-coupled sensor, whose high-pass adds a real pole, or for an offset (σ = 0).

    Returns
    -------
    ModalFit

    Raises
    ------
    ProcessingError
        Non-finite samples, ``fs <= 0``, a bad ``n_modes``, ``n_real`` or band, a window
        outside the signal, or a window too short for the model (fewer than ``8 M`` samples
        at the pencil rate, ``M = 2 n_modes + n_real``).

    Notes
    -----
    The model, with t from the window's start, is

    .. math:: x(t) = \\sum_k A_k e^{-ζ_k ω_k t} \\cos(ω_{d,k} t + φ_k)
              + \\sum_j B_j e^{-σ_j t}, \\qquad ω_{d,k} = ω_k \\sqrt{1 - ζ_k^2}.

    1. *Matrix pencil* (Hua & Sarkar 1990) for the poles. The window is low-passed (linear-
       phase FIR, ``scipy.signal.firwin``) and decimated by ``q = floor(fs / 10 fmax)``. With
       ``y_n`` the decimated samples and the Hankel matrix ``Y[i, j] = y_{i+j}`` (L + 1
       columns, ``L = min(N/3, 300)``), keep its first M right singular vectors (the
       dominant eigenvectors of ``Y^T Y``) as ``V``; with ``V_1`` its rows 0..L-1 and
       ``V_2`` rows 1..L, the eigenvalues of ``V_1^+ V_2`` are the poles
       ``z_i = exp(s_i q / fs)``. Amplitudes follow by linear least squares on the
       Vandermonde matrix ``z_i^n``; the ``n_modes`` complex pairs in the band (and the
       ``n_real`` real poles) of largest energy ``|c_i|^2 Σ_n |z_i|^{2n}`` are kept. The
       pencil is run with ``M = 2 n_modes + n_real + e`` singular values, ``e`` in
       0, 2, 4, 8 (extra order absorbs noise and out-of-band content).
    2. *Variable projection* (Golub & Pereyra 2003) on the full-rate window, from each of
       those starting points: for decay rates ``σ_k = ζ_k ω_k`` and damped frequencies
       ``ω_{d,k}`` the amplitudes ``a_k = A_k cos φ_k``, ``b_k = -A_k sin φ_k`` (and ``B_j``)
       solve a linear least-squares problem on the basis ``e^{-σ t} cos ω_d t``,
       ``e^{-σ t} sin ω_d t`` (``e^{-σ_j t}``), and ``scipy.optimize.least_squares``
       minimises the projected residual over ``σ_k >= 0``, ``ω_{d,k} > 0``. The start with
       the smallest residual is kept (starts within 0.1 % of one already refined are
       skipped). The iterations stop using samples once the slowest mode has decayed by
       e^-15 (130 dB); the amplitudes and the residual are over the whole window.

    Then ``ω_k = sqrt(σ_k^2 + ω_{d,k}^2)``, ``ζ_k = σ_k / ω_k``, ``A_k = hypot(a_k, b_k)``,
    ``φ_k = atan2(-b_k, a_k)``; modes with ``f_n`` outside ``[fmin, fmax]`` or ζ >= 1 are
    dropped, and so is a mode of numerically zero amplitude (below 1e-9 max|x|: the signal
    holds fewer modes than asked for).

    The least-squares estimate is the maximum-likelihood one for white Gaussian noise. A
    weak mode (the wheel hop in a body acceleration) is identified less precisely than a
    strong one: compare its amplitude with ``residual_rms``.
    """
    arr = check_array(x, "identify modes")
    fs = check_fs(fs, "identify modes fs")
    n_modes = _check_count(n_modes, "identify modes n_modes", 1, 8)
    n_real = _check_count(n_real, "identify modes n_real", 0, 4)
    fmin = check_number(fmin, "identify modes fmin")
    fmax = check_number(fmax, "identify modes fmax")
    if not 0.0 <= fmin < fmax < fs / 2.0:
        msg = (
            f"identify modes: expected 0 <= fmin < fmax < fs/2 = {fs / 2:g} Hz, found "
            f"fmin = {fmin:g} Hz, fmax = {fmax:g} Hz"
        )
        raise ProcessingError(msg)
    t0 = check_number(t0, "identify modes t0")
    window = _window(arr, fs, start, end, t0)
    seg = arr[window]
    q = max(1, int(fs // (_PENCIL_OVERSAMPLING * fmax)))
    order = 2 * n_modes + n_real
    n_pencil = min(-(-seg.size // q), _PENCIL_MAX_SAMPLES)
    if n_pencil < 8 * order:
        msg = (
            f"identify modes: the window [{t0 + window.start / fs:g}, {t0 + window.stop / fs:g})"
            f" s holds {n_pencil} samples at the pencil rate {fs / q:g} Hz; {n_modes} mode(s)"
            f" and {n_real} real term(s) need at least {8 * order}: give a longer decay"
        )
        raise ProcessingError(msg)
    if not np.any(seg):
        msg = "identify modes: the window holds only zeros"
        raise ProcessingError(msg)
    y = _decimate(arr, window, q)[:n_pencil]
    t = np.arange(seg.size) / fs
    best: tuple[float, FloatArray, FloatArray] | None = None
    right = _right_singular_vectors(y, order + max(_EXTRA_ORDERS))
    tried: list[FloatArray] = []
    for extra in _EXTRA_ORDERS:
        s0 = _pencil_poles(right[: order + extra], fs / q)
        theta0 = _starting_point(y, s0, fs / q, n_modes, n_real, fmin, fmax)
        if theta0 is None or any(_same_start(theta0, other) for other in tried):
            continue
        tried.append(theta0)
        theta, coef, cost = _refine(seg, t, theta0, n_osc=len(theta0) - n_real, fs=fs)
        if best is None or cost < best[0] * (1.0 - 1e-9):
            best = (cost, theta, coef)
    method = (
        f"matrix pencil (decimated x{q}, L = {_hankel_size(n_pencil)}) + variable-projection "
        f"least squares, {n_modes} damped sinusoid(s) + {n_real} real exponential(s)"
    )
    modes, rates, residual = _result(seg, best, n_real, fmin, fmax)
    return ModalFit(
        modes=modes,
        residual_rms=residual,
        start=t0 + window.start / fs,
        end=t0 + window.stop / fs,
        n_samples=int(seg.size),
        nuisance_rates=rates,
        method=method,
    )


def _result(
    seg: FloatArray,
    best: tuple[float, FloatArray, FloatArray] | None,
    n_real: int,
    fmin: float,
    fmax: float,
) -> tuple[tuple[Mode, ...], tuple[float, ...], float]:
    """Modes in the band (sorted), nuisance decay rates and relative residual of a fit."""
    if best is None:  # nothing oscillates in the band: the fit is zero
        return (), (), 1.0
    cost, theta, coef = best
    n_osc = (theta.size - n_real) // 2
    negligible = 1e-9 * float(np.max(np.abs(seg)))  # a mode the fit did not use
    modes = []
    for k in range(n_osc):
        sigma, wd = float(theta[2 * k]), float(theta[2 * k + 1])
        wn = math.hypot(sigma, wd)
        amp = float(math.hypot(coef[2 * k], coef[2 * k + 1]))
        mode = Mode(
            frequency_hz=wn / (2.0 * math.pi),
            damping_ratio=sigma / wn,
            amplitude=amp,
            phase=float(math.atan2(-coef[2 * k + 1], coef[2 * k])),
        )
        if fmin <= mode.frequency_hz <= fmax and mode.damping_ratio < 1.0 and amp > negligible:
            modes.append(mode)
    residual = math.sqrt(2.0 * cost / seg.size) / float(np.sqrt(np.mean(seg**2)))
    rates = tuple(float(r) for r in theta[2 * n_osc :])
    return tuple(sorted(modes, key=lambda m: m.frequency_hz)), rates, residual


def _check_count(value: Any, what: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not lo <= value <= hi:
        msg = f"{what}: expected an integer from {lo} to {hi}, found {value!r}"
        raise ProcessingError(msg)
    return int(value)


def _window(arr: FloatArray, fs: float, start: float | None, end: float | None, t0: float) -> slice:
    """Index slice of the fitted window; ``start`` None is the largest peak."""
    t_end = t0 + arr.size / fs
    stop = t_end if end is None else check_number(end, "identify modes end")
    if start is None:
        i0 = int(np.argmax(np.abs(arr)))
        begin = t0 + i0 / fs
        if stop <= begin:
            msg = (
                f"identify modes: end = {stop:g} s is not after the largest peak at "
                f"{begin:g} s; give start"
            )
            raise ProcessingError(msg)
        return slice(i0, _index(arr.size, fs, begin, stop, t0).stop)
    return _index(arr.size, fs, check_number(start, "identify modes start"), stop, t0)


def _index(size: int, fs: float, start: float, stop: float, t0: float) -> slice:
    try:
        return time_to_index(size, fs, start, stop, t0)
    except ProcessingError as exc:
        msg = f"identify modes: {exc}"
        raise ProcessingError(msg) from None


def _decimate(arr: FloatArray, window: slice, q: int) -> FloatArray:
    """Window samples every ``q``-th, after a zero-phase FIR low-pass at the new Nyquist."""
    if q == 1:
        return arr[window]
    taps = sps.firwin(20 * q + 1, 1.0 / q)
    half = taps.size // 2
    lo = max(0, window.start - half)
    hi = min(arr.size, window.stop + half)
    # "full" then drop the half-length: zero delay for any length (mode "same" is not
    # centred when the record is shorter than the filter)
    smooth = np.convolve(arr[lo:hi], taps)[half : half + hi - lo]
    return smooth[window.start - lo : window.stop - lo : q]


def _hankel_size(n: int) -> int:
    """Pencil parameter L: N/3 (Hua & Sarkar's choice for noise), at most 300."""
    return max(1, min(n // 3, _PENCIL_MAX_L))


def _right_singular_vectors(y: FloatArray, m: int) -> FloatArray:
    """First ``m`` right singular vectors (rows, shape (m, L+1)) of the Hankel matrix of y."""
    ell = _hankel_size(y.size)
    hank = np.lib.stride_tricks.sliding_window_view(y, ell + 1)
    # eigenvectors of the Gram matrix Y^T Y are the right singular vectors; squaring the
    # condition number only blurs the noise subspace, which is discarded
    values, vectors = np.linalg.eigh(hank.T @ hank)
    order = np.argsort(values)[::-1][: min(m, values.size)]
    return vectors[:, order].T


def _pencil_poles(right: FloatArray, fs: float) -> np.ndarray:
    """Continuous poles s_i (1/s) from the truncated right singular vectors."""
    v = right.conj().T  # (L+1, M)
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    z = z[np.abs(z) > 1e-12]
    return np.log(z.astype(complex)) * fs


def _starting_point(
    y: FloatArray,
    s: np.ndarray,
    fs: float,
    n_modes: int,
    n_real: int,
    fmin: float,
    fmax: float,
) -> FloatArray | None:
    """[σ_1, ω_d1, ..., σ_K, ω_dK, σ_real...] of the most energetic poles, or None."""
    n = np.arange(y.size) / fs
    # a pole growing more than e^20 over the window is noise, and would overflow the basis
    s = s[np.isfinite(s) & (s.real * n[-1] < 20.0)]
    if s.size == 0:
        return None
    basis = np.exp(np.outer(n, s))
    coef = np.linalg.lstsq(basis, y.astype(complex), rcond=None)[0]
    energy = np.abs(coef) ** 2 * np.sum(np.abs(basis) ** 2, axis=0)
    wn = np.abs(s)
    tol = 1e-6 * max(1.0, float(wn.max()))
    osc = (s.imag > tol) & (wn >= 2 * math.pi * fmin) & (wn <= 2 * math.pi * fmax)
    real = np.abs(s.imag) <= tol
    pick = [i for i in np.argsort(-energy) if osc[i]][:n_modes]
    if not pick:
        return None
    theta = [v for i in pick for v in (max(0.0, -s[i].real), s[i].imag)]
    rates = [max(0.0, -s[i].real) for i in np.argsort(-energy) if real[i]][:n_real]
    rates += [1.0 + j for j in range(n_real - len(rates))]  # not found: a guess
    return np.array(theta + rates)


def _same_start(a: FloatArray, b: FloatArray) -> bool:
    """Two starting points within 0.1 % of each other (refining both is wasted work)."""
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= 1e-3 * np.maximum(np.abs(b), 1.0)))


def _basis(t: FloatArray, theta: FloatArray, n_osc: int) -> FloatArray:
    """Columns e^{-σt} cos ω_d t, e^{-σt} sin ω_d t per mode, then e^{-σ_j t}."""
    cols = []
    for k in range(n_osc // 2):
        env = np.exp(-theta[2 * k] * t)
        cols += [env * np.cos(theta[2 * k + 1] * t), env * np.sin(theta[2 * k + 1] * t)]
    cols += [np.exp(-rate * t) for rate in theta[n_osc:]]
    return np.column_stack(cols)


def _refine(
    seg: FloatArray, t: FloatArray, theta0: FloatArray, *, n_osc: int, fs: float
) -> tuple[FloatArray, FloatArray, float]:
    """Variable-projection least squares from ``theta0`` (its first ``n_osc`` entries are
    σ, ω_d pairs); returns theta, the linear amplitudes and the cost ``½ Σ r²`` over the
    whole window. The iterations use the samples until the slowest starting mode has decayed
    by e^-15 (130 dB): a long noise-only tail holds nothing to fit but costs time."""
    slowest = float(np.min(theta0[0:n_osc:2]))
    n_fit = seg.size if slowest <= 0 else min(seg.size, max(100, math.ceil(15 * fs / slowest)))
    t_fit, seg_fit = t[:n_fit], seg[:n_fit]

    def residual(theta: FloatArray) -> FloatArray:
        phi = _basis(t_fit, theta, n_osc)
        coef = np.linalg.lstsq(phi, seg_fit, rcond=None)[0]
        return phi @ coef - seg_fit

    lower = np.zeros(theta0.size)
    lower[1:n_osc:2] = 1e-6
    upper = np.full(theta0.size, np.inf)
    upper[1:n_osc:2] = math.pi * fs
    start = np.clip(theta0, lower, np.minimum(upper, 1e12))
    scale = np.maximum(np.abs(start), 1.0)
    sol = spo.least_squares(residual, start, bounds=(lower, upper), x_scale=scale, method="trf")
    theta = np.asarray(sol.x, dtype=np.float64)
    phi = _basis(t, theta, n_osc)
    coef = np.asarray(np.linalg.lstsq(phi, seg, rcond=None)[0], dtype=np.float64)
    return theta, coef, 0.5 * float(np.sum((phi @ coef - seg) ** 2))


# --------------------------------------------------------------------------------------------
# model modes
# --------------------------------------------------------------------------------------------
def model_modes(model: StateSpace | Any) -> tuple[Mode, ...]:
    """Natural frequencies and damping ratios from the eigenvalues of a state matrix.

    Parameters
    ----------
    model : StateSpace or array_like
        A :class:`validate.model.StateSpace` (its ``A`` is used) or a square state matrix.

    Returns
    -------
    tuple of Mode
        One mode per complex-conjugate pair of eigenvalues, sorted by frequency, with
        ``amplitude`` and ``phase`` None. Real eigenvalues (overdamped or rigid-body
        motion) are no oscillating modes and are left out.

    Raises
    ------
    ProcessingError
        If the matrix is not square or not finite.

    Notes
    -----
    For an eigenvalue ``λ = -ζ ω_n ± j ω_n sqrt(1 - ζ²)`` of A:

    .. math:: ω_n = |λ|, \\qquad ζ = -\\operatorname{Re}(λ) / |λ|.
    """
    a = model.A if isinstance(model, StateSpace) else model
    try:
        mat = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        msg = f"model modes: expected a square state matrix, found {type(a).__name__} ({exc})"
        raise ProcessingError(msg) from None
    if mat.ndim != 2 or mat.shape[0] != mat.shape[1] or mat.size == 0:
        msg = f"model modes: expected a square state matrix, found shape {mat.shape}"
        raise ProcessingError(msg)
    if not np.all(np.isfinite(mat)):
        msg = "model modes: the state matrix holds NaN or inf"
        raise ProcessingError(msg)
    lam = np.linalg.eigvals(mat)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    modes = [
        Mode(frequency_hz=float(abs(v)) / (2.0 * math.pi), damping_ratio=float(-v.real / abs(v)))
        for v in lam
        if v.imag > tol
    ]
    return tuple(sorted(modes, key=lambda m: m.frequency_hz))
