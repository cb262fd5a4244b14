"""results.csv and campaigns.csv give every number to the last bit, as the .json files do.

Was: ``float_format="%.10g"``, so a |peak error| of 0.0192186393114986 against a limit of
0.0192186393114 (a fail) read ``-0.01921863931`` in results.csv: inside the limit for a script
reading the CSV (the tester's case).
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.results import results_files
from validate.report.overview import campaign_row, overview_files


def _numbers_agree(csv_bytes: bytes, records: list[dict]) -> int:
    """Every float of ``records`` is the same double in the CSV's row; how many there were."""
    rows = list(csv.DictReader(io.StringIO(csv_bytes.decode())))
    assert len(rows) == len(records)
    checked = 0
    for row, record in zip(rows, records, strict=True):
        for key, value in record.items():
            if isinstance(value, float):
                assert float(row[key]) == value, (key, row[key], value)
                checked += 1
    return checked


def test_every_number_of_the_csv_files_is_the_json_files_to_the_last_bit(tmp_path):
    rng = np.random.default_rng(3)
    runs = [
        {
            "id": f"v{v}",
            "nominal": v,
            "data": model_record(
                v * 1.013, bump_time=1.5, duration=4.0, rng=rng, height=LOW_BUMP_HEIGHT
            ),
            "bump_time": 1.5,  # a trigger: every metric assessed, the ISO 18571 rating too
        }
        for v in (20, 40)
    ]
    root = write_campaign(tmp_path / "c", runs, height=LOW_BUMP_HEIGHT)
    ingest(root)
    comparison = compare(root)
    files = results_files(comparison)
    assert _numbers_agree(files["results.csv"], json.loads(files["results.json"])["runs"]) > 40
    overview = overview_files([campaign_row(comparison, link="c/index.html")])
    doc = json.loads(overview["campaigns.json"])
    assert _numbers_agree(overview["campaigns.csv"], doc["campaigns"]) == 2  # the two means


def test_the_overview_files_have_the_same_columns_with_or_without_a_rating(tmp_path):
    """Was: a campaign without a trigger (no ISO 18571 rating) had no iso18571_grade key in
    campaigns.json, and the column moved past `report` in campaigns.csv, or went missing."""
    rng = np.random.default_rng(4)
    record = model_record(30.0, bump_time=1.5, duration=4.0, rng=rng, height=LOW_BUMP_HEIGHT)
    rows = []
    for name, trigger in (("alpha", {}), ("beta", {"bump_time": 1.5})):
        runs = [{"id": "v30", "nominal": 30, "data": record, **trigger}]
        root = write_campaign(tmp_path / name, runs, height=LOW_BUMP_HEIGHT)
        ingest(root)
        rows.append(campaign_row(compare(root), link=f"{name}/index.html"))
    files = overview_files(rows)
    header = files["campaigns.csv"].decode().splitlines()[0]
    assert header.split(",")[-1] == "report" and "iso18571_grade" in header.split(",")
    records = json.loads(files["campaigns.json"])["campaigns"]
    assert [r["iso18571_grade"] for r in records] == [None, records[1]["iso18571_grade"]]
    assert records[1]["iso18571_grade"] in {"excellent", "good", "fair", "poor"}
    assert list(records[0]) == list(records[1])
