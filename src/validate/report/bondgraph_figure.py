"""The bond graph of the model under validation, drawn for the report's method section.

Each element and junction is a label (its name in the file: an identifier, checked on
loading; ``I:I3``, ``1``, ``0``, ``Se:SE2``...). Every bond is drawn with the conventions of
the thesis' chapter 4: a half-arrow at the end that receives positive power (the file's second
name) and the causal stroke, a short bar across the bond, at the end that receives the effort
(:meth:`validate.bondgraph.Causality.stroke_at`). Bonds end at the edge of the labels' boxes,
so the half-arrows and strokes are never under a label.

The labels' places come from :mod:`validate.report.bondgraph_layout`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from markupsafe import Markup
from matplotlib.collections import LineCollection

from validate.report.bondgraph_layout import (
    BOND_CLEAR,
    ELEMENT_FONT,
    JUNCTION_FONT,
    PAD_EM,
    clearance,
    placement,
)
from validate.report.figures import COLORS, new_figure, report_style, to_svg

__all__ = ["bond_graph_figure"]

_BARB = 5.0  # length (pt) of the half-arrow's barb
_STROKE = 4.5  # half length (pt) of the causal stroke


def bond_graph_figure(graph: Any, key: str) -> Markup:
    """The graph drawn as an SVG: every element and junction, each bond with its half-arrow
    (power from the file's first name to the second) and its causal stroke.

    Parameters
    ----------
    graph : validate.bondgraph.BondGraph
        The model (its ``spec`` gives the elements and bonds, its ``causality`` the strokes).
    key : str
        Unique id prefix of the figure's SVG ids.

    Returns
    -------
    markupsafe.Markup
        The SVG (:func:`validate.report.figures.to_svg`), one point of the placement
        (:func:`placement`) to one point of the figure.
    """
    place = placement(graph)
    pos, half = place.positions, 0.5 * place.sizes
    n, bonds = len(place.labels), list(graph.spec.bonds)
    margin = 8.0
    low = (pos - half).min(axis=0) - margin if n else np.zeros(2)
    high = (pos + half).max(axis=0) + margin if n else np.full(2, 2 * margin)
    extent = np.maximum(high - low, 72.0)
    title = 24.0
    with report_style():
        fig = new_figure(
            float(extent[0]) / 72,
            (float(extent[1]) + title) / 72,
            left=0.0,
            right=0.0,
            bottom=0.0,
            top=title / 72,
        )
        ax = fig.add_subplot()
        ax.set_axis_off()
        ax.set_aspect("equal")
        lines: list[tuple[np.ndarray, np.ndarray]] = []  # bonds and their half-arrows
        strokes: list[tuple[np.ndarray, np.ndarray]] = []
        for bond, (t, h) in zip(bonds, place.bonds, strict=True):
            p, q = pos[t], pos[h]
            d = q - p
            length = float(np.hypot(*d))
            if length == 0:
                continue
            u = d / length
            a = p + u * (float(clearance(half[t], u)) + BOND_CLEAR)
            z = q - u * (float(clearance(half[h], u)) + BOND_CLEAR)
            if float((z - a) @ u) <= 0:  # boxes overlap along the bond: keep a stub
                a, z = p + 0.5 * d - u * _BARB, p + 0.5 * d + u * _BARB
            normal = np.array([-u[1], u[0]])
            tip = z - u * _BARB + normal * _BARB * 0.8  # half-arrow on one side, at the head
            lines += [(a, z), (z, tip)]
            stroke_end = a if graph.causality.stroke_at(bond) == bond.tail else z
            strokes.append((stroke_end + normal * _STROKE, stroke_end - normal * _STROKE))
        for segments, color, width in ((lines, "measured", 1.0), (strokes, "quarter", 1.6)):
            if segments:
                ax.add_collection(LineCollection(segments, colors=COLORS[color], linewidths=width))
        for text, junction, (x, y) in zip(place.labels, place.junction, pos, strict=True):
            ax.text(
                x,
                y,
                text,
                ha="center",
                va="center",
                fontsize=JUNCTION_FONT if junction else ELEMENT_FONT,
                fontweight="bold" if junction else "normal",
                bbox={
                    "boxstyle": f"round,pad={PAD_EM}",
                    "fc": "white",
                    "ec": "none",
                    "alpha": 0.9,
                },
            )
        ax.set_title(f"{n} elements and junctions, {len(bonds)} bonds", fontsize=9)
        ax.set_xlim(low[0], low[0] + extent[0])
        ax.set_ylim(low[1], low[1] + extent[1])
        return to_svg(
            fig,
            key,
            title="The bond graph of the compared model",
            description=(
                f"{n} elements and junctions joined by {len(bonds)} bonds; each bond has its "
                "half-arrow (the way positive power flows) and its causal stroke."
            ),
        )
