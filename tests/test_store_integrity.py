"""The store proves its content: file hashes, damaged files, unsafe store paths, clear errors."""

from __future__ import annotations

import hashlib
import importlib
import os
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from _files import nvgate_text, write_text
from conftest import MANIFEST_HEAD
from validate.campaign import Store, campaign_status, ingest, load_manifest
from validate.campaign.compare import compare_runs, ingested_runs
from validate.campaign.store import MAX_METADATA_BYTES
from validate.cli import main
from validate.errors import CampaignError, StoreError, ValidateError
from validate.io import read

ingest_module = importlib.import_module("validate.campaign.ingest")


def _snapshot(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.is_symlink()
    }


def _catalog(campaign: Path, query: str) -> list[tuple]:
    con = sqlite3.connect(campaign / ".validate" / "catalog.sqlite")
    try:
        return con.execute(query).fetchall()
    finally:
        con.close()


def _file(campaign: Path, run_id: str) -> Path:
    rows = _catalog(
        campaign,
        "SELECT s.file FROM signals s JOIN versions v ON v.id = s.version_id "
        f"JOIN runs r ON r.id = v.run_pk WHERE r.run_id = '{run_id}' AND s.selected = 1 "
        "ORDER BY v.version DESC LIMIT 1",
    )
    return campaign / ".validate" / rows[0][0]


def _load_all(campaign: Path) -> None:
    manifest = load_manifest(campaign)
    tasks, _ = ingested_runs(manifest)
    compare_runs(manifest, tasks)


def _one_line_error(capsys, argv: list[str], *needles: str) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert "\n" not in err and "Traceback" not in err
    for needle in needles:
        assert needle in err
    return err


# --- every signal file's hash is in the catalog, and checked --------------------------------


def test_catalog_holds_each_files_hash_and_size(campaign):
    ingest(campaign)
    rows = _catalog(campaign, "SELECT file, sha256, bytes FROM signals")
    assert len(rows) == 3  # one per run: the selected channel only
    for file, sha, size in rows:
        data = (campaign / ".validate" / file).read_bytes()
        assert (sha, size) == (hashlib.sha256(data).hexdigest(), len(data))


def test_only_the_selected_channel_is_stored(tmp_path):
    root = tmp_path / "wide"
    (root / "raw").mkdir(parents=True)
    n = 2000
    t = np.arange(64) / 64.0
    rows = [";".join([f"{ti:.6f}"] + [f"{k * ti:.3f}" for k in range(n)]) for ti in t]
    header = ";".join(["time [s]"] + [f"c{k} [m/s^2]" for k in range(n)])
    (root / "raw" / "wide.csv").write_text(header + "\n" + "\n".join(rows) + "\n")
    (root / "campaign.toml").write_text(
        MANIFEST_HEAD
        + '\n[[runs]]\nid = "w"\nspeed_kmh = 30\nfile = "raw/wide.csv"\n'
        + 'channel = "c1234"\nformat = "csv"\n'
    )
    result = ingest(root)
    assert result.added[0].channel == "c1234"
    files = list((root / ".validate" / "signals").rglob("*.parquet"))
    assert len(files) == 1
    assert _catalog(root, "SELECT name, position, selected FROM signals") == [("c1234", 1234, 1)]
    with Store(root).connect() as con:
        stored = Store(root).versions(con, "w")[-1].selected.load()
    np.testing.assert_allclose(stored.data, np.round(1234 * t, 3))


