"""The bond-graph drawing: labels apart, bonds off other labels, leaves next to their junction,
the same picture every time, drawn one point to one point.

The geometry is checked here with its own arithmetic (sampled points along each bond, plain box
intersection), not with the module's measuring functions.
"""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import validate.report.bondgraph_layout as bgl
from validate.bondgraph import load_bond_graph
from validate.report.bondgraph_figure import bond_graph_figure
from validate.report.bondgraph_layout import (
    ELEMENT_FONT,
    JUNCTION_FONT,
    crossings,
    label_box,
    layout,
    overlapping_pairs,
    placement,
)

SEAT = Path(__file__).parents[1] / "src/validate/examples/models/quarter_car_seat.toml"
SOURCES = {"full-car": "builtin:full-car", "quarter-car": "builtin:quarter-car", "seat": SEAT}
LEAF_KINDS = {"I", "C", "R", "Se", "Sf"}


@pytest.fixture(scope="module")
def graphs():
    return {key: load_bond_graph(source) for key, source in SOURCES.items()}


@pytest.fixture(scope="module")
def placements(graphs):
    return {key: placement(graph) for key, graph in graphs.items()}


def _overlaps(pos: np.ndarray, sizes: np.ndarray) -> list[tuple[int, int]]:
    half = sizes / 2
    return [
        (i, j)
        for i in range(len(pos))
        for j in range(i + 1, len(pos))
        if np.all(np.abs(pos[i] - pos[j]) < half[i] + half[j])
    ]


def _bond_through_labels(place) -> list[tuple[int, int]]:
    """(label, bond) where a point of the bond (1000 samples) is inside another label's box."""
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    half = place.sizes / 2
    found = []
    for k, (a, b) in enumerate(place.bonds):
        points = place.positions[a] + t * (place.positions[b] - place.positions[a])
        for node in range(len(place.labels)):
            if node in (a, b):
                continue
            inside = np.all(np.abs(points - place.positions[node]) < half[node], axis=1)
            if inside.any():
                found.append((node, k))
    return found


@pytest.mark.parametrize("key", list(SOURCES))
def test_no_two_labels_overlap(placements, key):
    """Was: 18 overlapping pairs on the full car (R:Rs_rl over Se:Sa_rl over C:Cs_rl, TF labels
    on top of each other), 1 on the seat model."""
    place = placements[key]
    assert _overlaps(place.positions, place.sizes) == []
    assert overlapping_pairs(place.positions, place.sizes) == []


@pytest.mark.parametrize(("key", "allowed"), [("full-car", 2), ("quarter-car", 0), ("seat", 0)])
def test_bonds_pass_by_the_labels_they_do_not_join(placements, key, allowed):
    """Was: 38 (label, bond) crossings on the full car; the 7-DOF graph is not planar, so a
    couple of crossings may stay (1 today)."""
    place = placements[key]
    found = _bond_through_labels(place)
    assert len(found) <= allowed, [(place.labels[i], place.bonds[k]) for i, k in found]
    assert sorted(crossings(place.positions, place.sizes, place.bonds)) == sorted(found)


def test_label_boxes_are_the_estimate_of_the_drawn_text(graphs, placements):
    place = placements["full-car"]
    kinds = {el.kind for el in graphs["full-car"].spec.elements}
    assert kinds == {"0", "1", "TF", "I", "C", "R", "Se", "Sf"}
    for text, junction, size in zip(place.labels, place.junction, place.sizes, strict=True):
        font = JUNCTION_FONT if junction else ELEMENT_FONT
        assert tuple(size) == label_box(text, font, bold=junction)
    assert "R:Rs_rl" in place.labels and "TF:TFp_fl" in place.labels
    width, height = label_box("TF:TFp_fl", 7.5)
    assert width == pytest.approx(7.5 * (0.66 * 9 + 0.4)) and height == pytest.approx(7.5 * 1.6)


