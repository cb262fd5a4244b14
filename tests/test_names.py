"""Campaign names and run ids (issue 12, items 12 and 13): checked as a whole (``fullmatch``,
no trailing newline), no id of dots only (``.`` and ``..`` named folders of the store
itself), and both at most :data:`validate.limits.MAX_NAME_LENGTH` characters (a
5000-character id failed deep in ingest with "File name too long", without the run)."""

from __future__ import annotations

import pytest

from conftest import MANIFEST_HEAD, RUNS
from validate.campaign import load_manifest
from validate.cli import main
from validate.errors import ManifestError
from validate.limits import MAX_NAME_LENGTH


def _write(campaign, text: str):
    path = campaign / "campaign.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _refused(capsys, campaign, *needles: str) -> str:
    rc = main(["ingest", str(campaign)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1, err
    assert str(campaign / "campaign.toml") in err
    for needle in needles:
        assert needle in err, (needle, err)
    with pytest.raises(ManifestError):
        load_manifest(campaign)
    assert not (campaign / ".validate").exists()  # refused before anything is written
    return err


@pytest.mark.parametrize("name", ["mini\\n", "mini\\r\\n", "\\nmini", "mini\\u0000"])
def test_campaign_name_with_a_line_end_is_refused(campaign, capsys, name):
    _write(campaign, MANIFEST_HEAD.replace('"test-campaign"', f'"{name}"') + RUNS)
    _refused(capsys, campaign, "[campaign]: name ", "must match [a-z0-9_-]+")


@pytest.mark.parametrize("run_id", ["v20\\n", "v20\\r", "\\nv20", "v 20"])
def test_run_id_with_a_line_end_is_refused(campaign, capsys, run_id):
    _write(campaign, MANIFEST_HEAD + RUNS.replace('id = "v20"', f'id = "{run_id}"'))
    err = _refused(capsys, campaign, "[[runs]] #1 (id ", "must match [A-Za-z0-9_.-]+")
    assert "\\n" in err or "\\r" in err or " " in err


@pytest.mark.parametrize("run_id", [".", "..", "...", "...."])
def test_run_id_of_dots_only_is_refused(campaign, capsys, run_id):
    _write(campaign, MANIFEST_HEAD + RUNS.replace('id = "v20"', f'id = "{run_id}"'))
    _refused(capsys, campaign, f"[[runs]] #1 (id '{run_id}')", "only dots")


@pytest.mark.parametrize("run_id", ["v20.a", "a..b", ".hidden", "v20.", "_", "-"])
def test_run_ids_with_some_dots_are_fine(campaign, run_id):
    _write(campaign, MANIFEST_HEAD + RUNS.replace('id = "v20"', f'id = "{run_id}"'))
    assert load_manifest(campaign).runs[0].id == run_id


def test_a_5000_character_run_id_is_refused_naming_the_run(campaign, capsys):
    long_id = "v" * 5000
    _write(campaign, MANIFEST_HEAD + RUNS.replace('id = "v30"', f'id = "{long_id}"'))
    err = _refused(
        capsys,
        campaign,
        "[[runs]] #2 (id 'vvvv",
        f"id has 5000 characters, more than the limit of {MAX_NAME_LENGTH}",
    )
    assert len(err) < 400  # the id itself is cut in the message


def test_name_and_id_length_limit(campaign, capsys):
    at_limit = "a" * MAX_NAME_LENGTH
    _write(
        campaign,
        MANIFEST_HEAD.replace('"test-campaign"', f'"{at_limit}"')
        + RUNS.replace('id = "v20"', f'id = "{at_limit}"'),
    )
    manifest = load_manifest(campaign)
    assert manifest.name == at_limit and manifest.runs[0].id == at_limit
    _write(campaign, MANIFEST_HEAD.replace('"test-campaign"', f'"{at_limit}b"') + RUNS)
    _refused(capsys, campaign, "[campaign]: name", "65 characters, more than the limit of 64")
