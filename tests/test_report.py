"""Tests of validate.report: the rendered HTML, parsed with the standard library.

The comparison is synthetic (``_report_fixture``) but built with the real metric, event,
comfort and model functions. Checks: sections and anchors, one summary row per run, the
summary numbers equal ``comparison.table`` at the documented precision, escaping of
file-derived text, no reference to another host, reference values exactly as published.
"""

from __future__ import annotations

import dataclasses
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _report_fixture import HOSTILE, default_specs, make_comparison
from validate.campaign.results import VERDICTS, CampaignComparison
from validate.report import MISSING, SIGNIFICANT_DIGITS, format_number, render, run_anchor
from validate.report.format import (
    anchor_ids,
    format_at,
    format_percent,
    format_uncertain,
    format_uncertainty,
    format_value,
    verdict,
)
from validate.report.render import render_run, render_trend
from validate.report.views import SUMMARY_COLUMNS, in_percent

ESCAPED = "&lt;script&gt;alert(1)&lt;/script&gt;"


class Page(HTMLParser):
    """Collect ids, links, styles, the summary table cells and reference values."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: list[str] = []
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.styles: list[str] = []
        self.text: list[str] = []
        self.rows: list[dict[str, str]] = []  # summary table: data-col -> text
        self.row_runs: list[str] = []
        self.ref_values: list[str] = []
        self._in_style = False
        self._table_depth = 0
        self._in_body = False
        self._cell: str | None = None
        self._cell_text: list[str] = []
        self._ref: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        self.tags.append((tag, a))
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "style":
            self._in_style = True
        if tag == "table" and a.get("id") == "results-table":
            self._table_depth = 1
        elif tag == "table" and self._table_depth:
            self._table_depth += 1
        if self._table_depth == 1:
            if tag == "tbody":
                self._in_body = True
            if self._in_body and tag == "tr" and "data-run" in a:  # its warnings row follows
                self.rows.append({})
                self.row_runs.append(a["data-run"])
            if self._in_body and tag in ("td", "th") and "data-col" in a:
                self._cell, self._cell_text = a["data-col"], []
        if tag == "span" and "ref-value" in a.get("class", "").split():
            self._ref = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "style":
            self._in_style = False
        if self._table_depth and tag == "table":
            self._table_depth -= 1
        if self._cell is not None and tag in ("td", "th"):
            self.rows[-1][self._cell] = "".join(self._cell_text).strip()
            self._cell = None
        if tag == "tbody":
            self._in_body = False
        if tag == "span" and self._ref is not None:
            self.ref_values.append("".join(self._ref))
            self._ref = None

    def handle_data(self, data: str) -> None:
        if self._in_style:
            self.styles.append(data)
        self.text.append(data)
        if self._cell is not None:
            self._cell_text.append(data)
        if self._ref is not None:
            self._ref.append(data)


@pytest.fixture(scope="module")
def comparison() -> CampaignComparison:
    return make_comparison()


@pytest.fixture(scope="module")
def html(comparison: CampaignComparison) -> str:
    return render(comparison)


@pytest.fixture(scope="module")
def page(html: str) -> Page:
    p = Page()
    p.feed(html)
    p.close()
    return p


def _section(html: str, anchor: str) -> str:
    start = html.index(f'id="{anchor}"')
    end = html.find('<section class="run"', start + 1)
    return html[start : end if end > 0 else len(html)]


# --------------------------------------------------------------------------------------------
# structure


def test_render_returns_a_complete_document(html: str) -> None:
    assert html.startswith("<!DOCTYPE html>")
    assert html.rstrip().endswith("</html>")
    assert '<meta charset="utf-8">' in html


def test_sections_exist(comparison: CampaignComparison, page: Page) -> None:
    for section in ("contents", "summary", "trend", "repeats", "runs", "method"):
        assert section in page.ids
    for anchor in anchor_ids(r.run_id for r in comparison.runs):
        assert anchor in page.ids
    assert "group-1" in page.ids  # the two 40 km/h runs


def test_ids_are_unique(page: Page) -> None:
    dupes = {i for i in page.ids if page.ids.count(i) > 1}
    assert not dupes


def test_table_of_contents_links_every_run(comparison: CampaignComparison, page: Page) -> None:
    links = {a["href"] for tag, a in page.tags if tag == "a" and "href" in a}
    for anchor in anchor_ids(r.run_id for r in comparison.runs):
        assert f"#{anchor}" in links
    internal = {h[1:] for h in links if h.startswith("#")}
    assert internal <= set(page.ids)  # no dangling link


def test_anchor_sanitised() -> None:
    assert run_anchor("v40 'b' \"two\"") == "run-v40--b---two-"
    assert run_anchor(HOSTILE) == "run--script-alert-1---script-"
    assert anchor_ids(["a b", "a-b", "a b"]) == ["run-a-b", "run-a-b-2", "run-a-b-3"]


def test_anchors_are_valid_ids(comparison: CampaignComparison, page: Page) -> None:
    anchors = [i for i in page.ids if i.startswith("run-")]
    assert len(anchors) == len(comparison.runs)
    for anchor in anchors:
        assert re.fullmatch(r"run-[A-Za-z0-9_-]+", anchor)


# --------------------------------------------------------------------------------------------
# summary table


def test_one_summary_row_per_run(comparison: CampaignComparison, page: Page) -> None:
    assert len(page.rows) == len(comparison.runs) == len(comparison.table)
    assert page.row_runs == [str(r) for r in comparison.table["run_id"]]


def test_summary_numbers_equal_the_table(comparison: CampaignComparison, page: Page) -> None:
    assert SIGNIFICANT_DIGITS == 4
    percent = {c.column for c in SUMMARY_COLUMNS if in_percent(c)}
    assert len(percent) == 1  # the peak error
    for row, record in zip(page.rows, comparison.table.to_dict("records"), strict=True):
        for col in (c.column for c in SUMMARY_COLUMNS):
            value, shown = record[col], row[col]
            if col == "iso18571_grade":
                assert shown == (MISSING if not isinstance(value, str) else value)
                continue
            if col in percent:  # a relative error, shown in % (display only)
                assert shown == format_percent(value)
                if shown != MISSING:
                    assert float(shown) / 100 == pytest.approx(float(value), rel=5e-4)
                continue
            assert shown == format_number(value)
            if shown != MISSING:
                assert float(shown) == pytest.approx(float(value), rel=5e-4, abs=1e-12)
                assert float(shown) == float(f"{float(value):.4g}")


def test_failed_run_shows_dashes_and_warning(comparison: CampaignComparison, page: Page) -> None:
    failed = [i for i, r in enumerate(comparison.runs) if r.compared is None]
    assert failed
    for i in failed:
        row = page.rows[i]
        for col in ("measured_peak", "simulated_peak", "peak_error_rel", "iso18571"):
            assert row[col] == MISSING
        assert "no bump event found" in row["warnings"]
        assert row["verdict"] == "not_compared"


def test_verdicts(comparison: CampaignComparison, page: Page) -> None:
    for row, run in zip(page.rows, comparison.runs, strict=True):
        assert row["verdict"] == run.verdict
    assert {r.verdict for r in comparison.runs} >= {"pass", "not_compared"}
    assert verdict(None) == "not_compared"
    for name in VERDICTS:
        assert verdict(name) == name


@pytest.mark.parametrize(
    ("value", "u", "text"),
    [
        (5.045, 0.08719, "5.045 ± 0.087"),  # the "5.045 ± 0.08719"
        (12.3456, 1.26, "12.3 ± 1.3"),
        (0.04906, 0.0996, "0.05 ± 0.10"),  # rounding up adds a digit: still two significant
        (-0.0004, 0.02, "0.000 ± 0.020"),  # no negative zero
        (1234.5, 37.0, "1234 ± 37"),
        (2.5, None, "2.5"),
        (None, 0.1, "—"),
    ],
)
def test_format_uncertain_follows_gum_7_2_6(value, u, text) -> None:
    assert format_uncertain(value, u) == text


@settings(max_examples=300, deadline=None)
@given(st.floats(1e-6, 1e6), st.floats(-1e6, 1e6))
def test_an_uncertainty_alone_and_an_interval_keep_gum_7_2_6(u, value) -> None:
    """Was: u_D and u_val printed `.2g` (0.040 as 0.04), the interval's bounds to 3
    significant digits. An uncertainty alone keeps two significant digits, trailing zeros
    too; a bound is at the uncertainty's place, as in ``value ± u``."""
    text = format_uncertainty(u)
    digits = text.replace(".", "").lstrip("0")
    if "." not in text:  # 120 or 1300: the zeros before the point only hold the place
        digits = digits.rstrip("0").ljust(2, "0")
    assert len(digits) == 2 and abs(float(text) - u) <= 0.05 * u * (1 + 1e-12)
    bound = format_at(value, u)  # at the uncertainty's decimal place, rounded to it
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert (len(bound.split(".")[1]) if "." in bound else 0) == decimals
    place = 10.0**-decimals if "." in text else 10.0 ** (len(text) - len(text.rstrip("0")))
    assert abs(float(bound) - value) <= 0.5 * place * (1 + 1e-9) + 1e-9 * abs(value)