@pytest.mark.parametrize("key", list(SOURCES))
def test_leaves_sit_a_fixed_short_bond_from_their_junction(graphs, placements, key):
    """Every one-bond element hangs on its neighbour with 19 pt between the two boxes."""
    place = placements[key]
    elements = graphs[key].spec.elements
    half = place.sizes / 2
    leaves = 0
    for i, el in enumerate(elements):
        bonded = [b for b in place.bonds if i in b]
        if el.kind in LEAF_KINDS and len(bonded) == 1:
            other = bonded[0][0] if bonded[0][1] == i else bonded[0][1]
            assert place.anchor[i] == other
            d = place.positions[i] - place.positions[other]
            u = d / np.hypot(*d)
            # how far the centre line runs inside each box
            inside = [np.min(h / np.maximum(np.abs(u), 1e-12)) for h in (half[i], half[other])]
            assert np.hypot(*d) - sum(inside) == pytest.approx(19.0, abs=1e-6)
            leaves += 1
        else:
            assert place.anchor[i] == -1
    assert leaves == {"full-car": 34, "quarter-car": 8, "seat": 12}[key]


def test_the_same_graph_gives_the_same_picture(graphs, placements):
    again = placement(load_bond_graph("builtin:full-car"))
    assert np.array_equal(again.positions, placements["full-car"].positions)
    first = bond_graph_figure(graphs["seat"], "bg")
    assert bond_graph_figure(load_bond_graph(SEAT), "bg") == first


def test_the_figure_draws_the_placement_one_point_to_one_point(graphs, placements):
    """The label texts sit where the placement puts them (x, in points: shifted, not scaled),
    with one causal stroke per bond, and the figure keeps its title and description."""
    graph, place = graphs["seat"], placements["seat"]
    svg = str(bond_graph_figure(graph, "bg"))
    assert '<title id="bg-title">The bond graph of the compared model</title>' in svg
    assert '<desc id="bg-desc">20 elements and junctions joined by 19 bonds;' in svg
    drawn = {
        text: float(x)
        for x, text in re.findall(r'<text [^>]*\bx="([-\d.]+)"[^>]*>([^<]+)</text>', svg)
        if ":" in text
    }
    elements = [i for i, j in enumerate(place.junction) if not j]
    assert len(drawn) == len(elements) == 12
    shift = {round(drawn[place.labels[i]] - place.positions[i, 0], 0) for i in elements}
    assert len(shift) == 1
    assert svg.count("stroke: #0072b2") == len(place.bonds)
    width = float(re.search(r'viewBox="0 0 ([\d.]+)', svg).group(1))
    span = (place.positions + place.sizes / 2).max(0) - (place.positions - place.sizes / 2).min(0)
    assert width == pytest.approx(span[0] + 16, abs=0.2)


def _fake_graph(elements: list[tuple[str, str]], bonds: list[tuple[str, str]]):
    spec = SimpleNamespace(
        elements=[SimpleNamespace(name=n, kind=k) for n, k in elements],
        bonds=[SimpleNamespace(tail=t, head=h) for t, h in bonds],
    )
    return SimpleNamespace(spec=spec, causality=SimpleNamespace(stroke_at=lambda b: b.head))


def test_any_user_graph_a_star_a_chain_and_a_lone_pair():
    """Not tied to the built-in names: a 1-junction with six leaves spreads them 60° apart, a
    TF between two junctions sits on their line, a separate Se-I pair is drawn beside."""
    leaves = [(f"x{i}", "C") for i in range(6)]
    graph = _fake_graph(
        [("hub", "1"), *leaves, ("t", "TF"), ("other", "0"), ("e", "Se"), ("m", "I")],
        [("hub", n) for n, _ in leaves] + [("hub", "t"), ("t", "other"), ("e", "m")],
    )
    place = placement(graph)
    assert _overlaps(place.positions, place.sizes) == []
    assert _bond_through_labels(place) == []
    hub = place.positions[0]
    angles = np.sort([np.arctan2(*(place.positions[i] - hub)[::-1]) for i in range(1, 7)])
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    assert gaps.min() > np.radians(30)  # 6 leaves and the TF around the hub
    t, other = place.positions[7], place.positions[8]
    (ax, ay), (bx, by) = t - hub, other - hub
    assert abs(ax * by - ay * bx) / np.hypot(bx, by) < 1e-6  # off the line hub-other: 0 pt
    assert place.anchor[10] == 9 and place.anchor[9] == -1
    assert "<svg" in bond_graph_figure(graph, "g")


