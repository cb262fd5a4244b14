"""Threads for the compiled kernels that release the GIL (numba's ``nogil``): how many, and
a map over them. Standard library only."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

__all__ = ["in_threads", "workers"]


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