def test_format_number() -> None:
    assert format_number(1.23456) == "1.235"
    assert format_number(-0.0712345) == "-0.07123"
    assert format_number(60.0) == "60"
    assert format_number(None) == MISSING
    assert format_number(float("nan")) == MISSING
    assert format_value(14900.0) == "14900"
    assert format_value({"cutoff": 30.0, "order": 4}) == "cutoff = 30, order = 4"


# --------------------------------------------------------------------------------------------
# safety: escaping, no other host


def test_hostile_strings_are_escaped(comparison: CampaignComparison, html: str, page: Page) -> None:
    assert HOSTILE in comparison.title
    assert HOSTILE not in html
    assert "<script" not in html.lower()
    assert ESCAPED in html
    assert not [t for t, _ in page.tags if t == "script"]
    text = "".join(page.text)
    assert HOSTILE in text  # shown as text: title, run id, channel, source, command


def test_hostile_channel_escaped_in_its_section(comparison: CampaignComparison, html: str) -> None:
    run = comparison.runs[1]
    assert HOSTILE in run.raw.name
    anchor = anchor_ids(r.run_id for r in comparison.runs)[1]
    assert f"acc {ESCAPED}" in _section(html, anchor)


def test_no_reference_to_another_host(html: str, page: Page) -> None:
    remote = re.compile(r"^\s*(https?:)?//", re.IGNORECASE)
    for _tag, attrs in page.tags:
        for name in ("src", "href", "xlink:href", "data", "action", "poster"):
            assert not remote.match(attrs.get(name, "")), (name, attrs[name])
        assert "url(" not in attrs.get("style", "").replace("url(#", "")
    css = "".join(page.styles)
    assert "@media print" in css
    for url in re.findall(r"url\(([^)]*)\)", css):
        assert not remote.match(url.strip("'\" "))
    assert "@import" not in css
    assert "http://" not in html
    assert "https://" not in html
    assert not [t for t, _ in page.tags if t in ("script", "link", "iframe", "img")]


