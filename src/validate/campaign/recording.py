"""Read a recording with a run's reader keys: windows, gaps, resampling, the vertical of a
tilted sensor, a speed channel, and a saturation check.

:func:`read_recording` is what ``validate ingest``, ``validate inspect`` and ``validate
events`` read with. Without keys it gives what :func:`validate.io.read` gives. With them,
for every format where they make sense:

- ``start``/``end``: the run is that window of a long recording (s from the first sample);
- ``max_gap``: a longer pause between time stamps inside the window is refused, naming the
  file, the time and the gap's length;
- ``resample``: irregular time stamps go onto a uniform grid
  (:func:`validate.irregular.resample_irregular`, recorded with the original step statistics);
- ``axes``: the channel ``vertical``, the three axes along the gravity direction estimated
  from the record (:func:`validate.orientation.gravity_direction`), gravity removed;
- ``speed_channel``: that channel is kept as a :class:`~validate.speed_track.SpeedTrack` in
  every signal's metadata (``speed_channel``) instead of as a signal;
- every channel is checked for a flat top at its largest magnitude (saturation that no
  declared range reports: ``saturation`` in its metadata).

Each step is recorded in the signals' history. A raw file is only ever read.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from validate.campaign import derived
from validate.campaign.run_keys import VERTICAL, ReaderKeys
from validate.errors import FormatError
from validate.io import FORMATS, sniff, uff
from validate.io import read as read_export
from validate.io.csv_header import column_names
from validate.io.csv_timed import TimedColumn, TimedTable, read_table, uniform_rate
from validate.io.raw_bytes import release
from validate.io.reader_keys import reader_keys
from validate.irregular import (
    find_gaps,
    grid_size,
    oversampling,
    resample_irregular,
    step_statistics,
)
from validate.limits import MAX_RESAMPLED_VALUES, check_samples
from validate.signal import Signal, Step
from validate.speed_track import SpeedTrack
from validate.units import to_si

__all__ = ["CSV_ONLY_KEYS", "Recording", "read", "read_recording"]

CSV_ONLY_KEYS = ("unit", "time_column", "time_format", "units", "resample")
"""Keys for a file that has no time base or units of its own (CSV): NVGate and UFF files
give theirs, and are sampled evenly -- but for ``resample``, which a UFF file with an uneven
abscissa (record 7 spacing 0) takes."""


@dataclass(frozen=True, kw_only=True, eq=False)
class Recording:
    """A recording read with its reader keys.

    Attributes
    ----------
    path : pathlib.Path
    format : str
    channels : tuple of str
        Every channel a run may select, in the file's order, then ``vertical`` (``axes``).
    signals : tuple of Signal
        The channels built (all, or the one selected), without the speed channel.
    speed : SpeedTrack or None
        The speed channel, when ``speed_channel`` names one.
    origin : float
        The record time of the file's first sample (``start`` and ``end`` count from it).
    keys : ReaderKeys
        The keys it was read with.
    """

    path: Path
    format: str
    channels: tuple[str, ...]
    signals: tuple[Signal, ...]
    speed: SpeedTrack | None = None
    origin: float = 0.0
    keys: ReaderKeys = field(default_factory=ReaderKeys)

    def position(self, name: str) -> int:
        """The channel's position in :attr:`channels` (its place in the file)."""
        return self.channels.index(name)

    def signal(self, name: str) -> Signal:
        """The built signal named ``name``.

        Raises
        ------
        FormatError
            When two channels of the file have that name (was: the first taken, silently, by
            ``validate events`` and ``inspect``: a CSV header ``time,a [g],a [g]`` showed its
            second column never).
        """
        found = [signal for signal in self.signals if signal.name == name]
        if len(found) > 1:
            raise _shared_name(self.path, name, len(found))
        if found:
            return found[0]
        msg = f"{self.path}: channel {name!r} was not built"  # pragma: no cover
        raise FormatError(msg)


def _shared_name(path: Path, name: str, count: int) -> FormatError:
    """The refusal of a channel picked by a name ``count`` channels of the file share."""
    return FormatError(
        f"{path}: channel name {name!r} appears {count} times; a run picks channels by name: "
        "give each its own in the file"
    )


