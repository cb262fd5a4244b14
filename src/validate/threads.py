"""Threads for the compiled kernels that release the GIL (numba's ``nogil``): how many, a map
over them, how to cut work among them, and the compilation of such a kernel. Standard library
only (numba is imported by :func:`compiled` when it is called)."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

__all__ = ["compiled", "in_threads", "ranges", "workers"]


def workers() -> int:
    """The CPUs this process may use, at most 8."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(8, cpus or 1))


def in_threads(task: Callable[[int], Any], count: int) -> list[Any]:
    """``[task(k) for k in range(count)]``, in threads when more than one."""
    if count == 1:
        return [task(0)]
    with ThreadPoolExecutor(max_workers=count) as pool:
        return list(pool.map(task, range(count)))


def ranges(size: int, least: int) -> list[tuple[int, int]]:
    """``0 .. size`` cut into one ``(start, stop)`` range per thread (:func:`workers`), each
    of at least ``least`` (one range when ``size`` is smaller)."""
    count = max(1, min(workers(), size // max(1, least)))
    bounds = [size * k // count for k in range(count + 1)]
    return list(itertools.pairwise(bounds))


def compiled(function: Callable[..., Any]) -> Any:
    """``numba.njit(cache=True, nogil=True)(function)``: a loop that runs in these threads
    without the GIL, cached beside its module. numba is imported here, at the first kernel a
    caller asks for (an ingest of small or evenly sampled files never loads it)."""
    import numba

    return numba.njit(cache=True, nogil=True)(function)
