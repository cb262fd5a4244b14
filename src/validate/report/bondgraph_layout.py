"""Where the labels of a drawn bond graph go (:mod:`validate.report.bondgraph_figure` draws it).

The placement (:func:`placement`) works in points of the final figure, from each label's box
as :func:`label_box` estimates it from the text's length and font size:

1. The *leaves*, elements with a single bond (I, C, R, Se, Sf), are set aside, and so are the
   two-ports (TF, GY) on a path between two other nodes; the rest, the junctions (the hubs),
   is laid out by stress majorization on graph distances whose bond lengths grow with the
   labels and leaves at their ends (:func:`layout`); then circles around each hub wide enough
   for its leaves are pushed apart.
2. The two-ports go on the straight line between the hubs they join, and each leaf next to
   its hub, in the largest free angular gaps between the hub's other bonds, its box a fixed
   19 pt from the hub's box.
3. Overlapping label boxes are pushed apart and labels that a bond of other elements crosses
   are pushed off it, for a few rounds: a leaf in the way turns about its hub (keeping its
   bond length), a hub carries its leaves along.

Every step is deterministic (no random start, ties broken by the order in the file), so the
same graph always gives the same picture; the figure's size follows the layout's extent, one
point of the placement to one point of the figure, so the labels keep their font size whatever
the size of the graph. :func:`overlapping_pairs` and :func:`crossings` measure the result.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np

__all__ = [
    "BOND_CLEAR",
    "ELEMENT_FONT",
    "JUNCTIONS",
    "JUNCTION_FONT",
    "PAD_EM",
    "Placement",
    "clearance",
    "crossings",
    "element_label",
    "label_box",
    "layout",
    "overlapping_pairs",
    "placement",
]

JUNCTION_FONT = 9.0
"""Font size (pt) of a junction's label (``0``, ``1``), bold."""
ELEMENT_FONT = 7.5
"""Font size (pt) of an element's label (``C:Cs_fl``)."""

_CHAR_EM = 0.66  # advance of one character, in em: DejaVu Sans' widest (digits) is 0.65
_BOLD_CHAR_EM = 0.74
_LINE_EM = 1.2  # height of a line of text, in em
PAD_EM = 0.2  # the white box around the text, in em (the bbox pad of the drawing)
_BOND = 16.0  # drawn length (pt) of a leaf's bond (its boxes 16 + 2 * BOND_CLEAR apart)
_GAP = 6.0  # extra length (pt) of a skeleton bond
_MARGIN = 2.0  # clearance (pt) kept between two label boxes
_BOND_MARGIN = 4.0  # clearance (pt) kept between a box and a bond of other labels
BOND_CLEAR = 1.5  # distance (pt) from a label box to the end of a bond drawn to it
_STRESS_ITERATIONS = 300
_STRESS_POWER = 4.0  # the stress weighs a pair by d^-power: near pairs count most
_ROUNDS = 40  # rounds of overlap and crossing removal
JUNCTIONS = ("0", "1")


def label_box(text: str, fontsize: float, *, bold: bool = False) -> tuple[float, float]:
    """The estimated size (width, height) in points of a label's white box.

    Parameters
    ----------
    text : str
        The label (one line).
    fontsize : float
        Font size in points.
    bold : bool
        Bold text (wider characters).

    Returns
    -------
    tuple of float
        Width and height in points.

    Notes
    -----
    :math:`w = s(c\\,n + 2p)`, :math:`h = s(l + 2p)` for ``n`` characters at size ``s``: one
    character advances :math:`c` = 0.66 em (0.74 em bold), at least DejaVu Sans' widest
    (the digits, 0.65 em) and wider than a serif face's, so the estimate covers the report's
    font and a browser's default one; a line is :math:`l` = 1.2 em high; the box's padding
    :math:`p` = 0.2 em is the one the drawing gives the text's white box.
    """
    char = _BOLD_CHAR_EM if bold else _CHAR_EM
    return (fontsize * (char * len(text) + 2 * PAD_EM), fontsize * (_LINE_EM + 2 * PAD_EM))


