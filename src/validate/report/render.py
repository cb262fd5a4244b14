"""Render a :class:`~validate.campaign.results.CampaignComparison` as one HTML document.

Templates are package data (``validate/report/templates/*.html.j2`` and ``report.css``),
loaded with :class:`jinja2.PackageLoader`, with autoescaping on for every template and for
strings (``select_autoescape(default=True, default_for_string=True)``). One small render
function per template, after MNE-Python's ``mne.Report``; each returns
:class:`markupsafe.Markup` that the page template inserts. The only markup marked safe
is what this package generated: rendered templates (whose file-derived text was escaped)
and the SVG of our own figures (which carry no file-derived text). Nothing is written to
disk and nothing is fetched: the CSS is inlined, figures are inline SVG.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import jinja2
import numpy as np
from markupsafe import Markup

from validate.campaign.results import CampaignComparison, RunComparison, SpeedGroup
from validate.campaign.sections import DEFAULT_PROCESSING
from validate.metrics import MIN_REPEATS, coverage_factor
from validate.model import ROADS
from validate.propagation import (
    INPUT_COVERAGE_FACTOR,
    NONLINEAR_TOLERANCE,
    SAMPLES_START,
    SETTLE_TOLERANCE,
    STEP_FRACTION,
)
from validate.report import campaign_figures, figure_text, run_figures, views
from validate.report.bondgraph_figure import bond_graph_figure
from validate.report.canvas import Canvases
from validate.report.figures import model_legend
from validate.report.format import (
    SIGNIFICANT_DIGITS,
    anchor_ids,
    clean_text,
    css_string,
    display_unit,
    format_at,
    format_beside,
    format_limit,
    format_number,
    format_percent,
    format_uncertain,
    format_uncertainty,
    format_value,
    is_missing,
    verdict,
    verdict_class,
)

__all__ = ["environment", "render", "run_section"]


@functools.lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    """The report's jinja2 environment (package templates, autoescape, strict undefined)."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("validate.report", "templates"),
        autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        finalize=_finalize,
    )
    env.filters.update(
        num=format_number,
        percent=format_percent,
        beside=format_beside,
        limit=format_limit,
        css_string=css_string,
        uncertain=format_uncertain,
        uncertainty=format_uncertainty,
        at=format_at,
        value=format_value,
        verdict=verdict,
        verdict_class=verdict_class,
    )
    env.tests["missing"] = is_missing
    env.globals.update(
        DIGITS=SIGNIFICANT_DIGITS,
        MIN_REPEATS=MIN_REPEATS,
        t_single=coverage_factor,
        NONLINEAR_TOLERANCE=NONLINEAR_TOLERANCE,
        INPUT_COVERAGE_FACTOR=INPUT_COVERAGE_FACTOR,
        SAMPLES_START=SAMPLES_START,
        SETTLE_TOLERANCE=SETTLE_TOLERANCE,
        STEP_FRACTION=STEP_FRACTION,
    )
    return env


def _finalize(value: Any) -> Any:
    """Every printed value goes through :func:`clean_text` (markup stays markup)."""
    if isinstance(value, Markup):
        return Markup(clean_text(str(value)))
    if isinstance(value, str):
        return clean_text(value)
    return value


def _template(name: str, **context: Any) -> Markup:
    return Markup(environment().get_template(name).render(**context))


def render_verdict(comparison: CampaignComparison, anchors: dict[str, str]) -> Markup:
    """The verdict box at the top: verdict counts, campaign metrics, shared warnings
    (``verdict.html.j2``, :func:`~validate.report.views.verdict_box`)."""
    return _template("verdict.html.j2", box=views.verdict_box(comparison, anchors))


def render_summary(comparison: CampaignComparison, anchors: dict[str, str]) -> Markup:
    """The summary: campaign, verdicts and the results table (``summary.html.j2``)."""
    rows = views.summary_rows(comparison, anchors)
    return _template(
        "summary.html.j2",
        c=comparison,
        rows=rows,
        columns=views.summary_columns(comparison),
        verdict_counts=views.verdict_counts(rows),
        vehicle=views.parameter_rows(comparison.vehicle),
        road=views.parameter_rows(comparison.road),
    )


