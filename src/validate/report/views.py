"""What each template shows, as plain dicts and lists built from the comparison.

The templates only loop and format; every decision (which rows, which columns, which
reference goes in which cell) is made here, in plain Python that the tests can call.
Strings from files stay plain ``str``: the templates escape them.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable, Mapping, Sequence
from typing import Any

from validate.campaign.results import (
    EXIT_VERDICTS_OK,
    RESULT_TABLE,
    VERDICTS,
    CampaignComparison,
    RunComparison,
)
from validate.iso18571 import iso18571_grade
from validate.metric_table import METRICS, Column, Metric, MetricResults
from validate.model import ROADS, VEHICLE_PARAMETERS, Parameter
from validate.report.format import (
    display_unit,
    is_missing,
    merge_texts,
    shorten,
    text_key,
    verdict,
)

__all__ = [
    "PRINT_COLUMNS",
    "RELATIVE_ERROR",
    "SUMMARY_COLUMNS",
    "campaign_metrics",
    "graded",
    "group_runs",
    "header",
    "in_percent",
    "metric_rows",
    "parameter_rows",
    "reference_columns",
    "shared_texts",
    "step_rows",
    "summary_columns",
    "summary_rows",
    "trend_rows",
    "verdict_box",
    "verdict_counts",
]


RELATIVE_ERROR = "(S − M)/M"
"""How the metric table labels a relative error (``peak error (S − M)/M``): a dimensionless
fraction that the report shows in percent (:func:`in_percent`). Display only: ``results.csv``
and ``results.json`` keep the fraction."""


def in_percent(column: Column) -> bool:
    """Whether the report shows ``column`` ×100 in %: a dimensionless relative error
    (:data:`RELATIVE_ERROR` in its metric-table label)."""
    return not column.unit and not column.text and column.label.endswith(RELATIVE_ERROR)


def header(column: Column, *, percent: bool = False, compared_unit: str = "m/s^2") -> str:
    """``label (unit)`` with the unit as printed (``%`` with ``percent``; a column in the
    compared quantity's unit in ``compared_unit``: :meth:`~validate.metric_table.Column.
    unit_for`)."""
    unit = "%" if percent else display_unit(column.unit_for(compared_unit))
    return f"{column.label} ({unit})" if unit else column.label


SUMMARY_COLUMNS: tuple[Column, ...] = tuple(
    c for c in RESULT_TABLE if c.summary and c.column not in ("run_id", "verdict", "warnings")
)
"""Columns of the summary table between the verdict and the warnings, from the results table's
``summary`` flags."""


PRINT_COLUMNS = 9
"""Most value columns the printed summary table holds beside the run and its verdict (portrait
A4 or US Letter): with more, the optional ones (ride comfort, the full car) print in a second
table under it. On screen the table stays whole."""


def summary_columns(comparison: CampaignComparison) -> list[dict[str, Any]]:
    """The summary's columns for this comparison: ``{"col", "header", "text", "percent",
    "extra"}`` (``percent``: shown ×100 in %, :func:`in_percent`; ``extra``: printed in the
    second table, :data:`PRINT_COLUMNS`); an optional column (the full car's peak) only when
    some run has a value."""
    table = comparison.table
    shown = [
        c
        for c in SUMMARY_COLUMNS
        if not c.optional or (c.column in table and table[c.column].notna().any())
    ]
    split = len(shown) > PRINT_COLUMNS
    return [
        {
            "col": c.column,
            "header": header(c, percent=in_percent(c), compared_unit=comparison.compared_unit),
            "text": c.text,
            "percent": in_percent(c),
            "extra": split and c.optional,
            # its criterion's limit: a value printed with the digits that tell it from it
            "limit": _limit(comparison, c),
            "absolute": isinstance(c, Metric) and c.criterion is not None and c.criterion.absolute,
            "compared": c.compared,
        }
        for c in shown
    ]


def _limit(comparison: CampaignComparison, column: Column) -> float | None:
    """The manifest's limit of ``column``'s criterion (None: none, or not a metric)."""
    criterion = column.criterion if isinstance(column, Metric) else None
    return None if criterion is None else comparison.acceptance.get(criterion.key)


def metric_rows(metrics: MetricResults, unit: str = "m/s^2") -> list[dict[str, Any]]:
    """The per-run metrics table: ``{"col", "header", "value", "text", "note"}`` for each
    metric of the metric table shown per run, a peak or an error in the run's ``unit``
    (:attr:`~validate.campaign.results.RunComparison.unit`); ``note`` says why a metric has
    no value (a phase metric not assessed, say:
    :attr:`~validate.metric_table.MetricResults.notes`)."""
    return [
        {
            "col": m.column,
            "header": header(m, percent=in_percent(m), compared_unit=unit),
            "value": metrics[m.column],
            "percent": in_percent(m),
            "text": m.text,
            "note": metrics.notes.get(m.column, "") if metrics[m.column] is None else "",
        }
        for m in METRICS
        if m.per_run
    ]


def parameter_rows(params: Mapping[str, Any] | None) -> list[dict[str, Any]]:
    """Rows ``{"name", "label", "value", "unit"}`` of a parameter mapping, in its order.

    Labels and SI units are the declared ones (:class:`validate.model.Parameter`): those of
    the road type for a ``[road]`` mapping (its ``type`` names a road of
    :data:`validate.model.ROADS`), :data:`validate.model.VEHICLE_PARAMETERS` for any other.
    A name declared nowhere (``type``, processing keys) is shown as it is, without a unit.
    """
    params = params or {}
    declared = _declared(params)
    rows = []
    for name, value in params.items():
        p = declared.get(str(name))
        label, unit = (p.label, p.unit) if p is not None else (str(name), "")
        rows.append({"name": str(name), "label": label, "value": value, "unit": unit})
    return rows


def _declared(params: Mapping[str, Any]) -> Mapping[str, Parameter]:
    road = ROADS.get(str(params.get("type")))
    if road is None:
        return VEHICLE_PARAMETERS
    return {p.name: p for p in road.parameters()}


def step_rows(steps: Sequence[Any]) -> list[dict[str, Any]]:
    """Rows ``{"name", "params"}`` of a history (``Step``) or a chain (``{"step": ...}``)."""
    rows = []
    for step in steps:
        if isinstance(step, Mapping):
            name = step.get("step", step.get("name", ""))
            params = step.get("params", {k: v for k, v in step.items() if k != "step"})
        else:
            name, params = getattr(step, "name", str(step)), getattr(step, "params", {})
        rows.append({"name": str(name), "params": dict(params or {})})
    return rows


def _cell(row: Mapping[Hashable, Any], column: str) -> Any:
    value = row.get(column)
    return None if is_missing(value) else value


def _warnings(value: Any) -> list[str]:
    if is_missing(value):
        return []
    if isinstance(value, str):
        return [w for w in value.split("; ") if w]
    return [str(w) for w in value]


def summary_rows(
    comparison: CampaignComparison, anchors: Mapping[str, str]
) -> list[dict[str, Any]]:
    """One row per row of ``comparison.table``: its values, verdict, warnings and anchor.

    The numbers are the table's own values (the template formats them with
    :func:`~validate.report.format.format_number`, a relative error with
    :func:`~validate.report.format.format_percent`); a run whose table cell is missing
    shows :data:`~validate.report.format.MISSING`. ``warnings`` are the run's warnings whole,
    ``short`` the same shortened for the screen (:func:`~validate.report.format.shorten`).
    """
    runs = {r.run_id: r for r in comparison.runs}
    rows = []
    for record in comparison.table.to_dict(orient="records"):
        run_id = str(record.get("run_id", ""))
        # each warning whole from its run (a warning may hold "; ", the CSV's separator)
        run = runs.get(run_id)
        warnings = list(run.warnings) if run is not None else _warnings(record.get("warnings"))
        rows.append(
            {
                "run_id": run_id,
                "anchor": anchors.get(run_id),
                "verdict": _cell(record, "verdict"),
                "cells": {c.column: _cell(record, c.column) for c in SUMMARY_COLUMNS},
                "warnings": warnings,
                "short": [shorten(w) for w in warnings],
                # a run in other units than the campaign's: its own, beside its values
                "unit": None
                if run is None or run.unit == comparison.compared_unit
                else display_unit(run.unit),
            }
        )
    return rows


def verdict_counts(rows: Sequence[Mapping[str, Any]]) -> list[tuple[str, int]]:
    """``(verdict, count)`` for each of :data:`~validate.campaign.results.VERDICTS`, in that
    order, over :func:`summary_rows` (zero counts included, so that a reader sees each)."""
    shown = [verdict(r.get("verdict")) for r in rows]
    return [(v, shown.count(v)) for v in VERDICTS]


def shared_texts(
    items: Iterable[tuple[str, str | None, Sequence[str]]], *, min_runs: int = 1
) -> list[dict[str, Any]]:
    """Texts (warnings, failed criteria) of several runs, each kind stated once.

    Parameters
    ----------
    items : iterable of (run_id, anchor, texts)
        Each run's texts; ``anchor`` links to its section (None: no link).
    min_runs : int
        Keep a kind only when at least this many runs have it.

    Returns
    -------
    list of dict
        ``{"text", "runs", "count"}`` per kind (texts equal but for their numbers,
        :func:`~validate.report.format.text_key`), most runs first, then in order of first
        appearance: ``text`` merged with its numbers as ranges
        (:func:`~validate.report.format.merge_texts`), ``runs`` the ``(run_id, anchor)``
        that have it.
    """
    kinds: dict[str, dict[str, Any]] = {}
    for run_id, anchor, texts in items:
        for text in dict.fromkeys(texts):  # a run counts once per kind
            kind = kinds.setdefault(text_key(text), {"texts": [], "runs": []})
            kind["texts"].append(text)
            if (run_id, anchor) not in kind["runs"]:
                kind["runs"].append((run_id, anchor))
    out = [
        {"text": merge_texts(k["texts"]), "runs": k["runs"], "count": len(k["runs"])}
        for k in kinds.values()
        if len(k["runs"]) >= min_runs
    ]
    return sorted(out, key=lambda k: -k["count"])  # stable: first appearance within a count


def _reasons(run: RunComparison) -> tuple[str, ...]:
    """Why a run has its verdict: the criteria it fails, the model assumptions that fail in
    its window and what the record cannot give there; for a run that could not be compared,
    its warnings (they say why)."""
    c = run.compared
    if c is None:
        return (*run.failures, *run.warnings)
    return (*run.failures, *c.extras.assumptions, *c.record_limits)


def campaign_metrics(
    comparison: CampaignComparison, anchors: Mapping[str, str]
) -> list[dict[str, Any]]:
    """The campaign-level metrics of the verdict box: one per metric with an acceptance
    criterion that is a summary metric or whose criterion the manifest sets (was: the summary
    ones only, so a campaign judged on Russell or a mode's error showed three rows marked
    "none"), in the metric table's order.

    Each: ``label``, ``mean`` (of ``|value|`` when the criterion is on ``|value|``) over the
    ``n`` runs with a value that enter the aggregates (:attr:`~validate.campaign.results.
    RunComparison.aggregated`), ``percent`` (:func:`in_percent`), ``worst`` (``(run_id, anchor,
    value)`` of the run farthest on the failing side, or None), ``op`` and ``limit`` of the
    manifest's criterion (None without one), and ``grade``: for the ISO 18571 rating, the grade
    of the mean (:func:`~validate.iso18571.iso18571_grade`), else None.
    """
    out = []
    aggregated = {run.run_id for run in comparison.runs if run.aggregated}
    for m in METRICS:
        crit = m.criterion
        shown = crit is not None and (m.summary or crit.key in comparison.acceptance)
        if crit is None or not shown or m.column not in comparison.table:
            continue
        table = comparison.table
        values = [
            (str(run_id), abs(float(v)) if crit.absolute else float(v))
            for run_id, v in zip(table["run_id"], table[m.column], strict=True)
            if run_id in aggregated and not is_missing(v) and math.isfinite(float(v))
        ]
        mean = sum(v for _, v in values) / len(values) if values else None
        worst = None
        if values:
            run_id, value = (max if crit.op == "<=" else min)(values, key=lambda rv: rv[1])
            worst = (run_id, anchors.get(run_id), value)
        out.append(
            {
                "col": m.column,
                "label": crit.label if crit.absolute else m.label,
                "mean": mean,
                "n": len(values),
                "percent": in_percent(m),
                "worst": worst,
                "op": crit.op,
                "limit": comparison.acceptance.get(crit.key),
                "grade": _grade(m, mean),
            }
        )
    return out


def graded(metric: Metric) -> bool:
    """Whether the metric's mean has a grade: the ISO 18571 rating (not its text grade)."""
    return metric.family == "iso18571" and not metric.text


def _grade(metric: Metric, mean: float | None) -> str | None:
    """The ISO 18571 grade of a mean overall rating (:func:`graded`; None without a mean)."""
    if mean is None or not graded(metric):
        return None
    return iso18571_grade(mean)


def verdict_box(comparison: CampaignComparison, anchors: Mapping[str, str]) -> dict[str, Any]:
    """What the verdict box at the top of the report shows.

    Returns
    -------
    dict
        ``total`` runs; ``accepted``: how many have a verdict of
        :data:`~validate.campaign.results.EXIT_VERDICTS_OK` (those with which ``validate
        report`` exits 0) and ``ok_verdicts``, those verdicts in :data:`VERDICTS` order;
        ``all_ok``; ``counts``: for each of :data:`VERDICTS` ``{"verdict", "count", "runs",
        "reasons"}`` (``runs`` as ``(run_id, anchor)``, ``reasons`` the failed criteria, failed
        model assumptions or, for a run not compared, its warnings, stated once
        (:func:`shared_texts`)); ``metrics`` (:func:`campaign_metrics`); ``shared``: the
        warnings that hold for most runs (more than half, :func:`shared_texts`).
    """
    runs = comparison.runs
    counts = []
    for v in VERDICTS:
        these = [r for r in runs if r.verdict == v]
        counts.append(
            {
                "verdict": v,
                "count": len(these),
                "runs": [(r.run_id, anchors.get(r.run_id)) for r in these],
                "reasons": []
                if v in EXIT_VERDICTS_OK
                else shared_texts((r.run_id, anchors.get(r.run_id), _reasons(r)) for r in these),
            }
        )
    accepted = sum(r.verdict in EXIT_VERDICTS_OK for r in runs)
    return {
        "total": len(runs),
        "accepted": accepted,
        "ok_verdicts": [v for v in VERDICTS if v in EXIT_VERDICTS_OK],
        "all_ok": bool(runs) and accepted == len(runs),
        "counts": counts,
        "metrics": campaign_metrics(comparison, anchors),
        "shared": shared_texts(
            ((r.run_id, anchors.get(r.run_id), r.warnings) for r in runs),
            min_runs=len(runs) // 2 + 1,
        ),
    }


def _speed_key(speed: float) -> float:
    return round(float(speed), 6)


def trend_rows(
    comparison: CampaignComparison, keys: Mapping[tuple[str, str], int]
) -> list[dict[str, Any]]:
    """Rows of the trend table: one per speed with a run group or a reference value.

    Each row: ``speed``, ``n``, ``mean``, ``std``, ``quarter``, ``full`` (None where
    absent) and ``refs``: for each reference key (in key order) the list of
    :class:`Reference` at that speed, printed with their ``text`` as published.
    """
    by_speed: dict[float, dict[str, Any]] = {}

    def row(speed: float) -> dict[str, Any]:
        k = _speed_key(speed)
        if k not in by_speed:
            by_speed[k] = {
                "speed": float(speed),
                "n": 0,
                "mean": None,
                "std": None,
                "quarter": None,
                "full": None,
                "refs": {key: [] for key in keys.values()},
            }
        return by_speed[k]

    for g in comparison.groups:
        r = row(g.speed_kmh)
        r.update(n=len(g.run_ids), std=g.measured_peak_std, full=g.full_car_peak)
        r["mean"] = None if is_missing(g.measured_peak_mean) else g.measured_peak_mean
        r["quarter"] = None if is_missing(g.simulated_peak) else g.simulated_peak
    for ref in comparison.references:
        row(ref.speed_kmh)["refs"][keys[(ref.source, ref.kind)]].append(ref)
    out = [by_speed[k] for k in sorted(by_speed)]
    for r in out:
        r["refs"] = [r["refs"][k] for k in sorted(r["refs"])]
    return out


def reference_columns(keys: Mapping[tuple[str, str], int]) -> list[dict[str, Any]]:
    """Header of each reference column: ``{"key", "source", "kind"}`` in key order."""
    return [{"key": k, "source": s, "kind": kind} for (s, kind), k in keys.items()]


def group_runs(comparison: CampaignComparison, run_ids: Sequence[str]) -> list[RunComparison]:
    """The runs of ``comparison`` with the given ids, in that order (unknown ids skipped)."""
    by_id = {r.run_id: r for r in comparison.runs}
    return [by_id[i] for i in run_ids if i in by_id]
