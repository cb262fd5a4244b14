"""Validation metrics: alignment, error metrics and ratings of a simulation against a test.

Every function is pure: it takes arrays (measured/reference first, simulated/comparison
second, both equally sampled on one time base) and returns a frozen, keyword-only result
dataclass or a float. Bad input raises :class:`validate.errors.ProcessingError`, never a
silent NaN.

The ISO/TS 18571 rating lives in :mod:`validate.iso18571`, the alignment in
:mod:`validate.alignment` and the repeated-run statistics in :mod:`validate.repeated`; all are
re-exported here.

References
----------
.. [1] L. E. Schwer, "Validation metrics for response histories: perspectives and case
   studies", Eng. Comput. 23, 2007, 295–309 (Sprague & Geers and Russell as used here).
.. [2] M. A. Sprague and T. L. Geers, "A spectral-element method for modelling cavitation in
   transient fluid–structure interaction", Int. J. Numer. Meth. Eng. 60, 2004, 2467–2499.
.. [3] D. M. Russell, "Error measures for comparing transient data: part I, development of a
   comprehensive error measure", Proc. 68th Shock and Vibration Symposium, 1997, 175–184.
.. [4] ISO/TS 18571:2014, Road vehicles — Objective rating metric for non-ambiguous signals.
.. [5] ASME V&V 20-2009, Standard for Verification and Validation in Computational Fluid
   Dynamics and Heat Transfer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from validate.alignment import Alignment, align
from validate.errors import ProcessingError
from validate.iso18571 import (
    ISO18571_FS,
    ISO18571Result,
    _as_pair,
    _check_fs,
    dtw_band,
    iso18571,
    iso18571_grade,
)
from validate.repeated import (
    MIN_REPEATS,
    VV20_VERDICTS,
    Corridor,
    ValidationUncertainty,
    corridor,
    coverage_factor,
    effective_dof,
    fraction_inside,
    validation_uncertainty,
)

__all__ = [
    "ISO18571_FS",
    "MIN_REPEATS",
    "VV20_VERDICTS",
    "Alignment",
    "Corridor",
    "ErrorMetrics",
    "ISO18571Result",
    "PeakError",
    "Russell",
    "SpragueGeers",
    "ValidationUncertainty",
    "align",
    "correlation",
    "corridor",
    "coverage_factor",
    "dtw_band",
    "effective_dof",
    "error_metrics",
    "fraction_inside",
    "iso18571",
    "iso18571_grade",
    "nrmse",
    "peak_error",
    "rmse",
    "russell",
    "sprague_geers",
    "theil_u",
    "validation_uncertainty",
]

FloatArray = NDArray[np.float64]
_NAMES = ("measured", "simulated")


# --------------------------------------------------------------------------------------------
# result types


@dataclass(frozen=True, kw_only=True)
class PeakError:
    """Error of the peak (largest absolute value) of a simulated signal.

    Attributes
    ----------
    measured_peak, simulated_peak : float
        max|m| and max|c|, in signal units.
    measured_peak_time_s, simulated_peak_time_s : float
        Times of these peaks from the first sample, s (first occurrence).
    absolute_error : float
        ``simulated_peak - measured_peak`` (signed), in signal units.
    relative_error : float
        ``absolute_error / measured_peak`` (signed; 0.1 means 10 % too high).
    time_difference_s : float
        ``simulated_peak_time_s - measured_peak_time_s`` (positive: simulated peak is late).
    """

    measured_peak: float
    simulated_peak: float
    measured_peak_time_s: float
    simulated_peak_time_s: float
    absolute_error: float
    relative_error: float
    time_difference_s: float


@dataclass(frozen=True, kw_only=True)
class ErrorMetrics:
    """RMSE, normalised RMSE, Pearson correlation and Theil's U of a simulated signal."""

    rmse: float
    nrmse: float
    correlation: float
    theil_u: float


@dataclass(frozen=True, kw_only=True)
class SpragueGeers:
    """Sprague & Geers magnitude, phase and comprehensive errors (0 for identical signals)."""

    magnitude: float
    phase: float
    comprehensive: float


@dataclass(frozen=True, kw_only=True)
class Russell:
    """Russell magnitude, phase and comprehensive errors (0 for identical signals)."""

    magnitude: float
    phase: float
    comprehensive: float


# --------------------------------------------------------------------------------------------
# point metrics


