"""The report's figure machinery: min/max thinning, canvases drawn again per run, the axes drawn
as a few SVG elements and legends drawn once.

References: a plain loop over the thinning's buckets; a figure built afresh for every run; and
matplotlib's own axes and legends (``Canvases(fast=False)``, what the report drew before),
whose tick labels, axis labels and legend entries the fast figures must show at the same
places.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np
import pytest
from markupsafe import Markup

from _report_fixture import make_comparison
from validate.campaign.results import CampaignComparison
from validate.report import run_figures
from validate.report.canvas import Canvases
from validate.report.figures import thin
from validate.report.render import render_run

BUILDERS = (
    run_figures.raw_figure,
    run_figures.overlay_figure,
    run_figures.iso_figure,
    run_figures.spectrum_figure,
)
_TEXT = re.compile(r"<text ([^>]*)>([^<]*)</text>")
_ATTR = re.compile(r'(\w[\w-]*)="([^"]*)"')


@pytest.fixture(scope="module")
def comparison() -> CampaignComparison:
    return make_comparison()


def test_thin_keeps_the_extremes_of_every_bucket() -> None:
    """Every bucket's minimum and maximum of each curve survive with their exact values (a
    plain loop over the buckets is the reference), so do the first and last samples and the
    single-sample spikes; a short curve is kept whole."""
    rng = np.random.default_rng(7)
    n, max_points = 50_001, 1200
    a = rng.standard_normal(n)
    a[[123, 31_337, 49_999]] = [9.0, -8.5, 7.25]  # spikes a stride would step over
    b = np.cumsum(rng.standard_normal(n))
    idx = thin(np.arange(n), a, b, max_points=max_points)
    assert np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] == n - 1
    width = math.ceil(n / (max_points // 2))
    kept = set(idx.tolist())
    for y in (a, b):
        for lo in range(0, n, width):
            inside = [i for i in kept if lo <= i < lo + width]
            seg = y[lo : lo + width].tolist()
            assert max(seg) in y[inside] and min(seg) in y[inside]
    assert {123, 31_337, 49_999} <= kept
    assert idx.size <= 2 * 2 * math.ceil(n / width) + 2
    np.testing.assert_array_equal(thin(np.arange(7), a[:7]), np.arange(7))


def test_a_canvas_draws_what_a_new_figure_draws(comparison: CampaignComparison) -> None:
    """A canvas drawn for one run and then another gives the second the SVG that a figure
    built for it alone gives (nothing of the first run is left)."""
    first, second, _, no_event = comparison.runs
    canvases = Canvases()
    for build in BUILDERS:
        assert build(first, "k", canvases) is not None
        assert build(second, "k", canvases) == build(second, "k")
    assert run_figures.raw_figure(no_event, "k", canvases) == run_figures.raw_figure(no_event, "k")


def _texts(svg: str) -> list[tuple[str, str, str, float, float]]:
    """(size, anchor, text, x, y) of each unrotated ``<text>``; rotated ones (the y label)
    with their text only."""
    out = []
    for attrs, text in _TEXT.findall(svg):
        a = dict(_ATTR.findall(attrs))
        size = re.search(r"font-size: ([\d.]+)px", a["style"])
        anchor = re.search(r"text-anchor: (\w+)", a["style"])
        rotated = "rotate(-90" in a.get("transform", "")
        x, y = (math.nan, math.nan) if rotated else (float(a["x"]), float(a["y"]))
        out.append((size.group(1) if size else "", anchor.group(1) if anchor else "", text, x, y))
    return out


@pytest.mark.parametrize("build", BUILDERS, ids=lambda b: b.__name__)
def test_fast_figures_show_what_matplotlib_draws(
    comparison: CampaignComparison, build: Callable[..., Markup | None]
) -> None:
    """The same words and numbers at the same places as matplotlib's own axes and legends:
    legend entries to 0.05 pt (the stored legend is matplotlib's), tick and axis labels to
    0.35 pt (the frame reproduces matplotlib's layout of 9 pt text; both round to 0.1 pt)."""
    run = comparison.runs[1]
    fast = _texts(str(build(run, "k", Canvases())))
    slow = _texts(str(build(run, "k", Canvases(fast=False))))
    assert sorted(t[2] for t in fast) == sorted(t[2] for t in slow)
    pool = [t for t in slow if not math.isnan(t[3])]
    for size, anchor, text, x, y in (t for t in fast if not math.isnan(t[3])):
        same = [t for t in pool if t[:3] == (size, anchor, text)]
        assert same, (size, anchor, text)
        best = min(same, key=lambda t: math.hypot(t[3] - x, t[4] - y))
        tol = 0.05 if size == "8" else 0.35
        assert math.hypot(best[3] - x, best[4] - y) <= tol, (text, (x, y), best)
        pool.remove(best)
    assert not pool  # and nothing of matplotlib's is missing


def test_fast_figures_change_nothing_but_the_figures(comparison: CampaignComparison) -> None:
    """A run's section is the same page text with fast or matplotlib-drawn figures."""
    run = comparison.runs[0]
    strip = re.compile(r"<svg\b.*?</svg>", re.DOTALL)
    fast = render_run(run, "run-x", Canvases())
    slow = render_run(run, "run-x", Canvases(fast=False))
    assert strip.sub("", fast) == strip.sub("", slow)
    assert fast.count("<svg") == slow.count("<svg") == 4


def test_a_run_section_does_not_depend_on_the_runs_drawn_before_it():
    """Was: a legend drawn once per canvas took its SVG ids from how many legends the canvas
    had drawn before, so a run's section drawn in another process, after other runs (--jobs:
    a worker, or the command's own process beside them), differed from the one --jobs 1 drew
    in the flaky CI run of the page comparison. Now every order gives every section alike."""
    from _report_fixture import make_comparison
    from validate.report.canvas import Canvases
    from validate.report.render import anchor_ids, render_run

    comparison = make_comparison()
    runs = list(comparison.runs)
    anchors = dict(zip((r.run_id for r in runs), anchor_ids([r.run_id for r in runs]), strict=True))

    def sections(order):
        canvases = Canvases(fast=True)
        return {r.run_id: str(render_run(r, anchors[r.run_id], canvases)) for r in order}

    forward, backward = sections(runs), sections(runs[::-1])
    assert len(forward) >= 3
    assert forward == backward
    alone = {r.run_id: sections([r])[r.run_id] for r in runs}
    assert alone == forward
