"""The worker processes of ``--jobs``: forked from a server that imported the comparison once.

A spawned worker imports numpy, scipy, pandas, pyarrow and numba before its first run (~2 s of
CPU each on 2 cores: scipy.stats alone, which scipy.signal loads, is 0.5 s), which is what kept
``--jobs 2`` from paying off on a campaign of a few dozen runs. Where the platform has it
(Linux, macOS), the workers come from a *fork server* (:mod:`multiprocessing.forkserver`): a
fresh interpreter, started with one BLAS thread, that imports :data:`WORKER_MODULES` once,
freezes its garbage collector's view of them (:data:`FREEZE_MODULE`) and forks each worker
with all of it loaded. It starts no threads before it forks (unlike the
calling process, whose pyarrow or BLAS may run threads: a fork of that could deadlock, which is
why the workers are never forked from the caller). The command line starts it at the beginning
of a command (:func:`start_early`), so its import runs beside the caller's own. Elsewhere
(Windows) the workers are spawned.

This module imports only the standard library: the command line uses it before it imports
anything heavy.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import importlib
import multiprocessing
import multiprocessing.forkserver
import multiprocessing.resource_tracker
import os
import signal
import threading
from collections.abc import Iterator
from multiprocessing.context import BaseContext
from types import FrameType
from typing import Any

__all__ = [
    "FIRST_MODULE",
    "FREEZE_MODULE",
    "RENDER_MODULES",
    "WORKER_MODULES",
    "ByName",
    "check_interrupt",
    "freeze_imported",
    "interrupted",
    "interrupts_held",
    "notice_interrupts",
    "one_blas_thread",
    "preload",
    "single_threaded_children",
    "start_early",
    "worker_context",
    "workers_draw",
]

WORKER_MODULES = ("validate.campaign.compare",)
"""What a worker needs imported before its first run (the comparison of a run)."""

RENDER_MODULES = ("validate.report.render",)
"""What a worker needs besides, when it draws the report sections of the runs it compared."""


def workers_draw(jobs: int) -> bool:
    """Whether the ``jobs - 1`` workers of ``--jobs`` draw the report sections of the runs
    they compared (:data:`RENDER_MODULES` then in their preload), or this process draws every
    run's section as its comparison arrives: with one worker (``jobs=2``) this process draws
    them all. A section is about a sixth of a run's work, and the report's import (~0.5 s,
    matplotlib) is the largest part of what a worker would import for it: this process
    imports it anyway, for the campaign's figures. Measured on 2 cores, the 40 runs of
    ``benchmarks/bench_parallel.py``, 4 alternated pairs: the fork server's CPU 2.0-2.6 s
    without, 1.6-2.0 s with; the CPU that ``--jobs 2`` spends beyond ``--jobs 1``, median
    3.4 s without, 2.2 s with. With two workers or more, this
    process drawing every section would become the one that finishes last, so each process
    draws the sections of its own runs."""
    return jobs > 2


FIRST_MODULE = "validate.fork_server_first"
"""Imported first by the fork server: it and its workers ignore Ctrl-C, which the command that
started them handles (:mod:`validate.fork_server_first`)."""

FREEZE_MODULE = "validate.fork_server"
"""Imported last by the fork server: freezes what the server imported (:mod:`validate.
fork_server`), so that a worker's garbage collector does not copy those pages."""


@dataclasses.dataclass(frozen=True)
class ByName:
    """``getattr(import_module(module), name)(*args, *more)``, imported where it is called: a
    function that a worker process receives without the caller importing its module."""

    module: str
    name: str
    args: tuple[Any, ...] = ()

    def __call__(self, *more: Any) -> Any:
        return getattr(importlib.import_module(self.module), self.name)(*self.args, *more)


_INTERRUPTED = threading.Event()


_COMPILER_PACKAGES = ("numba", "llvmlite")
"""Where an interrupt waits for the next :func:`check_interrupt`: KeyboardInterrupt raised in
numba's code (which loads and links kernels through LLVM, and gets called back by it through
ctypes) was seen dropped by ctypes (a report that ran on to its end and exited 0) and, once,
to leave LLVM's state broken (``free(): double free`` at exit)."""


def notice_interrupts() -> None:
    """Ctrl-C raises KeyboardInterrupt, as Python's own handler does, except inside numba or
    llvmlite (:data:`_COMPILER_PACKAGES`): there it is remembered and raised by the next
    :func:`check_interrupt`, between runs or when the command ends. For the command line's
    process (its workers ignore Ctrl-C: :data:`FIRST_MODULE`)."""
    signal.signal(signal.SIGINT, _interrupt)