def peak_error(measured: ArrayLike, simulated: ArrayLike, fs: float) -> PeakError:
    """Error of the peak (largest absolute value) and of its time.

    Parameters
    ----------
    measured, simulated : array_like
        Equally sampled 1-D signals of the same length.
    fs : float
        Sampling rate, Hz.

    Returns
    -------
    PeakError

    Raises
    ------
    ProcessingError
        Bad arrays, bad `fs`, or an all-zero measured signal (relative error undefined).

    Notes
    -----
    :math:`p_m = \\max_i |m_i|` at index :math:`i_m`, :math:`p_c = \\max_i |c_i|` at
    :math:`i_c`; absolute error :math:`p_c - p_m`, relative error :math:`(p_c - p_m)/p_m`,
    time difference :math:`(i_c - i_m)/f_s`.
    """
    fs = _check_fs(fs)
    m, c = _as_pair(measured, simulated, min_length=1, names=_NAMES)
    i_m, i_c = int(np.argmax(np.abs(m))), int(np.argmax(np.abs(c)))
    p_m, p_c = float(abs(m[i_m])), float(abs(c[i_c]))
    if p_m == 0.0:
        msg = "peak_error: the measured signal is all zero, so the relative error is undefined"
        raise ProcessingError(msg)
    return PeakError(
        measured_peak=p_m,
        simulated_peak=p_c,
        measured_peak_time_s=i_m / fs,
        simulated_peak_time_s=i_c / fs,
        absolute_error=p_c - p_m,
        relative_error=(p_c - p_m) / p_m,
        time_difference_s=(i_c - i_m) / fs,
    )


def rmse(measured: ArrayLike, simulated: ArrayLike) -> float:
    """Root-mean-square error :math:`\\sqrt{\\overline{(c - m)^2}}`, in signal units."""
    m, c = _as_pair(measured, simulated, min_length=1, names=_NAMES)
    return float(np.sqrt(np.mean((c - m) ** 2)))


def nrmse(measured: ArrayLike, simulated: ArrayLike) -> float:
    """RMSE normalised by the measured range: :math:`\\mathrm{RMSE}/(\\max m - \\min m)`.

    Raises
    ------
    ProcessingError
        If the measured signal is constant (range 0).
    """
    m, c = _as_pair(measured, simulated, min_length=1, names=_NAMES)
    span = float(np.max(m) - np.min(m))
    if span == 0.0:
        msg = "nrmse: the measured signal is constant (range 0), so NRMSE is undefined"
        raise ProcessingError(msg)
    return float(np.sqrt(np.mean((c - m) ** 2))) / span


def correlation(measured: ArrayLike, simulated: ArrayLike) -> float:
    """Pearson correlation coefficient of the two signals, in [-1, 1].

    Notes
    -----
    :math:`r = \\sum (m-\\bar m)(c-\\bar c) / \\sqrt{\\sum (m-\\bar m)^2 \\sum (c-\\bar c)^2}`.

    Raises
    ------
    ProcessingError
        If either signal is constant (r = 0/0) or has fewer than 2 samples.
    """
    m, c = _as_pair(measured, simulated, min_length=2, names=_NAMES)
    dm, dc = m - m.mean(), c - c.mean()
    den = float(np.sqrt(np.sum(dm * dm) * np.sum(dc * dc)))
    if den == 0.0:
        msg = "correlation: a constant signal has no Pearson correlation (0/0)"
        raise ProcessingError(msg)
    return float(np.clip(np.sum(dm * dc) / den, -1.0, 1.0))


def theil_u(measured: ArrayLike, simulated: ArrayLike) -> float:
    """Theil's inequality coefficient, in [0, 1] (0 = perfect).

    Notes
    -----
    :math:`U = \\sqrt{\\overline{(c-m)^2}} / (\\sqrt{\\overline{c^2}} + \\sqrt{\\overline{m^2}})`.

    Raises
    ------
    ProcessingError
        If both signals are all zero.
    """
    m, c = _as_pair(measured, simulated, min_length=1, names=_NAMES)
    den = float(np.sqrt(np.mean(c * c)) + np.sqrt(np.mean(m * m)))
    if den == 0.0:
        msg = "theil_u: both signals are all zero, so Theil's U is undefined"
        raise ProcessingError(msg)
    return float(np.sqrt(np.mean((c - m) ** 2))) / den


def error_metrics(measured: ArrayLike, simulated: ArrayLike) -> ErrorMetrics:
    """:func:`rmse`, :func:`nrmse`, :func:`correlation` and :func:`theil_u` in one result."""
    return ErrorMetrics(
        rmse=rmse(measured, simulated),
        nrmse=nrmse(measured, simulated),
        correlation=correlation(measured, simulated),
        theil_u=theil_u(measured, simulated),
    )


# --------------------------------------------------------------------------------------------
# Sprague & Geers, Russell


