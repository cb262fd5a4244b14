"""Time stamps of logged records: seconds, milliseconds, Unix time and clock times.

Data loggers write time in many ways: seconds or milliseconds from the start, seconds since
1970 (Unix time, ``1492638964.5``), or the time of day with no date (``19:00:25:0160``, four
sub-second digits), which wraps past midnight. :func:`time_format` checks a ``time_format``
key; :func:`numeric_seconds` and :func:`parse_clock` turn a time column into seconds, and
:func:`unwrap_midnight` makes clock times increase across midnight. Pure functions: the CSV
reader (:mod:`validate.io.csv_table`) names the file and the line.
"""

from __future__ import annotations

import datetime as dt
import re
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from validate.errors import FormatError
from validate.io._fast_clock import FAST_ROWS, FIELDS, clock_seconds
from validate.limits import MAX_ABS_START_S

__all__ = [
    "DAY_S",
    "NUMERIC_FORMATS",
    "ClockTimes",
    "TimeFormat",
    "describe_stamp",
    "numeric_seconds",
    "parse_clock",
    "time_format",
    "unwrap_midnight",
]

NUMERIC_FORMATS = ("s", "ms", "unix")
"""``time_format`` values for a numeric time column: seconds, milliseconds, seconds since
1970-01-01 00:00 UTC. Anything else is a strptime pattern."""

DAY_S = 86_400.0
"""Seconds in a day: a clock time that steps back by more than half of it wrapped past midnight."""

_FIELDS: dict[str, tuple[str, int, int]] = {
    # directive: (regex, smallest, largest value)
    "H": (r"\d{1,2}", 0, 24),
    "M": (r"\d{1,2}", 0, 59),
    "S": (r"\d{1,2}", 0, 61),
    "f": (r"\d{1,9}", 0, 999_999_999),
    "Y": (r"\d{4}", 1, 9999),
    "y": (r"\d{2}", 0, 99),
    "m": (r"\d{1,2}", 1, 12),
    "d": (r"\d{1,2}", 1, 31),
    "j": (r"\d{1,3}", 1, 366),
}
"""The strptime directives a ``time_format`` pattern may hold (all numeric)."""
_DATE = frozenset("Yymdj")


@dataclass(frozen=True, kw_only=True)
class TimeFormat:
    """A checked ``time_format``.

    Attributes
    ----------
    text : str
        As given: ``"s"``, ``"ms"``, ``"unix"`` or a strptime pattern (``"%H:%M:%S:%f"``).
    kind : {"s", "ms", "unix", "pattern"}
        Numeric kinds are parsed as numbers; a pattern as text.
    directives : tuple of str
        The pattern's directives in order (``("H", "M", "S", "f")``); empty when numeric.
    """

    text: str
    kind: Literal["s", "ms", "unix", "pattern"]
    directives: tuple[str, ...] = ()

    @property
    def numeric(self) -> bool:
        """The time column holds numbers."""
        return self.kind != "pattern"

    @property
    def has_date(self) -> bool:
        """The pattern holds a date (then it never wraps past midnight)."""
        return bool(_DATE.intersection(self.directives))


def time_format(text: str) -> TimeFormat:
    """Check a ``time_format`` value.

    Parameters
    ----------
    text : str
        ``"s"``, ``"ms"``, ``"unix"`` or a strptime pattern made of the numeric directives
        ``%H %M %S %f %Y %y %m %d %j`` (and ``%%``) with literal characters between them.

    Returns
    -------
    TimeFormat

    Raises
    ------
    FormatError
        For a pattern with another directive (``%b``, ``%z``, ...), a directive twice, or no
        time of day and no date at all.
    """
    if text in NUMERIC_FORMATS:
        return TimeFormat(text=text, kind=text)  # type: ignore[arg-type]
    directives = []
    for match in re.finditer(r"%(.?)", text):
        code = match.group(1)
        if code == "%":
            continue
        if code not in _FIELDS:
            known = " ".join(f"%{c}" for c in _FIELDS)
            msg = (
                f"time_format {text!r}: directive %{code} is not supported (expected "
                f"'s', 'ms', 'unix' or a pattern of {known})"
            )
            raise FormatError(msg)
        if code in directives:
            msg = f"time_format {text!r}: %{code} appears twice"
            raise FormatError(msg)
        directives.append(code)
    if not directives:
        msg = (
            f"time_format {text!r}: expected 's', 'ms', 'unix' or a strptime pattern such as "
            "'%H:%M:%S:%f'"
        )
        raise FormatError(msg)
    return TimeFormat(text=text, kind="pattern", directives=tuple(directives))


