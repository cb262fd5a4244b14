"""A report figure set up once and drawn again with each run's data, its legends drawn once.

The report draws the same kind of figure (raw record, overlay, ISO 18571, spectra) once per
run. What such a figure costs is mostly fixed: building the axes with their ticks and fonts,
drawing the ticks (:mod:`validate.report.axis_frame` writes them as a few SVG elements) and
laying out the legend, whose entries are the same for most runs. A :class:`Canvas` keeps
the empty figure, takes each run's artists for one :meth:`~Canvas.drawing` block, and draws
each distinct legend once into SVG that later figures reuse as it is.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import re
from collections.abc import Callable, Iterator
from typing import Any

from markupsafe import Markup
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from validate.report.axis_frame import frame
from validate.report.figures import new_figure, report_style, svg_text, to_svg

__all__ = ["Canvas", "Canvases", "canvas_for", "single_axes"]

_GROUP_TAG = re.compile(r"<g\b[^>]*>|</g>")
_LEGEND = '<g id="legend_1">'


Setup = Callable[[], tuple[Figure, list[Axes]]]
"""Builds an empty figure and returns it with its axes (a figure kind)."""


class _Stored(Artist):
    """Marks where a stored SVG fragment goes: draws the comment ``<!-- TOKEN -->`` that
    :func:`~validate.report.figures.to_svg` replaces with it (figure z-order of a legend)."""

    def __init__(self, token: str) -> None:
        super().__init__()
        self.token = token
        self.set_zorder(5.0)

    def draw(self, renderer: Any) -> None:
        renderer.writer.comment(self.token)
        self.stale = False


class Canvas:
    """A figure whose axes are set up once and drawn again with each run's data.

    Each :meth:`drawing` block adds the run's artists (curves, spans, markers, the legend);
    when the block ends they are removed, the axes forget their data limits and autoscale
    again, so the next run starts from the empty axes and its SVG is the one a figure built
    afresh would give (a test checks it).

    Parameters
    ----------
    setup : callable
        Builds the empty figure (inside :func:`~validate.report.figures.report_style`):
        returns it and its axes.
    fast : bool
        Draw the axes' ticks, grid and labels with :func:`~validate.report.axis_frame.frame`
        and each distinct legend once (:meth:`legend`); False: matplotlib's own axes and
        legends, every time.
    """

    def __init__(self, setup: Setup, *, fast: bool = True) -> None:
        with report_style():
            self.fig, self.axes = setup()
            if fast:
                for ax in self.axes:
                    frame(ax)
        self.fast = fast
        self._base = self._artists()
        self._legends: dict[str, str] = {}  # entries and placement -> the legend's SVG
        self._pending: dict[str, str] = {}  # token -> SVG for the figure being drawn

    def _artists(self) -> set[Artist]:
        return {*self.fig.get_children(), *(a for ax in self.axes for a in ax.get_children())}

    @contextlib.contextmanager
    def drawing(self) -> Iterator[list[Axes]]:
        """The axes, inside :func:`~validate.report.figures.report_style`; what is added in
        the block is removed after it (encode with :meth:`encode` inside)."""
        try:
            with report_style():
                yield self.axes
        finally:
            for artist in self._artists() - self._base:
                artist.remove()
            for ax in self.axes:
                ax.relim()
                ax.set_autoscale_on(True)
            self._pending = {}

    def legend(self, ax: Axes | None = None, **kwargs: Any) -> None:
        """The legend of what is drawn so far: of ``ax`` (``ax.legend(**kwargs)``), or of
        every axes (``fig.legend(**kwargs)``).

        With ``fast``, each distinct legend (entries, their styles, placement) is drawn once,
        alone on a figure of the same size (same axes position), and its SVG is written into
        every figure that has it; a legend placed by the data (``loc="best"``, the default of
        ``ax.legend``) is drawn with each figure.
        """
        best = kwargs.get("loc", "best" if ax is not None else "upper right") == "best"
        if not self.fast or best:
            (ax or self.fig).legend(**kwargs)
            return
        handles: list[Artist] = []
        labels: list[str] = []
        for a in [ax] if ax is not None else self.axes:
            h, lab = a.get_legend_handles_labels()
            handles += h
            labels += lab
        if not handles:
            return
        where = None if ax is None else self.axes.index(ax)
        key = repr((where, labels, [_style(h) for h in handles], sorted(kwargs.items())))
        if key not in self._legends:
            # ids from the legend itself, not from the order this canvas met its legends in:
            # a run's section is the same whichever process drew it, after whichever runs
            salt = "legend-" + hashlib.sha256(key.encode("utf-8")).hexdigest()[:12]
            self._legends[key] = _legend_svg(self.fig, ax, handles, labels, kwargs, salt)
        token = f"validate-legend-{len(self._pending)}"
        self._pending[token] = self._legends[key]
        self.fig.add_artist(_Stored(token))

    def encode(self, key: str, **text: str) -> Markup:
        """The figure drawn now as inline SVG (:func:`~validate.report.figures.to_svg`
        with ``keep``), ``text`` its ``title`` and ``description``."""
        return to_svg(self.fig, key, keep=True, stored=self._pending, **text)


class Canvases:
    """One :class:`Canvas` per figure kind (per setup function), built on first use and drawn
    again for every figure of that kind in one report.

    Parameters
    ----------
    fast : bool
        False: a new canvas for every figure, drawn with matplotlib's own axes and legends
        (the same figures, several times slower; the baseline of
        ``benchmarks/bench_report.py``).
    """

    def __init__(self, *, fast: bool = True) -> None:
        self.fast = fast
        self._canvases: dict[Setup, Canvas] = {}

    def get(self, setup: Setup) -> Canvas:
        """The canvas of the figure kind ``setup`` builds."""
        if not self.fast:
            return Canvas(setup, fast=False)
        if setup not in self._canvases:
            self._canvases[setup] = Canvas(setup)
        return self._canvases[setup]


@functools.cache
def single_axes(height: float, xlabel: str, ylabel: str, *, bottom: float = 0.75) -> Setup:
    """The figure kind of one axes, 7.6 in wide and ``height`` high, with these labels: one
    setup per set of arguments (a :class:`Canvases` key), so that a report's runs in other
    units draw on a canvas of their own."""

    def setup() -> tuple[Figure, list[Axes]]:
        fig = new_figure(7.6, height, bottom=bottom)
        ax = fig.add_subplot()
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        return fig, [ax]

    return setup


def canvas_for(canvases: Canvases | None, setup: Setup) -> Canvas:
    """``canvases``' canvas of the kind ``setup`` builds, or a new one (drawn once)."""
    return canvases.get(setup) if canvases is not None else Canvas(setup)


