"""The reader keys: how to read a real, imperfect recording, declared once for a
``[[runs]]`` entry, ``validate inspect`` / ``validate events`` and :func:`validate.read`.

``unit``, ``time_column``, ``time_format``, ``units``, ``axes`` (the channel ``vertical``),
``resample``, ``max_gap``, ``start``, ``end``, ``speed_channel``, ``speed_unit``:
:class:`ReaderKeys` holds and checks them; :func:`reader_keys` builds them from Python
values (a notebook's keywords); :mod:`validate.campaign.run_keys` reads them from a manifest
or the command line, and :mod:`validate.campaign.recording` applies them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, NoReturn

from validate.errors import FormatError
from validate.io.timestamps import time_format
from validate.limits import MAX_DURATION_S, SAMPLE_RATE_HZ, short_repr
from validate.units import to_si

__all__ = [
    "DEFAULT_MAX_GAP",
    "NO_KEYS",
    "READER_KEYS",
    "VERTICAL",
    "ReaderKeys",
    "reader_keys",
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
    "input_range",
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
    input_range : str, optional
        The sensor's or the analyzer's full scale with its unit (``"2 g"``, ``"50 m/s^2"``):
        samples at it are clipped (:attr:`input_range_si`), as at an NVGate file's
        ``RangePeak``. For a file that does not declare its range (a CSV logger): a peak cut
        there, under the noise added after the cut, shows no exactly flat top, and was
        compared as measured.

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
    input_range: str | None = None

    def __post_init__(self) -> None:
        if self.time_format is not None:
            time_format(self.time_format)
        if self.resample is not None and not (
            self.resample > 0 and self.resample in SAMPLE_RATE_HZ
        ):
            _refuse(
                f"resample must be > 0 and within {SAMPLE_RATE_HZ.text()}, found {self.resample:g}"
            )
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
        if self.input_range is not None:
            self.input_range_si  # noqa: B018  (checked here: refused when not a range)
            if self.axes is not None:
                _refuse("input_range is the range of a measured channel, not of axes")

    @property
    def input_range_si(self) -> tuple[float, str] | None:
        """``input_range`` in SI and its quantity (``(19.6133, "acceleration")`` for
        ``"2 g"``); None when not given."""
        if self.input_range is None:
            return None
        found = _RANGE.fullmatch(self.input_range)
        conversion = to_si(found.group(2)) if found else None
        if found is None or conversion is None or conversion.quantity == "unknown":
            _refuse(
                f"input_range must be a number and a unit, such as '2 g' or '50 m/s^2', "
                f"found {self.input_range!r}"
            )
        value = float(found.group(1)) * conversion.scale
        if not (math.isfinite(value) and value > 0):
            _refuse(f"input_range must be > 0, found {self.input_range!r}")
        return value, conversion.quantity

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


_RANGE = re.compile(r"\s*([0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)\s*(\S.*?)\s*")
"""``input_range``: a number, then its unit."""

NO_KEYS = ReaderKeys()
"""No reader key set: the file is read as it is."""


def _refuse(problem: str) -> NoReturn:
    raise FormatError(problem)


def _number(key: str, value: Any) -> float:
    """``value`` as a finite float (not a bool; an integer beyond the float range refused)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        _refuse(f"{key} must be a number, found {short_repr(value)}")
    try:
        number = float(value)
    except OverflowError:  # a Python or TOML integer beyond the float range
        _refuse(f"{key} must be finite, found an integer beyond the float range")
    if not math.isfinite(number):
        _refuse(f"{key} must be finite, found {number!r}")
    return number


def reader_keys(**keys: Any) -> ReaderKeys:
    """The reader keys given as Python values, as in a ``[[runs]]`` table: ``units`` a
    mapping (``{"gFx": "g"}``), ``axes`` a sequence of three names, numbers for ``resample``,
    ``max_gap``, ``start`` and ``end``, strings for the others.

    Raises
    ------
    FormatError
        For a key that is not a reader key (naming them all), a value of the wrong type, or
        a value :class:`ReaderKeys` refuses.
    """
    known = {f.name for f in fields(ReaderKeys)}
    unknown = sorted(set(keys) - known)
    if unknown:
        msg = (
            f"no reader key {', '.join(map(repr, unknown))} (the reader keys: "
            f"{', '.join(sorted(known))})"
        )
        raise FormatError(msg)
    kwargs = dict(keys)
    units = kwargs.pop("units", None)
    if units is not None:
        if not isinstance(units, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in units.items()
        ):
            found = short_repr(units)
            _refuse(f'units must map column names to units, e.g. {{"gFx": "g"}}, found {found}')
        kwargs["units"] = tuple(units.items())
    axes = kwargs.pop("axes", None)
    if axes is not None:
        if isinstance(axes, str) or not isinstance(axes, Sequence):
            found = short_repr(axes)
            _refuse(f'axes must be three channel names, e.g. ["ax", "ay", "az"], found {found}')
        if not all(isinstance(a, str) for a in axes):
            _refuse(f"axes must be three channel names (strings), found {short_repr(list(axes))}")
        kwargs["axes"] = tuple(axes)
    for key in ("resample", "max_gap", "start", "end"):
        value = kwargs.get(key)
        if value is not None:
            kwargs[key] = _number(key, value)
    for key in ("unit", "time_column", "time_format", "speed_channel", "speed_unit", "input_range"):
        value = kwargs.get(key)
        if value is not None and not isinstance(value, str):
            _refuse(f"{key} must be a string, found {short_repr(value)}")
    if kwargs.get("max_gap") is None:
        kwargs.pop("max_gap", None)
    return ReaderKeys(**kwargs)
