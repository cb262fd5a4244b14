"""Time stamps of logged records: clock times (fixed and mixed widths, past midnight), dates,
Unix time; checked against Python's own datetime.strptime and hand-made stamps."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validate.errors import FormatError
from validate.io.timestamps import (
    DAY_S,
    numeric_seconds,
    parse_clock,
    time_format,
    unwrap_midnight,
)

CLOCK = time_format("%H:%M:%S:%f")


def _since_midnight(text: str, pattern: str) -> float:
    """Python's reading of a time of day (the independent reference)."""
    when = dt.datetime.strptime(text, pattern)
    return when.hour * 3600 + when.minute * 60 + when.second + when.microsecond / 1e6


def test_time_formats():
    assert time_format("unix").numeric and time_format("ms").kind == "ms"
    assert CLOCK.directives == ("H", "M", "S", "f") and not CLOCK.has_date
    assert time_format("%Y-%m-%dT%H:%M:%S.%f").has_date
    assert time_format("%H%%%M").directives == ("H", "M")
    for bad, why in [
        ("%H:%M:%b", "directive %b is not supported"),
        ("%H:%H", "%H appears twice"),
        ("seconds", "expected 's', 'ms', 'unix' or a strptime pattern"),
    ]:
        with pytest.raises(FormatError, match=why):
            time_format(bad)


def test_four_sub_second_digits_and_bad_stamps():
    parsed = parse_clock(["19:00:25:0160", "19:00:25:0210", "19:00:26:9999"], CLOCK)
    np.testing.assert_allclose(parsed.seconds, [68425.016, 68425.021, 68426.9999], atol=1e-9)
    assert parsed.bad is None
    for stamps, bad in [
        (["19:00:25:0160", "19:61:25:0160"], 1),  # minute 61
        (["19:00:25:0160", "19:00:25"], 1),  # no fraction
        (["19:00:25:0160", "", "19:00:25:0160"], 1),
        (["25:00:00:0000"], 0),
    ]:
        assert parse_clock(stamps, CLOCK).bad == bad
    assert parse_clock(["2017-02-29"], time_format("%Y-%m-%d")).bad == 0  # no 29 Feb 2017
    assert parse_clock(["2016-02-29"], time_format("%Y-%m-%d")).bad is None


@st.composite
def _clock_record(draw):
    """Increasing times of day (s) with steps up to 2 h, possibly past midnight."""
    start = draw(st.integers(0, 86_399_9999)) / 1e4
    steps = draw(st.lists(st.integers(1, 72_000_000), min_size=1, max_size=40))
    return start + np.concatenate([[0.0], np.cumsum(steps) / 1e4])


@settings(max_examples=60, deadline=None)
@given(_clock_record(), st.booleans())
def test_clock_times_against_strptime_and_past_midnight(seconds, padded):
    """Each stamp written by hand (zero-padded or not, four sub-second digits), parsed and
    unwrapped, gives the time of day Python reads plus one day per midnight passed."""
    texts = []
    for value in seconds:
        tick = round(value * 1e4) % (86_400 * 10_000)
        h, rest = divmod(tick, 36_000_000)
        m, rest = divmod(rest, 600_000)
        s, f = divmod(rest, 10_000)
        texts.append(f"{h:02d}:{m:02d}:{s:02d}:{f:04d}" if padded else f"{h}:{m}:{s}:{f:04d}")
    parsed = parse_clock(texts, CLOCK)
    assert parsed.bad is None
    expected = np.array([_since_midnight(t, "%H:%M:%S:%f") for t in texts])
    np.testing.assert_allclose(parsed.seconds, expected, atol=1e-9)
    unwrapped, wraps = unwrap_midnight(parsed.seconds)
    np.testing.assert_allclose(unwrapped - unwrapped[0], seconds - seconds[0], atol=1e-6)
    assert wraps == int(seconds[-1] // DAY_S) - int(seconds[0] // DAY_S)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.datetimes(min_value=dt.datetime(1970, 1, 1), max_value=dt.datetime(2099, 12, 31)),
        min_size=1,
        max_size=20,
    ),
    st.sampled_from(["%Y-%m-%d %H:%M:%S.%f", "%d/%m/%Y %H:%M:%S.%f", "%Y%j %H%M%S.%f"]),
)
def test_dates_against_strptime(moments, pattern):
    texts = [m.strftime(pattern) for m in moments]
    parsed = parse_clock(texts, time_format(pattern))
    assert parsed.bad is None
    expected = [dt.datetime.strptime(t, pattern).replace(tzinfo=dt.UTC).timestamp() for t in texts]
    np.testing.assert_allclose(parsed.seconds, expected, rtol=0, atol=2e-6)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 1e9, allow_nan=False), min_size=1, max_size=20))
def test_numeric_formats(values):
    arr = np.array(values)
    np.testing.assert_array_equal(numeric_seconds(arr, time_format("s")), arr)
    np.testing.assert_allclose(numeric_seconds(arr, time_format("ms")), arr / 1000.0)
    np.testing.assert_array_equal(numeric_seconds(arr, time_format("unix")), arr)


def test_unix_milliseconds_are_named(tmp_path):
    with pytest.raises(FormatError, match=r"row 1: Unix time 1\.49264e\+12 s .*milliseconds"):
        numeric_seconds(np.array([1492638964.5, 1492638964500.0]), time_format("unix"))
    import validate

    path = tmp_path / "ms.csv"  # the reader names the file's line (was: "row 0")
    path.write_text("time,az [g]\n1492638964500,0.1\n1492638964510,0.2\n1492638964520,0.1\n")
    with pytest.raises(FormatError, match=r"ms\.csv: column 1 \(time\): line 2: Unix time"):
        validate.read(path, time_format="unix")