def read_recording(
    path: str | os.PathLike[str],
    keys: ReaderKeys | None = None,
    *,
    format: str | None = None,
    select: str | None = None,
    reader: Callable[..., list[Signal]] = read_export,
) -> Recording:
    """Read every channel of a recording (or only ``select``) with the reader keys applied.

    Parameters
    ----------
    path : path-like
        The raw file; only read.
    keys : ReaderKeys, optional
        The run's reader keys (default: none).
    format : str, optional
        Skip sniffing.
    select : str, optional
        Build only this channel (when the file has it): an ingest stores one channel, so
        the others are not resampled.
    reader : callable
        Reads an evenly sampled export (NVGate, UFF): :func:`validate.io.read`, or what the
        caller wraps it in.

    Returns
    -------
    Recording

    Raises
    ------
    FormatError
        Naming the file: a malformed file (the reader's error), a key the format does not
        take, a channel named by ``axes`` or ``speed_channel`` that is not there, a window
        outside the record, a gap longer than ``max_gap`` inside the window, uneven time
        stamps without ``resample``.
    """
    path = Path(path)
    if not path.is_file():
        read_export(path)  # "no such file", as the readers say it
    keys = keys or ReaderKeys()
    fmt = format or sniff(path)
    if fmt is None or fmt not in FORMATS:
        read_export(path, format=fmt)  # raises the reader's own reason
        msg = f"{path}: not a known export format"  # pragma: no cover
        raise FormatError(msg)
    if fmt == "csv":
        table = _table(path, keys)
        release(path)  # what follows works on the table's arrays
        return _from_table(table, keys, select)
    given = [k for k in CSV_ONLY_KEYS if getattr(keys, k) not in (None, ())]
    if given == ["unit"]:
        read_export(path, format=fmt, unit=keys.unit)  # the reader's own refusal
    timed = uff.read_timed(path) if given == ["resample"] and fmt == "uff" else None
    if timed is not None:  # an uneven abscissa: resampled as a CSV file's time stamps are
        release(path)
        return _from_table(timed, keys, select, fmt=fmt)
    if given:
        msg = (
            f"{path}: {', '.join(given)} {'is' if len(given) == 1 else 'are'} for CSV files "
            f"and UFF files with an uneven abscissa; the {fmt} file gives its own units and "
            "is sampled evenly (a resample step in [processing] chain changes the rate)"
        )
        raise FormatError(msg)
    signals = reader(path, format=fmt)
    release(path)
    return _from_uniform(path, fmt, signals, keys, select)


def read(
    path: str | os.PathLike[str],
    format: str | None = None,
    *,
    channel: str | None = None,
    **keys: Any,
) -> list[Signal]:
    """Read the signals of a raw file, with the reader keys of a ``[[runs]]`` entry.

    ``validate.read`` in a notebook: the same keys as a run in ``campaign.toml`` and the
    flags of ``validate inspect``, as Python values (:func:`validate.io.reader_keys.
    reader_keys`).

    Parameters
    ----------
    path : path-like
        The exported file (NVGate text, UFF 58/58b, CSV); only read.
    format : {"nvgate", "uff", "csv"}, optional
        Skip sniffing.
    channel : str, optional
        Return only this channel (``"vertical"`` with ``axes``).
    **keys
        ``unit``, ``units`` (``{"gFx": "g"}``), ``time_column``, ``time_format`` (``"s"``,
        ``"ms"``, ``"unix"``, ``"%H:%M:%S:%f"``), ``axes`` (three channel names: adds the
        channel ``vertical``), ``resample`` (Hz), ``max_gap`` (s), ``start``, ``end`` (s
        from the first sample), ``speed_channel``, ``speed_unit``.

    Returns
    -------
    list of Signal
        One signal per channel (the speed channel, when named, is in each signal's
        ``meta["speed_channel"]`` instead), samples in SI, the reader keys' steps (window,
        resampling, vertical) in the history.

    Raises
    ------
    FormatError
        A malformed file, an unknown reader key or a value it refuses, a key the format does
        not take, a channel the file does not hold; the message names the file.

    Examples
    --------
    >>> signals = validate.read("raw/drive.csv", time_format="%H:%M:%S:%f", unit="g",
    ...                         axes=["gFx", "gFy", "gFz"], resample=200.0,
    ...                         channel="vertical")  # doctest: +SKIP
    """
    try:
        checked = reader_keys(**keys)
    except FormatError as exc:
        raise FormatError(f"{path}: {exc}") from None
    recording = read_recording(path, checked, format=format, select=channel)
    if channel is None:
        return list(recording.signals)
    if channel not in recording.channels or channel == checked.speed_channel:
        names = [n for n in recording.channels if n != checked.speed_channel]
        msg = f"{path}: no channel {channel!r} (it holds {', '.join(map(repr, names))})"
        raise FormatError(msg)
    return [recording.signal(channel)]


