"""The workers of --jobs come from a fork server that imported the comparison once."""

from __future__ import annotations

import gc
import os
import sys
from concurrent.futures import ProcessPoolExecutor

from validate.workers import WORKER_MODULES, single_threaded_children, worker_context


def _loaded(name: str) -> bool:
    return name in sys.modules


def _environment(name: str) -> str | None:
    return os.environ.get(name)


def test_a_worker_starts_with_the_comparison_imported_and_one_blas_thread():
    context = worker_context()
    assert context.get_start_method() == ("spawn" if sys.platform == "win32" else "forkserver")
    with single_threaded_children(), ProcessPoolExecutor(1, mp_context=context) as pool:
        # this module imports no comparison: only the server's preload can have loaded it
        assert pool.submit(_loaded, WORKER_MODULES[0]).result()
        assert pool.submit(_environment, "OPENBLAS_NUM_THREADS").result() == "1"
        assert pool.submit(os.getpid).result() != os.getpid()
        assert pool.submit(gc.get_freeze_count).result() > 10_000  # the server froze its heap


def test_a_command_freezes_its_imports_while_it_compares_and_unfreezes_them_at_its_end(
    tmp_path, monkeypatch
):
    import numpy as np

    import validate.campaign.compare as compare_module
    from _campaigns import model_record, write_campaign
    from validate.cli import main
    from validate.errors import CampaignError

    data = model_record(30.0, bump_time=1.0, duration=3.0, rng=np.random.default_rng(0))
    root = write_campaign(tmp_path / "c", [{"id": "r1", "nominal": 30, "data": data}])
    frozen = []

    def prepare(campaign):  # where the comparison starts: stop there
        frozen.append(gc.get_freeze_count())
        raise CampaignError(f"{campaign}: stopped by the test")

    monkeypatch.setattr(compare_module, "prepare", prepare)
    assert main(["report", str(root), "--quiet", "--out", str(tmp_path / "report")]) == 2
    assert frozen[0] > 10_000  # the command's imports (numpy, scipy, pandas, the report's)
    assert gc.get_freeze_count() == 0  # and unfrozen when the command ended, though it failed