def _interrupt(_signum: int, frame: FrameType | None) -> None:
    _INTERRUPTED.set()
    while frame is not None:
        parts = frame.f_code.co_filename.replace("\\", "/").split("/")
        if any(package in parts for package in _COMPILER_PACKAGES):
            return  # raised at the next check_interrupt
        frame = frame.f_back
    raise KeyboardInterrupt


def interrupted() -> bool:
    """Ctrl-C was pressed (:func:`notice_interrupts`)."""
    return _INTERRUPTED.is_set()


def check_interrupt() -> None:
    """Raise KeyboardInterrupt when Ctrl-C was pressed (:func:`notice_interrupts`), whatever
    became of the first one: called between runs, and when a command ends."""
    if _INTERRUPTED.is_set():
        raise KeyboardInterrupt


THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> None:
    """Give this process one BLAS/OpenMP thread, as its workers have, unless the environment
    sets a count (call it before numpy is imported): the command line's own comparisons, and
    so a report's numbers, are then the workers' to the last bit, whichever process compared
    a run and whatever the machine's core count (a threaded BLAS sums in another order, which
    moves the last digits of the free-decay modes fit; the models' matrices are too small for
    threads to pay)."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def freeze_imported() -> None:
    """Leave every object alive now out of the garbage collector's scans (:func:`gc.freeze`)
    until the command ends (:func:`validate.cli.main` calls :func:`gc.unfreeze`): called by a
    command once the comparison and the report are imported, so that a full collection walks
    what the runs and the report made, not the ~180 000 objects of numpy, scipy, pandas,
    numba and matplotlib, as in the workers (:data:`FREEZE_MODULE`). Measured on a 40-run
    ``report --jobs 1``: the command's collections 0.49-0.55 s without, 0.26-0.37 s with."""
    gc.freeze()


def _noted_interrupts() -> Iterator[None]:
    """:func:`interrupts_held` without signal masks: SIGINT only noted inside the block (the
    main thread's handler), KeyboardInterrupt raised at its end when one came; elsewhere than
    in the main thread the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: came.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if came:
        _INTERRUPTED.set()
        raise KeyboardInterrupt


@contextlib.contextmanager
def single_threaded_children() -> Iterator[None]:
    """Set the BLAS/OpenMP thread counts to 1 for processes started inside the block (one
    BLAS thread per worker, or the workers' thread pools fight over the cores: measured, 3x the
    CPU time)."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def preload(*, render: bool = False, extra: tuple[str, ...] = ()) -> list[str]:
    """What the fork server imports before it forks a worker: first :data:`FIRST_MODULE`, then
    :data:`WORKER_MODULES`, with ``render`` :data:`RENDER_MODULES`, then ``extra`` (a Dask
    worker's ``distributed``), and last :data:`FREEZE_MODULE`. Only the process that starts
    the server sets it (the server runs once per process): every start goes here."""
    modules = [*WORKER_MODULES, *(RENDER_MODULES if render else ()), *extra]
    return [FIRST_MODULE, *modules, FREEZE_MODULE]


def worker_context(*, render: bool = False) -> BaseContext:
    """The fork server's context, its preload set to :data:`WORKER_MODULES` (and
    :data:`RENDER_MODULES` with ``render``: the preload of a server started later; spawn
    where there is no fork server)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(preload(render=render))
    return context


def start_early(*, render: bool = False) -> None:
    """Start the fork server now, with one BLAS thread, so that its import of
    :data:`WORKER_MODULES` (and :data:`RENDER_MODULES` with ``render``: the command draws a
    report, whose run sections the workers draw) runs while the caller does its own work (a
    no-op where workers are spawned, or when the server runs already)."""
    if worker_context(render=render).get_start_method() != "forkserver":
        return
    with single_threaded_children():
        # first, for its own start unblocks SIGINT (it blocks it while it starts its process)
        multiprocessing.resource_tracker.ensure_running()
        with interrupts_held():
            multiprocessing.forkserver.ensure_running()


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Block SIGINT in this thread inside the block (files renamed into place together:
    :func:`validate.campaign.outputs.write_files`; a no-op where there are no signal masks).
    A process started in it (the fork server) starts with SIGINT blocked until
    :data:`FIRST_MODULE` ignores it and unblocks it:
    a Ctrl-C while the server's interpreter imported :mod:`multiprocessing`, before its first
    module, printed that import's traceback (seen in CI). An interrupt that arrives here meanwhile
    is delivered to this process at the block's end."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: Ctrl-C noted, raised at the end
        yield from _noted_interrupts()
        return
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