def _table(path: Path, keys: ReaderKeys) -> TimedTable:
    _check_names(path, keys, column_names(path, keys.time_column))
    units = keys.units_map
    if keys.speed_channel is not None and keys.speed_unit is not None:
        units.setdefault(keys.speed_channel, keys.speed_unit)
    missing = frozenset({keys.speed_channel} if keys.speed_channel else ())
    return read_table(
        path,
        unit=keys.unit,
        units=units,
        time_column=keys.time_column,
        time_format=keys.time_format,
        missing_ok=missing,
    )


def _check_names(path: Path, keys: ReaderKeys, names: Sequence[str]) -> None:
    wanted = [("axes", a) for a in keys.axes or ()]
    if keys.speed_channel is not None:
        wanted.append(("speed_channel", keys.speed_channel))
    for key, name in wanted:
        if name not in names:
            msg = f"{path}: {key} names {name!r}, which the file does not hold (it holds "
            raise FormatError(msg + ", ".join(map(repr, names)) + ")")
    if keys.axes and VERTICAL in names:
        msg = f"{path}: the file has a channel {VERTICAL!r} already; axes would build another"
        raise FormatError(msg)


def _wanted(
    path: Path, names: Sequence[str], keys: ReaderKeys, select: str | None
) -> tuple[tuple[str, ...], list[str]]:
    """Every channel a run may select, and those to build (``select`` alone when given).

    Raises
    ------
    FormatError
        When the selected channel, an axis or the speed channel shares its name with another
        channel of the file: a run picks channels by name (was: the last of them, taken for
        each; a read of every channel builds each one in its place).
    """
    channels = (*names, *([VERTICAL] if keys.axes else []))
    wanted = [n for n in channels if n != keys.speed_channel]
    if select is not None and select in wanted:
        wanted = [select]
    picked = [select] if select is not None else []
    used = [*picked, *(keys.axes or ()), *([keys.speed_channel] if keys.speed_channel else [])]
    for name in dict.fromkeys(used):
        if names.count(name) > 1:
            raise _shared_name(path, name, names.count(name))
    return channels, wanted


def _window(path: Path, rel: np.ndarray, keys: ReaderKeys) -> tuple[int, int]:
    """Rows ``i0 .. i1 - 1`` with ``start <= rel <= end`` (``rel``: s from the first sample)."""
    start = 0.0 if keys.start is None else keys.start
    end = float(rel[-1]) if keys.end is None else keys.end
    if start > rel[-1]:
        msg = (
            f"{path}: start = {start:g} s is after the end of the record ({float(rel[-1]):.3f} "
            "s from the first sample)"
        )
        raise FormatError(msg)
    i0 = int(np.searchsorted(rel, start, side="left"))
    i1 = int(np.searchsorted(rel, end, side="right"))
    if i1 - i0 < 2:
        msg = f"{path}: the window {start:g} .. {end:g} s holds {i1 - i0} sample(s)"
        raise FormatError(msg)
    return i0, i1


def _window_step(keys: ReaderKeys, rel: np.ndarray, i0: int, i1: int) -> list[Step]:
    if keys.start is None and keys.end is None:
        return []
    params = {
        "start": keys.start,
        "end": keys.end,
        "first_sample_s": float(rel[i0]),
        "last_sample_s": float(rel[i1 - 1]),
        "time_base": "s from the first sample of the file",
    }
    return [Step(name="window", params=params)]


MIN_RESAMPLED = 4
"""Fewest samples a ``resample`` may leave (a detection and a spectrum need more)."""


