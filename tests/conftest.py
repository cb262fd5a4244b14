"""Shared fixtures: a small synthetic campaign folder written by the tests."""

from __future__ import annotations

import os

# one BLAS/OpenMP thread per test process: pytest runs one worker per core (pytest-xdist), and
# threaded BLAS on top of that oversubscribes the cores (set before numpy is imported)
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

from pathlib import Path

import numpy as np
import pytest

from _files import nvgate_text, uff58_dict, write_text, write_uff


@pytest.fixture(autouse=True)
def _no_interrupt_left_behind():
    """No test leaves this process marked interrupted (:func:`validate.workers.interrupted`):
    every later comparison in it would stop with KeyboardInterrupt (seen: a CI worker lost,
    and the tests it had not run yet, to a flag a test had set)."""
    yield
    from validate import workers

    if workers.interrupted():
        workers._INTERRUPTED.clear()
        pytest.fail("the test left the process marked interrupted")


MANIFEST_HEAD = """\
[campaign]
name = "test-campaign"
title = "Synthetic test campaign"

[vehicle]
sprung_mass = 378.25
unsprung_mass = 38.42
suspension_stiffness = 14900.0
suspension_damping = 475.0
tire_stiffness = 150000.0

[road]
type = "half_sine_bump"
height = 0.05
length = 0.4
"""

RUNS = """
[[runs]]
id = "v20"
speed_kmh = 20.0
file = "raw/run_20.txt"
channel = "Input 1"

[[runs]]
id = "v30"
speed_kmh = 30.0
file = "raw/run_30.uff"

[[runs]]
id = "v40"
speed_kmh = 40
file = "raw/run_40.csv"
"""


def make_campaign(root: Path, runs: str = RUNS) -> Path:
    """Write a campaign with an NVGate (two tracks), a UFF 58 and a CSV run."""
    raw = root / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(11)
    a, b = rng.normal(0, 0.2, 2048), rng.normal(0, 0.2, 2048)
    write_text(raw / "run_20.txt", nvgate_text([a, b], fs=2048.0, eol="\r\n"))
    write_uff(raw / "run_30.uff", [uff58_dict(rng.normal(0, 1, 1024), fs=1024.0)])
    t = np.arange(512) / 512.0
    (raw / "run_40.csv").write_text(
        "time [s];acc [m/s^2]\n"
        + "".join(
            f"{ti:.6f};{v:.6f}\n".replace(".", ",") for ti, v in zip(t, np.sin(8 * t), strict=True)
        )
    )
    (root / "campaign.toml").write_text(MANIFEST_HEAD + runs, encoding="utf-8")
    return root


@pytest.fixture
def campaign(tmp_path: Path) -> Path:
    return make_campaign(tmp_path / "campaign")


@pytest.fixture
def pool_sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The worker count of every process pool that validate opens during the test, in order
    (its executors' ``ProcessPoolExecutor`` replaced by one that records it)."""
    import concurrent.futures

    import validate.campaign.executors as executors

    sizes: list[int] = []
    real = concurrent.futures.ProcessPoolExecutor

    class Recorded(real):  # type: ignore[misc, valid-type]
        def __init__(self, max_workers=None, **kwargs):
            sizes.append(max_workers)
            super().__init__(max_workers=max_workers, **kwargs)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", Recorded)
    return sizes


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the modules that hold a test marked ``slow`` (several seconds: processes started,
    kill -9, Ctrl-C, Chromium) first, each module's tests together and in their order.

    pytest-xdist's ``worksteal`` gives each worker a contiguous half of this list and lets an
    idle worker take the back half of another's queue: with the long tests at the front, the
    workers end on short tests together, instead of one of them finishing a long one alone
    (measured before: the two Ctrl-C tests, which sat in the middle of the list, ran last, 10 s
    with one core idle). A module's tests stay together so that its module-scoped fixtures
    are built once per worker."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)