def numeric_seconds(values: np.ndarray, fmt: TimeFormat, *, first_line: int = 0) -> np.ndarray:
    """Seconds from a numeric time column: ``s`` as is, ``ms`` divided by 1000, ``unix``
    (seconds since 1970) as is.

    Raises
    ------
    FormatError
        For Unix time outside 0 .. :data:`validate.limits.MAX_ABS_START_S` (``1.49e12`` is
        milliseconds: use ``time_format = "ms"``); the message gives the row, or the file's
        line when ``first_line`` (that of the first value) is given.
    """
    if fmt.kind == "ms":
        return values / 1000.0
    if fmt.kind == "unix":
        bad = np.flatnonzero(~((values >= 0) & (values <= MAX_ABS_START_S)))
        if bad.size:
            row = int(bad[0])
            hint = " (milliseconds? use time_format = 'ms')" if values[row] > 1e11 else ""
            place = f"line {first_line + row}" if first_line else f"row {row}"
            msg = (
                f"{place}: Unix time {values[row]:.6g} s is outside 0 .. "
                f"{MAX_ABS_START_S:g} s{hint}"
            )
            raise FormatError(msg)
    return np.asarray(values, dtype=np.float64)


@dataclass(frozen=True, kw_only=True)
class ClockTimes:
    """A parsed text time column.

    Attributes
    ----------
    seconds : numpy.ndarray
        Seconds after midnight (a pattern without a date) or since 1970-01-01 00:00 (with a
        date; the time zone is the logger's); NaN for the rows that did not parse.
    bad : int or None
        The first row that does not match the pattern or holds an impossible value (minute
        61, 31 February); None when all parsed.
    """

    seconds: np.ndarray
    bad: int | None


def _regex(fmt: TimeFormat) -> str:
    """The pattern as a regular expression with one named group per directive."""
    out = ["^"]
    text = fmt.text
    i = 0
    while i < len(text):
        if text[i] == "%" and i + 1 < len(text):
            code = text[i + 1]
            out.append("%" if code == "%" else f"(?P<{code}>{_FIELDS[code][0]})")
            i += 2
        else:
            out.append(re.escape(text[i]))
            i += 1
    return "".join(out) + "$"


def _as_arrow(texts: Any) -> Any:
    """``texts`` (a pandas Series, numpy array, list or Arrow array) as one Arrow string array."""
    if isinstance(texts, pa.ChunkedArray):
        arr = texts.combine_chunks()
    elif isinstance(texts, pa.Array):
        arr = texts
    else:
        arr = pa.array(texts)
        if isinstance(arr, pa.ChunkedArray):
            arr = arr.combine_chunks()
    if not (pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type)):
        arr = pc.cast(arr, pa.large_string())
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class _Layout:
    """Stamps that all have the length of the first: their bytes, one row each, and where the
    first one's directives lie."""

    data: np.ndarray  # (n, width) uint8
    spans: dict[str, tuple[int, int]]


def _layout(arr: Any, fmt: TimeFormat) -> _Layout | None:
    """The stamps' bytes when every stamp is as long as the first, which the pattern matches
    (ASCII); None otherwise (mixed widths: the regular expression's way)."""
    n = len(arr)
    if n == 0 or arr.null_count:
        return None
    buffers = arr.buffers()
    offset_type = np.int64 if pa.types.is_large_string(arr.type) else np.int32
    offsets = np.frombuffer(buffers[1], dtype=offset_type)[arr.offset : arr.offset + n + 1]
    width = int(offsets[1] - offsets[0])
    if width == 0 or int(offsets[-1] - offsets[0]) != width * n:
        return None
    if np.any(np.diff(offsets) != width):
        return None
    first = arr[0].as_py()
    match = re.match(_regex(fmt), first)
    if match is None or not first.isascii():
        return None
    data = np.frombuffer(buffers[2], dtype=np.uint8)[offsets[0] : offsets[-1]].reshape(n, width)
    return _Layout(data=data, spans={code: match.span(code) for code in fmt.directives})