@dataclasses.dataclass(frozen=True, kw_only=True)
class Placement:
    """Where each label of a bond graph is drawn (points; y up).

    Attributes
    ----------
    labels : tuple of str
        The label of each element and junction, in the file's order.
    junction : tuple of bool
        Whether each is a junction (drawn bold, larger).
    positions : ndarray, shape (n, 2)
        Centre of each label's box.
    sizes : ndarray, shape (n, 2)
        Width and height of each label's box (:func:`label_box`).
    bonds : tuple of tuple of int
        Each bond as (tail, head) indices: power flows from tail to head.
    anchor : tuple of int
        For a leaf (an element with a single bond), the index of the node it hangs on; -1 for
        the skeleton.
    """

    labels: tuple[str, ...]
    junction: tuple[bool, ...]
    positions: np.ndarray
    sizes: np.ndarray
    bonds: tuple[tuple[int, int], ...]
    anchor: tuple[int, ...]


def layout(
    names: list[str], edges: list[tuple[int, int]], *, sizes: np.ndarray | None = None
) -> np.ndarray:
    """Positions (n, 2) of ``names`` joined by ``edges``.

    Parameters
    ----------
    names : list of str
        The nodes (only their number matters unless ``sizes`` is not given: each name is then
        a label of :data:`ELEMENT_FONT`).
    edges : list of tuple of int
        Pairs of indices into ``names``.
    sizes : ndarray, shape (n, 2), optional
        Width and height of each node's label box, in points.

    Returns
    -------
    ndarray, shape (n, 2)
        Positions in points (the units of ``sizes``): nodes joined by an edge sit about the sum
        of their boxes' half diagonals plus 6 pt apart.

    Notes
    -----
    Stress majorization (Gansner, Koren and North, "Graph drawing by stress majorization",
    2004): the ideal distance :math:`d_{ij}` of two nodes is their shortest path in the graph,
    each edge of length :math:`r_i + r_j + 6` with :math:`r` the half diagonal of a box, and at
    least :math:`r_i + r_j + 6` for every pair; the layout minimizes
    :math:`\\sum_{i<j} d_{ij}^{-4}(\\lVert x_i - x_j\\rVert - d_{ij})^2` by SMACOF iterations
    (weights :math:`d^{-4}`, which favour the near pairs over the global shape) from the
    classical multidimensional-scaling solution (eigenvectors with a fixed sign), and
    is then turned onto its principal axes, the longer one horizontal. Deterministic.
    Components are laid out separately and set side by side, in the order of their first node.
    """
    n = len(names)
    if sizes is None:
        sizes = np.array([label_box(name, ELEMENT_FONT) for name in names]).reshape(n, 2)
    radius = 0.5 * np.hypot(sizes[:, 0], sizes[:, 1])
    return _layout(n, edges, radius)


def _layout(
    n: int,
    edges: list[tuple[int, int]],
    radius: np.ndarray,
    lengths: list[float] | None = None,
) -> np.ndarray:
    """:func:`layout` with each node's radius (pt) given, and optionally each edge's length."""
    pos = np.zeros((n, 2))
    if n == 0:
        return pos
    links: list[dict[int, float]] = [{} for _ in range(n)]
    for k, (a, b) in enumerate(edges):
        if a != b:
            length = float(radius[a] + radius[b] + _GAP) if lengths is None else lengths[k]
            length = min(length, links[a].get(b, math.inf))
            links[a][b] = links[b][a] = length
    seen = [False] * n
    x_offset = 0.0
    for root in range(n):
        if seen[root]:
            continue
        component = [root]
        seen[root] = True
        for u in component:  # grows while iterating: a breadth-first walk
            for v in sorted(links[u]):
                if not seen[v]:
                    seen[v] = True
                    component.append(v)
        component.sort()
        local = _stress(component, links, radius)
        low = (local - radius[component, None]).min(axis=0)
        high = (local + radius[component, None]).max(axis=0)
        local += np.array([x_offset - low[0], -0.5 * (low[1] + high[1])])
        pos[component] = local
        x_offset += float(high[0] - low[0]) + 2 * _GAP
    return pos


