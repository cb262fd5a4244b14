"""What each template shows, as plain dicts and lists built from the comparison.

The templates only loop and format; every decision (which rows, which columns, which
reference goes in which cell) is made here, in plain Python that the tests can call.
Strings from files stay plain ``str``: the templates escape them.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from typing import Any

from validate.campaign.results import CampaignComparison, RunComparison
from validate.report.format import is_missing

__all__ = [
    "PARAMETER_UNITS",
    "SUMMARY_COLUMNS",
    "group_runs",
    "parameter_rows",
    "reference_columns",
    "step_rows",
    "summary_rows",
    "trend_rows",
]

SUMMARY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("speed_kmh", "nominal speed (km/h)"),
    ("speed_measured_kmh", "measured speed (km/h)"),
    ("measured_peak", "measured peak (m/s²)"),
    ("simulated_peak", "simulated peak (m/s²)"),
    ("peak_error_rel", "peak error (S − M)/M"),
    ("iso18571", "ISO 18571 rating R"),
    ("iso18571_grade", "grade"),
    ("sprague_geers_c", "Sprague–Geers C"),
    ("a_w_measured", "a_w measured (m/s²)"),
    ("a_w_simulated", "a_w simulated (m/s²)"),
    ("vdv_measured", "VDV measured (m/s^1.75)"),
    ("vdv_simulated", "VDV simulated (m/s^1.75)"),
)
"""Numeric (and grade) columns of the summary table: results-table column, header."""

PARAMETER_UNITS: Mapping[str, tuple[str, str]] = {
    "sprung_mass": ("sprung mass M_s", "kg"),
    "unsprung_mass": ("unsprung mass M_us", "kg"),
    "suspension_stiffness": ("suspension stiffness k_s", "N/m"),
    "suspension_damping": ("suspension damping b_s", "N·s/m"),
    "tire_stiffness": ("tire stiffness k_t", "N/m"),
    "pitch_inertia": ("pitch inertia J_p", "kg·m²"),
    "roll_inertia": ("roll inertia J_r", "kg·m²"),
    "cg_to_front": ("CG to front axle a", "m"),
    "cg_to_rear": ("CG to rear axle b", "m"),
    "track": ("track width w", "m"),
    "cg_height": ("CG height h", "m"),
    "anti_roll_front": ("front anti-roll bar", "N·m/rad"),
    "anti_roll_rear": ("rear anti-roll bar", "N·m/rad"),
    "height": ("bump height H", "m"),
    "length": ("bump length L", "m"),
}
"""Known parameter names: label and SI unit (others are shown by name, without a unit)."""


def parameter_rows(params: Mapping[str, Any] | None) -> list[dict[str, Any]]:
    """Rows ``{"name", "label", "value", "unit"}`` of a parameter mapping, in its order."""
    rows = []
    for name, value in (params or {}).items():
        label, unit = PARAMETER_UNITS.get(str(name), (str(name), ""))
        rows.append({"name": str(name), "label": label, "value": value, "unit": unit})
    return rows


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
    rows = []
    for record in comparison.table.to_dict(orient="records"):
        run_id = str(record.get("run_id", ""))
        rows.append(
            {
                "run_id": run_id,
                "anchor": anchors.get(run_id),
                "verdict": _cell(record, "verdict"),
                "cells": [(col, _cell(record, col)) for col, _ in SUMMARY_COLUMNS],
                "full_car_peak": _cell(record, "full_car_peak"),
                "warnings": _warnings(record.get("warnings")),
            }
        )
    return rows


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