def _fixed_width(layout: _Layout, fmt: TimeFormat) -> dict[str, np.ndarray] | None:
    """The directive fields as arrays (``f`` as its digits, plus its width under
    ``"f_width"``) when every stamp has the layout of the first one: the literals at the same
    places, digits elsewhere. None when they do not."""
    data = layout.data
    width = data.shape[1]
    spans = [layout.spans[code] for code in fmt.directives]
    digit = np.zeros(width, dtype=bool)
    for a, b in spans:
        digit[a:b] = True
    # one row per character (contiguous operations), always a copy: the digits are shifted in
    # place below, and data.T is already contiguous (no copy) for one-character stamps
    columns = data.T.copy()
    for j in np.flatnonzero(~digit):  # the literals, where the first stamp has them
        if np.any(columns[j] != columns[j, 0]):
            return None
    fields: dict[str, np.ndarray] = {}
    for code, (a, b) in zip(fmt.directives, spans, strict=True):
        digits = columns[a:b]
        digits -= np.uint8(48)
        if np.any(digits > 9):  # wraps below "0": one test for both ends
            return None
        value = digits[0].astype(np.int16 if b - a <= 4 else np.int32)  # 9999, 999999999
        for row in digits[1:]:
            value *= 10
            value += row
        fields[code] = value
    if "f" in fmt.directives:
        a, b = layout.spans["f"]
        fields["f_width"] = np.asarray(b - a)  # one width for all: a scalar broadcast
    return fields


def _compiled(layout: _Layout, fmt: TimeFormat) -> ClockTimes | None:
    """:func:`parse_clock` of a column of one layout by the compiled loop
    (:mod:`validate.io._fast_clock`: the same arithmetic in one pass); None when the stamps'
    layouts differ."""
    n, width = layout.data.shape
    ranges = {code: _FIELDS[code][1:] for code in fmt.directives}
    found = clock_seconds(layout.data.reshape(-1), n, width, layout.spans, ranges)
    return None if found is None else ClockTimes(seconds=found[0], bad=found[1])


