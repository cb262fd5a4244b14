"""The verdict box at the top of the report, the summary's warnings, and the figures' text for
screen readers, from the report fixture (no campaign is compared, no browser is started).

Checks: the box counts each verdict of ``VERDICTS`` as the runs have it and accepts the verdicts
of ``EXIT_VERDICTS_OK`` (those of exit code 0); the campaign metrics are the means computed here
from ``comparison.table`` (|peak error| in %, the ISO 18571 grade of the mean rating); a warning
held by most runs is stated once, its numbers as ranges, with a link to each of its runs, and a
warning of fewer runs is not; the box comes first in the page; long warnings are shortened in
the table on screen and linked to their run's section, and printed whole; the page header's
campaign title cannot break out of its CSS string; every figure is an image named and described
for screen readers; the palette stays distinguishable under simulated colour-vision deficiency.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _report_fixture import HOSTILE, make_comparison
from validate.campaign.results import (
    EXIT_VERDICTS_OK,
    RESULT_COLUMNS,
    VERDICTS,
    CampaignComparison,
)
from validate.iso18571 import iso18571_grade
from validate.report import render
from validate.report.figures import COLORS
from validate.report.format import (
    anchor_ids,
    css_string,
    format_beside,
    format_limit,
    format_percent,
    merge_texts,
    shorten,
    text_key,
)
from validate.report.render import (
    environment,
    render_run,
    render_summary,
    render_trend,
    render_verdict,
)
from validate.report.views import summary_columns, summary_rows, verdict_box

LIFT = "tire lift-off in the quarter car at {v} km/h (unloading {n} N): the linear model is outside"
"""A warning worded per run: the same but for its numbers."""


@pytest.fixture(scope="module")
def base() -> CampaignComparison:
    return make_comparison()


@pytest.fixture(scope="module")
def comparison(base: CampaignComparison) -> CampaignComparison:
    """The fixture's four runs (pass, pass, pass, not compared) with warnings set here: a
    lift-off warning in three runs (most), one in two runs (not most), one in a single run."""
    plan = {
        0: [LIFT.format(v="60.0", n=5210), "two of four", "only here"],
        1: [LIFT.format(v="40.2", n=4700), "two of four"],
        2: [LIFT.format(v="39.9", n=4690)],
    }
    runs = tuple(
        dataclasses.replace(r, warnings=tuple(plan.get(i, r.warnings)))
        for i, r in enumerate(base.runs)
    )
    table = pd.DataFrame([r.row for r in runs], columns=list(RESULT_COLUMNS))
    return dataclasses.replace(base, runs=runs, table=table)


@pytest.fixture(scope="module")
def anchors(comparison: CampaignComparison) -> dict[str, str]:
    ids = anchor_ids(r.run_id for r in comparison.runs)
    return {r.run_id: a for r, a in zip(comparison.runs, ids, strict=True)}


def test_counts_each_verdict(comparison: CampaignComparison, anchors: dict[str, str]) -> None:
    box = verdict_box(comparison, anchors)
    have = Counter(r.verdict for r in comparison.runs)
    assert [row["verdict"] for row in box["counts"]] == list(VERDICTS)
    assert {row["verdict"]: row["count"] for row in box["counts"]} == {v: have[v] for v in VERDICTS}
    assert have["pass"] == 3 and have["not_compared"] == 1
    assert box["total"] == 4
    assert box["accepted"] == sum(have[v] for v in EXIT_VERDICTS_OK) == 3
    assert not box["all_ok"]
    stopped = next(row for row in box["counts"] if row["verdict"] == "not_compared")
    run = comparison.runs[3]
    assert stopped["runs"] == [(run.run_id, anchors[run.run_id])]
    assert [k["text"] for k in stopped["reasons"]] == list(run.warnings)  # why not compared
    html = render_verdict(comparison, anchors)
    for v in VERDICTS:
        n = have[v]
        assert re.search(rf'data-verdict="{v}"><span class="n">{n}</span>', html), v
    assert "3 of 4 runs accepted" in html
    assert HOSTILE not in html  # the hostile run id is escaped


def test_campaign_metrics(comparison: CampaignComparison, anchors: dict[str, str]) -> None:
    table = comparison.table
    metrics = {m["col"]: m for m in verdict_box(comparison, anchors)["metrics"]}
    assert list(metrics) == ["peak_error_rel", "iso18571", "sprague_geers_c"]
    errors = table["peak_error_rel"].dropna().abs()
    peak = metrics["peak_error_rel"]
    assert peak["percent"] and peak["n"] == len(errors) == 3
    assert peak["mean"] == pytest.approx(errors.mean(), rel=1e-12)
    worst = table.loc[errors.idxmax(), "run_id"]
    assert peak["worst"] == (worst, anchors[worst], pytest.approx(errors.max()))
    assert peak["limit"] == comparison.acceptance["peak_error_max"] and peak["op"] == "<="
    ratings = table["iso18571"].dropna().astype(float)
    iso = metrics["iso18571"]
    assert iso["mean"] == pytest.approx(ratings.mean(), rel=1e-12)
    assert iso["grade"] == iso18571_grade(ratings.mean())
    assert iso["worst"][0] == table.loc[ratings.idxmin(), "run_id"]
    assert metrics["sprague_geers_c"]["limit"] is None  # no criterion in the fixture
    html = render_verdict(comparison, anchors)
    assert f"{format_percent(errors.mean(), signed=False)} %" in html
    assert f"({iso['grade']})" in html
    assert "≤ 15 %" in html and "≥ 0.58" in html  # the criteria, the peak error's in %


def test_the_verdict_box_shows_every_criterion_the_manifest_sets(
    comparison: CampaignComparison, anchors: dict[str, str]
) -> None:
    """Was: the summary metrics only, so a campaign judged on Russell RC and a mode's error
    showed three rows, two of them "none", and not the criteria that failed its runs."""
    judged = dataclasses.replace(
        comparison,
        acceptance={**comparison.acceptance, "russell_max": 0.05, "correlation_min": 0.99},
    )
    metrics = {m["col"]: m for m in verdict_box(judged, anchors)["metrics"]}
    assert list(metrics) == [
        "peak_error_rel",
        "correlation",
        "iso18571",
        "sprague_geers_c",
        "russell_c",
    ]
    assert metrics["russell_c"]["limit"] == 0.05 and metrics["correlation"]["op"] == ">="
    html = render_verdict(judged, anchors)
    assert "≤ 0.05" in html and "≥ 0.99" in html


@settings(max_examples=300, deadline=None)
@given(
    st.floats(1e-4, 2.0),
    st.floats(1e-12, 1e-6).flatmap(lambda e: st.sampled_from([e, -e])),
    st.booleans(),
    st.sampled_from([None, 1]),
)
def test_a_number_beside_its_limit_is_on_its_side(limit, excess, negative, decimals):
    """The summary's, the verdict box's and the terminal's digits: a value printed where it
    is, never as its limit (was: |peak error| 0.050225 printed "+5.0" and failed at 5 %;
    0.050556 printed "+5.056" beside a limit printed "5.056")."""
    value = limit * (1 + excess) * (-1 if negative else 1)
    text = format_beside(value, limit, percent=True, signed=True, absolute=True, decimals=decimals)
    shown = abs(float(text)) / 100
    assert (shown > limit) == (abs(value) > limit) and shown != limit
    assert format_limit(limit, percent=True) == format(100 * limit, ".12g")
    assert format_beside(value, None, percent=True, signed=True) == format_percent(value)


def test_warnings_of_most_runs_stated_once(
    comparison: CampaignComparison, anchors: dict[str, str]
) -> None:
    shared = verdict_box(comparison, anchors)["shared"]
    assert len(shared) == 1  # 3 of 4 runs; "two of four" is not most
    (k,) = shared
    assert k["count"] == 3
    assert k["text"] == LIFT.format(v="39.9–60.0", n="4690–5210")
    ids = [r.run_id for r in comparison.runs[:3]]
    assert k["runs"] == [(i, anchors[i]) for i in ids]
    html = render_verdict(comparison, anchors)
    assert "3 of 4 runs:" in html
    box = html[html.index("Warnings in most runs") :]
    for i in ids:
        assert f'href="#{anchors[i]}"' in box


def test_shared_warning_of_the_example(base: CampaignComparison) -> None:
    """A warning every run holds: "... in N of N runs" once, whatever its numbers."""
    runs = tuple(
        dataclasses.replace(r, warnings=(f"tire lift-off at {20 + 10 * i} km/h",))
        for i, r in enumerate(base.runs)
    )
    box = verdict_box(dataclasses.replace(base, runs=runs), {})
    assert [(k["count"], k["text"]) for k in box["shared"]] == [(4, "tire lift-off at 20–50 km/h")]


def test_verdict_first_then_summary(base: CampaignComparison) -> None:
    one = dataclasses.replace(base, runs=base.runs[:1], table=base.table.iloc[:1], groups=())
    html = render(one)
    main = html[html.index("<main>") :]
    assert main.index('id="verdict"') < main.index('id="summary"') < main.index('id="trend"')
    assert 'href="#verdict"' in html


def test_long_warnings_shortened_on_screen_whole_in_print(
    comparison: CampaignComparison, anchors: dict[str, str]
) -> None:
    long = "ride comfort not evaluated: the sensor is at the strut, and ISO 2631-1 (5.3) " * 2
    run = dataclasses.replace(comparison.runs[3], warnings=(long.strip(),))  # not compared
    one = dataclasses.replace(
        comparison,
        runs=(run,),
        table=pd.DataFrame([run.row], columns=list(RESULT_COLUMNS)),
    )
    [row] = summary_rows(one, anchors)
    assert row["short"] == ["ride comfort not evaluated …"]
    html = render_summary(one, anchors)
    anchor = anchors[run.run_id]
    assert f'<a class="w-short" href="#warnings-{anchor}">ride comfort not evaluated …</a>' in html
    assert f'<span class="w-full">{long.strip()}</span>' in html  # printed whole
    assert f'id="warnings-{anchor}"' in render_run(run, anchor)  # the full text in the section


def test_shorten() -> None:
    assert shorten("short") == "short"
    text = (
        "tire lift-off in the quarter car at 20.1 km/h (dynamic unloading 7780 N > static "
        "load 4086 N) inside the compared window: the linear model is outside its assumptions"
    )
    assert shorten(text) == "tire lift-off in the quarter car at 20.1 km/h …"
    words = "word " * 40
    cut = shorten(words, 30)
    assert cut.endswith(" …") and len(cut) <= 32 and words.startswith(cut[:-2])


def test_merge_texts() -> None:
    assert text_key("v20a at 20.5 km/h, ISO 2631-1") == "v20a at # km/h, ISO #-#"
    assert merge_texts(["at 20.5 km/h, ISO 2631-1", "at 3 km/h, ISO 2631-1"]) == (
        "at 3–20.5 km/h, ISO 2631-1"
    )
    assert merge_texts(["lag -0.02 s", "lag 0.01 s"]) == "lag -0.02 to 0.01 s"
    assert merge_texts(["same 1.0"]) == "same 1.0"
    with pytest.raises(ValueError, match="one key"):
        merge_texts(["a 1", "b 1"])
    with pytest.raises(ValueError, match="one key"):
        merge_texts([])


def test_page_header_title_cannot_break_out(base: CampaignComparison) -> None:
    title = 'Bump "x"; } </style><script>alert(1)</script> \\ é'
    body = css_string(title)
    assert re.fullmatch(r"(?:[A-Za-z0-9]|\\[0-9a-f]{1,6} )*", body)
    decoded = re.sub(r"\\([0-9a-f]{1,6}) ", lambda m: chr(int(m.group(1), 16)), body)
    assert decoded == title
    template = environment().get_template("report.html.j2")
    page = template.render(
        c=dataclasses.replace(base, title=title),
        **dict.fromkeys(("verdict", "summary", "calibration", "trend", "method"), ""),
        groups=[],
        group_links=[],
        runs=[],
        run_links=[],
        quantity="acceleration",
    )
    style = page[page.index('<style media="print">') : page.index("</head>")]
    assert f'@top-left {{ content: "{body}"; }}' in style
    assert "<script" not in page and style.count("</style>") == 1


def test_summary_peak_error_in_percent(comparison: CampaignComparison) -> None:
    (col,) = [c for c in summary_columns(comparison) if c["percent"]]
    assert col["header"] == "peak error (S − M)/M (%)"
    value = comparison.table["peak_error_rel"].iloc[0]
    assert format_percent(value) == f"{100 * value:+.4g}"
    assert format_percent(0.0) == "0" and format_percent(None) == "—"


def test_figures_are_named_images(comparison: CampaignComparison) -> None:
    """Each inline SVG is role="img", named by its <title> and described by its <desc>, which
    say what it shows with its main numbers."""
    run = comparison.runs[0]
    html = render_run(run, "run-x") + render_trend(comparison)
    svgs = re.findall(r"<svg\b[^>]*>", html)
    assert len(svgs) == 5  # raw, overlay, ISO 18571, spectrum; the trend
    for head in svgs:
        m = re.search(r'role="img" aria-labelledby="([^"]+)"', head)
        assert m, head
        for ref in m.group(1).split():
            assert re.search(rf'<(title|desc) id="{ref}">[^<]+</\1>', html), ref
    peak = run.compared.peak
    assert f"(peak error {format_percent(peak.relative_error)} %)" in html


# Machado, Oliveira & Fernandes (2009), severity 1.0, on linear RGB
CVD = {
    "protanopia": [
        [0.152286, 1.052583, -0.204868],
        [0.114503, 0.786281, 0.099216],
        [-0.003882, -0.048116, 1.051998],
    ],
    "deuteranopia": [
        [0.367322, 0.860646, -0.227968],
        [0.280085, 0.672501, 0.047413],
        [-0.011820, 0.042940, 0.968881],
    ],
    "tritanopia": [
        [1.255528, -0.076749, -0.178779],
        [-0.078411, 0.930809, 0.147602],
        [0.004733, 0.691367, 0.303900],
    ],
}


def _lab(rgb_linear: np.ndarray) -> np.ndarray:
    xyz = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    ) @ np.clip(rgb_linear, 0.0, 1.0)
    t = xyz / np.array([0.95047, 1.0, 1.08883])
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _linear(hex_color: str) -> np.ndarray:
    c = np.array([int(hex_color[i : i + 2], 16) / 255 for i in (1, 3, 5)])
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


TOGETHER = (
    ("raw", "event"),
    ("raw", "quarter"),
    ("event", "quarter"),
    ("measured", "quarter"),
    ("measured", "full"),
    ("quarter", "full"),
    ("quarter", "reference"),
    ("full", "reference"),
    ("measured", "reference"),
    ("corridor_inner", "quarter"),
    ("corridor_outer", "quarter"),
    ("corridor_inner", "corridor_outer"),
)
"""Colours drawn together in one figure (raw record; overlay; ISO 18571; trend; group)."""


@pytest.mark.parametrize("deficiency", list(CVD))
def test_palette_distinguishable(deficiency: str) -> None:
    """Colours drawn together differ by ΔE*ab > 15 (CIE 1976; about 7 just-noticeable
    differences) under each simulated deficiency and with normal vision. The closest pair is
    blue against bluish green under tritanopia (ΔE 17: the quarter car's dashed line against
    the references' black-edged markers, which differ by shape as well)."""
    matrix = np.array(CVD[deficiency])
    assert set(COLORS) == {c for pair in TOGETHER for c in pair}
    for a, b in TOGETHER:
        for m in (np.eye(3), matrix):
            d = _lab(m @ _linear(COLORS[a])) - _lab(m @ _linear(COLORS[b]))
            assert math.hypot(*d) > 15, (deficiency, a, b)
