"""The metric table is the one place a metric is declared: results columns, ``[acceptance]``,
the summary and per-run tables all derive from it, and a row can never drop a value."""

from __future__ import annotations

import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validate.campaign.results import RESULT_COLUMNS, RunComparison, result_row
from validate.campaign.sections import parse_acceptance
from validate.errors import ValidateError
from validate.metric_table import (
    ACCEPTANCE_KEYS,
    FAMILIES,
    METRICS,
    Criterion,
    MetricInput,
    criterion,
    evaluate_metrics,
    failed_criteria,
)
from validate.metrics import error_metrics, peak_error, russell, sprague_geers
from validate.modes import Mode
from validate.report import views

SRC = Path(__file__).resolve().parents[1] / "src" / "validate"


def _pair(n: int = 2000, fs: float = 1000.0) -> MetricInput:
    """A free decay of a body mode (2 Hz) and a wheel hop (12 Hz) on each side: every metric
    of the table has a value (the whole record is the measured window)."""
    t = np.arange(n) / fs
    m = np.exp(-3 * t) * np.sin(2 * np.pi * 2.0 * t)
    s = 1.1 * np.exp(-3.2 * t) * np.sin(2 * np.pi * 2.05 * t + 0.05)
    m += 0.3 * np.exp(-6.0 * t) * np.sin(2 * np.pi * 12.0 * t)
    s += 0.3 * np.exp(-6.5 * t) * np.sin(2 * np.pi * 12.5 * t)
    model = (
        Mode(frequency_hz=2.05, damping_ratio=0.25),
        Mode(frequency_hz=12.5, damping_ratio=0.08),
    )
    return MetricInput(
        measured=m, simulated=s, fs=fs, free_decay_start=0.0, model_modes=model, record=m
    )


def test_every_metric_gets_a_value_from_its_own_function():
    """Values read through the table equal the metric functions called directly."""
    pair = _pair()
    results, notes = evaluate_metrics(pair)
    assert notes == ()
    m, s = pair.measured, pair.simulated
    direct = {
        "peak_error_rel": peak_error(m, s, pair.fs).relative_error,
        "measured_peak": peak_error(m, s, pair.fs).measured_peak,
        "nrmse": error_metrics(m, s).nrmse,
        "correlation": error_metrics(m, s).correlation,
        "sprague_geers_c": sprague_geers(m, s).comprehensive,
        "russell_p": russell(m, s).phase,
    }
    for column, value in direct.items():
        assert results[column] == pytest.approx(value, rel=1e-12), column
    for metric in METRICS:
        value = results[metric.column]
        assert value is not None, metric.column
        assert isinstance(value, str) if metric.text else math.isfinite(value), metric.column


def test_columns_and_keys_are_unique_and_ordered():
    assert len(set(RESULT_COLUMNS)) == len(RESULT_COLUMNS)
    assert len(set(ACCEPTANCE_KEYS)) == len(ACCEPTANCE_KEYS)
    metric_columns = [m.column for m in METRICS]
    start = RESULT_COLUMNS.index(metric_columns[0])
    assert list(RESULT_COLUMNS[start : start + len(metric_columns)]) == metric_columns
    assert {m.family for m in METRICS} == {f.name for f in FAMILIES}


def test_a_row_has_exactly_the_results_columns(two_runs):
    """Compared and not-compared runs alike: one value (or None) per column, no other key. A
    compared run's value is None only with a note that says why (the report fixture gives
    neither a free-decay start nor the whole record: no modes, no exposure)."""
    compared, stopped = two_runs
    for run in (compared, stopped):
        assert list(result_row(run)) == list(RESULT_COLUMNS)
    row = result_row(compared)
    notes = compared.compared.metrics.notes
    missing = {m.column for m in METRICS if row[m.column] is None}
    exposure = {"a_w_exposure", "vdv_exposure"}
    assert missing == {m.column for m in METRICS if m.family == "modes"} | exposure
    assert all(notes[c] == "the start of the free decay is not known" for c in missing - exposure)
    assert all(notes[c] == "no whole record given" for c in exposure)
    assert all(result_row(stopped)[m.column] is None for m in METRICS)


