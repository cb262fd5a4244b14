"""The gravity direction of a tilted 3-axis sensor in a car that brakes and turns, against the
tilt it was made with."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from _loggers import G, rotation
from validate.errors import ProcessingError
from validate.orientation import gravity_direction, project, remove_gravity


def _drive(tilt, manoeuvre_share, rng, seconds=60.0, fs=100.0):
    """Specific force in the sensor's axes: vertical road input, and braking or a bend (one
    direction, 3-4 m/s²) in each 1-s block with probability ``manoeuvre_share``; also the
    share of the samples in such blocks (what tilts the plain mean)."""
    t = np.arange(int(seconds * fs)) / fs
    vertical = 0.8 * np.sin(2 * np.pi * 1.3 * t) + 0.3 * np.sin(2 * np.pi * 9.0 * t)
    along, across = np.zeros_like(t), np.zeros_like(t)
    blocks = rng.random(int(seconds)) < manoeuvre_share
    busy = blocks[(t // 1).astype(int)]
    along[busy] = -3.0
    across[busy] = 4.0 * (t[busy] % 2 < 1)
    R = rotation(*tilt)
    xyz = R @ np.stack([along, across, G + vertical])
    return t, xyz, vertical, R @ [0.0, 0.0, 1.0], float(busy.mean())


def _angle(u, v):
    return float(np.degrees(np.arccos(np.clip(np.dot(u, v), -1, 1))))


@settings(max_examples=30, deadline=None)
@given(st.floats(-60, 60), st.floats(-60, 60), st.floats(0.0, 0.35), st.integers(0, 2**32 - 1))
@example(ax=0.0, ay=0.0, share=0.25, seed=527)  # 5 of the 60 blocks drawn busy: 1.65° only
def test_the_direction_is_robust_to_braking_and_turning(ax, ay, share, seed):
    rng = np.random.default_rng(seed)
    t, xyz, _, up, busy = _drive((ax, ay), share, rng)
    estimate = gravity_direction(t, *xyz)
    assert _angle(estimate.direction, up) < 0.5
    assert estimate.moved is None  # braking and turning never look like a moved mount
    plain = xyz.mean(axis=1)
    if busy > 0.2:  # the plain mean is tilted by the manoeuvres (atan(3.6 busy / g) > 4°)
        assert _angle(plain / np.linalg.norm(plain), up) > 2.0
    tilts = np.degrees(np.arccos(up))
    np.testing.assert_allclose(estimate.tilt_deg, tilts, atol=0.5)


def test_the_vertical_is_the_road_input_with_gravity_removed():
    rng = np.random.default_rng(1)
    t, xyz, vertical, _, _ = _drive((25.0, -40.0), 0.3, rng)
    estimate = gravity_direction(t, *xyz)
    v, g = remove_gravity(project(*xyz, estimate))
    assert g == pytest.approx(G, abs=0.05)
    # braking and turning are horizontal: the projection does not see them
    np.testing.assert_allclose(v, vertical - vertical.mean(), atol=0.05)


def test_bad_axes():
    with pytest.raises(ProcessingError, match="different lengths"):
        gravity_direction([0, 1, 2], [1, 2, 3], [1, 2], [1, 2, 3])
    with pytest.raises(ProcessingError, match="no gravity"):
        gravity_direction([0.0, 0.5, 1.0], [0, 0, 0], [0, 0, 0], [0, 0, 0])


@settings(max_examples=30, deadline=None)
@given(
    st.floats(30.0, 150.0),
    st.floats(0.1, 0.4),
    st.booleans(),
    st.sampled_from([0.0, 0.1, 0.2]),
    st.integers(0, 2**32 - 1),
)
def test_a_mount_that_moved_is_found_where_it_moved(turn, share, early, manoeuvres, seed):
    """A phone that slid in its holder: for a share of the record (at its start or its end)
    the sensor is turned by ``turn`` degrees. Was: one gravity direction for the whole record,
    and a vertical wrong by up to 1 - cos(turn) there, with nothing said."""
    rng = np.random.default_rng(seed)
    t, xyz, _, up, _ = _drive((20.0, -35.0), manoeuvres, rng)
    moved = (t < share * t[-1]) if early else (t > (1 - share) * t[-1])
    axis = np.cross(up, [0.0, 1.0, 0.0])  # turned about an axis across gravity: by `turn`
    k = axis / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.radians(turn)
    turned = np.eye(3) + np.sin(a) * cross + (1 - np.cos(a)) * cross @ cross  # Rodrigues
    xyz[:, moved] = turned @ xyz[:, moved]
    estimate = gravity_direction(t, *xyz)
    assert estimate.moved is not None
    first, last = estimate.moved
    truth = t[moved]
    assert first <= truth[-1] and last >= truth[0]  # the stretch named holds moved samples
    if manoeuvres == 0.0:  # braking and turning blur where (their blocks point elsewhere too)
        assert estimate.moved_deg == pytest.approx(turn, abs=3.0)
        assert abs(first - truth[0]) <= 1.0 and abs(last - truth[-1]) <= 1.0


@settings(max_examples=30, deadline=None)
@given(
    st.floats(25.0, 90.0),  # clearly above TURN_LIMIT_DEG, which manoeuvres blur
    st.floats(0.4, 0.6),
    st.sampled_from([0.0, 0.1, 0.2]),
    st.integers(0, 2**32 - 1),
)
@example(turn=35.0, at=0.5, manoeuvres=0.0, seed=1)  # the recordings tester's phone
def test_a_mount_that_turned_half_way_through_is_found(turn, at, manoeuvres, seed):
    """The phone turned in its holder near the middle of the record. Was: accepted, the
    estimate half-way between the two mounts and every block alike along it (each at
    g cos(turn / 2)), so the vertical's peaks were read 1 - cos(turn / 2) low, 4-7 % at
    30-35 degrees, with nothing said."""
    rng = np.random.default_rng(seed)
    t, xyz, _, up, _ = _drive((20.0, -35.0), manoeuvres, rng)
    moved = t > at * t[-1]
    axis = np.cross(up, [0.0, 1.0, 0.0])
    k = axis / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.radians(turn)
    xyz[:, moved] = (np.eye(3) + np.sin(a) * cross + (1 - np.cos(a)) * cross @ cross) @ xyz[
        :, moved
    ]
    estimate = gravity_direction(t, *xyz)
    assert estimate.moved is not None
    first, last = estimate.moved  # one side of the turn, whichever is the other mount
    change = at * t[-1]
    if manoeuvres == 0.0:  # braking and turning blur where (their blocks point elsewhere too)
        assert last <= change + 1.0 or first >= change - 1.0
        assert estimate.moved_deg == pytest.approx(turn, abs=3.0)
        assert min(abs(first - change), abs(last - change)) <= 1.0


def test_a_fixed_mount_on_a_pass_is_not_a_turn():
    """The reviewer's case: two minutes of an 11 % climb and then its descent, the level blocks
    2 atan(0.11) = 12.6° apart with the mount fixed. Was flagged at a 12° limit."""
    fs = 100
    t = np.arange(120 * fs) / fs
    grade = np.arctan(np.where(t < 60, 0.11, -0.11))
    force = np.stack([G * np.sin(grade), 0 * t, G * np.cos(grade)])
    force = rotation(20.0, -35.0) @ force + 0.3 * np.random.default_rng(0).standard_normal(
        force.shape
    )
    assert gravity_direction(t, *force).moved is None
