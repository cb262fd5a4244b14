"""The method section names the ISO 2631-1 weighting the campaign actually used."""

from __future__ import annotations

import dataclasses

import pytest

from _report_fixture import default_specs, make_comparison
from validate.report.render import render_method


@pytest.fixture(scope="module")
def comparison():
    return make_comparison(default_specs()[:1], with_full_car=False, title="one run")


def _comfort_text(html: str) -> str:
    start = html.index("<dt>Ride comfort</dt>")
    return html[start : html.index("</dd>", start)]


def test_default_weighting_is_table_1s_for_each_run(comparison):
    text = _comfort_text(render_method(comparison))
    assert "frequency weighting as Table 1 gives each run's axis at its place" in text


@pytest.mark.parametrize(
    ("weighting", "shown", "not_shown"), [("Wk", "W_k", "W_d"), ("Wd", "W_d", "W_k")]
)
def test_weighting_chosen_is_named(comparison, weighting, shown, not_shown):
    processing = {**comparison.processing, "comfort_weighting": weighting}
    text = _comfort_text(render_method(dataclasses.replace(comparison, processing=processing)))
    assert f"frequency weighting {shown} (" in text
    assert f"frequency weighting {not_shown}" not in text
