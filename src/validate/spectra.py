"""Spectra of a window: one-sided amplitude spectrum and Welch power spectral density."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy import signal as sps

from validate.errors import ProcessingError
from validate.processing import check_array, check_fs, check_positive

__all__ = ["AmplitudeSpectrum", "PowerSpectrum", "amplitude_spectrum", "welch_psd"]


@dataclass(frozen=True, kw_only=True)
class AmplitudeSpectrum:
    """One-sided amplitude spectrum (same unit as the signal).

    Attributes
    ----------
    frequency : numpy.ndarray
        Bin frequencies in Hz, ``k * fs / nfft``.
    amplitude : numpy.ndarray
        Peak amplitude per bin: a sine ``A sin(2 pi f t)`` on a bin reads ``A``.
    window : str
        Window name (``scipy.signal.get_window``).
    nfft : int
        FFT length (``>= n``, zero padded).
    coherent_gain : float
        ``mean(w)`` of the window, divided out.
    enbw : float
        Equivalent noise bandwidth in Hz, ``fs * sum(w^2) / sum(w)^2``.
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    window: str
    nfft: int
    coherent_gain: float
    enbw: float


def amplitude_spectrum(
    x: Any,
    fs: float,
    *,
    window: str = "hann",
    resolution: float | None = None,
    detrend: bool = True,
) -> AmplitudeSpectrum:
    """One-sided amplitude spectrum of a window of samples.

    Parameters
    ----------
    x : array_like
        Samples (one event window, say).
    fs : float
        Sampling frequency in Hz.
    window : str
        Any ``scipy.signal.get_window`` name. ``"hann"`` (default) reads a sine between two
        bins up to 15 % (-1.42 dB) low; ``"flattop"`` reads any sine within 0.1 % at the cost
        of a wider peak; ``"boxcar"`` is the plain DFT.
    resolution : float, optional
        Bin spacing in Hz of the zero-padded FFT, ``nfft = max(n, ceil(fs/resolution))``.
        Zero padding interpolates the spectrum; the true resolution stays about ``fs/n``.
    detrend : bool
        Subtract the mean first (default) so the window does not spread the offset.

    Returns
    -------
    AmplitudeSpectrum

    Notes
    -----
    With window ``w`` of ``n`` samples and ``X_k = sum_i w_i x_i exp(-2 pi j i k / nfft)``,

    .. math:: A_k = \\frac{2 |X_k|}{\\sum_i w_i}\\ (0 < f_k < f_s/2), \\qquad
              A_0 = \\frac{|X_0|}{\\sum_i w_i}

    (no doubling at 0 Hz and at the Nyquist frequency). Dividing by ``sum(w)`` is the
    coherent-gain correction that makes a bin-centred sine of amplitude ``A`` read ``A``.
    """
    arr = check_array(x, "amplitude spectrum")
    fs = check_fs(fs)
    n = arr.size
    nfft = (
        n
        if resolution is None
        else max(n, math.ceil(fs / check_positive(resolution, "resolution")))
    )
    try:
        w = sps.get_window(window, n, fftbins=True) if n > 1 else np.ones(1)
    except ValueError as exc:
        msg = f"amplitude spectrum window: {exc}"
        raise ProcessingError(msg) from None
    data = arr - arr.mean() if detrend else arr
    spec = np.abs(np.fft.rfft(data * w, nfft)) / w.sum()
    spec[1:] *= 2.0
    if nfft % 2 == 0:
        spec[-1] /= 2.0
    return AmplitudeSpectrum(
        frequency=np.fft.rfftfreq(nfft, 1.0 / fs),
        amplitude=spec,
        window=str(window),
        nfft=int(nfft),
        coherent_gain=float(w.mean()),
        enbw=float(fs * np.sum(w**2) / w.sum() ** 2),
    )


@dataclass(frozen=True, kw_only=True)
class PowerSpectrum:
    """One-sided power spectral density (signal unit squared per Hz).

    Attributes
    ----------
    frequency : numpy.ndarray
        Frequencies in Hz.
    psd : numpy.ndarray
        Density; ``sum(psd) * resolution`` is the variance of the (detrended) signal.
    resolution : float
        Bin spacing ``fs / nperseg`` in Hz.
    nperseg : int
        Segment length.
    n_segments : int
        Number of averaged segments.
    window : str
        Segment window.
    """

    frequency: np.ndarray
    psd: np.ndarray
    resolution: float
    nperseg: int
    n_segments: int
    window: str


def welch_psd(
    x: Any,
    fs: float,
    *,
    resolution: float = 1.0,
    window: str = "hann",
    overlap: float = 0.5,
    average: Literal["mean", "median"] = "mean",
) -> PowerSpectrum:
    """Welch power spectral density with a given frequency resolution.

    Parameters
    ----------
    x : array_like
        Samples.
    fs : float
        Sampling frequency in Hz.
    resolution : float
        Bin spacing in Hz; the segment length is ``nperseg = round(fs / resolution)``.
    window : str
        Segment window.
    overlap : float
        Fraction of overlap between segments, ``0 <= overlap < 1``.
    average : {"mean", "median"}
        Segment averaging (``"median"`` resists a short event in a long record).

    Returns
    -------
    PowerSpectrum

    Raises
    ------
    ProcessingError
        If the signal is shorter than one segment, i.e. shorter than ``1 / resolution``.

    Notes
    -----
    ``scipy.signal.welch`` with ``scaling="density"`` and linear detrending per segment; the
    window's power is divided out, so the integral of the PSD equals the mean square
    (Parseval) and white noise of variance ``s^2`` reads ``2 s^2 / fs`` one-sided.

    References
    ----------
    P. D. Welch, "The use of fast Fourier transform for the estimation of power spectra",
    IEEE Trans. Audio Electroacoust. 15 (1967) 70-73.
    """
    arr = check_array(x, "welch psd")
    fs = check_fs(fs)
    res = check_positive(resolution, "resolution")
    nperseg = round(fs / res)
    if nperseg < 2 or nperseg > arr.size:
        msg = (
            f"welch psd: a resolution of {res:g} Hz needs segments of {nperseg} samples "
            f"({1 / res:g} s), but the signal has {arr.size} samples ({arr.size / fs:g} s)"
        )
        raise ProcessingError(msg)
    if not 0.0 <= float(overlap) < 1.0:
        msg = f"welch psd overlap: expected 0 <= overlap < 1, found {overlap!r}"
        raise ProcessingError(msg)
    noverlap = round(float(overlap) * nperseg)
    # scipy-stubs 1.17.1.5 spells the detrend literal "literal" instead of "linear"
    f, p = sps.welch(  # type: ignore[call-overload]
        arr,
        fs=fs,
        window=window,
        nperseg=nperseg,
        noverlap=noverlap,
        detrend="linear",
        scaling="density",
        average=average,
    )
    step = nperseg - noverlap
    return PowerSpectrum(
        frequency=f,
        psd=p,
        resolution=fs / nperseg,
        nperseg=int(nperseg),
        n_segments=1 + (arr.size - nperseg) // step,
        window=str(window),
    )
