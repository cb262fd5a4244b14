"""Every command that takes --jobs hands it to a worker pool: the class of the bug where
`--jobs` was parsed and never passed on (issue 16). The commands are found in the parser, so a
new command with --jobs fails here until it is covered."""

from __future__ import annotations

import argparse
import shutil
from importlib.resources import as_file, files
from pathlib import Path

import pytest

from validate.cli import _parser, main


def _commands_with_jobs() -> set[str]:
    parser = _parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return {
        name
        for name, p in sub.choices.items()
        if any("--jobs" in a.option_strings for a in p._actions)
    }


@pytest.fixture(scope="module")
def example(tmp_path_factory) -> Path:
    """The bundled example campaign (it declares input uncertainty), copied with two of its
    runs (a worker pool is used as with eight), and ingested."""
    root = tmp_path_factory.mktemp("example") / "campaign"
    with as_file(files("validate") / "examples" / "xuv500") as source:
        shutil.copytree(source, root, ignore=shutil.ignore_patterns(".validate"))
    manifest = root / "campaign.toml"
    head, *runs = manifest.read_text(encoding="utf-8").split("\n[[runs]]")
    assert len(runs) == 8
    manifest.write_text("\n[[runs]]".join([head, *runs[:2]]), encoding="utf-8")
    assert main(["ingest", "--quiet", str(root)]) == 0
    return root


def _argv(command: str, root: Path, out: Path) -> list[str]:
    return {
        "report": ["report", "--quiet", "--allow-fail", "--out", str(out), str(root)],
        "calibrate": ["calibrate", "--quiet", "--max-nfev", "2", str(root)],
        "uncertainty": ["uncertainty", "--quiet", str(root)],
    }[command]


COVERED_ELSEWHERE = {"demo": "tests/test_demo.py::test_demo_runs_the_whole_pipeline"}
"""Commands whose --jobs another test checks: the demo's (its default, 2), by the test that
runs the whole demo once anyway."""


def test_every_command_with_jobs_is_covered():
    assert _commands_with_jobs() == {"report", "calibrate", "uncertainty", *COVERED_ELSEWHERE}


@pytest.mark.parametrize("command", sorted({"report", "calibrate", "uncertainty"}))
@pytest.mark.slow
def test_jobs_reaches_a_worker_pool(command, example, tmp_path, pool_sizes):
    pools = pool_sizes
    argv = _argv(command, example, tmp_path / "out")
    code = main([*argv[:1], "--jobs", "2", *argv[1:]])
    assert code in (0, 1)  # ran (the example's verdicts may fail their criteria)
    assert pools and all(n == 1 for n in pools)  # --jobs 2: this process and one worker
