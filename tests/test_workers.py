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
