"""What each template shows, as plain dicts and lists built from the comparison.

The templates only loop and format; every decision (which rows, which columns, which
reference goes in which cell) is made here, in plain Python that the tests can call.
Strings from files stay plain ``str``: the templates escape them.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from typing import Any

from validate.campaign.results import RESULT_TABLE, VERDICTS, CampaignComparison, RunComparison
from validate.metric_table import METRICS, Column, MetricResults
from validate.model import ROADS, VEHICLE_PARAMETERS, Parameter
from validate.report.format import is_missing, verdict

__all__ = [
    "SUMMARY_COLUMNS",
    "display_unit",
    "group_runs",
    "header",
    "metric_rows",
    "parameter_rows",
    "reference_columns",
    "step_rows",
    "summary_columns",
    "summary_rows",
    "trend_rows",
    "verdict_counts",
]


def display_unit(unit: str) -> str:
    """An SI unit as printed: ``m/s^2`` → ``m/s²`` (other exponents stay ``^``)."""
    return unit.replace("^2", "²").replace("^3", "³")


def header(column: Column) -> str:
    """``label (unit)`` with the unit as printed."""
    return f"{column.label} ({display_unit(column.unit)})" if column.unit else column.label


SUMMARY_COLUMNS: tuple[Column, ...] = tuple(
    c for c in RESULT_TABLE if c.summary and c.column not in ("run_id", "verdict", "warnings")
)
"""Columns of the summary table between the verdict and the warnings, from the results table's
``summary`` flags."""


def summary_columns(comparison: CampaignComparison) -> list[dict[str, Any]]:
    """The summary's columns for this comparison: ``{"col", "header", "text"}``; an optional
    column (the full car's peak) only when some run has a value."""
    table = comparison.table
    return [
        {"col": c.column, "header": header(c), "text": c.text}
        for c in SUMMARY_COLUMNS
        if not c.optional or (c.column in table and table[c.column].notna().any())
    ]


def metric_rows(metrics: MetricResults) -> list[dict[str, Any]]:
    """The per-run metrics table: ``{"col", "header", "value", "text", "note"}`` for each
    metric of the metric table shown per run; ``note`` says why a metric has no value (a
    phase metric not assessed, say: :attr:`~validate.metric_table.MetricResults.notes`)."""
    return [
        {
            "col": m.column,
            "header": header(m),
            "value": metrics[m.column],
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
    :func:`~validate.report.format.format_number`); a run whose table cell is missing
    shows :data:`~validate.report.format.MISSING`.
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
            }
        )
    return rows


def verdict_counts(rows: Sequence[Mapping[str, Any]]) -> list[tuple[str, int]]:
    """``(verdict, count)`` for each of :data:`~validate.campaign.results.VERDICTS`, in that
    order, over :func:`summary_rows` (zero counts included, so that a reader sees each)."""
    shown = [verdict(r.get("verdict")) for r in rows]
    return [(v, shown.count(v)) for v in VERDICTS]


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