def render_calibration(comparison: CampaignComparison, anchors: dict[str, str]) -> Markup:
    """Nominal and calibrated results side by side (``calibration.html.j2``); empty when the
    campaign has no ``calibrated.toml``."""
    calibrated = comparison.calibrated
    if calibrated is None:
        return Markup("")
    params = [
        {**p, "nominal": comparison.vehicle.get(p["name"]), "calibrated": p["value"]}
        for p in views.parameter_rows(calibrated.vehicle)
    ]
    after = {row["run_id"]: row for row in calibrated.table.to_dict(orient="records")}
    rows = []
    for before in comparison.table.to_dict(orient="records"):
        other = after.get(before["run_id"], {})
        rows.append(
            {
                "run_id": before["run_id"],
                "anchor": anchors.get(before["run_id"]),
                "peak_nominal": before["peak_error_rel"],
                "peak_calibrated": other.get("peak_error_rel"),
                "iso_nominal": before["iso18571"],
                "iso_calibrated": other.get("iso18571"),
                "grade_nominal": None
                if is_missing(before["iso18571_grade"])
                else before["iso18571_grade"],
                "grade_calibrated": None
                if is_missing(other.get("iso18571_grade"))
                else other.get("iso18571_grade"),
                "sg_nominal": before["sprague_geers_c"],
                "sg_calibrated": other.get("sprague_geers_c"),
                "verdict_nominal": before.get("verdict"),
                "verdict_calibrated": other.get("verdict"),
            }
        )
    return _template("calibration.html.j2", source=calibrated.source, params=params, rows=rows)


def render_trend(comparison: CampaignComparison, *, fast: bool = True) -> Markup:
    """Peak vs speed figure and the table of the same numbers (``trend.html.j2``)."""
    keys = campaign_figures.reference_keys(comparison.references)
    rows = views.trend_rows(comparison, keys)
    return _template(
        "trend.html.j2",
        figure=campaign_figures.trend_figure(comparison, "fig-trend", fast=fast),
        rows=rows,
        ref_columns=views.reference_columns(keys),
        show_full=any(r["full"] is not None for r in rows),
        band=any(g.input_uncertainty is not None for g in comparison.groups),
        model=comparison.model,
        unit=display_unit(comparison.compared_unit),
        words=figure_text.compared_words(comparison),
        quantity=_quantity(comparison),
    )


def _quantity(comparison: CampaignComparison) -> str:
    """The compared quantity in a heading (``acceleration``; ``value`` when not known)."""
    quantity = comparison.compared_quantity
    return "value" if quantity == "unknown" else quantity


def render_group(
    comparison: CampaignComparison,
    group: SpeedGroup,
    anchors: dict[str, str],
    index: int,
    canvases: Canvases | None = None,
) -> Markup:
    """One speed with repeated runs: spread, corridor, V&V 20 (``group.html.j2``)."""
    runs = views.group_runs(comparison, group.run_ids)
    compared = [(r.run_id, r.compared) for r in runs if r.compared is not None]
    measured = {run_id: np.asarray(c.measured.data) for run_id, c in compared}
    sim = next((np.asarray(c.simulated.data) for _, c in compared), None)
    figure = campaign_figures.group_figure(
        group,
        measured,
        sim,
        f"fig-group-{index}",
        model=model_legend(comparison.graph is not None),
        figures=canvases,
        unit=comparison.compared_unit,
    )
    inputs = comparison.input_uncertainty
    return _template(
        "group.html.j2",
        g=group,
        anchor=f"group-{index}",
        runs=[(rid, anchors.get(rid)) for rid in group.run_ids],
        figure=figure,
        model=comparison.model,
        correlated=inputs.correlated if inputs is not None else (),
        not_assessed=inputs.not_assessed if inputs is not None else (),
        not_propagated=comparison.input_uncertainty_note,
        unit=display_unit(comparison.compared_unit),
    )


def _window_text(window: tuple[float, float] | None) -> str:
    if window is None:
        return ""
    return f"{format_number(window[0])} – {format_number(window[1])} s"


def render_run(run: RunComparison, anchor: str, canvases: Canvases | None = None) -> Markup:
    """One run's section: figures, metrics, comfort, history, lift-off (``run.html.j2``);
    its figures drawn on ``canvases`` (built afresh without)."""
    key = f"fig-{anchor}"
    figures = {
        "raw": run_figures.raw_figure(run, f"{key}-raw", canvases),
        "overlay": run_figures.overlay_figure(run, f"{key}-overlay", canvases),
        "iso": run_figures.iso_figure(run, f"{key}-iso", canvases),
        "spectrum": run_figures.spectrum_figure(run, f"{key}-spectrum", canvases),
    }
    events = run.detected.detection.events if run.detected is not None else ()
    c = run.compared
    return _template(
        "run.html.j2",
        r=run,
        c=c,
        metrics=views.metric_rows(c.metrics, run.unit) if c is not None else [],
        anchor=anchor,
        fig=figures,
        events=[
            {
                "onset": e.onset,
                "end": e.end,
                "peak": e.peak,
                "peak_time": e.peak_time,
                "window": _window_text(e.window),
                "hits": len(e.hits),
            }
            for e in events
        ],
        history_measured=views.step_rows(c.measured.history if c else ()),
        history_simulated=views.step_rows(c.simulated.history if c else ()),
        history_conditioned=views.step_rows(
            run.detected.conditioned.history if run.detected else ()
        ),
        lifted=bool(c is not None and c.extras.lift_off.lifted),
        unit=display_unit(run.unit),
        model=run_figures.model_label(c.simulated) if c is not None else "quarter car",
    )


