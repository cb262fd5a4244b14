"""A tilted 3-axis sensor: the gravity direction estimated from the record, and the vertical.

A phone or a logger box is rarely mounted square with the car: gravity is split between its
axes, so no single axis is vertical. :func:`gravity_direction` estimates the direction of
gravity in the sensor's axes from the record itself, robustly to a car that brakes,
accelerates and turns; :func:`project` gives the acceleration along it and
:func:`remove_gravity` the vertical dynamic acceleration. Pure functions on arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from validate.errors import ProcessingError
from validate.io._clipping import runs
from validate.processing import check_array

__all__ = [
    "BLOCK_S",
    "LEVEL_TOLERANCE",
    "MIDDLE_SHARE",
    "MOUNT_TOLERANCE",
    "MOVED_BLOCKS",
    "TURN_LIMIT_DEG",
    "TURN_SIDE",
    "GravityEstimate",
    "gravity_direction",
    "project",
    "remove_gravity",
]

BLOCK_S = 1.0
"""Length of the blocks whose mean specific force votes for the gravity direction (s)."""

MOUNT_TOLERANCE = 0.05
"""A block whose mean specific force along the estimated up direction differs from the median
block's by more than this share points elsewhere: the mount moved. Turned by ``a``, a block
gives ``g cos a`` (``±`` what the car does horizontally times ``sin a``), where braking and
turning leave the mount's own blocks at ``g`` and a road's grade of 10 % moves them by 0.5 %:
found from about 25° on a road that shakes the car by 1 m/s² (``1 - cos 25° = 9 %``)."""

MOVED_BLOCKS = 3
"""Consecutive blocks off the mount's direction that make a moved mount: a bump, or a clipped
peak, shifts the mean of a block or two; a sensor that turned stays turned."""

TURN_LIMIT_DEG = 15.0
"""The angle between the mean directions of the level blocks (:data:`LEVEL_TOLERANCE`) of the
record's two parts above which the mount turned between them. For a turn near the middle of
the record, where neither mount holds most blocks and :data:`MOUNT_TOLERANCE` cannot see it
(the estimate lies between the two mounts and every block is alike along it); a smaller turn
leaves the vertical at most ``1 - cos 7.5° = 0.9 %`` low, and a record that climbs a 13 %
grade and descends it (7.4° each way: seen at 12°, an 11 % pass flagged) stays below it, as
gentle braking before the bump and accelerating after it do (0.1 g: 5.7° each way)."""

MIDDLE_SHARE = 0.35
"""Runs of blocks off the median block's projection that span more than this share of the
record describe no stretch at an end of it: the turn is near the middle, and is named where
the level blocks turn (:data:`TURN_LIMIT_DEG`)."""

LEVEL_TOLERANCE = 0.005
"""A block whose mean specific force is within this share of the record's lowest (its 20th
percentile) is level: the car neither braked nor turned there (``sqrt(g² + a²)`` is 0.5 % above
``g`` at ``a = 0.1 g``), so its direction is the mount's, give or take the road's grade."""

TURN_SIDE = 0.2
"""Each part of :data:`TURN_LIMIT_DEG` holds at least this share of the level blocks (a stretch
at an end of the record is named by its runs, :data:`MOUNT_TOLERANCE`)."""

_ITERATIONS = 200


@dataclass(frozen=True, kw_only=True)
class GravityEstimate:
    """The direction of gravity in the sensor's axes.

    Attributes
    ----------
    direction : tuple of float
        Unit vector ``u`` (x, y, z components) pointing up: an accelerometer at rest reads
        ``+g u``.
    tilt_deg : tuple of float
        Angle of each sensor axis from the vertical (degrees).
    blocks : int
        Blocks that voted.
    spread_deg : float
        Median angle between a block's direction and ``u`` (degrees): small for steady
        driving, larger where the car braked and turned often.
    block_s : float
        Block length (s).
    moved : tuple of float, or None
        Where the mount is not the record's (:data:`MOUNT_TOLERANCE`): the first and last
        time (s, in the times given) of the blocks whose axes point elsewhere, in runs of
        :data:`MOVED_BLOCKS` or more, when those are 5 % of the blocks or more; None for a
        fixed mount.
    moved_deg : float
        Median angle of those blocks' directions from ``u`` (degrees; 0 when none).
    """

    direction: tuple[float, float, float]
    tilt_deg: tuple[float, float, float]
    blocks: int
    spread_deg: float
    block_s: float
    moved: tuple[float, float] | None = None
    moved_deg: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, for the processing history."""
        return {
            "estimator": "spherical geometric median of block-mean specific-force directions",
            "direction": list(self.direction),
            "tilt_deg": list(self.tilt_deg),
            "blocks": self.blocks,
            "spread_deg": self.spread_deg,
            "block_s": self.block_s,
            "moved": None if self.moved is None else list(self.moved),
            "moved_deg": self.moved_deg,
        }


