"""ISO 2631-1 whole-body vibration: frequency weighting and ride-comfort evaluation.

Pure functions on arrays (:func:`frequency_response`, :func:`weight`, :func:`evaluate`,
:func:`evaluate_exposure`, :func:`comfort_label`) and thin :class:`~validate.signal.Signal`
wrappers (:func:`weight_signal`, :func:`evaluate_signal`). :func:`evaluate` gives the values of
one record (an event); :func:`evaluate_exposure` those of a whole exposure, the only ones the
Annex C comfort labels apply to.

References
----------
ISO 2631-1:1997, Mechanical vibration and shock -- Evaluation of human exposure to
whole-body vibration -- Part 1: General requirements. Annex A (frequency weightings),
6.3 (additional evaluation: running r.m.s., MTVV, VDV), Annex C (comfort reactions).
ISO 8041-1:2017 (the same weighting filters).
BS 6841:1987, Guide to measurement and evaluation of human exposure to whole-body mechanical
vibration and repeated shock (the estimated vibration dose value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, TypedDict

import numpy as np
from scipy import fft as sfft

from validate.errors import ProcessingError
from validate.limits import MAX_DURATION_S, Range, check_range
from validate.processing import check_array, check_fs
from validate.signal import Signal, Step

__all__ = [
    "AXES",
    "COMFORT_AXES",
    "COMFORT_BANDS",
    "COMFORT_WEIGHTINGS",
    "EVDV_CREST_LIMIT",
    "EXPOSURE_S",
    "ISO_LOCATIONS",
    "LOCATIONS",
    "WEIGHTINGS",
    "ComfortResult",
    "ExposureComfort",
    "WeightingParameters",
    "comfort_label",
    "evaluate",
    "evaluate_exposure",
    "evaluate_signal",
    "frequency_response",
    "weight",
    "weight_signal",
]

Weighting = Literal["Wk", "Wd", "band"]

LOCATIONS = ("seat", "backrest", "floor", "strut", "body", "wheel", "other")
"""Where an accelerometer may sit (``[[runs]] location``)."""

AXES = ("x", "y", "z")
"""Sensor axes (``[[runs]] axis``): x fore-aft, y lateral, z vertical (ISO 2631-1 Figure 1)."""

COMFORT_AXES: dict[tuple[str, str], tuple[str, float]] = {
    ("seat", "x"): ("Wd", 1.0),
    ("seat", "y"): ("Wd", 1.0),
    ("seat", "z"): ("Wk", 1.0),
    ("backrest", "x"): ("Wc", 0.8),
    ("backrest", "y"): ("Wd", 0.5),
    ("backrest", "z"): ("Wd", 0.4),
    ("floor", "x"): ("Wk", 0.25),
    ("floor", "y"): ("Wk", 0.25),
    ("floor", "z"): ("Wk", 0.4),
}
"""(location, axis) → (weighting, k) for comfort, seated: ISO 2631-1 Table 1 (the principal
weightings: W_k on the seat surface's z and on the feet's x, y, z; W_d on the seat surface's
x, y and the seat-back's y, z) and Table 2 (W_c on the seat-back's x), with the multiplying
factors k of 8.2.2 for comfort (seat surface 1, 1, 1; seat-back 0.8, 0.5, 0.4; feet 0.25,
0.25, 0.4). The floor is where the feet rest. k scales a_w where the axes are combined into
the vibration total value, which the comfort reactions of Annex C refer to."""

COMFORT_WEIGHTINGS = ("auto", "Wk", "Wd")
"""``[processing] comfort_weighting``: ``auto`` (the default) weights each run as Table 1 gives
its place and axis (:data:`COMFORT_AXES`); ``Wk`` or ``Wd`` insists on one, and a run whose
place and axis want another gets no comfort figures."""

ISO_LOCATIONS = ("seat", "backrest", "floor")
"""Where ISO 2631-1 (§5.3) evaluates whole-body vibration for comfort: the interfaces between
the body and the vehicle. Elsewhere (a strut top, a wheel) the weighted values are not an
ISO 2631-1 evaluation."""


class WeightingParameters(TypedDict):
    """Annex A, Table A.2: f1, f2 (band limits, Hz); f3, f4, Q4 (a-v transition) and f5, Q5,
    f6, Q6 (upward step), all None where the weighting has no such filter."""

    f1: float
    f2: float
    f3: float | None
    f4: float | None
    Q4: float | None
    f5: float | None
    Q5: float | None
    f6: float | None
    Q6: float | None


WEIGHTINGS: dict[Weighting, WeightingParameters] = {
    "Wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63,
           "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91},
    "Wd": {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63,
           "f5": None, "Q5": None, "f6": None, "Q6": None},
    "band": {"f1": 0.4, "f2": 100.0, "f3": None, "f4": None, "Q4": None,
             "f5": None, "Q5": None, "f6": None, "Q6": None},
}  # fmt: skip
"""Annex A filter parameters (Hz); ``"band"`` is the band-limiting (Hh * Hl) alone."""

COMFORT_BANDS: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)
"""ISO 2631-1 Annex C comfort reactions, ``(low, high, label)`` in m/s^2; bands overlap."""

CREST_LIMIT = 9.0
MTVV_RATIO_LIMIT = 1.5
VDV_RATIO_LIMIT = 1.75
EVDV_CREST_LIMIT = 6.0
"""Largest crest factor for which BS 6841's estimated VDV, ``1.4 a_w T^(1/4)``, holds."""