def _from_table(
    table: TimedTable, keys: ReaderKeys, select: str | None, *, fmt: str = "csv"
) -> Recording:
    path = table.path
    names = [c.name for c in table.columns]
    _check_names(path, keys, names)
    channels, wanted = _wanted(path, names, keys, select)
    rel = table.time - table.time[0] if table.time[0] != 0 else table.time
    # anywhere in the file, not only in the window: a window is found by its times, which
    # then do not say where it is (seen: a second session appended to a log, whose rows a
    # search on the unsorted times left out without a word)
    back = np.flatnonzero(rel[1:] < rel[:-1])
    if back.size:
        k = int(back[0])
        msg = (
            f"{path}: {table.place(k + 1)}: the time goes back from {table.stamp(k, k + 1)} to "
            f"{table.stamp(k + 1, k)} (two recordings in one file, or a clock reset: cut the "
            "file where it does)"
        )
        raise FormatError(msg)
    i0, i1 = _window(path, rel, keys)
    gaps = find_gaps(rel[i0:i1], keys.max_gap)
    if gaps.size:
        k = i0 + int(gaps[0])
        msg = (
            f"{path}: {table.place(k + 1)}: a gap of {float(rel[k + 1] - rel[k]):.3f} s in "
            f"the time stamps after {table.stamp(k)}, longer than max_gap = {keys.max_gap:g} s;"
            " give the run a window (start, end) that avoids it, or raise max_gap"
        )
        raise FormatError(msg)
    rows = slice(i0, i1)
    times = table.time[rows]
    steps = _window_step(keys, rel, i0, i1)
    if keys.resample is None:
        fs, t0 = uniform_rate(table, rows)

        def sampled(values: np.ndarray) -> np.ndarray:
            return values
    else:
        fs, t0 = keys.resample, float(times[0])
        stats = step_statistics(times)
        factor = oversampling(stats, fs)
        span = float(times[-1] - times[0])
        points = grid_size(times, fs)
        check_samples(  # here, naming the file (was: the resampler's words alone)
            points * factor,
            f"resample to {fs:g} Hz over the {span:.6g} s the time stamps span (time_format "
            f"{table.time_format.text!r}: right for them?): the grid",
            str(path),
            error=FormatError,
            limit=MAX_RESAMPLED_VALUES,
        )
        if points < MIN_RESAMPLED:  # was: one sample, refused later without the file's name
            msg = (
                f"{path}: resample = {fs:g} Hz leaves {points} sample(s) over the {span:.6g} s "
                f"the time stamps span; give a rate of at least {MIN_RESAMPLED / span:.3g} Hz"
            )
            raise FormatError(msg)
        params = {
            "fs": fs,
            "method": "linear interpolant, cell means, Kaiser FIR decimation",
            "oversampling": factor,
            "original_steps": stats.to_dict(),
        }
        steps.append(Step(name="resample_irregular", params=params))

        def sampled(values: np.ndarray) -> np.ndarray:
            return resample_irregular(times, values, fs, stats=stats)

    columns = {c.name: c for c in table.columns}
    speed = None
    if keys.speed_channel is not None:
        c = columns[keys.speed_channel]
        original = str(c.meta.get("original_unit") or "")
        unit, values = c.unit, c.data[rows]
        if fmt != "csv":  # a CSV speed_unit is the column's unit (checked against the header)
            _check_speed_unit(path, keys, c.name, original)
            unit, original, values = _declared_speed_unit(keys, unit, original, values)
        speed = derived.speed(path, c.name, unit, original, times, values)

    def window(c: TimedColumn, data: np.ndarray) -> Signal:
        return Signal(
            data=data,
            fs=fs,
            t0=t0,
            name=c.name,
            unit=c.unit,
            quantity=c.quantity,
            source=str(path),
            meta={**c.meta, **table.meta},
            history=tuple(steps),
        )

    # the pauses the resampling fills in: the time stamps', shared by every channel
    filled = derived.filled_gaps(times) if keys.resample is not None else {}
    signals = []
    for c in table.columns:  # each in its place (two of one name are two channels)
        if c.name in wanted:
            values = c.data[rows]
            signal = window(c, sampled(values))
            extra = derived.extras(derived.saturation({c.name: values}, times), speed)
            extra |= derived.input_range(path, keys, signal) | filled
            signals.append(replace(signal, meta={**signal.meta, **extra}))
    if VERTICAL in wanted and keys.axes is not None:
        axes = [window(columns[a], columns[a].data[rows]) for a in keys.axes]  # the window
        vertical = derived.vertical(path, axes, times, sampled, speed, origin=float(table.time[0]))
        signals.append(replace(vertical, meta={**vertical.meta, **filled}))  # the axes' stamps
    return Recording(
        path=path,
        format=fmt,
        channels=channels,
        signals=tuple(signals),
        speed=speed,
        origin=float(table.time[0]),
        keys=keys,
    )


