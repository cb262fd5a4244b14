"""The bond graph of the model under validation, drawn for the report's method section.

Each element and junction is a label (its name in the file: an identifier, checked on
loading) (``I3``, ``1``, ``0``, ``Se``...) placed by a
deterministic force-directed layout (Fruchterman–Reingold: bonds pull their ends together,
every pair of nodes repels, the temperature falls linearly), seeded by a breadth-first
placement from the first junction so the same graph always gives the same picture. Each bond is
drawn with the conventions of the thesis' chapter 4: a half-arrow at the end that receives
positive power (the file's second name) and the causal stroke, a short bar across the bond, at
the end that receives the effort (:meth:`validate.bondgraph.Causality.stroke_at`).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
from markupsafe import Markup

from validate.report.figures import COLORS, new_figure, report_style, to_svg

__all__ = ["bond_graph_figure", "layout"]

_ITERATIONS = 400


def layout(names: list[str], edges: list[tuple[int, int]]) -> np.ndarray:
    """Positions (n, 2) of ``names`` joined by ``edges``, in a unit-scaled box.

    Notes
    -----
    Fruchterman–Reingold with ideal distance :math:`k = 1/\\sqrt n`: attraction
    :math:`d^2/k` along each edge, repulsion :math:`k^2/d` between every pair, displacements
    limited by a temperature falling linearly from 0.1 to 0 over the iterations. The start is
    a breadth-first placement (each BFS level on its own column), so the result is
    deterministic.
    """
    n = len(names)
    if n == 0:
        return np.zeros((0, 2))
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for a, b in edges:
        neighbours[a].append(b)
        neighbours[b].append(a)
    level = [-1] * n
    columns: dict[int, list[int]] = {}
    for root in range(n):
        if level[root] >= 0:
            continue
        level[root] = 0 if not columns else max(columns) + 1
        queue = deque([root])
        while queue:
            u = queue.popleft()
            columns.setdefault(level[u], []).append(u)
            for v in neighbours[u]:
                if level[v] < 0:
                    level[v] = level[u] + 1
                    queue.append(v)
    pos = np.zeros((n, 2))
    for col, members in columns.items():
        for row, u in enumerate(members):
            pos[u] = (col, row - (len(members) - 1) / 2)
    span = max(float(np.ptp(pos[:, 0])), float(np.ptp(pos[:, 1])), 1.0)
    pos /= span
    k = 1.0 / math.sqrt(n)
    e = np.array(edges, dtype=int).reshape(-1, 2)
    for it in range(_ITERATIONS):
        delta = pos[:, None, :] - pos[None, :, :]
        dist = np.maximum(np.linalg.norm(delta, axis=2), 1e-3)
        np.fill_diagonal(dist, np.inf)
        disp = np.sum(delta / dist[:, :, None] * (k * k / dist)[:, :, None], axis=1)
        if e.size:
            d = pos[e[:, 0]] - pos[e[:, 1]]
            length = np.maximum(np.linalg.norm(d, axis=1), 1e-3)
            pull = d / length[:, None] * (length**2 / k)[:, None]
            np.add.at(disp, e[:, 0], -pull)
            np.add.at(disp, e[:, 1], pull)
        temperature = 0.1 * (1 - it / _ITERATIONS)
        size = np.maximum(np.linalg.norm(disp, axis=1), 1e-12)
        pos += disp / size[:, None] * np.minimum(size, temperature)[:, None]
    return pos


def _label(element: Any) -> str:
    kind = element.kind
    return kind if kind in ("0", "1") else f"{kind}:{element.name}"


def bond_graph_figure(graph: Any, key: str) -> Markup:
    """The graph drawn as an SVG: every element and junction, each bond with its half-arrow
    (power from the file's first name to the second) and its causal stroke.

    Parameters
    ----------
    graph : validate.bondgraph.BondGraph
        The model (its ``spec`` gives the elements and bonds, its ``causality`` the strokes).
    key : str
        Unique id prefix of the figure's SVG ids.
    """
    elements = list(graph.spec.elements)
    names = [el.name for el in elements]
    index = {name: i for i, name in enumerate(names)}
    bonds = list(graph.spec.bonds)
    pos = layout(names, [(index[b.tail], index[b.head]) for b in bonds])
    n = len(names)
    size = 3.2 + 0.5 * math.sqrt(n)
    with report_style():
        fig = new_figure(size + 1.4, size, left=0.05, right=0.05, bottom=0.05, top=0.3)
        ax = fig.add_subplot()
        ax.set_axis_off()
        ax.set_aspect("equal")
        radius = 0.35 / math.sqrt(n)  # keep the bond ends off the labels
        for b in bonds:
            p, q = pos[index[b.tail]], pos[index[b.head]]
            d = q - p
            length = float(np.hypot(*d))
            if length == 0:
                continue
            u = d / length
            a, z = p + u * radius, q - u * radius
            ax.plot(*zip(a, z, strict=True), color=COLORS["measured"], lw=1.0)
            normal = np.array([-u[1], u[0]])
            barb = 0.5 * radius
            tip = z - u * barb + normal * barb  # half-arrow on one side, at the head
            ax.plot(*zip(z, tip, strict=True), color=COLORS["measured"], lw=1.0)
            stroke_end = a if graph.causality.stroke_at(b) == b.tail else z
            s1, s2 = stroke_end + normal * barb, stroke_end - normal * barb
            ax.plot(*zip(s1, s2, strict=True), color=COLORS["quarter"], lw=1.6)
        for el, (x, y) in zip(elements, pos, strict=True):
            junction = el.kind in ("0", "1")
            ax.text(
                x,
                y,
                _label(el),
                ha="center",
                va="center",
                fontsize=9 if junction else 7.5,
                fontweight="bold" if junction else "normal",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.9},
            )
        ax.set_title(f"{n} elements and junctions, {len(bonds)} bonds", fontsize=9)
        margin = 2 * radius
        ax.set_xlim(pos[:, 0].min() - margin, pos[:, 0].max() + margin)
        ax.set_ylim(pos[:, 1].min() - margin, pos[:, 1].max() + margin)
        return to_svg(
            fig,
            key,
            title="The bond graph of the compared model",
            description=(
                f"{n} elements and junctions joined by {len(bonds)} bonds; each bond has its "
                "half-arrow (the way positive power flows) and its causal stroke."
            ),
        )
