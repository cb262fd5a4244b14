"""The example campaign's criteria can reject a wrong model (issue 19: with the old criteria
k_s x 1.5 passed all 8 runs and b_s x 0.5 passed 7 of 8).

Two of the eight runs (the slowest and the fastest) keep the test short; all numbers come from
``compare`` on the shipped SYNTHETIC records."""

from __future__ import annotations

import re
import shutil
from importlib.resources import as_file, files
from pathlib import Path

import pytest

from validate.campaign import ingest
from validate.campaign.compare import compare

KEEP_RUNS = ("v20a", "v50b")


def _example(root: Path, key: str | None = None, factor: float = 1.0) -> Path:
    with as_file(files("validate") / "examples" / "xuv500") as source:
        shutil.copytree(source, root, ignore=shutil.ignore_patterns(".validate"))
    manifest = root / "campaign.toml"
    head, *runs = manifest.read_text(encoding="utf-8").split("[[runs]]\n")
    kept = [run for run in runs if any(f'id = "{k}"' in run for k in KEEP_RUNS)]
    if key is not None:
        line = re.search(rf"^{key} = ([0-9.]+)", head, re.M)
        assert line is not None
        head = head.replace(line.group(0), f"{key} = {float(line.group(1)) * factor!r}")
    manifest.write_text(head + "".join(f"[[runs]]\n{run}" for run in kept), encoding="utf-8")
    ingest(root)
    return root


@pytest.mark.parametrize(
    ("key", "factor", "failing"),
    [
        (None, 1.0, 0),
        ("suspension_stiffness", 1.5, len(KEEP_RUNS)),
        ("suspension_damping", 0.5, len(KEEP_RUNS)),
    ],
)
@pytest.mark.slow
def test_the_criteria_reject_a_wrong_model(tmp_path, key, factor, failing):
    result = compare(_example(tmp_path / "c", key, factor))
    assert len(result.runs) == len(KEEP_RUNS)
    failed = [r.run_id for r in result.runs if r.failures]
    assert len(failed) == failing, [(r.run_id, r.failures) for r in result.runs]
    # the linear tire leaves the road on the 50 mm bump at every speed: outside its validity
    assert {r.verdict for r in result.runs} == {"outside_validity"}


def test_without_the_full_car_no_speed_comes_from_axle_hits_the_fit_cannot_time(tmp_path):
    """Was: without [full_car], the speed from the rear-axle delay (a fit of two copies of
    the quarter car's response) was used at the strut top of the example's full car, where
    the rear hit arrives through the body: 18.4 +- 0.14 km/h for a truth of 20.1, 46.9 +- 1.5
    for 39.1, and four more 2-15 % off. Every one of them explains less of the window than
    it leaves unexplained: none is used now (the nominal speed is, with a warning)."""
    root = tmp_path / "c"
    with as_file(files("validate") / "examples" / "xuv500") as source:
        shutil.copytree(source, root, ignore=shutil.ignore_patterns(".validate"))
    manifest = root / "campaign.toml"
    text = manifest.read_text(encoding="utf-8")
    head, tail = text.split("[full_car]", 1)
    manifest.write_text(head + "[sensor]" + tail.split("[sensor]", 1)[1], encoding="utf-8")
    ingest(root)
    runs = compare(root).runs
    assert len(runs) == 8
    for run in runs:
        assert run.speed_measured_kmh is None and run.speed_used_kmh == run.speed_kmh
        assert any("rear-axle hit is not seen" in w for w in run.warnings)