EXPOSURE_S = Range(1e-3, MAX_DURATION_S, "s")
"""Declared exposure durations (``[[runs]] exposure_s``): up to a day (ISO 2631-1 B.3 speaks of
4 to 8 hours)."""


def frequency_response(f: Any, weighting: Weighting = "Wk") -> np.ndarray:
    """Complex frequency response of an ISO 2631-1 weighting.

    Parameters
    ----------
    f : array_like
        Frequencies in Hz (any sign; the response is Hermitian).
    weighting : {"Wk", "Wd", "band"}
        ``"Wk"``: vertical (z) seated/standing/recumbent; ``"Wd"``: horizontal (x, y);
        ``"band"``: the band-limiting filter ``Hh * Hl`` alone.

    Returns
    -------
    numpy.ndarray
        Complex ``W(j 2 pi f)``, same shape as ``f``.

    Notes
    -----
    Annex A, with ``p = j 2 pi f`` and ``w_i = 2 pi f_i``:

    .. math::
        H_h = \\frac{1}{1 + \\sqrt2\\,\\omega_1/p + (\\omega_1/p)^2}, \\quad
        H_l = \\frac{1}{1 + \\sqrt2\\,p/\\omega_2 + (p/\\omega_2)^2}, \\\\
        H_t = \\frac{1 + p/\\omega_3}{1 + p/(Q_4\\omega_4) + (p/\\omega_4)^2}, \\quad
        H_s = \\frac{1 + p/(Q_5\\omega_5) + (p/\\omega_5)^2}
                   {1 + p/(Q_6\\omega_6) + (p/\\omega_6)^2}
              \\left(\\frac{\\omega_5}{\\omega_6}\\right)^2,

    ``W = Hh Hl Ht Hs`` (Wd has no ``Hs``). Check values: ``|Wk| = 0.7718`` and
    ``|Wd| = 0.1261`` at 100 rad/s (15.915 Hz); ``|Wk(1 Hz)| = 0.482``,
    ``|Wk(4 Hz)| = 0.967``, ``|Wk(8 Hz)| = 1.036`` (Table 3).
    ``Hh`` is evaluated as ``p^2 / (p^2 + sqrt2 w1 p + w1^2)`` so that ``W(0) = 0``.
    """
    if weighting not in WEIGHTINGS:
        msg = f"weighting: expected one of {', '.join(WEIGHTINGS)}, found {weighting!r}"
        raise ProcessingError(msg)
    par = WEIGHTINGS[weighting]
    p = 2j * np.pi * np.asarray(f, dtype=np.float64)
    w1 = 2 * np.pi * float(par["f1"])
    w2 = 2 * np.pi * float(par["f2"])
    # plain ndarray: numpy's stubs type some complex128 quotients as float64
    h: np.ndarray = p**2 / (p**2 + math.sqrt(2.0) * w1 * p + w1**2)
    h = h * w2**2 / (p**2 + math.sqrt(2.0) * w2 * p + w2**2)
    f3, f4, q4 = par["f3"], par["f4"], par["Q4"]
    if f3 is not None and f4 is not None and q4 is not None:
        w3, w4 = 2 * np.pi * f3, 2 * np.pi * f4
        h = h * (1 + p / w3) / (1 + p / (q4 * w4) + (p / w4) ** 2)
    f5, q5, f6, q6 = par["f5"], par["Q5"], par["f6"], par["Q6"]
    if f5 is not None and q5 is not None and f6 is not None and q6 is not None:
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        num = 1 + p / (q5 * w5) + (p / w5) ** 2
        den = 1 + p / (q6 * w6) + (p / w6) ** 2
        h = h * num / den * (w5 / w6) ** 2
    return np.asarray(h, dtype=np.complex128)