def test_a_value_without_column_is_an_error(two_runs, monkeypatch):
    """Were a metric computed without a column (or a column left without a value), building
    the row fails loudly instead of pandas dropping the value silently."""
    compared, _ = two_runs
    import validate.campaign.results as results

    monkeypatch.setattr(results, "RESULT_COLUMNS", RESULT_COLUMNS[:-1])
    with pytest.raises(RuntimeError, match=r"no value for|no column for"):
        result_row(compared)
    monkeypatch.setattr(results, "RESULT_COLUMNS", (*RESULT_COLUMNS, "new_metric"))
    with pytest.raises(RuntimeError, match="new_metric"):
        result_row(compared)


@given(
    value=st.floats(-10, 10, allow_nan=False),
    limit=st.floats(0, 10, allow_nan=False),
    op=st.sampled_from(["<=", ">="]),
    absolute=st.booleans(),
)
def test_criterion_is_the_stated_inequality(value, limit, op, absolute):
    crit = Criterion(key="k", op=op, label="x", absolute=absolute)
    shown = abs(value) if absolute else value
    expected = shown <= limit if op == "<=" else shown >= limit
    assert crit.passes(value, limit) is expected


def test_every_criterion_reaches_the_verdict(tmp_path):
    """Each ``[acceptance]`` key parses and fails a run that is just beyond its limit."""
    results, _ = evaluate_metrics(_pair())
    for metric in METRICS:
        crit = metric.criterion
        if crit is None:
            continue
        value = float(results[metric.column])
        shown = abs(value) if crit.absolute else value
        limit = shown * (0.9 if crit.op == "<=" else 1.1)
        if crit.at_most is not None:
            limit = min(limit, crit.at_most)
        parsed = parse_acceptance(tmp_path / "campaign.toml", {crit.key: limit})
        if crit.passes(value, limit):  # a rating at its upper bound cannot fail
            continue
        (failure,) = failed_criteria(results.values, parsed)
        assert crit.label in failure
        assert failed_criteria(results.values, {crit.key: shown}) == ()


def test_bounds_of_a_criterion_are_checked(tmp_path):
    with pytest.raises(ValidateError, match="iso18571_min must be <= 1"):
        parse_acceptance(tmp_path / "campaign.toml", {"iso18571_min": 1.5})
    with pytest.raises(ValidateError, match="unknown key"):
        parse_acceptance(tmp_path / "campaign.toml", {"peak_error_rel": 0.1})
    # a limit on a fraction written in percent (was: 5 read as 500 %, every run passed)
    for key in ("peak_error_max", "sprague_geers_max", "russell_max", "body_damping_error_max"):
        with pytest.raises(
            ValidateError, match=rf"{key} must be <= 1 \(a fraction: 0.05 is 5 %\), found 5"
        ):
            parse_acceptance(tmp_path / "campaign.toml", {key: 5})
        assert parse_acceptance(tmp_path / "campaign.toml", {key: 0.05}) == {key: 0.05}


def test_a_missing_metric_fails_its_criterion():
    """An optional family that could not be computed never passes a criterion on it."""
    results, _ = evaluate_metrics(_pair())
    values = {**results.values, "correlation": None}
    (failure,) = failed_criteria(values, {"correlation_min": 0.5})
    assert "not computed" in failure


def test_comfort_failure_is_a_warning_not_a_stop():
    """At 100 Hz the W_k weighting up to 80 Hz is not possible: comfort columns stay empty."""
    pair = _pair(n=400, fs=100.0)
    results, notes = evaluate_metrics(pair)
    assert len(notes) == 1 and notes[0].startswith("ride comfort not evaluated")
    assert results["a_w_measured"] is None
    assert results["iso18571"] is not None


def test_the_rendered_report_shows_each_metric_of_the_table(two_runs):
    """Was compared with the expression that defines SUMMARY_COLUMNS (it could not fail). Now
    the rendered summary's header cells and the run section's metric rows are checked
    against the metric table's own flags."""
    from validate.report.render import render_run

    compared, _ = two_runs
    part = render_run(compared, "run-x")
    for metric in METRICS:
        assert (f'<tr data-col="{metric.column}">' in part) == metric.per_run, metric.column
    summary = [c.column for c in views.SUMMARY_COLUMNS]
    wanted = [m.column for m in METRICS if m.summary]
    assert [c for c in summary if c in {m.column for m in METRICS}] == wanted
    assert {"speed_kmh", "speed_measured_kmh", "full_car_peak"} <= set(summary)