@pytest.mark.parametrize(
    ("stamps", "pattern", "bad"),
    [
        (["1", "2", "x", "5"], "%S", 2),  # one character a stamp: the transpose is no copy
        (["7"], "%S", None),  # one stamp
        (["x"], "%S", 0),
        (["00:01", "00:0x"], "%M:%S", 1),
    ],
)
def test_parsing_leaves_the_stamps_as_written_and_names_the_first_bad_one(stamps, pattern, bad):
    """Was: the digits were shifted in place in the caller's Arrow buffer when its transpose
    needed no copy, so every stamp read as garbage and the error named the wrong line."""
    import pyarrow as pa

    texts = pa.array(stamps, pa.large_string())
    parsed = parse_clock(texts, time_format(pattern))
    assert texts.to_pylist() == stamps
    assert parsed.bad == bad
    good = [i for i in range(len(stamps)) if bad is None or i < bad]
    for i in good:
        wanted = sum(int(v) * w for v, w in zip(stamps[i].split(":")[::-1], (1, 60), strict=False))
        assert parsed.seconds[i] == wanted


_COMPILED_PATTERNS = ["%H:%M:%S:%f", "%H:%M:%S.%f", "%H%M%S", "%M:%S.%f", "%S.%f", "%H:%M"]


@st.composite
def _stamp_column(draw):
    """A column of one layout, as a logger writes it, with out-of-range values and (sometimes)
    one stamp whose layout breaks: a letter in a digit place, another literal, a shorter one."""
    pattern = draw(st.sampled_from(_COMPILED_PATTERNS))
    digits = draw(st.integers(1, 9))
    fields = {"H": (0, 25), "M": (0, 61), "S": (0, 63), "f": (0, 10**digits - 1)}
    n = draw(st.integers(1, 40))
    rows = []
    for _ in range(n):
        text = pattern
        for code, (lo, hi) in fields.items():
            value = draw(st.integers(lo, hi))
            text = text.replace(f"%{code}", str(value).zfill(digits if code == "f" else 2))
        rows.append(text)
    if draw(st.booleans()):
        k = draw(st.integers(0, n - 1))
        at = draw(st.integers(0, len(rows[k]) - 1))
        rows[k] = rows[k][:at] + draw(st.sampled_from(["x", ";", "."])) + rows[k][at + 1 :]
    return pattern, digits, rows


@given(_stamp_column(), st.booleans())
@settings(max_examples=150, deadline=None)
def test_the_compiled_clock_parser_gives_the_vectorised_ones_bits(column, wrap):
    """A long column of times of day goes through the compiled loop
    (:mod:`validate.io._fast_clock`); it must give the vectorised path's seconds to the bit, NaN
    at the same rows, the same first bad row, and fall back where a layout differs."""
    import validate.io.timestamps as timestamps

    pattern, digits, rows = column
    if wrap:  # a midnight in the middle: the caller unwraps; both paths must agree before it
        rows = rows[len(rows) // 2 :] + rows[: len(rows) // 2]
    fmt = time_format(pattern)
    saved = timestamps.FAST_ROWS
    try:
        timestamps.FAST_ROWS = 10**9  # the vectorised path
        slow = parse_clock(rows, fmt)
        timestamps.FAST_ROWS = 1  # the compiled one
        fast = parse_clock(rows, fmt)
    finally:
        timestamps.FAST_ROWS = saved
    assert fast.bad == slow.bad
    assert np.array_equal(np.isnan(fast.seconds), np.isnan(slow.seconds))
    assert fast.seconds.tobytes() == slow.seconds.tobytes()  # the same bits (NaN included)
    if slow.bad is None and ("%f" not in pattern or digits <= 6):  # strptime: 6 at most
        for row, seconds in zip(rows, fast.seconds, strict=True):
            try:  # Python's strptime knows no leap second (60, 61)
                expected = _since_midnight(row, pattern)
            except ValueError:
                continue
            assert abs(seconds - expected) <= 1e-9


def test_the_compiled_clock_parser_over_several_threads():
    """A column long enough to be cut into pieces (one per thread): the first bad row and a
    broken layout are found in any piece."""
    import validate.io.timestamps as timestamps
    from validate.io._fast_clock import FAST_ROWS

    n = 2 * FAST_ROWS
    ticks = 68_425 * 10_000 + np.arange(n) * 50  # 19:00:25.0000, every 5 ms
    h, rest = np.divmod(ticks, 36_000_000)
    m, rest = np.divmod(rest, 600_000)
    sec, frac = np.divmod(rest, 10_000)
    rows = [f"{a:02d}:{b:02d}:{c:02d}:{d:04d}" for a, b, c, d in zip(h, m, sec, frac, strict=True)]
    late, later = n - 10, n - 5  # both in the last piece
    cases = {
        "good": rows,
        "minute 61": [*rows[:late], "19:61:00:0000", *rows[late + 1 :]],
        "two bad": [*rows[:late], "19:61:00:0000", *rows[late + 1 : later], "25:00:00:0000"],
        "layout": [*rows[:late], "19:00:00.0000", *rows[late + 1 :]],
    }
    for name, column in cases.items():
        saved = timestamps.FAST_ROWS
        try:
            timestamps.FAST_ROWS = 10**9
            slow = parse_clock(column, CLOCK)
        finally:
            timestamps.FAST_ROWS = saved
        fast = parse_clock(column, CLOCK)
        assert fast.bad == slow.bad, name
        assert fast.seconds.tobytes() == slow.seconds.tobytes(), name
    assert parse_clock(cases["two bad"], CLOCK).bad == late
    assert parse_clock(cases["layout"], CLOCK).bad == late
    np.testing.assert_allclose(parse_clock(rows, CLOCK).seconds, ticks / 1e4, rtol=0, atol=1e-9)