def _check_speed_unit(path: Path, keys: ReaderKeys, name: str, original: str) -> None:
    """A file that gives the speed channel's unit must agree with ``speed_unit``."""
    if keys.speed_unit is not None and original and original != keys.speed_unit:
        msg = (
            f"{path}: speed_unit is {keys.speed_unit!r} but the file gives {name!r} in {original!r}"
        )
        raise FormatError(msg)


def _declared_speed_unit(
    keys: ReaderKeys, unit: str, original: str, values: np.ndarray
) -> tuple[str, str, np.ndarray]:
    """The speed channel's (unit, original unit, values): ``speed_unit`` is the unit of a
    channel whose file gives none (an NVGate track without ``Unit``, a UFF units label
    ``NONE``, whose SI unit is at most assumed from its data type), its values converted
    to m/s; a file's own unit is kept (:func:`_check_speed_unit` has checked that it agrees)."""
    if original or keys.speed_unit is None:
        return unit, original, values
    conversion = to_si(keys.speed_unit)
    return conversion.si, keys.speed_unit, values * conversion.scale


def _cut(path: Path, signal: Signal, keys: ReaderKeys, origin: float) -> Signal:
    """An evenly sampled signal cut to the run's window, in s from ``origin``, the file's
    first sample (the step recorded). Was: from the signal's own first sample, so a UFF
    dataset starting 5 s into the file compared the pass 5 s later."""
    if keys.start is None and keys.end is None:
        return signal
    rel = (signal.t0 - origin) + np.arange(signal.npts) / signal.fs
    i0, i1 = _window(path, rel, keys)
    return replace(
        signal,
        data=signal.data[i0:i1],
        t0=signal.t0 + i0 / signal.fs,
        history=(*signal.history, *_window_step(keys, rel, i0, i1)),
    )


def _from_uniform(
    path: Path, fmt: str, read_signals: list[Signal], keys: ReaderKeys, select: str | None
) -> Recording:
    names = [s.name for s in read_signals]
    _check_names(path, keys, names)
    channels, wanted = _wanted(path, names, keys, select)
    by_name = {s.name: s for s in read_signals}
    origin = min(s.t0 for s in read_signals)  # the file's first sample
    speed = None
    if keys.speed_channel is not None:
        s = _cut(path, by_name[keys.speed_channel], keys, origin)
        original = str(s.meta.get("original_unit") or "")
        _check_speed_unit(path, keys, s.name, original)
        unit, original, values = _declared_speed_unit(keys, s.unit, original, np.asarray(s.data))
        doubt = str(s.meta.get("conversion_warning") or "")  # an NVGate Coef_A off its unit
        speed = derived.speed(path, s.name, unit, original, s.time, values, doubt)
    signals = []
    for read_signal in read_signals:  # each in its place (two of one name are two channels)
        if read_signal.name in wanted:
            s = _cut(path, read_signal, keys, origin)
            saturated = derived.saturation({s.name: np.asarray(s.data)}, s.time)
            extra = derived.extras(saturated, speed) | derived.input_range(path, keys, s)
            signals.append(replace(s, meta={**s.meta, **extra}))
    if VERTICAL in wanted and keys.axes is not None:
        axes = [_cut(path, by_name[a], keys, origin) for a in keys.axes]
        first = axes[0]
        for a in axes[1:]:
            if (a.fs, a.npts, a.t0) != (first.fs, first.npts, first.t0):
                msg = (
                    f"{path}: axes {a.name!r} ({a.npts} points at {a.fs:g} Hz) and "
                    f"{first.name!r} ({first.npts} at {first.fs:g} Hz) are not sampled alike"
                )
                raise FormatError(msg)
        signals.append(derived.vertical(path, axes, first.time, lambda x: x, speed, origin=origin))
    return Recording(
        path=path,
        format=fmt,
        channels=channels,
        signals=tuple(signals),
        speed=speed,
        origin=origin,
        keys=keys,
    )
