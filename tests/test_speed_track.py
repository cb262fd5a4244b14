"""A speed channel's track: binned valid samples and the mean over an interval, against a
brute-force count of the same samples."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validate.speed_track import SpeedTrack, speed_track


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.001, 0.5), st.floats(0.0, 0.5))
def test_the_mean_over_an_interval_skips_invalid_values(seed, step, invalid_share):
    rng = np.random.default_rng(seed)
    t = 3.0 + np.cumsum(rng.uniform(0.2 * step, 1.8 * step, 500))
    v = rng.uniform(0.0, 30.0, t.size)
    v[rng.random(t.size) < invalid_share] = -1.0
    v[rng.random(t.size) < invalid_share / 4] = np.nan
    track = SpeedTrack.from_dict(speed_track(t, v, name="gps", original_unit="m/s").to_dict())
    assert track.invalid == int(np.count_nonzero(~(v >= 0)))
    # brute force: the samples in the bins whose centres lie in the interval
    index = np.minimum(((t - t[0]) // track.bin_s).astype(int), len(track.means) - 1)
    centres = track.start + (np.arange(len(track.means)) + 0.5) * track.bin_s
    a, b = t[100], t[300]
    inside = np.isin(index, np.flatnonzero((centres >= a) & (centres <= b))) & (v >= 0)
    mean = track.mean(a, b)
    if inside.any():
        assert mean == pytest.approx(v[inside].mean(), abs=1e-3)  # means kept to 0.1 mm/s
    np.testing.assert_array_equal(
        track.counts, np.bincount(index[v >= 0], minlength=index.max() + 1)
    )


def test_no_valid_value_gives_none():
    track = speed_track(np.arange(10.0), np.full(10, -1.0), name="gps", original_unit="m/s")
    assert track.mean(0.0, 9.0) is None and track.invalid == 10