# --------------------------------------------------------------------------------------------
# trend, references, repeats


def test_reference_values_exactly_as_published(comparison: CampaignComparison, page: Page) -> None:
    assert sorted(page.ref_values) == sorted(r.text for r in comparison.references)
    assert "2.10000" in page.ref_values  # trailing zeros kept
    assert "1.45e0" in page.ref_values  # notation kept


def test_reference_errors_are_shown_and_marked(comparison: CampaignComparison) -> None:
    ref = comparison.references[0]
    like = dataclasses.replace(ref, model_value=1.5 * ref.value, like_for_like=True)
    other = dataclasses.replace(ref, model_value=0.5 * ref.value, like_for_like=False)
    trend = render_trend(dataclasses.replace(comparison, references=(like, other)))
    assert '<span class="ref-error" data-like="yes">(model +50 %)</span>' in trend
    assert '<span class="ref-error" data-like="no">(model -50 %, not like-for-like)</span>' in trend


def test_trend_figure_and_table(comparison: CampaignComparison, html: str) -> None:
    trend = html[html.index('id="trend"') : html.index('id="repeats"')]
    assert trend.count("<svg") == 1
    assert "speed (km/h)" in trend
    assert "mean ± 1σ" in trend
    group = next(g for g in comparison.groups if g.measured_peak_std is not None)
    # mean ± σ rounded as GUM 7.2.6 (was "2.65 ± 0.07399")
    assert format_uncertain(group.measured_peak_mean, group.measured_peak_std) in trend
    assert "2.650 ± 0.074" in trend


