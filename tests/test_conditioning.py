"""Conditioning invariance: a chain that only adds a resample step (to any rate at least 4x
the low-pass corner) changes no verdict and moves every metric by less than 1 %.

Was: compare_run took window lengths, the onset index and the alignment rate from the raw
record, so `{step = "resample", fs = 1024}` read a measured peak of 0.254 instead of 4.98
(+1955 %), and fs = 256 left the run "not compared"; peaks read off samples at 4x the corner
were 3-4 % low.
"""

from __future__ import annotations

import numpy as np
import pytest

from _campaigns import FS, LOW_BUMP_HEIGHT, model_record, write_campaign
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.manifest import load_manifest
from validate.campaign.simulated import ANALYSIS_FS_MIN
from validate.errors import ManifestError

CORNER = 20.0
CHAIN = '{{ step = "detrend", method = "constant" }}, {{ step = "lowpass", cutoff = {corner} }}'
RATES = [4 * CORNER, 125.0, 300.0, 2 * FS]  # 4x the corner, odd ratios, upsampling

RELATIVE = ("measured_peak", "simulated_peak", "a_w_measured", "a_w_simulated", "vdv_measured")
"""Compared as |b/a - 1| < 1 %."""
SCORES = (
    "peak_error_rel",
    "iso18571",
    "sprague_geers_c",
    "russell_c",
    "correlation",
    "theil_u",
    "nrmse",
)
"""Dimensionless, on a 0..1 scale: compared as |b - a| < 0.01."""


def _manifest(root, chain: str) -> None:
    path = root / "campaign.toml"
    head = path.read_text().split("\n[processing]")[0]
    path.write_text(head + f"\n[processing]\nchain = [{chain}]\n")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    rng = np.random.default_rng(41)
    runs = [
        {
            "id": "v25",
            "nominal": 25,
            "data": model_record(
                25.5, bump_time=1.7, duration=4.5, rng=rng, height=LOW_BUMP_HEIGHT
            ),
            "bump_time": 1.7,  # the trigger: the ISO 18571 rating is assessed
        },
        {
            "id": "v45",
            "nominal": 45,
            "data": model_record(
                39.0, bump_time=2.1, duration=4.5, rng=rng, height=LOW_BUMP_HEIGHT
            ),
            "bump_time": 2.1,
        },
    ]
    extra = "\n[acceptance]\npeak_error_max = 0.02\niso18571_min = 0.9\n"
    root = write_campaign(
        tmp_path_factory.mktemp("cond") / "c", runs, extra=extra, height=LOW_BUMP_HEIGHT
    )
    ingest(root)
    _manifest(root, CHAIN.format(corner=CORNER))
    return root, compare(root)


@pytest.mark.parametrize("rate", RATES)
def test_a_resample_step_changes_no_verdict_and_no_metric(campaign, rate):
    root, base = campaign
    _manifest(root, CHAIN.format(corner=CORNER) + f', {{ step = "resample", fs = {rate} }}')
    resampled = compare(root)
    for a, b in zip(base.runs, resampled.runs, strict=True):
        assert b.compared is not None, b.warnings
        steps = {step.name: step.params for step in b.detected.conditioned.history}
        assert steps["resample"]["fs"] == rate
        assert b.detected.conditioned.fs >= ANALYSIS_FS_MIN
        assert b.verdict == a.verdict
        assert [f.split(" not ")[0].rsplit(" ", 1)[0] for f in b.failures] == [
            f.split(" not ")[0].rsplit(" ", 1)[0] for f in a.failures
        ]  # the same criteria fail
        for key in RELATIVE:
            assert b.row[key] == pytest.approx(a.row[key], rel=0.01), (rate, a.run_id, key)
        for key in SCORES:
            assert b.row[key] == pytest.approx(a.row[key], abs=0.01), (rate, a.run_id, key)
        assert b.row["rmse"] == pytest.approx(a.row["rmse"], abs=0.01 * a.row["measured_peak"])
        # where the bump is in the record (the lag itself is relative to the detected onset,
        # which is picked on the conditioned samples: 12.5 ms apart at 80 Hz)
        assert b.row["bump_time_s"] == pytest.approx(a.row["bump_time_s"], abs=5e-4)


def test_the_base_campaign_has_both_verdicts(campaign):
    """The invariance above is only worth something if the verdicts can differ."""
    _, base = campaign
    assert {r.verdict for r in base.runs} == {"pass", "fail"}


@pytest.mark.parametrize(
    "step",
    ['{ step = "trim", start = 0.0, end = 30.0 }', '{ step = "offset", window = [0.0, 1.0] }'],
)
def test_steps_in_the_records_time_base_are_refused(tmp_path, step):
    """Was: a trim or a windowed offset cut the simulation (which starts window_pre s before
    the bump) at other instants than the record: the pre-rest part was lost or the offset
    taken over the response, silently."""
    record = np.random.default_rng(1).standard_normal(256)
    root = write_campaign(tmp_path / "c", [{"id": "r", "nominal": 30, "data": record}])
    _manifest(root, CHAIN.format(corner=CORNER) + ", " + step)
    with pytest.raises(ManifestError, match="record's own time base"):
        load_manifest(root)
    _manifest(root, CHAIN.format(corner=CORNER) + ', { step = "offset" }')  # whole signal: fine
    assert load_manifest(root).processing["chain"][-1] == {"step": "offset"}