def weight(
    x: Any, fs: float, weighting: Weighting = "Wk", *, fmax: float = 80.0, pad: float = 8.0
) -> np.ndarray:
    """Frequency-weighted acceleration time history (ISO 2631-1 Annex A).

    Parameters
    ----------
    x : array_like
        Acceleration in m/s^2.
    fs : float
        Sampling frequency in Hz; must exceed ``2 * fmax``.
    weighting : {"Wk", "Wd", "band"}
        See :func:`frequency_response`.
    fmax : float
        Highest frequency that must be weighted correctly (ISO 2631-1 covers 0.5-80 Hz).
    pad : float
        Zero padding in seconds appended before the FFT (see Notes).

    Returns
    -------
    numpy.ndarray
        ``a_w(t)``, same length as ``x``.

    Raises
    ------
    ProcessingError
        Empty or non-finite input, ``fs <= 0``, or ``fs <= 2 * fmax`` (the message says which
        rate is needed).

    Notes
    -----
    The mean is removed (``W(0) = 0``), the signal is zero padded by ``pad`` seconds, its DFT
    is multiplied by the *exact analog* response ``W(j 2 pi f_k)`` at the bin frequencies and
    transformed back; the first ``len(x)`` samples are kept. No bilinear warping: every
    component below the Nyquist frequency gets exactly ``|W(f)|`` and the phase of the
    causal analog filter (which matters for the crest factor and the VDV). The padding holds
    the filter's tail -- the slowest pole (0.4 Hz high-pass, damping 1/sqrt2) decays as
    ``exp(-1.78 t)``, so 8 s leave less than 1e-6 of wrap-around. Because the response is
    only applied up to ``fs/2``, content between ``fmax`` and ``fs/2`` is weighted correctly
    too, and nothing above ``fs/2`` exists in the sampled signal; the price is a slight
    non-causal ringing of the band-limited impulse response near ``fs/2``.
    """
    arr = check_array(x, "weight")
    fs = check_fs(fs)
    frequency_response(0.0, weighting)  # validates the name
    if fs <= 2.0 * fmax:
        msg = (
            f"weight {weighting}: fs = {fs:g} Hz is too low to weight up to {fmax:g} Hz; "
            f"need fs > {2 * fmax:g} Hz (ISO 2631-1 covers 0.5-80 Hz; 256 Hz or more is usual)"
        )
        raise ProcessingError(msg)
    n = arr.size
    nfft = sfft.next_fast_len(n + math.ceil(pad * fs), real=True)
    spec = sfft.rfft(arr - arr.mean(), nfft)
    h = frequency_response(sfft.rfftfreq(nfft, 1.0 / fs), weighting)
    if nfft % 2 == 0:
        h[-1] = h[-1].real  # the Nyquist bin of a real signal is real
    return np.asarray(sfft.irfft(spec * h, nfft)[:n], dtype=np.float64)