@functools.cache
def _worker_canvases() -> Canvases:
    """The canvases of this process's :func:`run_section` calls (set up once per process)."""
    return Canvases(fast=True)


@functools.lru_cache(maxsize=8)
def _anchors(run_ids: tuple[str, ...]) -> tuple[str, ...]:
    """:func:`anchor_ids` of a campaign's runs, once per campaign in a worker."""
    return tuple(anchor_ids(run_ids))


def run_section(run_ids: tuple[str, ...], task: int, run: RunComparison) -> str:
    """The section of run ``task`` of a campaign's nominal comparison, drawn in the process
    that compared the run (with ``--jobs``, a worker or the command's own process beside
    them: :func:`validate.campaign.compare.iter_compare`'s ``then``). ``run_ids``: the
    comparison's run ids in task order, from which follow the anchors :func:`render` gives
    them; :func:`render` puts the section in the page as it would have drawn it."""
    return str(render_run(run, _anchors(run_ids)[task], _worker_canvases()))


def render_method(comparison: CampaignComparison) -> Markup:
    """Method and provenance: model, road (its type's own description), chain, metrics,
    criteria, files, command."""
    chain = comparison.processing.get("chain", ()) if comparison.processing else ()
    other = {k: v for k, v in (comparison.processing or {}).items() if k != "chain"}
    road_type = ROADS.get(str(comparison.road.get("type")))
    return _template(
        "method.html.j2",
        c=comparison,
        vehicle=views.parameter_rows(comparison.vehicle),
        full_car=views.parameter_rows(comparison.full_car) if comparison.full_car else [],
        road=views.parameter_rows(comparison.road),
        road_description=road_type.describe() if road_type is not None else "",
        chain=views.step_rows(chain if isinstance(chain, list | tuple) else ()),
        processing=views.parameter_rows(other),
        weighting=other.get("comfort_weighting", DEFAULT_PROCESSING["comfort_weighting"]),
        acceptance=views.parameter_rows(comparison.acceptance),
        tire=comparison.tire,
        graph=comparison.graph,
        graph_source=comparison.graph.spec.source if comparison.graph is not None else "",
        graph_figure=(
            bond_graph_figure(comparison.graph, "fig-bond-graph")
            if comparison.graph is not None
            else ""
        ),
    )


def render(
    comparison: CampaignComparison,
    *,
    fast_figures: bool = True,
    sections: Sequence[str | None] | None = None,
) -> str:
    """Render the whole report of a campaign comparison as one self-contained HTML page.

    Parameters
    ----------
    comparison : CampaignComparison
        The compared campaign (:func:`validate.campaign.compare`).
    fast_figures : bool
        Draw each kind of run figure on one canvas set up once
        (:class:`~validate.report.canvas.Canvases`), its legends drawn once, and the axes'
        ticks, grid and labels as a few SVG elements (:mod:`~validate.report.axis_frame`).
        False: every figure built afresh with matplotlib's own axes and legends, the same
        content several times slower (the baseline of ``benchmarks/bench_report.py``).
    sections : sequence of str or None, optional
        The runs' sections as :func:`run_section` drew them (one per run, in order; None
        where it did not): put in the page instead of drawing them again.

    Returns
    -------
    str
        A complete HTML5 document: CSS inlined, figures as inline SVG, no script and no
        reference to any other file or host. Numbers are printed with
        :data:`~validate.report.format.SIGNIFICANT_DIGITS` significant digits.

    Notes
    -----
    Sections, in order: summary (``id="summary"``), trend (``id="trend"``), repeated runs
    (``id="repeats"``, one ``group-N`` per speed with two or more runs), one section per
    run (``id`` from :func:`~validate.report.format.run_anchor`, made unique), method and
    provenance (``id="method"``).
    """
    anchors_list = anchor_ids(r.run_id for r in comparison.runs)
    anchors = {r.run_id: a for r, a in zip(comparison.runs, anchors_list, strict=True)}
    groups = [g for g in comparison.groups if len(g.run_ids) >= 2]
    canvases = Canvases(fast=fast_figures)
    page = environment().get_template("report.html.j2")
    return page.render(
        c=comparison,
        verdict=render_verdict(comparison, anchors),
        summary=render_summary(comparison, anchors),
        calibration=render_calibration(comparison, anchors),
        trend=render_trend(comparison, fast=fast_figures),
        groups=[render_group(comparison, g, anchors, i, canvases) for i, g in enumerate(groups, 1)],
        group_links=[(f"group-{i}", g.speed_kmh) for i, g in enumerate(groups, 1)],
        runs=[
            Markup(done) if done is not None else render_run(r, a, canvases)
            for r, a, done in zip(
                comparison.runs,
                anchors_list,
                sections if sections is not None else [None] * len(comparison.runs),
                strict=True,
            )
        ],
        run_links=[
            (a, r.run_id, r.verdict) for r, a in zip(comparison.runs, anchors_list, strict=True)
        ],
        method=render_method(comparison),
        quantity=_quantity(comparison),
    )
