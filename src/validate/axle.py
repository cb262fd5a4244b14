"""Vehicle speed from the time between the front and rear axle hits.

A sensor on the body (or a strut top) sees the bump twice: when the front wheels cross it and
``(a + b) / V`` later when the rear wheels do. With the wheelbase ``a + b`` known, the delay
gives the actual speed, which speedometers get wrong by several percent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal as sps

from validate.errors import ProcessingError

__all__ = ["AxleDelay", "correlation_time", "two_hit_delay"]


@dataclass(frozen=True, kw_only=True)
class AxleDelay:
    """Delay between the axle hits and the speed it implies.

    Attributes
    ----------
    delay_s : float
        Rear-hit minus front-hit time, s.
    speed_kmh : float
        ``3.6 * wheelbase / delay_s``.
    front_gain, rear_gain : float
        Least-squares amplitudes of the two hits (in units of the template).
    explained : float
        Fraction of the measured energy the two-hit fit explains, ``1 - |r|² / |m|²``.
    explained_single : float
        The same for the front hit alone, ``<m,s>² / (|s|² |m|²)``: when the rear copy adds
        little, the sensor did not see the rear axle.
    at_search_limit : bool
        True when the best delay is at the edge of the searched range.
    delay_std_s : float
        Standard uncertainty of ``delay_s`` from the curvature of the residual energy at its
        minimum, for a residual whose samples are correlated (see :func:`two_hit_delay`);
        NaN when the minimum is not a parabola (at the search limit, flat).
    """

    delay_s: float
    speed_kmh: float
    front_gain: float
    rear_gain: float
    explained: float
    explained_single: float
    at_search_limit: bool
    delay_std_s: float = math.nan

    @property
    def speed_std_kmh(self) -> float:
        """Standard uncertainty of ``speed_kmh``: ``u(V) = V u(τ) / τ`` (first order)."""
        return self.speed_kmh * self.delay_std_s / self.delay_s

    @property
    def rear_seen(self) -> bool:
        """True when the rear copy is at least 10 % of the front, explains 1 % more of the
        window's energy, and more than the fit leaves unexplained (:attr:`misfit`): else
        what the two copies do not describe (a rear hit of another shape, noise) could move
        the delay as much as the rear hit fixes it. Was: the first two only, so at a full
        car's front strut top, where the rear hit arrives through the body and explains
        1.5-5 % against 4-33 % unexplained, speeds 8-20 % off (up to 12 of their standard
        uncertainties) were used (tester).

        Noise counts as unexplained too, so a real rear hit in a noisy record is sometimes
        refused (the nominal speed is then used, with a warning): a rear copy of half the
        front, 100 records each, is kept 100 times at a noise r.m.s. of 3.4 % of the peak and
        89 times at 6.8 % (where its speed is right to 0.2 km/h). The noise of the record
        cannot stand in for it: before the bump it holds road roughness and engine tones,
        5-38 % of the window's energy on the example, which would pass those wrong speeds
        again."""
        gained = self.explained - self.explained_single
        return (
            abs(self.rear_gain) >= 0.1 * abs(self.front_gain)
            and gained >= 0.01
            and gained > self.misfit
            and not self.at_search_limit
        )

    @property
    def misfit(self) -> float:
        """The fraction of the window's energy the two-hit fit leaves unexplained."""
        return 1.0 - self.explained