@dataclass(frozen=True, kw_only=True)
class ComfortResult:
    """ISO 2631-1 evaluation of one weighted acceleration record.

    Attributes
    ----------
    weighting : str
        ``"Wk"``, ``"Wd"`` or ``"band"``.
    a_w : float
        Weighted r.m.s. acceleration (m/s^2), eq. (1).
    mtvv : float
        Maximum transient vibration value: largest 1 s running r.m.s. (m/s^2), eq. (6)-(7).
    vdv : float
        Fourth-power vibration dose value (m/s^1.75), eq. (8).
    peak : float
        Largest ``|a_w(t)|`` (m/s^2).
    crest_factor : float
        ``peak / a_w``.
    mtvv_ratio : float
        ``mtvv / a_w`` (6.3.3: above 1.5 the basic method underestimates).
    vdv_ratio : float
        ``vdv / (a_w T^(1/4))`` (above 1.75 likewise).
    crest_exceeded : bool
        ``crest_factor > 9``: the r.m.s. alone is not enough; report MTVV and VDV (6.2.1).
    mtvv_exceeded, vdv_exceeded : bool
        The ratio limits of 6.3.3 exceeded.
    comfort : str
        Annex C label(s) for ``k a_w``; overlapping bands joined by ``" / "``. They refer to
        a whole exposure: meaningful when this record is one (:func:`evaluate_exposure`),
        not for an event's window.
    k : float
        The multiplying factor of 8.2.2 for the axis and place (:data:`COMFORT_AXES`; 1 on
        the seat surface): the label is of ``k a_w``, the axis' share of the vibration total
        value.
    duration : float
        ``T`` in seconds.
    fs : float
        Sampling frequency in Hz.
    """

    weighting: str
    a_w: float
    mtvv: float
    vdv: float
    peak: float
    crest_factor: float
    mtvv_ratio: float
    vdv_ratio: float
    crest_exceeded: bool
    mtvv_exceeded: bool
    vdv_exceeded: bool
    comfort: str
    duration: float
    fs: float
    k: float = 1.0


def comfort_label(a_w: float) -> str:
    """ISO 2631-1 Annex C comfort reaction(s) for a weighted r.m.s. ``a_w`` in m/s^2.

    The bands overlap in the standard, so every band with ``low <= a_w < high`` is named:
    ``comfort_label(0.55) == "a little uncomfortable / fairly uncomfortable"``.

    Notes
    -----
    Annex C applies to the vibration total value; for one vertical axis with ``k = 1``
    that is the axis' ``a_w``. The reactions depend on many factors (Annex C): the label is
    an indication, not a limit.
    """
    value = float(a_w)
    if not math.isfinite(value) or value < 0:
        msg = f"comfort label: expected a finite a_w >= 0 m/s^2, found {a_w!r}"
        raise ProcessingError(msg)
    return " / ".join(label for lo, hi, label in COMFORT_BANDS if lo <= value < hi)


