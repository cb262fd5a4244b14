"""A long drive: the events a recording holds, for ``validate events`` (one ``[[runs]]`` entry
per pass with ``start``/``end``).

:func:`drive_events` conditions one channel of a :class:`~validate.campaign.recording.
Recording` as a campaign does by default (:data:`~validate.campaign.sections.DEFAULT_CHAIN`,
its low-pass lowered below a slow record's Nyquist frequency), detects the events
(:func:`validate.events.detect_events`) and describes each: onset, end, peak, dominant
frequency, and the mean of the speed channel over it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from validate.campaign.recording import Recording
from validate.campaign.run_keys import VERTICAL
from validate.campaign.sections import DEFAULT_CHAIN
from validate.chain import apply_chain
from validate.errors import CampaignError
from validate.events import detect_events, event_peaks, passes
from validate.signal import Signal

__all__ = ["DriveEvent", "DriveEvents", "drive_events", "pick_channel"]

NYQUIST_FRACTION = 0.4
"""A default low-pass above this fraction of the sampling rate is lowered to it."""


@dataclass(frozen=True, kw_only=True)
class DriveEvent:
    """One event of a drive; times in s from the file's first sample (as ``start``/``end``).

    Attributes
    ----------
    number : int
        1, 2, ... in time order.
    onset, end, peak_time : float
        Start, end and time of the largest envelope value.
    peak : float
        Largest |a| in the event window (m/s²).
    dominant_frequency : float
        Of the event window (Hz).
    speed_kmh : float or None
        Mean of the speed channel over ``onset .. end``; None without one (or no valid value).
    """

    number: int
    onset: float
    end: float
    peak_time: float
    peak: float
    dominant_frequency: float
    speed_kmh: float | None


@dataclass(frozen=True, kw_only=True)
class DriveEvents:
    """The events of one channel of a recording, and how they were found."""

    channel: str
    fs: float
    duration: float
    chain: tuple[dict[str, Any], ...]
    noise_floor: float
    threshold: float
    events: tuple[DriveEvent, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``validate events --json``)."""
        doc = asdict(self)
        doc["time_base"] = "s from the first sample of the file (as [[runs]] start/end)"
        return doc


def pick_channel(recording: Recording, channel: str | None) -> Signal:
    """``channel``, else ``vertical`` when ``axes`` built it, else the only channel.

    Raises
    ------
    CampaignError
        When the channel is not there, or there are several and none is named.
    """
    names = [s.name for s in recording.signals]
    if channel is None:
        if VERTICAL in names:
            channel = VERTICAL
        elif len(names) == 1:
            channel = names[0]
        else:
            msg = (
                f"{recording.path}: holds {len(names)} channels ({', '.join(map(repr, names))});"
                " name one with --channel (or give --axes for the vertical)"
            )
            raise CampaignError(msg)
    if channel not in names:
        msg = f"{recording.path}: no channel {channel!r}; it holds {', '.join(map(repr, names))}"
        raise CampaignError(msg)
    return recording.signal(channel)


def _chain(fs: float) -> tuple[dict[str, Any], ...]:
    chain = []
    for step in DEFAULT_CHAIN:
        step = dict(step)
        if step["step"] == "lowpass":
            step["cutoff"] = min(float(step["cutoff"]), NYQUIST_FRACTION * fs)
        chain.append(step)
    return tuple(chain)


def drive_events(recording: Recording, channel: str | None = None) -> DriveEvents:
    """Detect and describe the events of one channel of a recording.

    Parameters
    ----------
    recording : Recording
        Read with the reader keys.
    channel : str, optional
        As :func:`pick_channel`.

    Returns
    -------
    DriveEvents

    Raises
    ------
    CampaignError
        As :func:`pick_channel`.
    ProcessingError
        When the record is too short or too slow to be conditioned.
    """
    signal = pick_channel(recording, channel)
    chain = _chain(signal.fs)
    conditioned = apply_chain(signal, chain)
    found = detect_events(conditioned.data, conditioned.fs, t0=conditioned.t0)
    events = []
    origin = recording.origin
    for k, group in enumerate(passes(found.events), start=1):
        onset, end = group[0].onset, group[-1].end
        start, stop = group[0].window[0], group[-1].window[1]
        peaks = event_peaks(
            conditioned.data, conditioned.fs, t0=conditioned.t0, window=(start, stop), onset=onset
        )
        speed = None if recording.speed is None else recording.speed.mean(onset, end)
        events.append(
            DriveEvent(
                number=k,
                onset=onset - origin,
                end=end - origin,
                peak_time=peaks.max_abs_time - origin,
                peak=peaks.max_abs,
                dominant_frequency=peaks.dominant_frequency,
                speed_kmh=None if speed is None else 3.6 * speed,
            )
        )
    return DriveEvents(
        channel=signal.name,
        fs=signal.fs,
        duration=signal.duration,
        chain=chain,
        noise_floor=found.noise_floor,
        threshold=found.threshold,
        events=tuple(events),
    )