def two_hit_delay(
    measured: np.ndarray,
    template: np.ndarray,
    fs: float,
    *,
    wheelbase: float,
    expected_delay: float,
    search: float = 0.25,
) -> AxleDelay:
    """Fit a measured window as two delayed copies of the single-axle response.

    Parameters
    ----------
    measured : numpy.ndarray
        The aligned measured window: its front hit is in step with ``template``.
    template : numpy.ndarray
        The one-axle (quarter-car) response on the same time grid, same length.
    fs : float
        Sampling frequency, Hz.
    wheelbase : float
        ``a + b``, m.
    expected_delay : float
        ``wheelbase / V_nominal``, s: the centre of the search.
    search : float
        Delays within ``(1 ± search) * expected_delay`` are tried.

    Returns
    -------
    AxleDelay

    Raises
    ------
    ProcessingError
        When the arrays differ in length, the wheelbase or the expected delay is not
        positive, or the window is too short for the delays searched.

    Notes
    -----
    For each integer delay ``k`` (samples) the model ``m ≈ α s + β s_k`` with
    ``s_k[i] = s[i - k]`` is fitted by least squares; its residual is

    .. math:: |r_k|^2 = |m|^2 - b_k^T G_k^{-1} b_k,\\quad
              G_k = \\begin{pmatrix}\\langle s,s\\rangle & \\langle s,s_k\\rangle\\\\
              \\langle s,s_k\\rangle & \\langle s_k,s_k\\rangle\\end{pmatrix},\\quad
              b_k = (\\langle m,s\\rangle, \\langle m,s_k\\rangle)^T,

    all inner products for all ``k`` coming from two cross-correlations. The delay
    minimising the residual is refined between samples by a parabola. Fitting both hits at
    once keeps the overlap of the first hit's ringing with the second from biasing the
    delay, which onset picking or the autocorrelation do by several percent at 40-50 km/h.
    The template's shape is the model's; only the timing of the rear copy is estimated, so
    a model that is wrong in amplitude still gives the right delay.

    The delay's standard uncertainty follows from the residual energy
    :math:`E(k) = |r_k|^2 \\approx E_* + \\tfrac12 E''(k - k_*)^2` near its minimum: for a
    least-squares fit with residual variance :math:`\\sigma^2 = E_*/(N - 3)`,
    :math:`u^2(k) = 2\\sigma^2 / E''` (samples²). The residual of a low-passed window is not
    white, so :math:`\\sigma^2` is scaled by its integrated autocorrelation time
    :math:`\\tau = 1 + 2\\sum_{j \\ge 1} \\rho_j` (summed while :math:`\\rho_j > 0`): the
    number of independent samples is about :math:`N/\\tau`. Model error that is not noise
    (a wrong shape) is not in it, so it is a lower bound when the model is poor; and when the
    noise is so large that the minimum jumps between neighbouring dips of E(k) (a noise r.m.s.
    above ~10 % of the peak, in the Monte Carlo of ``tests/test_axle.py``), the spread is
    larger than this local estimate.
    """
    m = np.asarray(measured, dtype=np.float64)
    s = np.asarray(template, dtype=np.float64)
    if m.shape != s.shape or m.ndim != 1:
        msg = f"measured and template must be 1-D of equal length, found {m.shape}, {s.shape}"
        raise ProcessingError(msg)
    try:
        checked = [float(v) for v in (wheelbase, expected_delay, fs, search)]
    except (TypeError, ValueError):
        checked = [math.nan]
    if not all(math.isfinite(v) for v in checked) or min(checked[:3]) <= 0:
        msg = (
            "wheelbase, expected delay and fs must be > 0 and finite, found "
            f"{wheelbase!r}, {expected_delay!r}, {fs!r}"
        )
        raise ProcessingError(msg)
    if not 0 <= search < 1:
        msg = f"search must be a fraction from 0 to 1, found {search!r}"
        raise ProcessingError(msg)
    n = m.size
    if (1 + search) * expected_delay * fs >= n:  # before any int() of it (inf, 1e308)
        msg = (
            f"window of {n / fs:.2f} s is too short to search axle delays up to "
            f"{(1 + search) * expected_delay:.3g} s"
        )
        raise ProcessingError(msg)
    k_lo = max(1, int(np.floor((1 - search) * expected_delay * fs)))
    k_hi = int(np.ceil((1 + search) * expected_delay * fs))
    if k_hi >= n - 8:
        msg = f"window of {n / fs:.2f} s is too short to search axle delays up to {k_hi / fs:.2f} s"
        raise ProcessingError(msg)
    lags = np.arange(k_lo, k_hi + 1)
    # <x, s_k> = sum_i x[i] s[i-k] = full cross-correlation at lag k
    ms_full = sps.correlate(m, s, mode="full", method="fft")  # index n-1+k -> lag k
    ss_full = sps.correlate(s, s, mode="full", method="fft")
    m_s = ms_full[n - 1 + lags]
    s_sk = ss_full[n - 1 + lags]
    energy = np.concatenate([[0.0], np.cumsum(s * s)])
    sk_sk = energy[n - lags]  # s_k holds s[0 .. n-1-k]
    s_s = energy[n]
    m_sv = float(np.dot(m, s))
    det = s_s * sk_sk - s_sk**2
    ok = det > 1e-12 * s_s * np.maximum(sk_sk, 1e-300)
    explained = np.full(lags.size, -np.inf)
    explained[ok] = (
        sk_sk[ok] * m_sv**2 - 2 * s_sk[ok] * m_sv * m_s[ok] + s_s * m_s[ok] ** 2
    ) / det[ok]
    best = int(np.argmax(explained))
    shift = 0.0
    if 0 < best < lags.size - 1 and np.all(np.isfinite(explained[best - 1 : best + 2])):
        left, mid, right = explained[best - 1 : best + 2]
        denom = left - 2 * mid + right
        if denom < 0:
            shift = 0.5 * (left - right) / denom
    k = lags[best]
    alpha, beta = np.linalg.solve([[s_s, s_sk[best]], [s_sk[best], sk_sk[best]]], [m_sv, m_s[best]])
    total = float(np.dot(m, m))
    delay = (k + shift) / fs
    delay_std = math.nan
    if 0 < best < lags.size - 1 and np.all(np.isfinite(explained[best - 1 : best + 2])):
        curvature = -float(explained[best - 1] - 2 * explained[best] + explained[best + 1])
        rear = np.zeros(n)
        rear[k:] = s[: n - k]
        residual = m - alpha * s - beta * rear
        sigma2 = float(np.dot(residual, residual)) / max(n - 3, 1)
        if curvature > 0 and sigma2 > 0:
            delay_std = math.sqrt(2 * sigma2 * correlation_time(residual) / curvature) / fs
    return AxleDelay(
        delay_s=float(delay),
        speed_kmh=float(3.6 * wheelbase / delay),
        front_gain=float(alpha),
        rear_gain=float(beta),
        explained=float(explained[best] / total) if total > 0 else 0.0,
        explained_single=float(m_sv**2 / s_s / total) if total > 0 and s_s > 0 else 0.0,
        at_search_limit=best in (0, lags.size - 1),
        delay_std_s=delay_std,
    )


def correlation_time(x: np.ndarray) -> float:
    """``1 + 2 sum_j rho_j`` over the lags while the autocorrelation ``rho_j`` stays > 0."""
    x = x - x.mean()
    n = x.size
    spectrum = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if acf[0] <= 0:
        return 1.0
    rho = acf / acf[0]
    negative = np.flatnonzero(rho[1:] <= 0)
    stop = int(negative[0]) + 1 if negative.size else n
    return float(1.0 + 2.0 * np.sum(rho[1:stop]))