def _style(handle: Artist) -> tuple[Any, ...]:
    """What a legend entry draws of ``handle`` (beside its label)."""
    if isinstance(handle, Line2D):
        return (
            "line",
            handle.get_color(),
            handle.get_linestyle(),
            handle.get_linewidth(),
            handle.get_marker(),
            handle.get_markersize(),
            handle.get_markerfacecolor(),
            handle.get_markeredgecolor(),
            handle.get_markeredgewidth(),
            handle.get_alpha(),
        )
    face = getattr(handle, "get_facecolor", lambda: None)()
    edge = getattr(handle, "get_edgecolor", lambda: None)()
    return (type(handle).__name__, repr(face), repr(edge), handle.get_alpha())


def _legend_svg(
    fig: Figure,
    ax: Axes | None,
    handles: list[Artist],
    labels: list[str],
    kwargs: dict[str, Any],
    salt: str,
) -> str:
    """The SVG group of the legend of ``handles`` placed as on ``fig`` (on ``ax``, or on the
    figure), drawn alone on a figure of the same size."""
    alone = Figure(figsize=tuple(fig.get_size_inches()))
    if ax is None:
        alone.legend(handles, labels, **kwargs)
    else:
        host = alone.add_axes(tuple(ax.get_position().bounds))
        host.set_axis_off()
        host.patch.set_visible(False)
        host.legend(handles, labels, **kwargs)
    text = svg_text(alone, salt)
    start = text.index(_LEGEND)
    depth = 0
    for m in _GROUP_TAG.finditer(text, start):
        tag = m.group(0)
        depth += -1 if tag == "</g>" else 0 if tag.endswith("/>") else 1
        if depth == 0:
            return text[start : m.end()]
    msg = "matplotlib wrote an unclosed legend group"
    raise RuntimeError(msg)
