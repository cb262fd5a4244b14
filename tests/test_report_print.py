"""The report printed to PDF by headless Chromium, on A4 and on US Letter portrait.

A demo-like campaign (the report fixture's eight runs at 20-50 km/h, with the example's two
warnings worded as the comparison words them, and the linear tire outside its assumptions where
the simulation lifts the wheel) is rendered once and printed once per paper size, both prints at
the same time. The paper is chosen as a reader's print dialog does, by an ``@page { size }`` rule
added to the page. Read back with poppler's ``pdfinfo`` (page sizes) and ``pdftotext`` (the text,
in paint order with ``-raw``; word boxes with ``-bbox``), the PDF must show:

- every page the size of the paper (never wider);
- every word inside the page, clear of its edges (nothing clipped or run off the paper);
- on the summary pages (those before the trend section's table), the verdict first, every column
  header of the summary table and every warning of every run in full, and the warnings the
  verdict box states once;
- each run's section starting on a page of its own, in order.

Without Chromium or poppler-utils the test is skipped, unless ``VALIDATE_REQUIRE_BROWSER=1``
(set by CI), which turns the skip into a failure.
"""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from _report_fixture import RunSpec, make_comparison
from test_report_browser import _chromium, headless, page_errors
from validate.campaign.results import RESULT_COLUMNS, CampaignComparison, RunComparison
from validate.report import render
from validate.report.views import summary_columns, verdict_box

PAPERS = {"A4": (595.28, 841.89), "letter": (612.0, 792.0)}
"""Paper sizes in points (portrait), by their CSS ``@page size`` keyword."""
EDGE_PT = 10.0
"""No word may come closer than this to a side of the page (the report's margins are wider)."""
TITLE = "SYNTHETIC demo-like campaign: 8 runs over a half-sine bump"
COMFORT = (
    "ride comfort not evaluated: the sensor is at the strut, and ISO 2631-1 (5.3) evaluates "
    "comfort at the seat, backrest, floor"
)
TREND_TABLE = "The numbers of the figure per speed"
"""Start of the trend table's caption: the first page holding it ends the summary pages."""