def _string_literals(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.FunctionDef | ast.ClassDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
    }
    exports = {
        id(const)
        for node in ast.walk(tree)
        if isinstance(node, ast.Assign)
        and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets)
        for const in ast.walk(node.value)
    }
    skip = docstrings | exports
    return {
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in skip
    }


DECLARATION_SITES = (
    "campaign/compare_run.py",
    "campaign/sections.py",
    "campaign/compare.py",
    "report/views.py",
)
"""Where a metric used to be listed by hand (the criteria, the acceptance keys, the summary
columns): none of them may name one again. The row (campaign/results.py) is checked at run
time by :func:`result_row` against :data:`RESULT_COLUMNS`."""


def test_no_metric_is_declared_a_second_time():
    """The modules that build the row, the criteria, ``[acceptance]`` and the summary name no
    metric column or acceptance key, and no template does as a literal or a row field (they
    loop over the table). Family
    names (``"iso18571"``) are keys of the results, not declarations, and are left out."""
    names = ({m.column for m in METRICS} | set(ACCEPTANCE_KEYS)) - {f.name for f in FAMILIES}
    offenders = {}
    for site in DECLARATION_SITES:
        found = names & _string_literals(SRC / site)
        if found:
            offenders[site] = sorted(found)
    for path in (SRC / "report" / "templates").glob("*.j2"):
        text = path.read_text(encoding="utf-8")
        found = {n for n in names if f'"{n}"' in text or f"row.{n}" in text}
        if found:
            offenders[path.name] = sorted(found)
    assert offenders == {}


@pytest.fixture(scope="module")
def two_runs():
    """A compared and a not-compared run from the report fixture (real metric functions)."""
    from _report_fixture import make_comparison

    comparison = make_comparison()
    compared = next(r for r in comparison.runs if r.compared is not None)
    stopped = next(r for r in comparison.runs if r.compared is None)
    assert isinstance(compared, RunComparison)
    return compared, dataclasses.replace(stopped)


def test_phase_metrics_are_not_assessed_after_a_correlation_fit():
    """Was: ISO 18571 phase = 1 and shift 0 in every run, because the alignment had removed
    the phase before it was scored. A pair aligned by cross-correlation leaves every phase
    metric empty; the magnitude metrics are unchanged."""
    pair = _pair()
    assessed, _ = evaluate_metrics(pair)
    aligned, _ = evaluate_metrics(dataclasses.replace(pair, phase_assessed=False))
    phase = {m.column for m in METRICS if m.phase}
    assert phase == {
        "peak_time_diff_s",
        "iso18571",  # R holds 0.2 E_P, which the fit makes 1 (the tester's free 0.2)
        "iso18571_grade",
        "iso18571_phase",
        "iso18571_shift_s",
        "sprague_geers_p",
        "russell_p",
    }
    for m in METRICS:
        if m.column in phase:
            assert aligned[m.column] is None and assessed[m.column] is not None
        else:
            assert aligned[m.column] == assessed[m.column]
    notes = {r["col"]: r["note"] for r in views.metric_rows(aligned)}
    assert all(notes[c].startswith("not assessed") for c in phase if c in notes)
    # a criterion on the rating is then failed, saying why, never passed on E_P = 1
    (failure,) = failed_criteria(aligned.values, {"iso18571_min": 0.5}, aligned.notes)
    assert "ISO 18571 rating" in failure and "bump_time" in failure
    assert failed_criteria(assessed.values, {"iso18571_min": 0.5}, assessed.notes) == ()


@settings(max_examples=200, deadline=None)
@given(st.floats(0.01, 10.0), st.floats(1e-12, 1e-2), st.booleans())
def test_a_failure_never_reads_as_the_limit(limit, excess, at_most):
    """The number a failure prints is on the failing side of the limit. Was: three decimals
    always, so |peak error| 0.10045 read "0.100 not <= 0.1"."""
    import re

    key = "peak_error_max" if at_most else "iso18571_min"
    rule = criterion(key)[1]
    value = limit * (1 + excess) if at_most else limit * (1 - excess)
    assert not rule.passes(value, limit)
    shown = float(re.search(r" (-?[\d.]+) not ", rule.failure(value, limit)).group(1))
    assert (shown > limit) if at_most else (shown < limit)
