"""Benchmark: the input-uncertainty propagation (5 inputs) against the comparison it belongs to,
on two 8-run campaigns.

Run as ``python benchmarks/bench_uncertainty.py``. Campaigns: the bundled example (8 runs at
2048 Hz, the full car configured, so each run's comparison includes the full-car speed fit)
and the calibration tests' synthetic one (8 runs at 2048 Hz, quarter car only: a cheaper
comparison, so a harder ratio). Five inputs are declared, normal: m_s, k_s, b_s, k_t at 5 %
and the bump height at 2 mm. Timed in the same process: the runs' comparison
(:func:`validate.campaign.compare.compare_runs`) and the propagation
(:func:`validate.campaign.input_uncertainty.input_uncertainty`, both methods of V&V 20
section 4). Aim: the propagation under a third of the comparison's own time.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_calibrate import synthetic_campaign
from validate.campaign import ingest, load_manifest
from validate.campaign.compare import _speed_groups, compare_runs, ingested_runs
from validate.campaign.input_uncertainty import input_uncertainty
from validate.campaign.uncertainty_spec import DeclaredUncertainty, UncertaintySpec

AIM = 1.0 / 3.0
SPEC = UncertaintySpec(
    parameters=(
        DeclaredUncertainty(name="sprung_mass", relative=0.05),
        DeclaredUncertainty(name="suspension_stiffness", relative=0.05),
        DeclaredUncertainty(name="suspension_damping", relative=0.05),
        DeclaredUncertainty(name="tire_stiffness", relative=0.05),
        DeclaredUncertainty(name="height", u=0.002),
    )
)


def bench(name: str, root: Path) -> float:
    """Compare, propagate, print both times; return their ratio."""
    manifest = replace(load_manifest(root), uncertainty=SPEC)
    tasks, _ = ingested_runs(manifest)
    t0 = time.perf_counter()
    runs = compare_runs(manifest, tasks)
    t1 = time.perf_counter()
    result = input_uncertainty(manifest, runs, _speed_groups(runs))
    t2 = time.perf_counter()
    assert result is not None
    compare_s, propagate_s = t1 - t0, t2 - t1
    ratio = propagate_s / compare_s
    print(
        f"{name}: {len(runs)} runs compared in {compare_s:.2f} s; {len(result.inputs)} inputs "
        f"propagated in {propagate_s:.2f} s ({result.samples} Sobol' points + "
        f"{2 * len(result.inputs) + 1} for the sensitivities, one simulation per run each): "
        f"ratio {ratio:.2f} (aim < {AIM:.2f})"
    )
    for speed, p in result.groups.items():
        print(
            f"    S at {speed:g} km/h = {p.nominal:.3f} m/s^2: u_input {p.u_input:.3f} "
            f"(first order {p.u_first_order:.3f})"
        )
    return ratio


def main() -> int:
    example = Path(__file__).resolve().parents[1] / "src" / "validate" / "examples" / "xuv500"
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "example"
        shutil.copytree(example, root)
        ingest(root)
        ratios = [bench("example campaign (with the full car)", root)]
        synthetic = synthetic_campaign(
            Path(tmp) / "synthetic", [20, 25, 30, 35, 40, 45, 50, 55], seed=8, fs=2048.0
        )
        ratios.append(bench("synthetic campaign (quarter car only)", synthetic))
    met = all(r < AIM for r in ratios)
    print(f"aim {'met' if met else 'MISSED'}: ratios {', '.join(f'{r:.2f}' for r in ratios)}")
    return 0 if met else 1


if __name__ == "__main__":
    raise SystemExit(main())
