"""Verdicts and exit codes of `validate report`: 0 all compared and passed (or no criteria),
1 a run failed its criteria or could not be compared (0 with --allow-fail), 2 bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _campaigns import model_record, write_campaign
from validate.campaign.results import VERDICTS
from validate.cli import main


@pytest.fixture(scope="module")
def records():
    rng = np.random.default_rng(12)
    good = model_record(30.0, bump_time=1.6, duration=4.0, rng=rng)
    noise = 0.02 * rng.standard_normal(good.size)  # no bump: cannot be compared
    return good, noise


def _campaign(root: Path, records, *, acceptance: str = "", noise_run: bool = False) -> Path:
    good, noise = records
    runs = [{"id": "v30", "nominal": 30, "data": good}]
    if noise_run:
        runs.append({"id": "quiet", "nominal": 30, "data": noise})
    extra = f"\n[acceptance]\n{acceptance}\n" if acceptance else ""
    return write_campaign(root, runs, extra=extra)


def _verdicts(out: Path) -> dict[str, str]:
    table = pd.read_csv(out / "results.csv", keep_default_na=False)
    doc = json.loads((out / "results.json").read_text())
    from_json = {r["run_id"]: r["verdict"] for r in doc["runs"]}
    from_csv = dict(zip(table["run_id"], table["verdict"], strict=True))
    assert from_csv == from_json
    assert set(from_csv.values()) <= set(VERDICTS)
    return from_csv


def test_all_passed_exits_0(tmp_path, records, capsys):
    root = _campaign(tmp_path / "c", records, acceptance="peak_error_max = 0.5")
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert _verdicts(out) == {"v30": "pass"}
    assert "verdicts: 1 pass of 1 runs" in capsys.readouterr().out


def test_no_criteria_exits_0(tmp_path, records):
    root = _campaign(tmp_path / "c", records)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 0
    assert _verdicts(out) == {"v30": "no criteria"}


def test_failed_criteria_exit_1_unless_allowed(tmp_path, records, capsys):
    # |peak error| <= 0 cannot hold for a noisy record
    root = _campaign(tmp_path / "c", records, acceptance="peak_error_max = 0.0")
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    assert _verdicts(out) == {"v30": "fail"}
    text = capsys.readouterr().out
    assert "verdicts: 1 fail of 1 runs (exit 1)" in text
    assert (out / "index.html").is_file()  # the report is written all the same
    assert main(["report", "--quiet", "--allow-fail", "--out", str(out), str(root)]) == 0
    assert "--allow-fail" in capsys.readouterr().out


@pytest.mark.parametrize("acceptance", ["", "peak_error_max = 0.5"])
def test_a_run_that_cannot_be_compared_exits_1(tmp_path, records, acceptance, capsys):
    """Was: verdict "no criteria" and exit 0 although [acceptance] exists."""
    root = _campaign(tmp_path / "c", records, acceptance=acceptance, noise_run=True)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    verdicts = _verdicts(out)
    assert verdicts["quiet"] == "not compared"
    assert verdicts["v30"] == ("pass" if acceptance else "no criteria")
    assert "1 not compared" in capsys.readouterr().out
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "not compared" in html


def test_a_chain_that_fails_on_a_record_is_not_compared(tmp_path, records):
    """Was: exit 2 after the report had already ingested a new version: a low-pass above the
    record's Nyquist frequency passes the manifest check (the rate is not known there)."""
    root = _campaign(tmp_path / "c", records)
    text = (root / "campaign.toml").read_text()
    (root / "campaign.toml").write_text(
        text + '\n[processing]\nchain = [{ step = "lowpass", cutoff = 5000.0 }]\n'
    )
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--out", str(out), str(root)]) == 1
    assert _verdicts(out) == {"v30": "not compared"}
    doc = json.loads((out / "results.json").read_text())
    assert "Nyquist" in doc["runs"][0]["warnings"]


@pytest.mark.parametrize("jobs", ["0", "-3", "x"])
def test_jobs_must_be_positive(tmp_path, records, jobs, capsys):
    root = _campaign(tmp_path / "c", records)
    for command in ("report", "calibrate"):
        with pytest.raises(SystemExit) as exc:
            main([command, "--jobs", jobs, str(root)])
        assert exc.value.code == 2
        assert "expected a whole number >= 1" in capsys.readouterr().err
    assert not (root / ".validate").exists()


def test_report_jobs_runs_in_worker_processes(tmp_path, records, monkeypatch):
    """Was: `--jobs` never reached compare(); the runs went serially."""
    import concurrent.futures

    import validate.campaign.compare as compare_module

    pools: list[int] = []
    real = concurrent.futures.ProcessPoolExecutor

    class Spy(real):  # type: ignore[misc, valid-type]
        def __init__(self, max_workers=None, **kwargs):
            pools.append(max_workers)
            super().__init__(max_workers=max_workers, **kwargs)

    monkeypatch.setattr(compare_module, "ProcessPoolExecutor", Spy)
    good, _ = records
    runs = [{"id": f"v30{k}", "nominal": 30, "data": good} for k in "ab"]
    root = write_campaign(tmp_path / "c", runs)
    out = tmp_path / "out"
    assert main(["report", "--quiet", "--jobs", "2", "--out", str(out), str(root)]) == 0
    assert pools == [2]
    assert _verdicts(out) == {"v30a": "no criteria", "v30b": "no criteria"}