def _axes(ax: Any, ay: Any, az: Any) -> list[np.ndarray]:
    arrays = [
        check_array(a, f"axis {k}", min_size=1) for k, a in zip("xyz", (ax, ay, az), strict=True)
    ]
    if len({a.size for a in arrays}) != 1:
        sizes = ", ".join(str(a.size) for a in arrays)
        msg = f"gravity direction: the three axes have different lengths ({sizes})"
        raise ProcessingError(msg)
    return arrays


def _weiszfeld(points: np.ndarray) -> np.ndarray:
    """The unit vector minimising the sum of chord distances to the unit vectors ``points``
    (Weiszfeld's iteration, renormalised onto the sphere each step)."""
    u = np.median(points, axis=0)
    if not np.any(u):
        u = points.mean(axis=0)
    u = u / np.linalg.norm(u)
    for _ in range(_ITERATIONS):
        distance = np.maximum(np.linalg.norm(points - u, axis=1), 1e-12)
        weighted = (points / distance[:, None]).sum(axis=0)
        new = weighted / np.linalg.norm(weighted)
        if np.linalg.norm(new - u) < 1e-13:
            return new
        u = new
    return u


def gravity_direction(
    t: Any, ax: Any, ay: Any, az: Any, *, block_s: float = BLOCK_S
) -> GravityEstimate:
    """Estimate the direction of gravity in a 3-axis record.

    Parameters
    ----------
    t : array_like
        Sample times in s (irregular stamps are fine).
    ax, ay, az : array_like
        The three axes' accelerations, same unit.
    block_s : float
        Block length in s.

    Returns
    -------
    GravityEstimate

    Raises
    ------
    ProcessingError
        Arrays of different lengths or non-finite values, or no block with a non-zero
        mean (a record without gravity: not an accelerometer that is DC coupled).

    Notes
    -----
    An accelerometer measures the specific force ``f = a - g_vec``; in a car on a level road
    its mean over a second or so is gravity's reaction ``g u`` plus whatever the car does
    horizontally: braking and accelerating (along the car) and turning (across it). Those
    tilt a block's mean direction away from ``u`` -- by ``atan(3/9.81) = 17°`` at 0.3 g of
    braking -- but in different directions, and only in some blocks. The estimate is

    .. math:: \\hat u = \\arg\\min_{|u| = 1} \\sum_b \\| u - \\bar f_b / |\\bar f_b| \\|,

    the spherical geometric median of the block-mean directions ``f̄_b`` (blocks of
    ``block_s``; those with fewer than half the median number of samples are left out).
    The geometric median has a breakdown point of 50 %: as long as the car drives steadily
    in most blocks, braking and turning blocks move ``û`` little, whereas the plain mean of
    the record would be tilted by the average manoeuvre. The mount is assumed fixed for the
    record (a phone that slides in its holder needs one record per position), and the road
    level on average (a long climb tilts ``û`` by its grade).

    That assumption is checked: whatever the car does horizontally, a block's mean specific
    force along the true up direction is ``g`` (braking and turning add a force across it),
    whereas a block recorded with the sensor turned by ``a`` gives ``g cos a`` plus ``sin a``
    times the horizontal force. Blocks whose ``f̄_b · û`` differs from the median block's by
    more than :data:`MOUNT_TOLERANCE` are where the mount moved (``moved``; the median is
    the record's own mount while that holds most blocks, as for ``û`` itself). Where no
    mount holds most blocks (turned near the middle of the record), the level blocks (where
    the car neither braked nor turned: :data:`LEVEL_TOLERANCE`) of the two parts before and
    after some block point more than :data:`TURN_LIMIT_DEG` apart: ``moved`` is then the
    shorter part, at the block where they differ most.
    """
    xyz = _axes(ax, ay, az)
    times = check_array(t, "time stamps", min_size=1)
    if times.size != xyz[0].size:
        msg = f"gravity direction: {times.size} time stamps for {xyz[0].size} samples"
        raise ProcessingError(msg)
    if np.any(times[1:] < times[:-1]):
        msg = "gravity direction: the time stamps must not decrease"
        raise ProcessingError(msg)
    # the blocks are contiguous runs of the (sorted) samples: sums by reduceat
    edges = times[0] + block_s * np.arange(math.floor((times[-1] - times[0]) / block_s) + 1)
    starts = np.unique(np.searchsorted(times, edges, side="left"))
    starts = starts[starts < times.size]
    counts = np.diff(np.append(starts, times.size))
    sums = np.stack([np.add.reduceat(axis, starts) for axis in xyz], axis=1)
    keep = counts >= max(1.0, 0.5 * float(np.median(counts[counts > 0])))
    means = sums[keep] / counts[keep, None]
    first = starts[keep]
    last = np.append(starts[1:], times.size)[keep] - 1
    norms = np.linalg.norm(means, axis=1)
    nonzero = norms > 0
    means, norms, first, last = means[nonzero], norms[nonzero], first[nonzero], last[nonzero]
    if norms.size == 0:
        msg = "gravity direction: the axes average to zero; no gravity in the record"
        raise ProcessingError(msg)
    directions = means / norms[:, None]
    u = _weiszfeld(directions)
    angles = np.degrees(np.arccos(np.clip(directions @ u, -1.0, 1.0)))
    tilt = np.degrees(np.arccos(np.clip(u, -1.0, 1.0)))
    along = means @ u
    # along the true up direction every block of the record's own mount gives g, whatever
    # the car does horizontally; a block of a moved mount g cos(a) +- sin(a) a_horizontal
    reference = float(np.median(along))
    starts, stops = runs(np.abs(along - reference) > MOUNT_TOLERANCE * reference, MOVED_BLOCKS)
    moved, moved_deg = None, 0.0
    off = float((stops - starts).sum()) / norms.size  # the share of blocks off the median's
    if starts.size and off >= 0.05:  # a stretch off the mount of the median block
        moved = (float(times[first[starts[0]]]), float(times[last[stops[-1] - 1]]))
        away = np.concatenate([angles[a:b] for a, b in zip(starts, stops, strict=True)])
        moved_deg = float(np.median(away))
    k, turn = _turn(directions, norms)
    # a turn near the middle is named where the level blocks turn (the median block, and the
    # runs off it, may then belong to neither mount); a stretch at either end by its runs
    extent = float(stops[-1] - starts[0]) / norms.size if starts.size else 0.0
    if turn > TURN_LIMIT_DEG and (moved is None or extent > MIDDLE_SHARE):
        # the shorter side of the turn is the stretch named (a window avoids it)
        a, b = (0, k) if k <= norms.size - k else (k, norms.size)
        moved, moved_deg = (float(times[first[a]]), float(times[last[b - 1]])), turn
    return GravityEstimate(
        direction=(float(u[0]), float(u[1]), float(u[2])),
        tilt_deg=(float(tilt[0]), float(tilt[1]), float(tilt[2])),
        blocks=int(norms.size),
        spread_deg=float(np.median(angles)),
        block_s=float(block_s),
        moved=moved,
        moved_deg=moved_deg,
    )