def _stress(component: list[int], links: list[dict[int, float]], radius: np.ndarray) -> np.ndarray:
    """Stress-majorization positions of one connected ``component`` (see :func:`layout`)."""
    m = len(component)
    if m == 1:
        return np.zeros((1, 2))
    local = {node: i for i, node in enumerate(component)}
    r = radius[component]
    separation = r[:, None] + r[None, :] + _GAP
    dist = np.full((m, m), np.inf)
    np.fill_diagonal(dist, 0.0)
    for node in component:
        for other, length in links[node].items():
            dist[local[node], local[other]] = length
    for k in range(m):  # Floyd–Warshall
        dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
    dist = np.maximum(dist, separation)
    np.fill_diagonal(dist, 0.0)
    # classical MDS start: the two leading eigenvectors of the double-centred squared distances
    centred = np.eye(m) - 1.0 / m
    gram = -0.5 * centred @ (dist**2) @ centred
    values, vectors = np.linalg.eigh(gram)
    order = np.argsort(-values, kind="stable")[:2]
    x = vectors[:, order] * np.sqrt(np.maximum(values[order], 1e-9))
    x = x * np.where(x[np.argmax(np.abs(x), axis=0), [0, 1]] < 0, -1.0, 1.0)
    if x.shape[1] < 2:
        x = np.column_stack([x, np.zeros(m)])
    # SMACOF with weights d^-2 (the Guttman transform, the weighted Laplacian's pseudo-inverse)
    off = ~np.eye(m, dtype=bool)
    weight = np.zeros((m, m))
    weight[off] = dist[off] ** -_STRESS_POWER
    laplacian = np.diag(weight.sum(axis=1)) - weight
    inverse = np.linalg.pinv(laplacian)
    for _ in range(_STRESS_ITERATIONS):
        delta = x[:, None, :] - x[None, :, :]
        length = np.linalg.norm(delta, axis=2)
        ratio = np.zeros((m, m))
        np.divide(weight * dist, length, out=ratio, where=length > 1e-9)
        b = np.diag(ratio.sum(axis=1)) - ratio
        new = inverse @ (b @ x)
        moved = float(np.abs(new - x).max())
        x = new
        if moved < 1e-3:
            break
    # principal axes, the longer horizontal; each axis' sign fixed by its largest coordinate
    x = x - x.mean(axis=0)
    _, axes = np.linalg.eigh(x.T @ x)
    x = x @ axes[:, ::-1]
    return x * np.where(x[np.argmax(np.abs(x), axis=0), [0, 1]] < 0, -1.0, 1.0)


def _spread(pos: np.ndarray, room: np.ndarray) -> np.ndarray:
    """``pos`` with the circles of radius ``room`` pushed apart until each pair is 6 pt apart.

    Jacobi rounds (at most 100): each pair closer than the sum of its radii plus the gap moves
    apart by half the shortfall each, along the line of their centres (coincident centres:
    along x, the lower index to the left).
    """
    pos = pos.copy()
    want = room[:, None] + room[None, :] + _GAP
    np.fill_diagonal(want, 0.0)
    for _ in range(100):
        delta = pos[:, None, :] - pos[None, :, :]
        dist = np.linalg.norm(delta, axis=2)
        short = np.triu(dist < want - 1e-6, 1)
        if not short.any():
            break
        push = np.zeros_like(pos)
        for i, j in zip(*np.nonzero(short), strict=True):
            u = delta[i, j] / dist[i, j] if dist[i, j] > 1e-9 else np.array([-1.0, 0.0])
            step = 0.5 * (want[i, j] - dist[i, j]) * u
            push[i] += step
            push[j] -= step
        pos += push
    return pos


