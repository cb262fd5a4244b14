"""`validate demo` end to end, `validate report`, and the example generator's determinism."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from _campaigns import LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign.results import RESULT_COLUMNS
from validate.cli import main

ROOT = Path(__file__).resolve().parents[1]


class _Ids(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        self.ids.update(v for k, v in attrs if k == "id" and v)


@pytest.mark.slow
def test_demo_runs_the_whole_pipeline(tmp_path, capsys, pool_sizes):
    """``validate demo`` as the README's first command runs it; its default ``--jobs 2``
    reaches a worker pool (this process and one worker: tests/test_jobs_everywhere.py covers
    the other commands with --jobs)."""
    out = tmp_path / "demo"
    shipped = ROOT / "src" / "validate" / "examples" / "xuv500"
    before = _digest(shipped)
    assert main(["demo", "--quiet", "--out", str(out)]) == 0
    assert pool_sizes == [1]
    text = capsys.readouterr().out
    index = out / "report" / "index.html"
    assert f"report: {index}" in text
    assert "SYNTHETIC" in text
    html = index.read_text(encoding="utf-8")
    assert "SYNTHETIC" in html
    assert html.count("bump met at (s in the raw record)") == 8
    parser = _Ids()
    parser.feed(html)
    table = pd.read_csv(out / "report" / "results.csv")
    assert list(table.columns) == list(RESULT_COLUMNS)
    assert len(table) == 8
    assert table["measured_peak"].notna().all()
    # the example's speeds are a few percent off nominal; the full-car fit finds them
    assert ((table["speed_measured_kmh"] / table["speed_kmh"] - 1).abs() < 0.15).all()
    # with a standard uncertainty from the fit's curvature (noise only: a lower bound)
    u = table["speed_measured_u_kmh"]
    assert (u > 0).all() and (u < 0.15 * table["speed_kmh"]).all(), u.tolist()
    doc = json.loads((out / "report" / "results.json").read_text())
    assert [r["run_id"] for r in doc["runs"]] == table["run_id"].tolist()
    for run_id in table["run_id"]:
        assert any(run_id in i for i in parser.ids), run_id
        assert any(line.startswith(run_id + " ") for line in text.splitlines())
    # the copy is ingested, the packaged example is untouched
    assert (out / "campaign" / ".validate" / "catalog.sqlite").is_file()
    assert _digest(shipped) == before
    assert not (shipped / ".validate").exists()


def test_demo_refuses_a_non_empty_folder(tmp_path, capsys):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("mine")
    assert main(["demo", "--out", str(tmp_path / "x")]) == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert (tmp_path / "x" / "keep.txt").read_text() == "mine"


def test_report_command(tmp_path, capsys, monkeypatch):
    rng = np.random.default_rng(3)
    runs = [
        {
            "id": f"r{k}",
            "nominal": v,
            "data": model_record(
                v, bump_time=2.0 + 0.3 * k, duration=5.0, rng=rng, height=LOW_BUMP_HEIGHT
            ),
        }
        for k, v in enumerate((20, 40))
    ]
    root = write_campaign(tmp_path / "camp", runs, height=LOW_BUMP_HEIGHT)
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--quiet", str(root)]) == 0  # ingests first
    index = tmp_path / "reports" / "synthetic" / "index.html"
    assert f"report: {Path('reports') / 'synthetic' / 'index.html'}" in capsys.readouterr().out
    assert index.is_file() and (index.parent / "results.json").is_file()


def _digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.mark.slow
def test_example_generator_is_deterministic(tmp_path):
    """The tool writes, byte for byte, the example that an earlier run of it wrote and that
    the package ships."""
    tool = ROOT / "tools" / "make_example_campaign.py"
    subprocess.run([sys.executable, str(tool), str(tmp_path / "a")], check=True)
    first = _digest(tmp_path / "a")
    assert len(first) == 9  # campaign.toml and eight raw files
    shipped = ROOT / "src" / "validate" / "examples" / "xuv500"
    generated = {
        k: v
        for k, v in _digest(shipped).items()
        if not k.startswith(".validate") and k != "README.md"  # the README is written by hand
    }
    assert generated == first