def evaluate(
    x: Any,
    fs: float,
    weighting: Weighting = "Wk",
    *,
    tau: float = 1.0,
    weighted: bool = False,
    k: float = 1.0,
) -> ComfortResult:
    """Weighted r.m.s., MTVV, VDV, crest factor and comfort label (ISO 2631-1).

    Parameters
    ----------
    x : array_like
        Acceleration in m/s^2 (unweighted unless ``weighted=True``).
    fs : float
        Sampling frequency in Hz.
    weighting : {"Wk", "Wd", "band"}
        Frequency weighting applied by :func:`weight`.
    tau : float
        Integration time of the running r.m.s. in seconds (1 s for MTVV).
    weighted : bool
        ``x`` is already weighted; skip :func:`weight`.
    k : float
        The multiplying factor of the axis and place (:data:`COMFORT_AXES`), for the comfort
        label (of ``k a_w``).

    Returns
    -------
    ComfortResult

    Raises
    ------
    ProcessingError
        As :func:`weight`; or an all-zero record (``a_w = 0``, no crest factor).

    Notes
    -----
    With ``T`` the duration and ``a_w(t)`` the weighted acceleration:

    .. math::
        a_w = \\Big[\\frac1T\\int_0^T a_w^2(t)\\,dt\\Big]^{1/2}, \\qquad
        a_w(t_0) = \\Big[\\frac1\\tau\\int_{t_0-\\tau}^{t_0} a_w^2(t)\\,dt\\Big]^{1/2},
        \\qquad \\mathrm{MTVV} = \\max_{t_0} a_w(t_0), \\qquad
        \\mathrm{VDV} = \\Big[\\int_0^T a_w^4(t)\\,dt\\Big]^{1/4}

    (eq. 1, 6 with linear integration, 7, 8; integrals as sums times ``1/fs``). The
    running r.m.s. treats the signal as zero before its start, so a record shorter than
    ``tau`` gives ``MTVV = (integral of a_w^2 / tau)^(1/2)``. For a sine of amplitude ``A``
    at ``f``: ``a_w = |W(f)| A / sqrt2``, ``MTVV = a_w``, ``VDV = |W(f)| A (3T/8)^(1/4)``.
    """
    fs = check_fs(fs)
    frequency_response(0.0, weighting)  # validates the name
    aw = check_array(x, "evaluate") if weighted else weight(x, fs, weighting)
    if not (math.isfinite(tau) and tau > 0):
        msg = f"evaluate: running r.m.s. time tau must be > 0 s, found {tau!r}"
        raise ProcessingError(msg)
    n = aw.size
    duration = n / fs
    sq = aw * aw
    a_rms = math.sqrt(float(sq.mean()))
    if a_rms == 0.0:
        msg = "evaluate: the weighted signal is identically zero; nothing to evaluate"
        raise ProcessingError(msg)
    m = max(1, round(tau * fs))
    c = np.concatenate(([0.0], np.cumsum(sq)))
    window_sums = c[m:] - c[:-m] if n >= m else c[-1:]
    mtvv = math.sqrt(float(window_sums.max()) / (m if n >= m else tau * fs))
    vdv = float(np.sum(sq * sq) / fs) ** 0.25
    peak = float(np.abs(aw).max())
    crest = peak / a_rms
    mtvv_ratio = mtvv / a_rms
    vdv_ratio = vdv / (a_rms * duration**0.25)
    return ComfortResult(
        weighting=str(weighting),
        a_w=a_rms,
        mtvv=mtvv,
        vdv=vdv,
        peak=peak,
        crest_factor=crest,
        mtvv_ratio=mtvv_ratio,
        vdv_ratio=vdv_ratio,
        crest_exceeded=crest > CREST_LIMIT,
        mtvv_exceeded=mtvv_ratio > MTVV_RATIO_LIMIT,
        vdv_exceeded=vdv_ratio > VDV_RATIO_LIMIT,
        comfort=comfort_label(k * a_rms),
        duration=duration,
        fs=fs,
        k=k,
    )


@dataclass(frozen=True, kw_only=True)
class ExposureComfort:
    """ISO 2631-1 evaluation of a whole exposure, from a record taken as representative of it.

    Attributes
    ----------
    record : ComfortResult
        :func:`evaluate` of the whole record (duration ``T = record.duration``).
    exposure_s : float
        The exposure duration ``T_e`` in s: declared, or the record's own ``T``.
    declared : bool
        ``T_e`` was declared (the record stands for a longer or shorter exposure).
    vdv : float
        VDV of the exposure, ``VDV_record (T_e/T)^(1/4)`` (m/s^1.75).
    evdv : float
        BS 6841's estimated VDV ``1.4 a_w T_e^(1/4)`` (m/s^1.75), for comparison.
    """

    record: ComfortResult
    exposure_s: float
    declared: bool
    vdv: float
    evdv: float

    @property
    def a_w(self) -> float:
        """Weighted r.m.s. of the exposure (m/s^2): that of the representative record."""
        return self.record.a_w

    @property
    def comfort(self) -> str:
        """ISO 2631-1 Annex C comfort reaction(s) to ``k`` :attr:`a_w` (an indication, not a
        limit; k of :data:`COMFORT_AXES`)."""
        return comfort_label(self.record.k * self.a_w)

    @property
    def evdv_valid(self) -> bool:
        """Crest factor at most :data:`EVDV_CREST_LIMIT`: the estimate applies."""
        return self.record.crest_factor <= EVDV_CREST_LIMIT

    @property
    def basic_method_enough(self) -> bool:
        """None of the 6.3.3 ratio limits (nor the crest factor of 9) is exceeded: a_w alone
        describes the exposure, and so does its comfort label."""
        r = self.record
        return not (r.mtvv_exceeded or r.vdv_exceeded or r.crest_exceeded)

    @property
    def method(self) -> str:
        """How the exposure was evaluated, in words (for the report)."""
        r = self.record
        if not self.declared:
            return (
                f"the whole record of {r.duration:.3g} s taken as the exposure (no "
                "[[runs]] exposure_s declared)"
            )
        return (
            f"the record of {r.duration:.3g} s taken as representative of an exposure of "
            f"{self.exposure_s:.4g} s ([[runs]] exposure_s): a_w unchanged, VDV scaled by "
            f"(T_e/T)^(1/4) = {(self.exposure_s / r.duration) ** 0.25:.3g}"
        )