def clearance(half: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Distance from a box's centre to its edge along unit ``direction`` (broadcasting)."""
    cx = np.abs(direction[..., 0])
    cy = np.abs(direction[..., 1])
    with np.errstate(divide="ignore"):
        tx = np.where(cx > 1e-12, half[..., 0] / np.maximum(cx, 1e-12), np.inf)
        ty = np.where(cy > 1e-12, half[..., 1] / np.maximum(cy, 1e-12), np.inf)
    return np.minimum(tx, ty)


def _leaf_angles(taken: list[float], count: int) -> list[float]:
    """Directions for ``count`` leaves around a node whose other bonds leave at ``taken``.

    The free angular gaps between the taken directions share the leaves so that the smallest
    spacing is largest (each next leaf to the gap of largest gap / (leaves + 1), the first such
    gap on ties), then the leaves of a gap are spread evenly across it. With no taken
    direction, the leaves are spread evenly from straight up.
    """
    if count == 0:
        return []
    if not taken:
        return [math.pi / 2 + 2 * math.pi * i / count for i in range(count)]
    ordered = sorted(a % (2 * math.pi) for a in taken)
    gaps = [
        (ordered[(i + 1) % len(ordered)] - ordered[i]) % (2 * math.pi) or 2 * math.pi
        for i in range(len(ordered))
    ]
    shares = [0] * len(gaps)
    for _ in range(count):
        best = max(range(len(gaps)), key=lambda g: (gaps[g] / (shares[g] + 1), -g))
        shares[best] += 1
    angles: list[float] = []
    for start, gap, share in zip(ordered, gaps, shares, strict=True):
        angles.extend(start + gap * (i + 1) / (share + 1) for i in range(share))
    return angles


def _reach(half: np.ndarray, node: Any, leaf: Any, u: np.ndarray) -> Any:
    """Distance between the centres of ``node`` and its ``leaf`` in direction ``u`` (indices
    or index arrays, ``u`` one direction per pair; broadcasting)."""
    return clearance(half[node], u) + clearance(half[leaf], u) + _BOND + 2 * BOND_CLEAR


def _place_leaves(
    pos: np.ndarray, half: np.ndarray, anchor: list[int], neighbours: list[list[int]]
) -> None:
    """Put every leaf (``anchor[i] >= 0``) next to its anchor, in place."""
    for node in range(len(anchor)):
        leaves = [i for i in range(len(anchor)) if anchor[i] == node]
        if not leaves:
            continue
        taken = [
            math.atan2(*(pos[v] - pos[node])[::-1])
            for v in neighbours[node]
            if anchor[v] < 0 and np.any(pos[v] != pos[node])
        ]
        for leaf, angle in zip(leaves, _leaf_angles(taken, len(leaves)), strict=True):
            u = np.array([math.cos(angle), math.sin(angle)])
            pos[leaf] = pos[node] + _reach(half, node, leaf, u) * u


def _box_overlaps(pos: np.ndarray, half: np.ndarray, margin: float) -> np.ndarray:
    """Overlap (n, n, 2) in x and y of every pair of boxes grown by ``margin`` (<= 0: none)."""
    reach = half[:, None, :] + half[None, :, :] + margin
    return reach - np.abs(pos[:, None, :] - pos[None, :, :])


def _hits(p: np.ndarray, q: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Whether each segment p–q (b, 2) meets each box (m, 2): (b, m), Liang–Barsky clipping."""
    d = (q - p)[:, None, :]
    low = (centre - half)[None, :, :] - p[:, None, :]
    high = (centre + half)[None, :, :] - p[:, None, :]
    flat = np.abs(d) < 1e-12
    safe = np.where(flat, 1.0, d)
    ta, tb = low / safe, high / safe
    enter = np.where(flat, -np.inf, np.minimum(ta, tb)).max(axis=2)
    leave = np.where(flat, np.inf, np.maximum(ta, tb)).min(axis=2)
    inside = ~flat | ((low <= 0) & (high >= 0))
    return inside.all(axis=2) & (np.maximum(enter, 0.0) <= np.minimum(leave, 1.0))


def _crossed(pos: np.ndarray, half: np.ndarray, bonds: np.ndarray, margin: float) -> np.ndarray:
    """(bonds, nodes): the bond passes through the box (grown by ``margin``) of a node that
    is not one of its ends."""
    if not len(bonds):
        return np.zeros((0, len(pos)), dtype=bool)
    hit = _hits(pos[bonds[:, 0]], pos[bonds[:, 1]], pos, half + margin)
    rows = np.arange(len(bonds))
    hit[rows, bonds[:, 0]] = False
    hit[rows, bonds[:, 1]] = False
    return hit


def overlapping_pairs(
    pos: np.ndarray, sizes: np.ndarray, margin: float = 0.0
) -> list[tuple[int, int]]:
    """Pairs (i < j) of label boxes (centres ``pos``, ``sizes``) that overlap.

    Parameters
    ----------
    pos, sizes : ndarray, shape (n, 2)
        Centres and (width, height) of the boxes (:class:`Placement`).
    margin : float
        Boxes closer than this (pt) count as overlapping.

    Returns
    -------
    list of tuple of int
        The pairs, in index order.
    """
    over = _box_overlaps(pos, 0.5 * sizes, margin)
    both = (over[..., 0] > 0) & (over[..., 1] > 0)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(np.triu(both, 1)), strict=True)]


def crossings(
    pos: np.ndarray,
    sizes: np.ndarray,
    bonds: tuple[tuple[int, int], ...],
    margin: float = 0.0,
) -> list[tuple[int, int]]:
    """Pairs (label, bond index) where a bond passes through the box of a label it does not join.

    Parameters
    ----------
    pos, sizes : ndarray, shape (n, 2)
        Centres and (width, height) of the boxes (:class:`Placement`).
    bonds : tuple of tuple of int
        (tail, head) of each bond; a bond is the segment between its labels' centres.
    margin : float
        The boxes grown by this much (pt) on each side.

    Returns
    -------
    list of tuple of int
        (label, bond) pairs, by bond then label.
    """
    edges = np.array(bonds, dtype=int).reshape(-1, 2)
    hit = _crossed(pos, 0.5 * sizes, edges, margin)
    return [(int(node), int(k)) for k, node in zip(*np.nonzero(hit), strict=True)]


def _turn_leaf(
    pos: np.ndarray, half: np.ndarray, leaf: int, anchor: int, bonds: np.ndarray
) -> bool:
    """Turn ``leaf`` about its anchor to the nearest clear direction (5° steps, each turn
    first anticlockwise, then clockwise), in place; False (and unmoved) when no direction is
    clear. The 72 directions are tested at once (the tests check it against one at a time)."""
    start = pos[anchor]
    heading = math.atan2(*(pos[leaf] - start)[::-1])
    angles = [
        heading + sign * math.radians(5.0 * step) for step in range(1, 37) for sign in (1, -1)
    ]
    u = np.array([[math.cos(a), math.sin(a)] for a in angles])
    reach = _reach(half, anchor, leaf, u)
    at = start + reach[:, None] * u  # (72, 2) candidate centres of the leaf
    others = np.ones(len(pos), dtype=bool)
    others[[leaf]] = False
    over = np.abs(pos[others][None, :, :] - at[:, None, :]) < (
        half[others] + half[leaf] + 2 * _MARGIN
    )
    clear = ~over.all(axis=2).any(axis=1)
    foreign = (bonds[:, 0] != leaf) & (bonds[:, 1] != leaf)
    boxes = np.broadcast_to(half[leaf] + _BOND_MARGIN, at.shape)
    clear &= ~_hits(pos[bonds[foreign, 0]], pos[bonds[foreign, 1]], at, boxes).any(axis=0)
    ends = np.broadcast_to(start, at.shape)
    own = _hits(ends, at, pos, half + _BOND_MARGIN)  # (72, nodes): the leaf's bond
    own[:, [leaf, anchor]] = False
    clear &= ~own.any(axis=1)
    first = np.flatnonzero(clear)
    if not first.size:
        return False
    pos[leaf] = at[first[0]]
    return True


def _separate(
    pos: np.ndarray,
    half: np.ndarray,
    anchor: list[int],
    bonds: tuple[tuple[int, int], ...],
) -> None:
    """Push overlapping boxes apart and boxes off the bonds that cross them, in place.

    Each round, a leaf in trouble is first turned about its anchor to the nearest clear
    direction; the other boxes in trouble are moved by the sum of their pushes (half the
    overlap each, along the axis of least overlap; off a crossing bond, along the bond's
    normal), a skeleton node carrying its leaves along. Stops after a round without trouble.
    """
    n = len(pos)
    edges = np.array(bonds, dtype=int).reshape(-1, 2)
    members = [
        [i, *(j for j in range(n) if anchor[j] == i)] if anchor[i] < 0 else [i] for i in range(n)
    ]
    is_leaf = np.array(anchor) >= 0
    leaves = np.flatnonzero(is_leaf)
    anchors = np.array(anchor, dtype=int)[leaves]
    for _ in range(_ROUNDS):
        over = _box_overlaps(pos, half, 2 * _MARGIN)
        both = (over[..., 0] > 0) & (over[..., 1] > 0)
        np.fill_diagonal(both, False)
        crossed = _crossed(pos, half, edges, _BOND_MARGIN)
        if not both.any() and not crossed.any():
            return
        turned = set()
        trouble = both.any(axis=1) | crossed.any(axis=0)
        for leaf in np.flatnonzero(trouble & is_leaf):
            if _turn_leaf(pos, half, int(leaf), anchor[leaf], edges):
                turned.add(int(leaf))
        if turned:
            continue
        push = np.zeros_like(pos)
        for i, j in zip(*np.nonzero(np.triu(both, 1)), strict=True):
            axis = 0 if over[i, j, 0] < over[i, j, 1] else 1
            step = 0.5 * over[i, j, axis] + 0.5
            sign = 1.0 if pos[i, axis] >= pos[j, axis] else -1.0  # a tie: i up or right
            if anchor[j] == i:  # a leaf against its own anchor: the leaf moves
                push[j, axis] -= 2 * sign * step
            elif anchor[i] == j:
                push[i, axis] += 2 * sign * step
            else:
                push[i, axis] += sign * step
                push[j, axis] -= sign * step
        for k, node in zip(*np.nonzero(crossed), strict=True):
            p, q = pos[edges[k, 0]], pos[edges[k, 1]]
            d = q - p
            length = float(np.hypot(*d))
            if length < 1e-9:
                continue
            normal = np.array([-d[1], d[0]]) / length
            side = float((pos[node] - p) @ normal)
            sign = 1.0 if side > 0 or (side == 0 and k % 2 == 0) else -1.0
            reach = float(np.abs(normal) @ (half[node] + _BOND_MARGIN))
            push[node] += normal * sign * (reach - abs(side) + 0.5)
        move = np.zeros_like(pos)
        for i in range(n):
            move[members[i]] += push[i]
        pos += move
        # back to a leaf's bond length: a push turns the leaf (an anchor is no leaf)
        d = pos[leaves] - pos[anchors]
        u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]
        reach = _reach(half, anchors, leaves, u)
        pos[leaves] = pos[anchors] + reach[:, None] * u


def _chains(
    junction: tuple[bool, ...], anchor: list[int], neighbours: list[list[int]]
) -> list[list[int]]:
    """The skeleton's bonds as chains: paths whose inner nodes are two-port elements (TF, GY).

    A node is *inner* when it is no junction and has exactly two bonds, both to distinct
    skeleton nodes. Each chain runs from one non-inner node through inner nodes to another;
    a chain whose ends are the same node, or are already joined by an earlier chain, is cut
    into its single bonds (so no two chains are drawn on the same line). Chains are listed
    in the order of the first bond of each, from the node of lower index.
    """
    n = len(anchor)

    def is_inner(i: int) -> bool:
        ends = neighbours[i]
        return (
            not junction[i]
            and anchor[i] < 0
            and len(ends) == 2
            and ends[0] != ends[1]
            and i not in ends
            and all(anchor[e] < 0 for e in ends)
        )

    inner = [is_inner(i) for i in range(n)]
    chains: list[list[int]] = []
    joined: set[tuple[int, int]] = set()
    used: set[tuple[int, int]] = set()
    for start in range(n):
        if anchor[start] >= 0 or inner[start]:
            continue
        for first in neighbours[start]:
            if anchor[first] >= 0 or (start, first) in used:
                continue
            path = [start, first]
            while inner[path[-1]] and path[-1] != start:
                a, b = neighbours[path[-1]]
                path.append(b if a == path[-2] else a)
            for u, v in itertools.pairwise(path):
                used.update({(u, v), (v, u)})
            ends = (min(path[0], path[-1]), max(path[0], path[-1]))
            if len(path) > 2 and (ends[0] == ends[1] or ends in joined):
                chains.extend([u, v] for u, v in itertools.pairwise(path))
            else:
                chains.append(path)
            joined.add(ends)
    for i in range(n):  # rings of inner nodes only: their single bonds
        for j in neighbours[i]:
            if inner[i] and (i, j) not in used and anchor[j] < 0:
                used.update({(i, j), (j, i)})
                chains.append([i, j])
    return chains


def placement(graph: Any) -> Placement:
    """The labels of ``graph`` and where :func:`bond_graph_figure` draws them.

    Parameters
    ----------
    graph : validate.bondgraph.BondGraph
        The model (its ``spec`` gives the elements and bonds).

    Returns
    -------
    Placement
        Labels, box sizes and centres (points), bonds and leaves.
    """
    elements = list(graph.spec.elements)
    index = {el.name: i for i, el in enumerate(elements)}
    bonds = tuple((index[b.tail], index[b.head]) for b in graph.spec.bonds)
    labels = tuple(element_label(el) for el in elements)
    junction = tuple(el.kind in JUNCTIONS for el in elements)
    n = len(elements)
    sizes = np.array(
        [
            label_box(text, JUNCTION_FONT if j else ELEMENT_FONT, bold=j)
            for text, j in zip(labels, junction, strict=True)
        ]
    ).reshape(n, 2)
    half = 0.5 * sizes
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for a, b in bonds:
        neighbours[a].append(b)
        neighbours[b].append(a)
    anchor = [-1] * n
    for i in range(n):
        if junction[i] or len(neighbours[i]) != 1:
            continue
        other = neighbours[i][0]
        if other != i and anchor[other] < 0 and (len(neighbours[other]) > 1 or other < i):
            anchor[i] = other  # of two lone elements bonded together, the second is the leaf
    skeleton = [i for i in range(n) if anchor[i] < 0]
    own = np.hypot(half[:, 0], half[:, 1])
    room = own.copy()  # the circle a node and its leaves take
    for i in range(n):
        if anchor[i] >= 0:
            room[anchor[i]] = max(room[anchor[i]], own[anchor[i]] + _BOND + 2 * own[i])
    radius = 0.5 * (own + room)  # a bond's ideal length: the leaves share it with the bond
    pos = np.zeros((n, 2))
    chains = _chains(junction, anchor, neighbours)
    inner = {node for chain in chains for node in chain[1:-1]}
    hubs = [i for i in skeleton if i not in inner]
    at = {node: k for k, node in enumerate(hubs)}
    edges: list[tuple[int, int]] = []
    lengths: list[float] = []
    for chain in chains:
        edges.append((at[chain[0]], at[chain[-1]]))
        lengths.append(sum(radius[u] + radius[v] + _GAP for u, v in itertools.pairwise(chain)))
    pos[hubs] = _spread(_layout(len(hubs), edges, radius[hubs], lengths), room[hubs])
    for chain in chains:  # the inner nodes of a chain along the straight line of its ends
        steps = np.cumsum([radius[u] + radius[v] + _GAP for u, v in itertools.pairwise(chain)])
        start, end = pos[chain[0]], pos[chain[-1]]
        for node, step in zip(chain[1:-1], steps[:-1] / steps[-1], strict=True):
            pos[node] = start + step * (end - start)
    _place_leaves(pos, half, anchor, neighbours)
    _separate(pos, half, anchor, bonds)
    return Placement(
        labels=labels,
        junction=junction,
        positions=pos,
        sizes=sizes,
        bonds=bonds,
        anchor=tuple(anchor),
    )


def element_label(element: Any) -> str:
    """The label drawn for an element: ``0``/``1`` for a junction, ``KIND:NAME`` otherwise."""
    kind = element.kind
    return kind if kind in JUNCTIONS else f"{kind}:{element.name}"