def _turn(directions: np.ndarray, norms: np.ndarray) -> tuple[int, float]:
    """Where the mount turned, from the level blocks (:data:`LEVEL_TOLERANCE`): the block that
    splits them into the two parts (each at least :data:`TURN_SIDE` of them) whose mean
    directions differ most, and that angle (degrees; 0 with too few level blocks)."""
    floor = float(np.quantile(norms, 0.2))
    level = np.flatnonzero(np.abs(norms - floor) <= LEVEL_TOLERANCE * floor)
    m = level.size
    side = max(MOVED_BLOCKS, math.ceil(TURN_SIDE * m))
    if m < 2 * side:
        return 0, 0.0
    d = directions[level]
    before = np.cumsum(d, axis=0)[:-1]
    after = before[-1] + d[-1] - before
    k = np.arange(1, m)
    cosine = np.einsum("ij,ij->i", before, after) / (
        np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1)
    )
    cosine = np.where((k >= side) & (m - k >= side), cosine, np.inf)
    best = int(np.argmin(cosine))
    angle = float(np.degrees(np.arccos(np.clip(cosine[best], -1.0, 1.0))))
    # the blocks between the two level blocks either side of the split go with the part whose
    # direction theirs is nearer (a bump or the road's shake moved their mean, not the mount)
    u, v = before[best] / np.linalg.norm(before[best]), after[best] / np.linalg.norm(after[best])
    j, end = int(level[k[best] - 1]) + 1, int(level[k[best]])
    while j < end and directions[j] @ u >= directions[j] @ v:
        j += 1
    return j, angle


def project(ax: Any, ay: Any, az: Any, estimate: GravityEstimate) -> np.ndarray:
    """The acceleration along the estimated up direction: ``a · û`` (gravity included)."""
    x, y, z = _axes(ax, ay, az)
    ux, uy, uz = estimate.direction
    out = x * ux
    out += y * uy
    out += z * uz
    return out


def remove_gravity(projected: Any) -> tuple[np.ndarray, float]:
    """The vertical dynamic acceleration and the gravity magnitude removed.

    Returns
    -------
    vertical : numpy.ndarray
        ``a · û - ĝ``.
    g : float
        ``ĝ``, the mean of ``a · û`` over the record (uniformly sampled): the vertical
        dynamic acceleration of a drive that starts and ends at the same height averages to
        zero, and the sensor's own gain and offset errors go with it.
    """
    values = check_array(projected, "vertical acceleration")
    g = float(values.mean())
    if not math.isfinite(g):  # pragma: no cover - check_array refuses non-finite samples
        msg = "vertical acceleration: the mean is not finite"
        raise ProcessingError(msg)
    return values - g, g