def evaluate_exposure(
    x: Any,
    fs: float,
    weighting: Weighting = "Wk",
    *,
    exposure_s: float | None = None,
    k: float = 1.0,
) -> ExposureComfort:
    """ISO 2631-1 values of a whole exposure from a record that represents it.

    Parameters
    ----------
    x : array_like
        The whole record, acceleration in m/s^2 (unweighted).
    fs : float
        Sampling frequency in Hz.
    weighting : {"Wk", "Wd", "band"}
        As for :func:`evaluate`.
    exposure_s : float, optional
        The exposure ``T_e`` the record stands for, s (within :data:`EXPOSURE_S`); default:
        the record's own duration.
    k : float
        As for :func:`evaluate`.

    Returns
    -------
    ExposureComfort

    Raises
    ------
    ProcessingError
        As :func:`evaluate`, or an exposure duration outside :data:`EXPOSURE_S`.

    Notes
    -----
    With ``T`` the record's duration and the record taken as representative of the
    exposure (a stationary vibration repeated for ``T_e``), the r.m.s. does not change and
    the fourth-power integral grows with the duration (ISO 2631-1, 6.3.2):

    .. math:: a_{w,e} = a_w, \\qquad
              \\mathrm{VDV}_e = \\Big[\\frac{T_e}{T}\\int_0^T a_w^4\\,dt\\Big]^{1/4}
              = \\mathrm{VDV}\\,(T_e/T)^{1/4}, \\qquad
              \\mathrm{eVDV} = 1.4\\,a_w\\,T_e^{1/4}

    (eVDV: BS 6841, for crest factors up to 6). The ratios of 6.3.3, ``MTVV/a_w`` and
    ``VDV/(a_w T^(1/4))``, are the record's (the second does not change with the scaling).
    When one exceeds its limit (1.5, 1.75), a_w alone underestimates the exposure: the
    comfort label of Annex C, which refers to a_w, is then only indicative.
    """
    fs = check_fs(fs)
    if exposure_s is not None:
        exposure_s = check_range(
            exposure_s, EXPOSURE_S, "exposure_s", "evaluate exposure", error=ProcessingError
        )
    record = evaluate(x, fs, weighting, k=k)
    t_e = record.duration if exposure_s is None else float(exposure_s)
    return ExposureComfort(
        record=record,
        exposure_s=t_e,
        declared=exposure_s is not None,
        vdv=record.vdv * (t_e / record.duration) ** 0.25,
        evdv=1.4 * record.a_w * t_e**0.25,
    )


def _check_acceleration(signal: Signal, what: str) -> None:
    if not isinstance(signal, Signal):
        msg = f"{what}: expected a Signal, found {type(signal).__name__}"
        raise ProcessingError(msg)
    if signal.unit not in ("", "m/s^2"):
        msg = (
            f"{what}: {signal.source or 'signal'} {signal.name!r} is in {signal.unit!r}; "
            "ISO 2631-1 needs acceleration in m/s^2"
        )
        raise ProcessingError(msg)


def weight_signal(signal: Signal, weighting: Weighting = "Wk") -> Signal:
    """:func:`weight` on a :class:`Signal`; appends a ``"weight"`` step to its history."""
    _check_acceleration(signal, "weight")
    data = weight(signal.data, signal.fs, weighting)
    return signal.with_step(data, Step(name="weight", params={"weighting": weighting}))


def evaluate_signal(signal: Signal, weighting: Weighting = "Wk") -> ComfortResult:
    """:func:`evaluate` on a :class:`Signal` (acceleration in m/s^2)."""
    _check_acceleration(signal, "evaluate")
    return evaluate(signal.data, signal.fs, weighting)
