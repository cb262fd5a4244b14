"""Bump-event detection and per-event peaks: pure functions on arrays, thin Signal wrappers.

A recording holds quiet driving (road noise, an engine tone at a steady frequency), then the
passage over the bump -- the front-axle hit and, ``(a + b) / V`` later, the rear-axle hit --
then quiet driving again. :func:`detect_events` finds the passages on the Hilbert envelope
with a threshold set from the envelope's own noise floor; each :class:`Event` lists the
axle hits (:class:`Hit`) inside it. :func:`event_peaks` measures one event window.

Split from :mod:`validate.processing` (which it uses) to keep modules small.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import fft as sfft

# scipy's signal, stats, interpolate, optimize and integrate are imported in the functions that
# use them: together ~1 s, which `validate status` and the manifest's checks do not need
from validate.errors import ProcessingError
from validate.limits import FACTOR, FRACTION, TIME_PARAMETER_S, Range, check_range, check_samples
from validate.processing import check_array, check_fs, time_to_index
from validate.signal import Signal
from validate.spectra import fourier_magnitude

__all__ = [
    "DETECTION_LIMITS",
    "PASS_MERGE_S",
    "Event",
    "EventDetection",
    "EventPeaks",
    "Hit",
    "detect_events",
    "detect_signal_events",
    "envelope",
    "event_peaks",
    "interpolate_peak",
    "passes",
    "peaks_of_events",
]

_MAD_TO_SIGMA = 1.4826  # 1 / Phi^-1(3/4): MAD -> standard deviation for a Gaussian

DETECTION_LIMITS: dict[str, Range] = {
    "threshold_factor": FACTOR,
    "min_ratio": FACTOR,
    "min_separation": TIME_PARAMETER_S,
    "hit_separation": TIME_PARAMETER_S,
    "hit_prominence": FRACTION,
    "end_factor": FACTOR,
    "quiet": TIME_PARAMETER_S,
    "lookback": TIME_PARAMETER_S,
    "pre": TIME_PARAMETER_S,
    "post": TIME_PARAMETER_S,
}
"""Allowed values of each :func:`detect_events` parameter (zero, or a magnitude in the range:
times in s from :data:`validate.limits.TIME_PARAMETER_S`, factors from
:data:`validate.limits.FACTOR`, ``hit_prominence`` a :data:`validate.limits.FRACTION`)."""


@dataclass(frozen=True, kw_only=True)
class Hit:
    """One axle hit: a prominent maximum of the envelope.

    Attributes
    ----------
    onset : float
        Start of the hit in seconds (change point of the envelope's energy, see
        :func:`detect_events`).
    peak_time : float
        Time of the envelope maximum in seconds.
    envelope_peak : float
        Envelope maximum (signal unit).
    """

    onset: float
    peak_time: float
    envelope_peak: float


@dataclass(frozen=True, kw_only=True)
class Event:
    """One passage over the bump (one or more axle hits closer than ``min_separation``).

    Attributes
    ----------
    onset : float
        Onset of the first hit, seconds.
    end : float
        First instant after the last hit from which the envelope stays below the end level
        for ``quiet`` seconds (or the next event's onset, or the end of the recording).
    peak_time : float
        Time of the largest ``|x|`` in ``[onset, end)`` (parabolic interpolation), seconds.
    peak : float
        That largest ``|x|`` (interpolated).
    window : (float, float)
        ``(onset - pre, end + post)`` clipped to the recording and to the neighbouring
        events: the window to measure (:func:`event_peaks`).
    hits : tuple of Hit
        The axle hits, in time order.
    """

    onset: float
    end: float
    peak_time: float
    peak: float
    window: tuple[float, float]
    hits: tuple[Hit, ...]

    @property
    def duration(self) -> float:
        """``end - onset`` in seconds."""
        return self.end - self.onset

    @property
    def hit_intervals(self) -> tuple[float, ...]:
        """Times between successive hit onsets (front to rear axle: ``(a + b) / V``)."""
        return tuple(b.onset - a.onset for a, b in zip(self.hits, self.hits[1:], strict=False))


@dataclass(frozen=True, kw_only=True)
class EventDetection:
    """Result of :func:`detect_events`; ``events`` is empty when nothing rose above noise.

    Attributes
    ----------
    events : tuple of Event
        Passages in time order.
    noise_floor : float
        Median of the envelope (the background level: noise, engine tone).
    noise_spread : float
        ``1.4826 * median(|envelope - noise_floor|)``, a robust standard deviation.
    threshold : float
        Detection level used.
    fs, t0, duration : float
        Sampling frequency, start time and duration of the recording.
    params : dict
        The detection parameters.
    """

    events: tuple[Event, ...]
    noise_floor: float
    noise_spread: float
    threshold: float
    fs: float
    t0: float
    duration: float
    params: dict[str, Any]

    @property
    def detected(self) -> bool:
        """True when at least one event was found."""
        return bool(self.events)

    @property
    def hits(self) -> tuple[Hit, ...]:
        """All axle hits of all events, in time order."""
        return tuple(h for e in self.events for h in e.hits)


def envelope(x: Any) -> np.ndarray:
    """Hilbert envelope ``|x + j H{x}|`` with odd-reflection padding against edge effects.

    The instantaneous amplitude: smooth through the oscillation of a ringing mode, so a
    decaying response is one peak, not one per half-cycle. The signal is extended at each
    end by its point reflection (which continues value and slope), so the FFT's implied
    periodic wrap sits one signal length away from the data. The ``1/t`` kernel of the
    Hilbert transform spreads a pulse's low-frequency content before its start, which is why
    onsets are not read off the envelope (see :func:`detect_events`).
    """
    from scipy import signal as sps

    arr = check_array(x, "envelope")
    m = arr.size - 1
    padded = np.pad(arr, m, mode="reflect") if m > 0 else arr
    n_fft = sfft.next_fast_len(padded.size)
    return np.abs(sps.hilbert(padded, N=n_fft)[m : m + arr.size])


def interpolate_peak(y: np.ndarray, i: int) -> tuple[float, float]:
    """Parabolic interpolation of the extremum at sample ``i``.

    Returns
    -------
    offset : float
        Position of the vertex in samples relative to ``i`` (``|offset| <= 0.5``).
    value : float
        Value at the vertex.

    Notes
    -----
    Through ``(y[i-1], y[i], y[i+1])``:
    ``d = (y[i-1] - y[i+1]) / (2 (y[i-1] - 2 y[i] + y[i+1]))``,
    ``value = y[i] - (y[i-1] - y[i+1]) d / 4``. At the ends of ``y`` the sample is returned.
    """
    if i <= 0 or i >= y.size - 1:
        return 0.0, float(y[i])
    a, b, c = float(y[i - 1]), float(y[i]), float(y[i + 1])
    den = a - 2.0 * b + c
    if den == 0.0:
        return 0.0, b
    d = min(0.5, max(-0.5, 0.5 * (a - c) / den))
    return d, b - 0.25 * (a - c) * d


PASS_MERGE_S = 1.0
"""An event that starts less than this (s) after the previous one ends is that pass's tail
(the body still ringing): both belong to one pass over the bump."""


def passes(events: Sequence[Event]) -> list[tuple[Event, ...]]:
    """The events (in time order) grouped into passes over the bump: an event that starts
    less than :data:`PASS_MERGE_S` after the previous one ends joins its pass."""
    groups: list[list[Event]] = []
    for event in events:
        if groups and event.onset - groups[-1][-1].end < PASS_MERGE_S:
            groups[-1].append(event)
        else:
            groups.append([event])
    return [tuple(g) for g in groups]


def detect_events(
    x: Any,
    fs: float,
    *,
    t0: float = 0.0,
    threshold_factor: float = 8.0,
    min_ratio: float = 2.0,
    min_separation: float = 1.0,
    hit_separation: float = 0.15,
    hit_prominence: float = 0.5,
    end_factor: float = 3.0,
    quiet: float = 0.05,
    lookback: float = 0.25,
    pre: float = 0.05,
    post: float = 0.1,
) -> EventDetection:
    """Find the passages over the bump, and the axle hits inside each.

    Parameters
    ----------
    x : array_like
        Conditioned acceleration (offset removed, filtered as wanted).
    fs : float
        Sampling frequency in Hz.
    t0 : float
        Time of the first sample; all times returned are in this time base.
    threshold_factor : float
        Threshold ``= noise_floor + threshold_factor * noise_spread``. The default 8 puts it
        at about 6.5 sigma for Gaussian noise (envelope exceedance probability ~1e-9 per
        sample).
    min_ratio : float
        The threshold is at least ``min_ratio * noise_floor``: an event must stand clear of a
        steady background (an engine tone has a nearly constant envelope, hence a tiny
        spread).
    min_separation : float
        Hits whose onsets are closer than this (seconds) belong to one event. The default
        1 s groups front and rear axle hits (0.2-0.6 s apart) into one passage; a value
        below the axle spacing (e.g. 0.15 s) reports each hit as its own event.
    hit_separation : float
        Minimum time between two hits (envelope peaks), seconds.
    hit_prominence : float
        A hit's envelope peak must rise above the dip that separates it from its neighbours
        by at least this fraction of its height above the noise floor.
    end_factor : float
        End level ``noise_floor + end_factor * noise_spread``.
    quiet : float
        The envelope must stay below the end level this long (s) for the event to end.
    lookback : float
        How far before the threshold crossing (s) the onset is searched.
    pre, post : float
        Margins (s) added before the onset and after the end to form ``Event.window``.

    Returns
    -------
    EventDetection
        With ``events == ()`` when no hit rises above the threshold; ``noise_floor`` and
        ``threshold`` are reported either way.

    Raises
    ------
    ProcessingError
        Empty or non-finite samples, ``fs <= 0``, or a parameter that is negative or outside
        :data:`DETECTION_LIMITS` (times up to 60 s, factors up to 1000).

    Notes
    -----
    Envelope ``e = |x_a|`` of the analytic signal of ``x - median(x)`` (:func:`envelope`).
    Noise floor ``m = median(e)``, spread ``s = 1.4826 median(|e - m|)`` [1]_; both ignore a
    short event in a long recording. Hits are envelope maxima above the threshold
    ``max(m + k s, min_ratio m)`` (``scipy.signal.find_peaks`` with ``hit_separation`` and the
    prominence rule). Onset of each hit: the AIC change point [2]_ of the raw samples
    ``x[a..p]`` between a quiet stretch and the hit's envelope peak ``p``,

    .. math:: k^* = \\arg\\min_k\\ k \\log \\sigma^2(x_{a..k}) + (N-k) \\log \\sigma^2(x_{k..p})

    where ``a`` is ``lookback`` before the threshold crossing (after a previous hit: no
    earlier than half-way from it). The raw samples are used because the Hilbert
    envelope leaks a pulse's low-frequency content tens of milliseconds before it starts;
    the variance split is insensitive to a steady engine tone. Accuracy on synthetic
    recordings (noise, engine tone, damped 10 Hz hits, 1 kHz): first hit within 4 ms (the
    pick lags a gradual rise by the time it takes to emerge from the background); a second
    hit arriving on the tail of the first within about 8 ms. A second hit that lands on
    strong ringing of the first (lightly damped wheel hop) is found, but its onset can be
    tens of milliseconds off: there the variance does not change enough.

    Hits are meant to be read on wheel/suspension (unsprung) acceleration; on body
    acceleration the slow body mode dominates and ``hit_prominence``/``hit_separation``
    decide what counts as a second hit.

    References
    ----------
    .. [1] P. J. Rousseeuw, C. Croux, "Alternatives to the median absolute deviation",
       J. Am. Stat. Assoc. 88 (1993) 1273-1283.
    .. [2] H. Akaike, "A new look at the statistical model identification", IEEE Trans.
       Autom. Control 19 (1974) 716-723; N. Maeda, "A method for reading and checking phase
       times in autoprocessing system of seismic wave data", Zisin 38 (1985) 365-379.
    """
    from scipy import signal as sps

    arr = check_array(x, "detect_events", min_size=3)
    fs = check_fs(fs)
    params = {
        "threshold_factor": threshold_factor,
        "min_ratio": min_ratio,
        "min_separation": min_separation,
        "hit_separation": hit_separation,
        "hit_prominence": hit_prominence,
        "end_factor": end_factor,
        "quiet": quiet,
        "lookback": lookback,
        "pre": pre,
        "post": post,
    }
    for key, value in params.items():
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
            msg = f"detect_events {key}: expected a number >= 0, found {value!r}"
            raise ProcessingError(msg)
        check_range(
            value, DETECTION_LIMITS[key], key, "detect_events", error=ProcessingError, zero=True
        )
    n = arr.size
    xc = arr - np.median(arr)
    env = envelope(xc)
    floor = float(np.median(env))
    spread = _MAD_TO_SIGMA * float(np.median(np.abs(env - floor)))
    # 1e-3 of the maximum: on a silent (all-zero) background, rounding noise is no event
    threshold = max(floor + threshold_factor * spread, min_ratio * floor, 1e-3 * env.max())
    result = {
        "noise_floor": floor,
        "noise_spread": spread,
        "threshold": threshold,
        "fs": fs,
        "t0": float(t0),
        "duration": n / fs,
        "params": params,
    }
    if not env.max() > threshold:
        return EventDetection(events=(), **result)

    back = max(2, round(lookback * fs))
    distance = max(1, round(min(hit_separation, min_separation) * fs))
    idx, props = sps.find_peaks(env, height=threshold, distance=distance, prominence=0.0)
    peaks = [
        int(p)
        for p, q in zip(idx, props["prominences"], strict=True)
        if q >= hit_prominence * (env[p] - floor)
    ]
    if not peaks:
        return EventDetection(events=(), **result)

    onsets = []
    prev = -1
    for p in peaks:
        lo = prev + 1
        below = np.flatnonzero(env[lo:p] <= threshold)
        if below.size:  # rose from below the threshold: search the lookback before it
            crossing = lo + int(below[-1]) + 1
            # after a previous hit, skip the first half of the gap where it still rings
            a = max(lo + (crossing - lo) // 2 if prev >= 0 else 0, crossing - back)
        else:  # the previous hit still rings: search the second half of the gap, whose
            # ringing is close to stationary
            a = max(lo + (p - lo) // 2, p - back)
        onsets.append(a + _aic_pick(xc[a : p + 1]))
        prev = p

    # group hits into passages
    groups: list[list[int]] = [[0]]
    for j in range(1, len(peaks)):
        if (onsets[j] - onsets[groups[-1][-1]]) / fs < min_separation:
            groups[-1].append(j)
        else:
            groups.append([j])

    end_level = floor + end_factor * spread
    n_quiet = max(1, round(quiet * fs))
    starts = [onsets[g[0]] for g in groups]
    ends = []
    for k, g in enumerate(groups):
        limit = starts[k + 1] if k + 1 < len(groups) else n
        ends.append(_end(env, peaks[g[-1]], limit, end_level, n_quiet))

    events = []
    for k, g in enumerate(groups):
        i0, i1 = starts[k], max(ends[k], starts[k] + 1)
        seg = np.abs(arr[i0:i1])
        i_pk = i0 + int(np.argmax(seg))
        sign = 1.0 if arr[i_pk] >= 0 else -1.0
        off, val = interpolate_peak(sign * arr, i_pk)
        lo = ends[k - 1] if k > 0 else 0
        hi = starts[k + 1] if k + 1 < len(groups) else n
        w0 = max(lo, i0 - round(pre * fs))
        w1 = min(hi, i1 + round(post * fs))
        hits = tuple(
            Hit(
                onset=t0 + onsets[j] / fs,
                peak_time=t0 + peaks[j] / fs,
                envelope_peak=float(env[peaks[j]]),
            )
            for j in g
        )
        events.append(
            Event(
                onset=t0 + i0 / fs,
                end=t0 + i1 / fs,
                peak_time=t0 + (i_pk + off) / fs,
                peak=float(val),
                window=(t0 + w0 / fs, t0 + w1 / fs),
                hits=hits,
            )
        )
    return EventDetection(events=tuple(events), **result)


def _aic_pick(seg: np.ndarray) -> int:
    """Index that best splits ``seg`` into two parts of different variance (AIC picker).

    ``AIC(k) = k log var(seg[:k]) + (N - k) log var(seg[k:])`` (Maeda 1985), minimised.
    """
    n = seg.size
    if n < 6:
        return 0
    k = np.arange(2, n - 1)
    c1 = np.cumsum(seg)
    c2 = np.cumsum(seg * seg)
    var1 = c2[k - 1] / k - (c1[k - 1] / k) ** 2
    var2 = (c2[-1] - c2[k - 1]) / (n - k) - ((c1[-1] - c1[k - 1]) / (n - k)) ** 2
    tiny = 1e-300
    aic = k * np.log(np.maximum(var1, tiny)) + (n - k) * np.log(np.maximum(var2, tiny))
    return int(k[np.argmin(aic)])


def _end(env: np.ndarray, p: int, limit: int, level: float, n_quiet: int) -> int:
    """First index after ``p`` from which ``env <= level`` for ``n_quiet`` samples."""
    if p >= limit:
        return limit
    quiet = env[p:limit] <= level
    if not quiet.any():
        return limit
    # run-length of consecutive quiet samples
    edges = np.diff(np.concatenate(([0], quiet.astype(np.int8), [0])))
    run_starts = np.flatnonzero(edges == 1)
    run_ends = np.flatnonzero(edges == -1)
    for s, e in zip(run_starts, run_ends, strict=True):
        if e - s >= n_quiet or p + e >= limit:
            return p + int(s)
    return limit


@dataclass(frozen=True, kw_only=True)
class EventPeaks:
    """Peaks of one event window (signal unit, times in seconds).

    Attributes
    ----------
    max_abs : float
        Largest ``|x|`` (the seed's "maximum acceleration"), interpolated.
    max_abs_time : float
        Its time.
    time_from_onset : float
        ``max_abs_time - onset``.
    positive, positive_time : float
        Largest value of ``x`` and its time.
    negative, negative_time : float
        Smallest value of ``x`` (negative for a bump response) and its time.
    peak_to_peak : float
        ``positive - negative``.
    dominant_frequency : float
        Frequency (Hz) of the largest ``|X(f)|`` (Fourier-transform magnitude, rectangular
        window over the whole window: :func:`validate.spectra.fourier_magnitude`) in
        ``[fmin, fmax]``, refined by parabolic interpolation; ``nan`` when the window is flat.
    frequency_resolution : float
        ``1/T`` of the window (Hz): two spectral peaks closer than this are not resolved,
        and the dominant frequency means no more than about half of it.
    tail_ratio : float
        ``max |x|`` over the window's last 5 % over ``max |x|``
        (:attr:`validate.spectra.TransientSpectrum.tail_ratio`): near 0 when the response has
        decayed inside the window, so that the rectangular window truncates nothing; a
        noise floor (road, sensor) keeps it above 0.
    onset : float
        Onset used for ``time_from_onset`` (the window start when not given).
    window : (float, float)
        The window measured.
    """

    max_abs: float
    max_abs_time: float
    time_from_onset: float
    positive: float
    positive_time: float
    negative: float
    negative_time: float
    peak_to_peak: float
    dominant_frequency: float
    frequency_resolution: float
    tail_ratio: float
    onset: float
    window: tuple[float, float]

    @property
    def dominant_frequency_u(self) -> float:
        """Half the resolution, ``1/(2T)`` (Hz): what the dominant frequency is good to."""
        return 0.5 * self.frequency_resolution


def event_peaks(
    x: Any,
    fs: float,
    *,
    t0: float = 0.0,
    window: tuple[float, float] | None = None,
    onset: float | None = None,
    fmin: float = 0.5,
    fmax: float | None = None,
    resolution: float = 0.05,
) -> EventPeaks:
    """Peak values, their times and the dominant frequency of one event window.

    Parameters
    ----------
    x : array_like
        Samples of the whole recording (or of the window alone with ``window=None``).
    fs : float
        Sampling frequency in Hz.
    t0 : float
        Time of the first sample of ``x``.
    window : (float, float), optional
        ``[start, end)`` in seconds, e.g. ``Event.window``. Default: all of ``x``.
    onset : float, optional
        Event onset for ``time_from_onset`` (``Event.onset``); default: the window start.
    fmin, fmax : float
        Search range of the dominant frequency in Hz (``fmax`` default: Nyquist).
    resolution : float
        Bin spacing (Hz) of the zero-padded Fourier transform searched for the dominant
        frequency (an interpolation); the resolution is ``1 / window length``
        (:attr:`EventPeaks.frequency_resolution`).

    Returns
    -------
    EventPeaks

    Raises
    ------
    ProcessingError
        Empty or non-finite samples, ``fs <= 0``, a window outside the signal, fewer than
        3 samples in the window, or an empty frequency range.

    Notes
    -----
    Each extremum is refined by a parabola through the extreme sample and its two
    neighbours (:func:`interpolate_peak`), so the value does not depend on where the samples
    fall. Without it the worst case (peak half-way between samples) reads low by
    ``1 - cos(pi f / fs)`` for a sinusoidal peak of frequency ``f``: 1.2e-4 (0.012 %) for a
    5 Hz body mode at 1 kHz, 3.1e-5 at 2 kHz; 4.9e-4 and 7.1e-4 for a 10 and 12 Hz wheel
    hop at 1 kHz (1.8e-4 for 12 Hz at 2 kHz) -- negligible. A half-sine pulse sampled with
    10 samples per pulse reads up to ``1 - cos(pi/20)`` = 1.2 % low (4.9 % at 5 samples);
    with the parabola the worst case is 2.3e-4 (0.023 %; 0.35 % at 5 samples), and below
    1e-6 for the sinusoidal cases above. Times are refined by the same parabola.

    The dominant frequency is the largest peak of the Fourier-transform magnitude
    ``|X(f)| = |Δt Σ (x_n - x̃) e^{-j2πfnΔt}|`` of the window (``x̃`` its median, the
    baseline; no taper: a Hann window would weight an impact at the window's start by
    almost nothing), zero padded to ``resolution`` and refined by a parabola. It is only
    meaningful to about ``1/(2T)`` (:attr:`EventPeaks.dominant_frequency_u`), and it jumps
    between modes of similar ``|X|`` (body mode, wheel hop): the modes themselves come from
    :func:`validate.modes.free_decay_modes`.
    """
    arr = check_array(x, "event_peaks")
    fs = check_fs(fs)
    if window is None:
        sl = slice(0, arr.size)
        window = (t0, t0 + arr.size / fs)
    else:
        sl = time_to_index(arr.size, fs, float(window[0]), float(window[1]), t0)
    seg = arr[sl]
    if seg.size < 3:
        msg = f"event_peaks: window {window} holds {seg.size} samples; expected at least 3"
        raise ProcessingError(msg)
    t_start = t0 + sl.start / fs
    onset = float(window[0]) if onset is None else float(onset)

    i_pos = int(np.argmax(seg))
    i_neg = int(np.argmin(seg))
    d_pos, v_pos = interpolate_peak(seg, i_pos)
    d_neg, v_neg = interpolate_peak(-seg, i_neg)
    v_neg = -v_neg
    t_pos = t_start + (i_pos + d_pos) / fs
    t_neg = t_start + (i_neg + d_neg) / fs
    if v_pos >= -v_neg:
        max_abs, t_max = v_pos, t_pos
    else:
        max_abs, t_max = -v_neg, t_neg

    nyq = fs / 2.0
    f_hi = nyq if fmax is None else min(float(fmax), nyq)
    if not 0.0 <= fmin < f_hi:
        msg = f"event_peaks: frequency range [{fmin:g}, {f_hi:g}] Hz is empty (fs = {fs:g} Hz)"
        raise ProcessingError(msg)
    if not (isinstance(resolution, int | float) and math.isfinite(resolution) and resolution > 0):
        msg = f"event_peaks: resolution must be a number > 0 Hz, found {resolution!r}"
        raise ProcessingError(msg)
    check_samples(
        fs / resolution,
        f"event_peaks: a spectrum at {resolution:g} Hz spacing",
        error=ProcessingError,
    )
    spec = fourier_magnitude(seg - np.median(seg), fs, resolution=resolution)
    band = np.flatnonzero((spec.frequency >= fmin) & (spec.frequency <= f_hi))
    f_dom = math.nan
    if band.size and spec.value[band].max() > 0:
        k = int(band[np.argmax(spec.value[band])])
        d, _ = interpolate_peak(spec.value, k)
        f_dom = float(spec.frequency[k] + d * spec.bin_spacing_hz)

    return EventPeaks(
        max_abs=float(max_abs),
        max_abs_time=float(t_max),
        time_from_onset=float(t_max - onset),
        positive=float(v_pos),
        positive_time=float(t_pos),
        negative=float(v_neg),
        negative_time=float(t_neg),
        peak_to_peak=float(v_pos - v_neg),
        dominant_frequency=f_dom,
        frequency_resolution=spec.resolution_hz,
        tail_ratio=spec.tail_ratio,
        onset=onset,
        window=(float(window[0]), float(window[1])),
    )


def peaks_of_events(
    x: Any, fs: float, detection: EventDetection, *, t0: float = 0.0, **kwargs: Any
) -> tuple[EventPeaks, ...]:
    """:func:`event_peaks` of every event of ``detection`` (its window and onset)."""
    return tuple(
        event_peaks(x, fs, t0=t0, window=e.window, onset=e.onset, **kwargs)
        for e in detection.events
    )


def detect_signal_events(signal: Signal, **kwargs: Any) -> EventDetection:
    """:func:`detect_events` on a :class:`Signal` (times in its time base)."""
    return detect_events(signal.data, signal.fs, t0=signal.t0, **kwargs)