def test_optional_summary_columns_only_with_values(comparison: CampaignComparison) -> None:
    """A summary column that no run fills (ride comfort at a strut top, no full car) is left
    out; the others stay."""
    from validate.report.views import summary_columns

    full = [c["col"] for c in summary_columns(comparison)]
    assert "a_w_measured" in full and "full_car_peak" in full
    table = comparison.table.copy()
    table[["a_w_measured", "a_w_simulated", "vdv_measured", "vdv_simulated"]] = None
    table["full_car_peak"] = None
    shown = [c["col"] for c in summary_columns(dataclasses.replace(comparison, table=table))]
    assert shown == [c for c in full if not c.startswith(("a_w", "vdv", "full_car"))]


def test_repeated_runs_section(comparison: CampaignComparison, html: str) -> None:
    group = next(g for g in comparison.groups if len(g.run_ids) >= 2)
    assert group.uncertainty is not None
    part = html[html.index('id="repeats"') : html.index('id="runs"')]
    u = group.uncertainty
    assert format_uncertain(u.error, u.expanded) in part  # GUM 7.2.6 rounding
    assert format_number(u.u_val, 2) in part
    assert format_number(100 * group.simulation_inside) in part
    assert f'data-vv20="{u.verdict}"' in part
    assert u.verdict == ("inconclusive" if u.n < 3 else "within" if u.within else "exceeds")
    assert part.count("data-vv20=") == sum(g.uncertainty is not None for g in comparison.groups)
    assert part.count("<svg") == 1


# --------------------------------------------------------------------------------------------
# run sections


def test_run_sections(comparison: CampaignComparison, html: str) -> None:
    anchors = anchor_ids(r.run_id for r in comparison.runs)
    for run, anchor in zip(comparison.runs, anchors, strict=True):
        part = _section(html, anchor)
        if run.compared is None:
            assert part.count("<svg") == 1  # the raw record only
            assert "could not be compared" in part
            for w in run.warnings:
                assert w.replace("'", "&#39;").replace("<", "&lt;").replace(">", "&gt;") in part
            continue
        assert part.count("<svg") == 4  # raw, overlay + residual, ISO 18571, spectra
        for step in (*run.compared.measured.history, *run.compared.simulated.history):
            assert f"<code>{step.name}</code>" in part
        assert format_number(run.compared.alignment.lag_s) in part
        assert format_number(run.compared.comfort.measured.vdv) in part
        # an event window is not an exposure: no Annex C comfort label
        assert f">{run.compared.comfort.measured.comfort}<" not in part
        assert "over the compared window of" in part
        assert "rectangular window" in part and "|X(f)| (m/s)" in part  # a transient
        assert ("Tire lift-off" in part) == run.compared.extras.lift_off.lifted
        assert ("full-car simulation" in part) == (
            run.compared.extras.simulated_full_car is not None
        )


