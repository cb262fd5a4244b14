"""The reader keys of a ``[[runs]]`` entry (and of ``validate inspect`` / ``validate events``):
how to read a real, imperfect recording.

``time_column``, ``time_format``, ``unit``, ``units``, ``axes`` (with ``channel =
"vertical"``), ``resample``, ``max_gap``, ``start``, ``end``, ``speed_channel``,
``speed_unit``: :class:`ReaderKeys` holds and checks them (one place for both the manifest
and the command line); :func:`parse_run_keys` reads them from a ``[[runs]]`` table;
:mod:`validate.campaign.recording` applies them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from validate.campaign._checks import build, fail, number, string
from validate.errors import FormatError
from validate.io.timestamps import time_format
from validate.limits import MAX_DURATION_S, SAMPLE_RATE_HZ
from validate.units import to_si

__all__ = [
    "DEFAULT_MAX_GAP",
    "NO_KEYS",
    "READER_KEYS",
    "VERTICAL",
    "ReaderKeys",
    "keys_from_flags",
    "parse_run_keys",
]

DEFAULT_MAX_GAP = 1.0
"""Longest pause in the time stamps (s) a run accepts by default: an Android logger's 150 ms
steps are jitter, a pause of seconds is a gap."""

VERTICAL = "vertical"
"""The channel ``axes`` builds: the acceleration along gravity, gravity removed."""

READER_KEYS = (
    "time_column",
    "time_format",
    "units",
    "axes",
    "resample",
    "max_gap",
    "start",
    "end",
    "speed_channel",
    "speed_unit",
)
"""The ``[[runs]]`` keys of this module (``unit`` and ``channel`` are the manifest's own)."""


@dataclass(frozen=True, kw_only=True)
class ReaderKeys:
    """How to read one recording.

    Parameters
    ----------
    unit : str, optional
        Unit of the CSV channels whose header names none.
    time_column : str, optional
        The CSV time column's name (default: the first column).
    time_format : str, optional
        ``"s"``, ``"ms"``, ``"unix"`` or a strptime pattern (``"%H:%M:%S:%f"``).
    units : tuple of (str, str)
        Unit per CSV column, ``(("gFx", "g"), ("speed", "m/s"))``.
    axes : (str, str, str), optional
        The sensor's x, y, z channels: projected onto the gravity direction estimated from
        the record, gravity removed, as the channel :data:`VERTICAL`.
    resample : float, optional
        Rate (Hz) of the uniform grid irregular time stamps are resampled onto.
    max_gap : float
        Longest pause between time stamps (s) inside the run's window.
    start, end : float, optional
        The run's window, s from the first sample.
    speed_channel : str, optional
        A speed channel whose mean over the event is the run's measured speed.
    speed_unit : str, optional
        Its unit, when the file does not say (``"m/s"``, ``"km/h"``).

    Raises
    ------
    FormatError
        For a value out of place: an unknown time format, a rate outside
        :data:`validate.limits.SAMPLE_RATE_HZ`, ``end <= start``, axes that are not three
        distinct names, ``speed_unit`` without ``speed_channel`` or not a speed, ...
    """

    unit: str | None = None
    time_column: str | None = None
    time_format: str | None = None
    units: tuple[tuple[str, str], ...] = ()
    axes: tuple[str, str, str] | None = None
    resample: float | None = None
    max_gap: float = DEFAULT_MAX_GAP
    start: float | None = None
    end: float | None = None
    speed_channel: str | None = None
    speed_unit: str | None = None

    def __post_init__(self) -> None:
        if self.time_format is not None:
            time_format(self.time_format)
        if self.resample is not None and self.resample not in SAMPLE_RATE_HZ:
            _refuse(f"resample must be within {SAMPLE_RATE_HZ.text()}, found {self.resample:g}")
        if not (math.isfinite(self.max_gap) and 0 < self.max_gap <= MAX_DURATION_S):
            _refuse(f"max_gap must be > 0 and at most {MAX_DURATION_S:g} s, found {self.max_gap:g}")
        for key in ("start", "end"):
            value = getattr(self, key)
            if value is not None and not (math.isfinite(value) and 0 <= value <= MAX_DURATION_S):
                _refuse(
                    f"{key} must be within 0 .. {MAX_DURATION_S:g} s from the first sample, "
                    f"found {value:g}"
                )
        if self.start is not None and self.end is not None and self.end <= self.start:
            _refuse(f"end ({self.end:g} s) must be after start ({self.start:g} s)")
        if self.axes is not None:
            if len(self.axes) != 3 or len(set(self.axes)) != 3 or not all(self.axes):
                _refuse(f"axes must name three different channels, found {list(self.axes)}")
            if VERTICAL in self.axes:
                _refuse(f"axes cannot use the name {VERTICAL!r}: it is the channel they build")
        names = [name for name, _ in self.units]
        if len(set(names)) != len(names):
            _refuse("units names a column twice")
        if self.speed_unit is not None:
            if self.speed_channel is None:
                _refuse("speed_unit needs speed_channel")
            if to_si(self.speed_unit).quantity != "velocity":
                _refuse(f"speed_unit {self.speed_unit!r} is not a speed (m/s, km/h)")
        if self.speed_channel is not None and self.axes and self.speed_channel in self.axes:
            _refuse(f"speed_channel {self.speed_channel!r} is one of the axes")

    @property
    def units_map(self) -> dict[str, str]:
        """``units`` as a dict."""
        return dict(self.units)

    def options(self) -> dict[str, object]:
        """The keys that differ from the defaults, JSON-ready (the ingest key: a change of
        any of them makes a new version; ``{"unit": "g"}`` for a run that sets only that)."""
        out: dict[str, object] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value == f.default:
                continue
            if f.name == "units":
                value = dict(value)
            elif f.name == "axes":
                value = list(value)
            out[f.name] = value
        return out


NO_KEYS = ReaderKeys()
"""No reader key set: the file is read as it is."""


def _refuse(problem: str) -> None:
    raise FormatError(problem)


def keys_from_flags(
    *, units: str | None, axes: str | None, max_gap: float | None, **keys: Any
) -> ReaderKeys:
    """The reader keys given as command-line flags: ``units`` as ``NAME=UNIT,NAME=UNIT``,
    ``axes`` as ``X,Y,Z``, the others as the keys themselves (None: not given).

    Raises
    ------
    FormatError
        For ``units`` or ``axes`` not in that form, or a value :class:`ReaderKeys` refuses.
    """
    pairs = []
    for item in (units or "").split(","):
        if not item.strip():
            continue
        name, sep, unit = item.partition("=")
        if not sep or not name.strip() or not unit.strip():
            msg = f"--units {units!r}: expected NAME=UNIT,NAME=UNIT (e.g. gFx=g,speed=m/s)"
            raise FormatError(msg)
        pairs.append((name.strip(), unit.strip()))
    names = None
    if axes is not None:
        names = tuple(a.strip() for a in axes.split(","))
        if len(names) != 3:
            msg = f"--axes {axes!r}: expected three names X,Y,Z"
            raise FormatError(msg)
    return ReaderKeys(
        units=tuple(pairs),
        axes=names,  # type: ignore[arg-type]
        max_gap=DEFAULT_MAX_GAP if max_gap is None else max_gap,
        **keys,
    )


def parse_run_keys(path: Path, where: str, entry: dict[str, Any]) -> ReaderKeys:
    """The reader keys of a ``[[runs]]`` table (checked types and values).

    Raises
    ------
    ManifestError
        Naming the manifest, the run and the key; also when ``axes`` is given and
        ``channel`` is not ``"vertical"``.
    """
    kwargs: dict[str, Any] = {}
    for key in ("unit", "time_column", "time_format", "speed_channel", "speed_unit"):
        if key in entry:
            kwargs[key] = string(path, where, key, entry[key])
    for key in ("resample", "max_gap"):
        if key in entry:
            kwargs[key] = number(path, where, key, entry[key])
    for key in ("start", "end"):
        if key in entry:
            kwargs[key] = number(path, where, key, entry[key], allow_zero=True)
    if "units" in entry:
        units = entry["units"]
        if not isinstance(units, dict):
            raise fail(path, where, 'units must be a table, e.g. units = { gFx = "g" }')
        kwargs["units"] = tuple(
            (name, string(path, where, f"units.{name}", unit)) for name, unit in units.items()
        )
    if "axes" in entry:
        axes = entry["axes"]
        if not isinstance(axes, list) or not all(isinstance(a, str) for a in axes):
            raise fail(path, where, 'axes must be a list of three names, e.g. ["ax", "ay", "az"]')
        kwargs["axes"] = tuple(axes)
        channel = entry.get("channel")
        if channel != VERTICAL:
            raise fail(
                path,
                where,
                f"axes build the channel {VERTICAL!r}: set channel = {VERTICAL!r}"
                + (f" (found {channel!r})" if channel is not None else ""),
            )
    keys: ReaderKeys = build(path, where, ReaderKeys, kwargs)
    return keys
