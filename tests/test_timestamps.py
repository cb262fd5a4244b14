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


def test_unix_milliseconds_are_named():
    with pytest.raises(FormatError, match=r"row 1: Unix time 1\.49264e\+12 s .*milliseconds"):
        numeric_seconds(np.array([1492638964.5, 1492638964500.0]), time_format("unix"))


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