def _by_regex(arr: Any, fmt: TimeFormat) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The fields by a regular expression (Arrow's RE2, vectorised) and the rows that match."""
    found = pc.extract_regex(arr, _regex(fmt))
    valid = pc.is_valid(found)
    ok = np.asarray(valid.to_numpy(zero_copy_only=False), dtype=bool)
    fields: dict[str, np.ndarray] = {}
    for code in fmt.directives:
        part = pc.if_else(valid, pc.fill_null(found.field(code), "0"), "0")
        fields[code] = np.asarray(pc.cast(part, pa.int64()).to_numpy(), dtype=np.int64)
        if code == "f":
            width = pc.utf8_length(part).to_numpy()
            fields["f_width"] = np.asarray(width, dtype=np.int64)
    return fields, ok


def _days_from_civil(year: np.ndarray, month: np.ndarray, day: np.ndarray) -> np.ndarray:
    """Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm)."""
    y = year - (month <= 2)
    era = np.floor_divide(y, 400)
    yoe = y - era * 400
    mp = (month + 9) % 12
    doy = (153 * mp + 2) // 5 + day - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146_097 + doe - 719_468


def _month_days(year: np.ndarray, month: np.ndarray) -> np.ndarray:
    leap = ((year % 4 == 0) & (year % 100 != 0)) | (year % 400 == 0)
    days = np.array([31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31], dtype=np.int64)
    return days[np.clip(month, 1, 12) - 1] + ((month == 2) & leap)


def _seconds(fields: dict[str, np.ndarray], fmt: TimeFormat, ok: np.ndarray) -> np.ndarray:
    """Seconds from the fields; rows with a value out of range are cleared in ``ok``."""
    n = ok.size
    for code in fmt.directives:
        _, lo, hi = _FIELDS[code]
        ok &= (fields[code] >= lo) & (fields[code] <= hi)
    zero = np.zeros(n)
    hours, minutes, secs = (fields.get(c, zero) for c in "HMS")
    ok &= (hours < 24) | ((minutes == 0) & (secs == 0))  # 24:00:00 is the next midnight
    seconds = np.asarray(hours * 3600.0 + minutes * 60.0 + secs, dtype=np.float64)
    if "f" in fields:
        seconds += fields["f"] / np.power(10.0, fields["f_width"])
    if fmt.has_date:
        ints = {c: fields[c].astype(np.int64) for c in "Yymdj" if c in fields}
        if "Y" in ints:
            year = ints["Y"]
        elif "y" in ints:
            year = ints["y"] + np.where(ints["y"] < 69, 2000, 1900)
        else:
            year = np.full(n, 1970, dtype=np.int64)
        if "j" in ints:
            days = _days_from_civil(year, np.ones(n, np.int64), np.ones(n, np.int64))
            leap = _month_days(year, np.full(n, 2, np.int64)) == 29
            ok &= ints["j"] <= 365 + leap
            days = days + ints["j"] - 1
        else:
            month = ints.get("m", np.ones(n, dtype=np.int64))
            day = ints.get("d", np.ones(n, dtype=np.int64))
            ok &= day <= _month_days(year, month)
            days = _days_from_civil(year, month, day)
        seconds += days * DAY_S
    if not ok.all():
        seconds[~ok] = np.nan
    return seconds


def parse_clock(texts: Any, fmt: TimeFormat) -> ClockTimes:
    """Parse a text time column with a strptime pattern.

    Parameters
    ----------
    texts : sequence of str, pandas Series or Arrow string array
        The time column as written.
    fmt : TimeFormat
        A pattern (``fmt.kind == "pattern"``).

    Returns
    -------
    ClockTimes
        Seconds after midnight (no date in the pattern) or since 1970-01-01 (with a date),
        and the first row that does not parse.

    Notes
    -----
    ``%f`` is a decimal fraction of the second with as many digits as written (Python's
    strptime reads ``0160`` as 0.016 s, and so does this), up to nine. ``%y`` is 1969-2068
    as in POSIX. Stamps of one fixed layout (every row the length of the first, its literal
    characters at the same places: the usual logger output) are parsed from the bytes of the
    Arrow string buffer directly (a column of :data:`~validate.io._fast_clock.FAST_ROWS` or
    more times of day by a compiled loop, :mod:`validate.io._fast_clock`, to the same bits);
    others by a regular expression over the Arrow array.
    """
    if fmt.kind != "pattern":  # pragma: no cover - the callers dispatch on the kind
        msg = f"time_format {fmt.text!r} is numeric, not a pattern"
        raise FormatError(msg)
    arr = _as_arrow(texts)
    n = len(arr)
    layout = _layout(arr, fmt)
    fields = None
    if layout is not None and n >= FAST_ROWS and set(fmt.directives) <= set(FIELDS):
        compiled = _compiled(layout, fmt)
        if compiled is not None:
            return compiled
    elif layout is not None:
        fields = _fixed_width(layout, fmt)
    if fields is not None:
        ok = np.ones(n, dtype=bool)
    else:
        fields, ok = _by_regex(arr, fmt)
    seconds = _seconds(fields, fmt, ok)
    bad = np.flatnonzero(~ok)
    return ClockTimes(seconds=seconds, bad=int(bad[0]) if bad.size else None)


def unwrap_midnight(seconds: np.ndarray) -> tuple[np.ndarray, int]:
    """Make times of day increase across midnight.

    A step back by more than half a day (:data:`DAY_S` / 2) is a wrap past midnight: one day
    is added to that stamp and every later one.

    Returns
    -------
    seconds : numpy.ndarray
        ``seconds + 86400 * (wraps before each stamp)``.
    wraps : int
        How many midnights the record passes.
    """
    if seconds.size < 2:
        return seconds, 0
    wrapped = np.diff(seconds) < -DAY_S / 2
    count = int(np.count_nonzero(wrapped))
    if count == 0:
        return seconds, 0
    days = np.concatenate([[0.0], np.cumsum(wrapped, dtype=np.float64)])
    return seconds + DAY_S * days, count


def describe_stamp(origin: float, fmt: TimeFormat, relative: float) -> str:
    """A time stamp for messages: the clock time (or Unix date) ``relative`` s after the
    first stamp ``origin`` (in the format's own seconds)."""
    value = origin + relative
    if fmt.kind == "unix" or (fmt.kind == "pattern" and fmt.has_date):
        when = dt.datetime(1970, 1, 1) + dt.timedelta(seconds=value)
        return when.isoformat(sep=" ", timespec="milliseconds")
    if fmt.kind == "pattern":
        day, rest = divmod(value, DAY_S)
        hours, rest = divmod(rest, 3600.0)
        minutes, secs = divmod(rest, 60.0)
        extra = f" (+{int(day)} d)" if day >= 1 else ""
        return f"{int(hours):02d}:{int(minutes):02d}:{secs:06.3f}{extra}"
    return f"{value:.6g} s"