def test_lift_off_warning_shown(comparison: CampaignComparison) -> None:
    """Each run whose simulation lifts the tire shows the lift-off box; the others do not."""
    compared = [r for r in comparison.runs if r.compared is not None]
    lifted = [r for r in compared if r.compared.extras.lift_off.lifted]
    kept = [r for r in compared if not r.compared.extras.lift_off.lifted]
    assert lifted and kept  # the fixture has both, so both branches are tested
    for run in lifted:
        html = render_run(run, "run-x")
        assert "Tire lift-off in the simulation." in html
        assert format_number(run.compared.extras.lift_off.peak_force) in html
    for run in kept:
        assert "Tire lift-off in the simulation." not in render_run(run, "run-x")


def test_alignment_at_search_limit_flagged(comparison: CampaignComparison) -> None:
    run = comparison.runs[0]
    c = run.compared
    windows = dataclasses.replace(
        c.windows, alignment=dataclasses.replace(c.alignment, at_search_limit=True)
    )
    flagged = dataclasses.replace(run, compared=dataclasses.replace(c, windows=windows))
    assert "at the search limit" in render_run(flagged, "run-x")
    assert "at the search limit" not in render_run(run, "run-x")


def test_provenance(comparison: CampaignComparison, html: str) -> None:
    method = html[html.index('id="method"') :]
    for run in comparison.runs:
        assert run.raw_file.sha256 in method
        assert str(run.raw_file.size) in method
    for name in ("Sprague", "Russell", "ISO/TS 18571:2014", "ISO 2631-1:1997", "V&amp;V 20-2009"):
        assert name in method
    assert "N·s/m" in method
    assert "kg·m²" in method  # full car
    assert "validate report data/synthetic" in method
    assert "peak_error_max" in method  # acceptance criteria


def test_render_is_deterministic(comparison: CampaignComparison, html: str) -> None:
    assert render(comparison) == html


def test_minimal_campaign_renders() -> None:
    small = make_comparison(default_specs()[:1], with_full_car=False, title="one run")
    small = dataclasses.replace(small, references=(), acceptance={}, command="")
    out = render(small)
    p = Page()
    p.feed(out)
    assert "repeats" not in p.ids  # no speed with two runs
    assert len(p.rows) == 1
    assert "full-car peak" not in out
    assert "inside the model's validity reads" in out


def test_spectrum_figure_is_the_fourier_magnitude_of_the_windows(
    comparison: CampaignComparison, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The report's spectrum is |X(f)| with a rectangular window (a transient): its inputs are
    the aligned windows, and |X(0)| is the plain integral of the window (no taper)."""
    from validate.report import run_figures

    run = next(r for r in comparison.runs if r.compared is not None)
    calls = []
    real = run_figures.fourier_magnitude

    def spy(x: np.ndarray, fs: float, **kw: object) -> object:
        out = real(x, fs, **kw)
        calls.append((np.asarray(x), out))
        return out

    monkeypatch.setattr(run_figures, "fourier_magnitude", spy)
    assert run_figures.spectrum_figure(run, "k") is not None
    (xm, sm), (xs, _) = calls
    np.testing.assert_array_equal(xm, run.compared.measured.data)
    np.testing.assert_array_equal(xs, run.compared.simulated.data)
    assert sm.unit == "m/s"
    assert sm.value[0] == pytest.approx(abs(np.sum(xm)) / run.compared.measured.fs, rel=1e-9)


def test_a_warning_with_a_semicolon_stays_whole(comparison: CampaignComparison) -> None:
    """Was: the summary split each run's warnings on the CSV separator "; ", so a warning
    holding one (an error message quoted in it) showed as two."""
    from validate.report.views import summary_rows

    run = comparison.runs[0]
    odd = dataclasses.replace(run, warnings=("not compared: a; b",))
    table = comparison.table.copy()
    table.loc[0, "warnings"] = "not compared: a; b"
    changed = dataclasses.replace(comparison, runs=(odd, *comparison.runs[1:]), table=table)
    rows = summary_rows(changed, {})
    assert rows[0]["warnings"] == ["not compared: a; b"]