def test_layout_api():
    assert layout([], []).shape == (0, 2)
    pos = layout(["a", "b", "c", "d"], [(0, 1), (1, 2), (2, 3)])
    assert pos.shape == (4, 2) and np.isfinite(pos).all()
    assert np.array_equal(pos, layout(["a", "b", "c", "d"], [(0, 1), (1, 2), (2, 3)]))
    steps = np.hypot(*np.diff(pos, axis=0).T)
    assert steps.min() > 20  # two 1-character boxes' half diagonals + 6 pt
    assert np.hypot(*(pos[3] - pos[0])) > 2 * steps.max()  # a path is drawn stretched out


def _leaf_is_clear(
    pos: np.ndarray, half: np.ndarray, leaf: int, anchor: int, bonds: np.ndarray
) -> bool:
    """Whether ``leaf`` at its position overlaps no box and crosses no bond, nor its bond a box
    (the layout's test of one turn direction, as first written)."""
    others = np.ones(len(pos), dtype=bool)
    others[leaf] = False
    over = np.abs(pos - pos[leaf]) < half + half[leaf] + 2 * bgl._MARGIN
    if np.any(over.all(axis=1) & others):
        return False
    foreign = (bonds[:, 0] != leaf) & (bonds[:, 1] != leaf)
    box = bgl._hits(
        pos[bonds[foreign, 0]],
        pos[bonds[foreign, 1]],
        pos[leaf : leaf + 1],
        half[leaf : leaf + 1] + bgl._BOND_MARGIN,
    )
    if box.any():
        return False
    own = bgl._hits(pos[anchor : anchor + 1], pos[leaf : leaf + 1], pos, half + bgl._BOND_MARGIN)[0]
    own[[leaf, anchor]] = False
    return not own.any()


def _turn_one_direction_at_a_time(pos, half, leaf, anchor, bonds):
    """The leaf turn as first written: each 5° direction placed and tested in turn with
    ``_leaf_is_clear`` (the oracle of the vectorised ``_turn_leaf``)."""
    import math

    from validate.report.bondgraph_layout import _reach

    start = pos[leaf].copy()
    heading = math.atan2(*(start - pos[anchor])[::-1])
    for step in range(1, 37):
        for sign in (1.0, -1.0):
            angle = heading + sign * math.radians(5.0 * step)
            u = np.array([math.cos(angle), math.sin(angle)])
            pos[leaf] = pos[anchor] + _reach(half, anchor, leaf, u) * u
            if _leaf_is_clear(pos, half, leaf, anchor, bonds):
                return True
    pos[leaf] = start
    return False


@pytest.mark.parametrize("seed", range(30))
def test_a_leaf_turns_where_testing_each_direction_in_turn_puts_it(seed):
    """The 72 directions tested at once give the position, to the bit, that testing them one
    by one gives (crowded random layouts: some leaves find no clear direction)."""
    from validate.report.bondgraph_layout import _turn_leaf

    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 30))
    pos = rng.uniform(0, 40 + 10 * n, (n, 2))
    half = rng.uniform(4, 20, (n, 2))
    bonds = np.array([(int(rng.integers(0, i)), i) for i in range(1, n)], dtype=int)
    leaf = n - 1
    anchor = int(bonds[-1, 0])
    mine, theirs = pos.copy(), pos.copy()
    assert _turn_leaf(mine, half, leaf, anchor, bonds) == _turn_one_direction_at_a_time(
        theirs, half, leaf, anchor, bonds
    )
    assert np.array_equal(mine, theirs)
