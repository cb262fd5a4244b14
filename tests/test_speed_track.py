"""A speed channel's track: binned valid samples and the mean over an interval, against a
brute-force count of the same samples."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from validate.speed_track import STOP_DECELERATION, SpeedTrack, speed_track, zero_dropouts


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.001, 0.5), st.floats(0.0, 0.5))
@example(seed=76, step=0.24609375, invalid_share=0.0)  # the last sample on a bin edge
def test_the_mean_over_an_interval_skips_invalid_values(seed, step, invalid_share):
    rng = np.random.default_rng(seed)
    t = 3.0 + np.cumsum(rng.uniform(0.2 * step, 1.8 * step, 500))
    v = rng.uniform(0.0, 30.0, t.size)
    v[rng.random(t.size) < invalid_share] = -1.0
    v[rng.random(t.size) < invalid_share / 4] = np.nan
    track = SpeedTrack.from_dict(speed_track(t, v, name="gps", original_unit="m/s").to_dict())
    assert track.invalid == int(np.count_nonzero(~(v >= 0)))
    # brute force: the samples in the bins whose centres lie in the interval
    # bin k holds t0 + k bin_s <= t < t0 + (k + 1) bin_s, with the edges as floating-point
    # numbers (a sample on an edge in exact arithmetic may fall either side of (t - t0)//bin_s)
    edges = t[0] + track.bin_s * np.arange(len(track.means))
    index = np.searchsorted(edges, t, side="right") - 1
    centres = track.start + (np.arange(len(track.means)) + 0.5) * track.bin_s
    a, b = t[100], t[300]
    inside = np.isin(index, np.flatnonzero((centres >= a) & (centres <= b))) & (v >= 0)
    mean = track.mean(a, b)
    if inside.any():
        assert mean == pytest.approx(v[inside].mean(), abs=1e-3)  # means kept to 0.1 mm/s
    # the track's bins run to span // bin_s, so a last sample on an edge (in floating point just
    # before it) leaves a last bin empty: the reference counts as many bins
    np.testing.assert_array_equal(
        track.counts, np.bincount(index[v >= 0], minlength=len(track.counts))
    )


def test_no_valid_value_gives_none():
    track = speed_track(np.arange(10.0), np.full(10, -1.0), name="gps", original_unit="m/s")
    assert track.mean(0.0, 9.0) is None and track.invalid == 10


def test_the_spread_is_the_weighted_spread_of_the_bin_means():
    """Against numpy: the count-weighted standard deviation of the valid bin means over the
    interval, with the B/(B - 1) correction; None with fewer than two bins."""
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 20.0, 0.2)
    v = 10.0 + 0.3 * t + rng.normal(0.0, 0.2, t.size)  # speeding up over the event
    v[::7] = -1.0
    track = speed_track(t, v, name="gps", original_unit="m/s")
    a, b = 4.0, 12.0
    centres = track.start + (np.arange(len(track.means)) + 0.5) * track.bin_s
    sel = (centres >= a) & (centres <= b) & (np.asarray(track.counts) > 0)
    means = np.asarray(track.means, dtype=float)[sel]
    weights = np.asarray(track.counts, dtype=float)[sel]
    expected = np.sqrt(np.cov(means, aweights=weights, ddof=0) * sel.sum() / (sel.sum() - 1))
    assert track.spread(a, b) == pytest.approx(float(expected), rel=1e-12)
    assert track.spread(a, a + 0.5 * track.bin_s) is None


def test_a_zero_where_the_car_cannot_have_stopped_is_a_dropout():
    """A logger writing 0 for "no fix": 0.15 s of zeros inside a 30 km/h event. Was: counted,
    the event's mean speed 21 km/h instead of 30."""
    t = np.arange(0.0, 4.0, 1 / 2048)
    v = np.full(t.size, 30 / 3.6)
    v[(t > 1.2) & (t < 1.35)] = 0.0
    track = speed_track(t, v, name="gps", original_unit="m/s")
    assert track.mean(0.9, 1.6) == pytest.approx(30 / 3.6)
    assert track.invalid == int(np.count_nonzero(v == 0.0))


@pytest.mark.parametrize("stop_s", [1.0, 2.0, 3.0])
def test_a_real_stop_is_kept(stop_s):
    """A car braking at 0.5 g to a stop, standing ``stop_s`` and pulling away: its zeros are
    speeds (it stopped), whatever the logger's rate."""
    t = np.arange(0.0, 10.0, 0.01)
    a = 0.5 * STOP_DECELERATION
    v0 = 10.0
    t_stop = 2.0 + v0 / a
    v = np.clip(v0 - a * (t - 2.0), 0.0, v0)
    go = t > t_stop + stop_s
    v[go] = np.minimum(a * (t[go] - t_stop - stop_s), v0)
    assert not zero_dropouts(t, v, v >= 0).any()
    track = speed_track(t, v, name="gps", original_unit="m/s")
    assert track.invalid == 0


def test_zero_dropouts_against_the_stopping_bound():
    """Two readings of 10 m/s with zeros between: a stop and a start at 1 g take 2 x 10 / g =
    2.04 s, so zeros spanning less are a dropout, more a stop; at the record's start only
    the reading after counts (1.02 s)."""
    for gap, dropped in ((1.9, True), (2.2, False)):
        t = np.array([0.0, 0.5, gap - 0.5, gap])
        v = np.array([10.0, 0.0, 0.0, 10.0])
        assert zero_dropouts(t, v, v >= 0).tolist() == [False, dropped, dropped, False]
    t = np.array([0.0, 0.5, 1.0])
    assert zero_dropouts(t, np.array([0.0, 0.0, 10.0]), np.ones(3, bool)).tolist() == [
        True,
        True,
        False,
    ]
    t = np.array([0.0, 0.5, 1.1])
    assert not zero_dropouts(t, np.array([0.0, 0.0, 10.0]), np.ones(3, bool)).any()


def test_a_real_stop_between_held_fixes_is_kept():
    """1 Hz fixes held at 200 Hz: 7.85 m/s at 0 s, 0 at 1 s, 3.92 m/s at 2 s (braking at
    0.8 g, pulling away at 0.4 g). Was: the zeros dropped, the time taken from the last
    sample holding the fix before them (0.995 s) instead of the fix (0 s)."""
    t = np.arange(0.0, 3.0, 1 / 200)
    v = np.select([t < 1.0, t < 2.0], [7.85, 0.0], 3.92)
    assert not zero_dropouts(t, v, v >= 0).any()
