"""The overview of several campaigns' reports (``validate report A B ...``): one page and two
tables of one row per campaign.

:func:`campaign_row` keeps what the overview needs of a compared campaign (so that the
comparison itself can be dropped once its report is written: a fleet of a thousand campaigns
never holds them all); :func:`overview_files` renders the rows as ``index.html`` (the template
``overview.html.j2`` with the report's own stylesheet and number formats), ``campaigns.csv``
and ``campaigns.json``. The means are those of each campaign's own verdict box
(:func:`~validate.report.views.campaign_metrics`): the mean |peak error| and the mean ISO 18571
rating over the runs with a value. Nothing is written to disk here.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import math
from collections.abc import Sequence
from typing import Any

import pandas as pd

from validate._version import __version__
from validate.campaign.results import EXIT_VERDICTS_OK, VERDICTS, CampaignComparison
from validate.metric_table import METRICS
from validate.report import views
from validate.report.render import environment

__all__ = [
    "OVERVIEW_FILES",
    "OVERVIEW_METRICS",
    "CampaignMean",
    "CampaignRow",
    "campaign_row",
    "overview_files",
    "render_overview",
]

OVERVIEW_FILES = ("index.html", "campaigns.csv", "campaigns.json")
"""What the overview writes into its folder, beside one report folder per campaign."""

OVERVIEW_METRICS = ("peak_error_rel", "iso18571")
"""The result columns whose campaign mean the overview shows (of those with an acceptance
criterion, :func:`~validate.report.views.campaign_metrics`)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class CampaignMean:
    """The mean of one metric over a campaign's runs with a value."""

    column: str
    """The result column (:data:`OVERVIEW_METRICS`)."""
    label: str
    """As the verdict box names it: ``|peak error|``, ``ISO 18571 rating R``."""
    absolute: bool
    """The mean is of ``|value|`` (as the metric's acceptance criterion)."""
    mean: float | None
    """Over the runs with a value (None: no run has one)."""
    runs: int
    percent: bool
    """Shown ×100 in % (a relative error); the files keep the fraction."""
    grade: str | None
    """The ISO 18571 grade of the mean rating (None for other metrics, or without a mean)."""
    graded: bool = False
    """The metric's mean has a grade (:func:`~validate.report.views.graded`): its column is
    in the files whether or not this campaign has one."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class CampaignRow:
    """One campaign of the overview."""

    name: str
    title: str
    link: str
    """The campaign's report relative to the overview (``NAME/index.html``)."""
    runs: int
    verdicts: tuple[tuple[str, int], ...]
    """``(verdict, count)`` for each of :data:`~validate.campaign.results.VERDICTS`."""
    accepted: int
    """Runs with a verdict of :data:`~validate.campaign.results.EXIT_VERDICTS_OK`."""
    means: tuple[CampaignMean, ...]
    """One per :data:`OVERVIEW_METRICS`, in that order."""

    @property
    def all_ok(self) -> bool:
        """Every run accepted: ``validate report`` exits 0 for this campaign."""
        return self.runs > 0 and self.accepted == self.runs


def campaign_row(comparison: CampaignComparison, *, link: str) -> CampaignRow:
    """The overview row of a compared campaign whose report is at ``link``."""
    found = {m["col"]: m for m in views.campaign_metrics(comparison, {})}
    means = []
    for column in OVERVIEW_METRICS:
        m = found.get(column)
        metric = next(x for x in METRICS if x.column == column)
        means.append(
            CampaignMean(
                column=column,
                label=m["label"] if m else metric.label,
                absolute=bool(metric.criterion and metric.criterion.absolute),
                mean=m["mean"] if m else None,
                runs=m["n"] if m else 0,
                percent=bool(m and m["percent"]),
                grade=m["grade"] if m else None,
                graded=views.graded(metric),
            )
        )
    verdicts = [run.verdict for run in comparison.runs]
    return CampaignRow(
        name=comparison.name,
        title=comparison.title,
        link=link,
        runs=len(verdicts),
        verdicts=tuple((v, verdicts.count(v)) for v in VERDICTS),
        accepted=sum(v in EXIT_VERDICTS_OK for v in verdicts),
        means=tuple(means),
    )


def render_overview(rows: Sequence[CampaignRow], *, created_at: str) -> str:
    """The overview page: a self-contained HTML document (the report's CSS inlined, no script,
    no figure) with one row per campaign, those with a run not accepted first (each group in
    the given order), and the counts over all campaigns at the top."""
    ordered = [r for r in rows if not r.all_ok] + [r for r in rows if r.all_ok]
    totals = [(v, sum(dict(r.verdicts)[v] for r in rows)) for v in VERDICTS]
    first = rows[0].means if rows else ()
    page = environment().get_template("overview.html.j2")
    return page.render(
        rows=ordered,
        columns=[{"label": m.label, "percent": m.percent} for m in first],
        verdicts=VERDICTS,
        totals=totals,
        runs=sum(r.runs for r in rows),
        accepted=sum(r.accepted for r in rows),
        campaigns_ok=sum(r.all_ok for r in rows),
        ok_verdicts=[v for v in VERDICTS if v in EXIT_VERDICTS_OK],
        created_at=created_at,
        software_version=__version__,
    )


def _record(row: CampaignRow) -> dict[str, Any]:
    """The row as a flat record of ``campaigns.csv`` / ``campaigns.json`` (fractions, not %)."""
    record: dict[str, Any] = {
        "campaign": row.name,
        "title": row.title,
        "runs": row.runs,
        "accepted": row.accepted,
        **dict(row.verdicts),
    }
    for m in row.means:
        mean = m.mean if m.mean is not None and math.isfinite(m.mean) else None
        record[f"mean_{'abs_' if m.absolute else ''}{m.column}"] = mean
        record[f"{m.column}_runs"] = m.runs
        if m.graded:  # every campaign has the column (was: only one with a rating)
            record[f"{m.column}_grade"] = m.grade
    record["report"] = row.link
    return record


def overview_files(rows: Sequence[CampaignRow], *, command: str = "") -> dict[str, bytes]:
    """The contents of :data:`OVERVIEW_FILES`, by file name, for ``rows`` in the given order
    (the page lists the campaigns with a run not accepted first)."""
    created_at = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    records = [_record(r) for r in rows]
    doc = {
        "software_version": __version__,
        "created_at": created_at,
        "command": command,
        "campaigns": records,
    }
    return {
        "index.html": render_overview(rows, created_at=created_at).encode(),
        "campaigns.csv": pd.DataFrame(records).to_csv(index=False).encode(),  # floats as repr
        "campaigns.json": (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode(),
    }