def _require(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        msg = f"{tool} is not installed (Debian: apt-get install -y poppler-utils)"
        if os.environ.get("VALIDATE_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{msg}, and VALIDATE_REQUIRE_BROWSER=1")
        pytest.skip(msg)
    return path


def _demo_like_run(run: RunComparison) -> RunComparison:
    """The run with the example's warnings; the linear tire outside its assumptions where the
    simulation lifts the wheel (the verdict is then outside_validity)."""
    c = run.compared
    assert c is not None
    lift = c.extras.lift_off
    warnings = [COMFORT]
    extras = c.extras
    if lift.lifted:
        warnings.append(
            f"tire lift-off in the quarter car at {run.speed_used_kmh:.1f} km/h (dynamic "
            f"unloading {lift.peak_force:.0f} N > static load {lift.static_load:.0f} N) inside "
            "the compared window: the linear model is outside its assumptions"
        )
        extras = dataclasses.replace(
            extras,
            assumptions=(
                f"linear tire: the wheel would leave the road at {lift.intervals[0][0]:.3f} s, "
                "inside the compared window (choose [model] tire = 'unilateral' or 'auto')",
            ),
        )
    return dataclasses.replace(
        run, warnings=tuple(warnings), compared=dataclasses.replace(c, extras=extras)
    )


def demo_like() -> CampaignComparison:
    """Eight runs, two per speed at 20, 30, 40 and 50 km/h, worded like the example's."""
    specs = [
        RunSpec(run_id=f"v{v}{s}", speed_kmh=float(v), scale=1.0 + 0.04 * (i % 3 - 1))
        for i, (v, s) in enumerate((v, s) for v in (20, 30, 40, 50) for s in "ab")
    ]
    base = make_comparison(specs, title=TITLE)
    runs = tuple(_demo_like_run(r) for r in base.runs)
    table = pd.DataFrame([r.row for r in runs], columns=list(RESULT_COLUMNS))
    return dataclasses.replace(base, runs=runs, table=table)


def _print_cmd(chromium: str, page: Path, pdf: Path, profile: Path) -> list[str]:
    return [
        *headless(chromium, profile),
        "--no-pdf-header-footer",  # the page's own @page header, not the browser's
        f"--print-to-pdf={pdf}",
        page.as_uri(),
    ]


@pytest.fixture(scope="module")
def comparison() -> CampaignComparison:
    return demo_like()


@pytest.fixture(scope="module")
def printed(
    comparison: CampaignComparison, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    """Each paper size's PDF (both printed at once)."""
    chromium = _chromium()
    if chromium is None:
        msg = "headless Chromium is not installed (Debian: apt-get install -y chromium)"
        if os.environ.get("VALIDATE_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{msg}, and VALIDATE_REQUIRE_BROWSER=1")
        pytest.skip(msg)
    for tool in ("pdftotext", "pdfinfo"):
        _require(tool)
    html = render(comparison)
    assert html.count("</head>") == 1
    root = tmp_path_factory.mktemp("print")
    jobs = {}
    for paper in PAPERS:
        page = root / f"report-{paper}.html"
        page.write_text(
            html.replace("</head>", f"<style>@page {{ size: {paper} portrait; }}</style></head>"),
            encoding="utf-8",
        )
        pdf = root / f"report-{paper}.pdf"
        cmd = _print_cmd(chromium, page, pdf, root / f"profile-{paper}")
        jobs[paper] = (page, pdf, subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True))
    out = {}
    for paper, (page, pdf, proc) in jobs.items():
        _, stderr = proc.communicate(timeout=120)
        assert proc.returncode == 0, stderr[-2000:]
        assert pdf.is_file() and pdf.stat().st_size > 10_000, stderr[-2000:]
        assert page_errors(stderr, page) == []
        out[paper] = pdf
    return out


def _pages(pdf: Path) -> list[str]:
    """The text of each page, in paint order (``pdftotext -raw``)."""
    text = subprocess.run(
        ["pdftotext", "-raw", "-enc", "UTF-8", str(pdf), "-"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return text.split("\f")[:-1]


def _squeeze(text: str) -> str:
    """Text without whitespace: a header or warning wrapped over lines (or cells) still
    matches, wherever the lines broke."""
    return re.sub(r"\s+", "", text)


def _summary_pages(pages: list[str]) -> list[str]:
    end = next(i for i, p in enumerate(pages) if TREND_TABLE in p)
    assert end >= 1
    return pages[:end]


@pytest.mark.parametrize("paper", list(PAPERS))
@pytest.mark.slow
def test_no_page_wider_than_the_paper(printed: dict[str, Path], paper: str) -> None:
    info = subprocess.run(
        ["pdfinfo", "-f", "1", "-l", "10000", str(printed[paper])],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    sizes = [
        (float(w), float(h))
        for w, h in re.findall(r"^Page\s+\d+ size:\s+([\d.]+) x ([\d.]+) pts", info, re.M)
    ]
    pages = int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))  # type: ignore[union-attr]
    assert len(sizes) == pages > 8  # a page per run at least
    width, height = PAPERS[paper]
    for w, h in sizes:
        assert w == pytest.approx(width, abs=1.0) and h == pytest.approx(height, abs=1.0)


@pytest.mark.parametrize("paper", list(PAPERS))
def test_every_word_inside_the_page(printed: dict[str, Path], paper: str) -> None:
    """Nothing runs off the paper: every word's box lies inside the page, clear of its sides
    (a table cut at the page edge leaves words there, or none at all: see the summary test)."""
    boxes = subprocess.run(
        ["pdftotext", "-bbox", "-enc", "UTF-8", str(printed[paper]), "-"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    pages = re.findall(r'<page width="([\d.]+)" height="[\d.]+">(.*?)</page>', boxes, re.S)
    assert pages
    outside = []
    for number, (width, body) in enumerate(pages, 1):
        for x0, x1, word in re.findall(
            r'<word xMin="([-\d.]+)" yMin="[-\d.]+" xMax="([-\d.]+)" yMax="[-\d.]+">(.*?)</word>',
            body,
        ):
            if float(x0) < EDGE_PT or float(x1) > float(width) - EDGE_PT:
                outside.append((number, word, x0, x1))
    assert outside == []


@pytest.mark.parametrize("paper", list(PAPERS))
def test_summary_pages_show_the_verdict_headers_and_every_warning(
    comparison: CampaignComparison, printed: dict[str, Path], paper: str
) -> None:
    summary = _summary_pages(_pages(printed[paper]))
    first = summary[0]
    assert first.index("Verdict:") < first.index("Summary")  # the verdict first
    text = _squeeze("".join(summary))
    headers = ["run", "verdict", *(c["header"] for c in summary_columns(comparison))]
    assert any("(%)" in h for h in headers)  # the peak error, in percent
    missing = [h for h in headers if _squeeze(h) not in text]
    assert missing == []
    warnings = {w for r in comparison.runs for w in r.warnings}
    assert COMFORT in warnings and any(w.startswith("tire lift-off") for w in warnings)
    missing = [w for w in sorted(warnings) if _squeeze(w) not in text]
    assert missing == []
    box = verdict_box(comparison, {})
    assert box["shared"]  # the example's warnings hold for most runs: stated once
    for shared in box["shared"]:
        assert _squeeze(f"{shared['count']} of {box['total']} runs: {shared['text']}") in text
    for row in box["counts"]:
        assert _squeeze(f"{row['count']} {row['verdict']}") in text


@pytest.mark.parametrize("paper", list(PAPERS))
def test_each_run_starts_a_page(
    comparison: CampaignComparison, printed: dict[str, Path], paper: str
) -> None:
    pages = _pages(printed[paper])
    total = len(pages)
    footer = f"validate {comparison.software_version} · {comparison.created_at}"
    seen = []
    for run in comparison.runs:
        heading = f"Run {run.run_id} {run.verdict}"
        number = next(i for i, p in enumerate(pages, 1) if heading in p)
        before = pages[number - 1].split(heading)[0]
        for margin in (TITLE, f"page {number} of {total}", footer):
            before = before.replace(margin, "")
        # only the page header and footer (and, once, the "Runs" heading) come before it
        assert before.split() in ([], ["Runs"]), (run.run_id, before)
        seen.append(number)
    assert seen == sorted(set(seen))