def _psi(measured: ArrayLike, simulated: ArrayLike, who: str) -> tuple[float, float, float]:
    """ψ_mm, ψ_cc and the phase P = arccos(ψ_mc/√(ψ_mm ψ_cc))/π."""
    m, c = _as_pair(measured, simulated, min_length=1, names=_NAMES)
    psi_mm, psi_cc = float(np.mean(m * m)), float(np.mean(c * c))
    if psi_mm == 0.0:
        msg = f"{who}: the measured signal is all zero (ψ_mm = 0), so the metric is undefined"
        raise ProcessingError(msg)
    if psi_cc == 0.0:
        msg = f"{who}: the simulated signal is all zero (ψ_cc = 0), so the phase is undefined"
        raise ProcessingError(msg)
    # angle between m and c; 2·atan2(|m̂ − ĉ|, |m̂ + ĉ|) equals arccos(m̂·ĉ) but stays
    # accurate near 0 and π, where arccos loses half the digits.
    um, uc = m / np.linalg.norm(m), c / np.linalg.norm(c)
    theta = 2.0 * math.atan2(float(np.linalg.norm(um - uc)), float(np.linalg.norm(um + uc)))
    return psi_mm, psi_cc, theta / math.pi


def sprague_geers(measured: ArrayLike, simulated: ArrayLike) -> SpragueGeers:
    """Sprague & Geers magnitude, phase and comprehensive errors.

    Parameters
    ----------
    measured, simulated : array_like
        Equally sampled 1-D signals of the same length (m and c).

    Returns
    -------
    SpragueGeers
        `magnitude` M (≥ −1, 0 perfect, k − 1 for c = k·m), `phase` P in [0, 1]
        (0 in phase, 0.5 uncorrelated, 1 opposite) and `comprehensive` C.

    Raises
    ------
    ProcessingError
        Bad arrays, or an all-zero measured or simulated signal (0/0).

    Notes
    -----
    With :math:`\\psi_{ab} = \\frac1N\\sum_i a_i b_i` (the mean over the interval; the
    integrals of the original cancel to the same ratios on a uniform grid):

    .. math::
        M = \\sqrt{\\psi_{cc}/\\psi_{mm}} - 1, \\quad
        P = \\frac1\\pi \\arccos\\frac{\\psi_{mc}}{\\sqrt{\\psi_{mm}\\psi_{cc}}}, \\quad
        C = \\sqrt{M^2 + P^2}.

    The arccos is evaluated as :math:`2\\,\\mathrm{atan2}(|\\hat m - \\hat c|,
    |\\hat m + \\hat c|)` with unit vectors :math:`\\hat m, \\hat c` (same value, full
    precision near P = 0).

    References
    ----------
    .. [1] Sprague & Geers 2004; Schwer 2007 (see module docstring).
    """
    psi_mm, psi_cc, p = _psi(measured, simulated, "sprague_geers")
    mag = math.sqrt(psi_cc / psi_mm) - 1.0
    return SpragueGeers(magnitude=mag, phase=p, comprehensive=math.hypot(mag, p))


def russell(measured: ArrayLike, simulated: ArrayLike) -> Russell:
    """Russell magnitude, phase and comprehensive errors.

    Parameters
    ----------
    measured, simulated : array_like
        Equally sampled 1-D signals of the same length (m and c).

    Returns
    -------
    Russell
        `magnitude` RM (signed, 0 perfect), `phase` RP in [0, 1] and `comprehensive` RC.

    Raises
    ------
    ProcessingError
        Bad arrays, or an all-zero measured or simulated signal (0/0).

    Notes
    -----
    With :math:`\\psi_{ab}` as in :func:`sprague_geers`:

    .. math::
        m_R = \\frac{\\psi_{cc} - \\psi_{mm}}{\\sqrt{\\psi_{cc}\\psi_{mm}}}, \\quad
        RM = \\mathrm{sign}(m_R)\\log_{10}(1 + |m_R|), \\quad
        RP = \\frac1\\pi \\arccos\\frac{\\psi_{mc}}{\\sqrt{\\psi_{mm}\\psi_{cc}}}, \\quad
        RC = \\sqrt{\\tfrac\\pi4 (RM^2 + RP^2)}.

    For c = k·m, :math:`m_R = (k^2 - 1)/k`.

    References
    ----------
    .. [1] Russell 1997; Schwer 2007 (see module docstring).
    """
    psi_mm, psi_cc, p = _psi(measured, simulated, "russell")
    m_r = (psi_cc - psi_mm) / math.sqrt(psi_cc * psi_mm)
    rm = math.copysign(math.log10(1.0 + abs(m_r)), m_r) if m_r != 0.0 else 0.0
    return Russell(magnitude=rm, phase=p, comprehensive=math.sqrt(math.pi / 4 * (rm**2 + p**2)))


# --------------------------------------------------------------------------------------------
# alignment


# --------------------------------------------------------------------------------------------
# repeated runs
