"""Ingest keys: everything that shapes a stored signal decides whether a run is up to date."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

import validate
from conftest import MANIFEST_HEAD, RUNS
from validate.campaign import Store, campaign_status, ingest
from validate.cli import main
from validate.errors import StoreError

G = 9.80665
UNITLESS = """
[[runs]]
id = "plain"
speed_kmh = 50
file = "raw/plain.csv"
unit = "{unit}"
"""


def _catalog(campaign: Path, query: str, args: tuple = ()) -> list[tuple]:
    con = sqlite3.connect(campaign / ".validate" / "catalog.sqlite")
    try:
        return con.execute(query, args).fetchall()
    finally:
        con.close()


def _with_unitless_run(campaign: Path, unit: str) -> None:
    t = np.arange(256) / 256.0
    (campaign / "raw" / "plain.csv").write_text(
        "time;acc\n" + "".join(f"{ti:.6f};{np.cos(5 * ti):.6f}\n" for ti in t)
    )
    (campaign / "campaign.toml").write_text(MANIFEST_HEAD + RUNS + UNITLESS.format(unit=unit))


def _stored(campaign: Path, run_id: str) -> np.ndarray:
    with Store(campaign).connect() as con:
        record = Store(campaign).versions(con, run_id)[-1]
    return record.selected.load().data


def test_changing_a_runs_unit_makes_a_new_version(campaign):
    _with_unitless_run(campaign, "g")
    ingest(campaign)
    in_g = _stored(campaign, "plain")
    assert _catalog(
        campaign,
        "SELECT v.reader_options FROM versions v JOIN runs r ON r.id = v.run_pk "
        "WHERE r.run_id = 'plain'",
    ) == [('{"unit":"g"}',)]
    _with_unitless_run(campaign, "m/s^2")  # same raw bytes, another reader option
    assert [r.state for r in campaign_status(campaign)] == [
        "ingested",
        "ingested",
        "ingested",
        "changed",
    ]
    result = ingest(campaign)
    assert [(r.run_id, r.version) for r in result.added] == [("plain", 2)]
    np.testing.assert_allclose(_stored(campaign, "plain") * G, in_g)
    assert campaign_status(campaign)[3].state == "ingested"
    assert ingest(campaign).added == ()


def test_a_new_reader_version_makes_a_new_version(campaign, monkeypatch):
    ingest(campaign)
    monkeypatch.setattr(validate.io.FORMATS["csv"], "VERSION", "99.0")
    assert [r.state for r in campaign_status(campaign)] == ["ingested", "ingested", "changed"]
    result = ingest(campaign)
    assert [(r.run_id, r.version) for r in result.added] == [("v40", 2)]
    rows = _catalog(campaign, "SELECT reader_version FROM versions ORDER BY id")
    assert rows[-1] == ("99.0",)


def _downgrade_to_schema_1(campaign: Path) -> None:
    """Turn the catalog into what validate with schema 1 wrote (no options, no file hashes)."""
    con = sqlite3.connect(campaign / ".validate" / "catalog.sqlite")
    try:
        con.execute("ALTER TABLE versions DROP COLUMN reader_options")
        con.execute("ALTER TABLE signals DROP COLUMN sha256")
        con.execute("ALTER TABLE signals DROP COLUMN bytes")
        con.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
        con.commit()
    finally:
        con.close()


def test_a_schema_1_catalog_is_migrated_and_its_runs_ingested_again(campaign):
    ingest(campaign)
    _downgrade_to_schema_1(campaign)
    # readable as it is: the options of its versions are unknown, so they are not current
    assert [r.state for r in campaign_status(campaign)] == ["changed"] * 3
    with Store(campaign).connect() as con:
        record = Store(campaign).versions(con, "v20")[-1]
    with pytest.raises(StoreError, match=r"no checksum.*run `validate ingest"):
        record.selected.load()
    result = ingest(campaign)
    assert [(r.run_id, r.version) for r in result.added] == [("v20", 2), ("v30", 2), ("v40", 2)]
    assert _catalog(campaign, "SELECT value FROM meta WHERE key = 'schema_version'") == [("2",)]
    assert [r.state for r in campaign_status(campaign)] == ["ingested"] * 3
    assert ingest(campaign).added == ()


def test_a_catalog_from_a_newer_validate_is_refused(campaign, capsys):
    ingest(campaign)
    con = sqlite3.connect(campaign / ".validate" / "catalog.sqlite")
    con.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    for command in ("status", "ingest"):
        assert main([command, str(campaign)]) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err
        assert "catalog.sqlite: written by a newer validate (catalog schema 99" in err