@pytest.mark.parametrize("damage", ["swapped", "flipped", "deleted"])
def test_a_damaged_file_is_never_used_and_ingest_recreates_it(campaign, damage, capsys):
    ingest(campaign)
    target = _file(campaign, "v20")
    if damage == "swapped":  # another run's valid signal file in its place
        shutil.copyfile(_file(campaign, "v30"), target)
    elif damage == "flipped":
        data = bytearray(target.read_bytes())
        data[len(data) // 2] ^= 0xFF
        target.write_bytes(bytes(data))
    else:
        target.unlink()
    with pytest.raises(StoreError) as info:
        _load_all(campaign)
    message = str(info.value)
    assert message.startswith(f"{target}: ")
    assert "run 'v20'" in message
    assert "altered or damaged" in message or "missing" in message
    assert f"run `validate ingest {campaign}` to re-create it from the raw file" in message
    assert [r.state for r in campaign_status(campaign)] == ["damaged", "ingested", "ingested"]
    assert main(["status", str(campaign)]) == 0
    assert "damaged" in capsys.readouterr().out

    result = ingest(campaign)
    assert result.added == ()
    assert [(r.run_id, r.version) for r in result.repaired] == [("v20", 1)]
    assert result.unchanged == ("v30", "v40")
    assert [r.state for r in campaign_status(campaign)] == ["ingested"] * 3
    assert [r.versions for r in campaign_status(campaign)] == [1, 1, 1]
    _load_all(campaign)
    with Store(campaign).connect() as con:
        stored = Store(campaign).versions(con, "v20")[-1].selected.load()
    np.testing.assert_array_equal(stored.data, read(campaign / "raw" / "run_20.txt")[0].data)
    assert ingest(campaign).repaired == ()


def test_damaged_file_and_changed_raw_file_is_a_new_version(campaign):
    ingest(campaign)
    _file(campaign, "v20").unlink()
    rng = np.random.default_rng(3)
    write_text(campaign / "raw" / "run_20.txt", nvgate_text([rng.normal(0, 1, 200)] * 2))
    assert campaign_status(campaign)[0].state == "changed"
    result = ingest(campaign)
    assert [(r.run_id, r.version) for r in result.added] == [("v20", 2)]
    assert result.repaired == ()
    assert campaign_status(campaign)[0].state == "ingested"


# --- what is written can be read back ------------------------------------------------------


def test_a_header_field_too_big_for_the_store_is_refused(campaign):
    ingest(campaign)
    before = _snapshot(campaign / ".validate")
    path = campaign / "raw" / "run_20.txt"
    rng = np.random.default_rng(4)
    text = nvgate_text([rng.normal(0, 1, 100)] * 2)
    big = "x" * (20 * MAX_METADATA_BYTES)
    write_text(path, text.replace("Number_of_tracks", f"Comment\t{big}\nNumber_of_tracks", 1))
    with pytest.raises(ValidateError) as info:
        ingest(campaign)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert "'header.Comment'" in message and "1 MiB" in message
    assert _snapshot(campaign / ".validate") == before
    assert campaign_status(campaign)[0].state == "changed"


def test_a_file_that_cannot_be_read_back_is_never_committed(campaign, monkeypatch):
    def broken_writer(signal, path):
        Path(path).write_bytes(b"PAR1 not really parquet PAR1")

    monkeypatch.setattr(ingest_module, "write_signal", broken_writer)
    with pytest.raises(StoreError, match=r"run_20\.txt: .*cannot be read back"):
        ingest(campaign)
    assert not (campaign / ".validate").exists()


# --- the store never follows a symlink, never deletes what is not its own -------------------


def _outside(tmp_path: Path) -> Path:
    """A folder outside the campaign holding files named like the store's own."""
    out = tmp_path / "elsewhere"
    (out / "signals" / "v20").mkdir(parents=True)
    (out / "signals" / "v20" / "v1-000000000000-0.parquet").write_bytes(b"precious")
    (out / "signals" / "v20" / "notes.parquet").write_bytes(b"precious")
    (out / "v1-000000000000-0.parquet").write_bytes(b"precious")
    (out / ".catalog-1.sqlite").write_bytes(b"precious")
    return out


@pytest.mark.parametrize("link", [".validate", ".validate/signals", ".validate/signals/v20"])
def test_a_symlinked_store_folder_is_refused(campaign, tmp_path, link, capsys):
    ingest(campaign)
    outside = _outside(tmp_path)
    target = {
        ".validate": outside,
        ".validate/signals": outside / "signals",
        ".validate/signals/v20": outside / "signals" / "v20",
    }[link]
    place = campaign / link
    shutil.rmtree(place)
    place.symlink_to(target, target_is_directory=True)
    before = _snapshot(outside)
    for command in ("ingest", "status"):
        _one_line_error(capsys, [command, str(campaign)], f"{place}: ", "symbolic link")
    with pytest.raises(StoreError, match="symbolic link"):
        _load_all(campaign)
    assert _snapshot(outside) == before


def test_a_symlinked_catalog_is_refused(campaign, tmp_path, capsys):
    ingest(campaign)
    catalog = campaign / ".validate" / "catalog.sqlite"
    moved = tmp_path / "catalog.sqlite"
    shutil.move(catalog, moved)
    catalog.symlink_to(moved)
    before = moved.read_bytes()
    _one_line_error(capsys, ["ingest", str(campaign)], f"{catalog}: ", "symbolic link")
    assert moved.read_bytes() == before


def test_orphan_clean_up_removes_only_the_stores_own_files(campaign, tmp_path):
    ingest(campaign)
    signals = campaign / ".validate" / "signals"
    keep = [
        signals / "v20" / "notes.parquet",
        signals / "README.txt",
        signals / "v20" / "v1-abc.parquet",
        campaign / ".validate" / "mine.sqlite",
    ]
    for path in keep:
        path.write_bytes(b"not the store's")
    precious = tmp_path / "precious.parquet"
    precious.write_bytes(b"precious")
    link = signals / "v20" / "v7-0123456789ab-0.parquet"
    link.symlink_to(precious)
    orphans = [
        signals / "v20" / "v9-0123456789ab-0.parquet",
        signals / "v30" / ".tmp-123-v9-0123456789ab-0.parquet",
        campaign / ".validate" / ".catalog-123.sqlite",
    ]
    for path in orphans:
        path.write_bytes(b"left by a killed ingest")
    ingest(campaign)
    assert all(p.is_file() for p in keep)
    assert not any(p.exists() for p in orphans)
    assert precious.read_bytes() == b"precious"
    assert link.is_symlink()  # not the store's: left alone


@pytest.mark.parametrize("run_id", [".", "..", "a/b", ""])
def test_a_run_folder_is_a_direct_child_of_signals(campaign, run_id):
    with pytest.raises(StoreError, match="not a direct child"):
        Store(campaign).run_folder(run_id)


def test_a_symlinked_signal_file_is_refused_on_load(campaign, tmp_path):
    ingest(campaign)
    target = _file(campaign, "v20")
    copy = tmp_path / "copy.parquet"
    shutil.copyfile(target, copy)
    target.unlink()
    target.symlink_to(copy)
    with pytest.raises(StoreError, match="symbolic link"):
        _load_all(campaign)
    assert campaign_status(campaign)[0].state == "damaged"


# --- one clear line for a broken store ------------------------------------------------------


def test_store_folder_that_is_a_file(campaign, capsys):
    (campaign / ".validate").write_text("not a folder")
    for command in ("ingest", "status"):
        _one_line_error(
            capsys, [command, str(campaign)], f"{campaign / '.validate'}: ", "not a folder"
        )
    assert (campaign / ".validate").read_text() == "not a folder"


def test_lock_that_is_a_folder(campaign, capsys):
    ingest(campaign)
    lock = campaign / ".validate" / "lock"
    lock.unlink(missing_ok=True)  # the lock file stays after an ingest
    lock.mkdir()
    for command in ("ingest", "status"):
        _one_line_error(
            capsys,
            [command, str(campaign)],
            f"{campaign / '.validate' / 'lock'}: ",
            "not a regular file",
        )


def test_corrupt_catalog_gives_a_recovery_hint(campaign, capsys):
    ingest(campaign)
    catalog = campaign / ".validate" / "catalog.sqlite"
    catalog.write_bytes(os.urandom(4096))
    hint = "move " + str(campaign / ".validate") + " aside and run `validate ingest"
    for command in ("ingest", "status"):
        _one_line_error(capsys, [command, str(campaign)], f"{catalog}: ", "damaged", hint)
    with pytest.raises(StoreError, match="the raw files are untouched"):
        _load_all(campaign)


@pytest.mark.parametrize("kind", ["FIFO", "directory"])
def test_raw_file_that_is_not_a_regular_file(campaign, kind, capsys):
    path = campaign / "raw" / "run_30.uff"
    path.unlink()
    if kind == "FIFO":
        os.mkfifo(path)
    else:
        path.mkdir()
    with pytest.raises(CampaignError, match=rf"run_30\.uff: .*is a {kind}, not a regular file"):
        ingest(campaign)
    assert [r.state for r in campaign_status(campaign)] == [
        "not_ingested",
        "not_a_file",
        "not_ingested",
    ]
    _one_line_error(capsys, ["ingest", str(campaign)], f"is a {kind}, not a regular file")
