"""Where the per-run comparisons run: this process with local worker processes, or a Dask
cluster.

:func:`shared_results` and :func:`dask_results` take a worker function (importable by name,
so that a worker process can unpickle it) and one tuple of arguments per task, submit every
task at once and yield ``(index, result)`` as each task completes: a progress bar moves with
the work, and a caller can finish a campaign as soon as its own runs are done while the
workers go on with the next. Locally, ``--jobs N`` is this process and ``N - 1`` workers
(:func:`worker_pool`): this process has its imports done while the workers start, so it
computes too (:func:`shared_results`). The serial case (this process alone, no pickling)
stays with the caller, which has the objects at hand.

Dask (the ``distributed`` package, the optional extra ``validate[dask]``) is imported only in
:func:`connect` and :func:`dask_results`, i.e. only when a scheduler is asked for: ``validate
--help`` and every other command never load it.
"""

from __future__ import annotations

import contextlib
import queue
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, TypeVar

from validate._version import __version__
from validate.errors import ClusterError
from validate.workers import (
    check_interrupt,
    single_threaded_children,
    start_early,
    worker_context,
)

__all__ = ["RETRIES", "connect", "dask_results", "shared_results", "worker_pool"]

T = TypeVar("T")

RETRIES = 2
"""How many times Dask runs a task again after it raised (``Client.submit(retries=...)``): a
worker reading a campaign over a network file system may meet a passing ``OSError``. A task
whose worker died under it (killed, out of memory) is run again on another worker by the
scheduler itself, up to ``distributed.scheduler.allowed-failures`` times (3 by default); after
that it fails with :class:`ClusterError`."""


@contextlib.contextmanager
def worker_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """The ``jobs - 1`` worker processes that compute beside this process
    (:func:`shared_results`: ``jobs`` processes in all), for several calls in a row (each
    worker started once, its imports and caches kept), shut down at the end of the block.

    Raises
    ------
    ValueError
        When ``jobs < 2`` (one process is this one alone: no pool).
    """
    if jobs < 2:
        msg = f"a worker pool is for jobs >= 2, found {jobs}"
        raise ValueError(msg)
    # forked from the fork server (validate.workers), never from this process, which may hold
    # threads (BLAS, pyarrow); spawned where there is no fork server
    context = worker_context()
    start_early()  # with Ctrl-C held while it starts, if the command line has not started it
    with single_threaded_children():
        pool = ProcessPoolExecutor(
            max_workers=jobs - 1, mp_context=context, initializer=_leave_interrupts_to_the_caller
        )
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


def _leave_interrupts_to_the_caller() -> None:
    """A worker ignores Ctrl-C (SIGINT, which the terminal sends to the whole process group):
    the command that started it stops it (:func:`_stop`), and the worker prints no
    traceback of its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop(pool: ProcessPoolExecutor) -> None:
    """End the workers now: the command was interrupted or failed, and their runs are not
    wanted. Waiting for them instead could wait for ever: an interrupt that lands while the
    pool's own thread hands work over can leave that thread waiting for a result that never
    comes (seen: 1 Ctrl-C in 14 hung ``report --jobs 2``)."""
    # the pool's own table of its workers, which a submit in another thread may still add to
    # until the shutdown (a worker started then, missed, kept the command waiting at exit)
    processes = getattr(pool, "_processes", None) or {}
    manager = getattr(pool, "_executor_manager_thread", None)
    previous = threading.excepthook

    def quiet(args: Any) -> None:  # the pool's thread may trip over the pipes closed below
        if args.thread is not manager:
            previous(args)

    threading.excepthook = quiet
    pool.shutdown(wait=False, cancel_futures=True)  # wait=True was seen to hang here too
    workers = list(processes.values())
    for worker in workers:
        worker.terminate()
    for worker in workers:
        worker.join(timeout=5.0)


def shared_results(
    local: Callable[[int], T],
    fn: Callable[..., T],
    calls: Sequence[tuple[Any, ...]],
    *,
    pool: ProcessPoolExecutor,
    jobs: int,
) -> Iterator[tuple[int, T]]:
    """``(index, result)`` for every call, in order of completion, computed by the ``jobs -
    1`` workers of ``pool`` (``fn(*calls[index])``) and by this process (``local(index)``)
    together.

    The workers take the calls from the front, one at a time (a worker that finishes a call
    is given the next at once, from the executor's thread; the first ones are given from a
    thread of their own, since starting a worker waits for the fork server's imports); this
    process takes them from the back, and yields what the workers finished after each of its
    own. So this process, whose imports are done, computes from the start while the workers
    start, and the two meet in the middle with nothing claimed that either would wait for (a
    pool given every call at once holds the next ones in its queue, out of this process's
    reach).

    Raises
    ------
    Exception
        The first exception a call raised; the calls not yet started are not run.
    """
    done: queue.SimpleQueue[tuple[int, Future[T] | BaseException]] = queue.SimpleQueue()
    lock = threading.RLock()  # re-entrant: a callback may run at once, in this thread
    state = {"front": 0, "back": len(calls), "submitted": 0, "stopped": False}
    futures: list[Future[T]] = []

    def give_next() -> None:
        with lock:  # the call is the pool's from here on
            if state["stopped"] or state["front"] >= state["back"]:
                return
            index = state["front"]
            state["front"] += 1
            state["submitted"] += 1
        try:  # not holding the lock: the first submit waits for the fork server's preload
            future = pool.submit(fn, *calls[index])
        except BaseException as exc:  # a broken or closed pool: said in this process
            with lock:
                state["stopped"] = True
            done.put((-1, exc))
            return
        with lock:
            futures.append(future)
        future.add_done_callback(lambda f: finished(index, f))

    def finished(index: int, future: Future[T]) -> None:
        """In the executor's thread: the result to this process, the next call to the
        worker that is free."""
        done.put((index, future))
        give_next()

    def result(item: tuple[int, Future[T] | BaseException]) -> tuple[int, T]:
        index, future = item
        if isinstance(future, BaseException):
            raise future
        return index, future.result()

    received = 0
    try:
        # the workers' first calls from a thread: submitting starts the workers, which waits
        # for the fork server's imports, while this process computes already
        def give_first() -> None:
            for _ in range(jobs - 1):
                give_next()

        threading.Thread(target=give_first, daemon=True).start()
        while True:
            check_interrupt()
            while not done.empty():
                received += 1
                yield result(done.get())
            with lock:
                if state["back"] <= state["front"] or state["stopped"]:
                    break
                state["back"] -= 1
                mine = state["back"]
            yield mine, local(mine)
        while received < state["submitted"] or not done.empty():
            received += 1
            yield result(done.get())
    except BaseException:
        with lock:
            state["stopped"] = True
            started = list(futures)
        for future in started:
            future.cancel()
        raise


@contextlib.contextmanager
def connect(address: str) -> Iterator[Any]:
    """A ``distributed.Client`` connected to the Dask scheduler at ``address``
    (``tcp://host:8786``), closed at the end of the block (the cluster keeps running).

    The connection waits up to Dask's ``distributed.comm.timeouts.connect`` (30 s by default;
    the environment variable ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT`` sets it).

    Raises
    ------
    ClusterError
        When ``distributed`` is not installed or the scheduler cannot be reached.
    """
    try:
        import distributed
    except ImportError:
        msg = (
            f"--scheduler {address}: needs the Dask `distributed` package; install it with "
            "pip install 'validate[dask]'"
        )
        raise ClusterError(msg) from None
    client_type: Any = distributed.Client  # as Any: distributed does not annotate it
    try:
        client = client_type(address, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        msg = f"{address}: cannot connect to the Dask scheduler ({reason})"
        raise ClusterError(msg) from None
    except Exception as exc:  # another service answers, and its reply is read as Dask's
        # (an HTTP server's reply decoded as a message length: "Unable to allocate 3 EiB")
        msg = (
            f"{address}: cannot connect to the Dask scheduler (what answers there is not one: "
            f"{type(exc).__name__})"
        )
        raise ClusterError(msg) from None
    try:
        yield client
    finally:
        client.close()


def _checked(version: str, fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)`` on a Dask worker, refused when the worker's validate is another version
    than the client's (its results could differ)."""
    if __version__ != version:
        msg = (
            f"a Dask worker runs validate {__version__}, this client {version}; install the same "
            "version on every worker"
        )
        raise ClusterError(msg)
    return fn(*args)


def dask_results(
    client: Any,
    fn: Callable[..., T],
    calls: Sequence[tuple[Any, ...]],
    *,
    names: Sequence[str] | None = None,
    retries: int = RETRIES,
) -> Iterator[tuple[int, T]]:
    """``(index, fn(*calls[index]))`` for every call, in order of completion, computed on the
    cluster of the ``distributed.Client`` ``client``.

    Every call is submitted at once (``pure=False``: each is computed, never shared with an
    equal task of another client) with ``retries`` (:data:`RETRIES`); each result is released
    on the cluster as soon as it has been fetched. ``names`` (one per call) name a lost task in
    the error message.

    Raises
    ------
    ClusterError
        When the workers running a task died more than Dask's
        ``distributed.scheduler.allowed-failures`` times (``KilledWorker``), or a worker runs
        another version of validate.
    Exception
        The first exception a call raised (after its retries); the other tasks are cancelled.
    """
    import distributed

    completed: Any = distributed.as_completed  # as Any: distributed does not annotate it

    futures = [
        client.submit(_checked, __version__, fn, *args, pure=False, retries=retries)
        for args in calls
    ]
    index = {future.key: i for i, future in enumerate(futures)}
    pending = set(range(len(futures)))
    try:
        for future in completed(futures, loop=client.loop):
            i = index[future.key]
            try:
                result = future.result()
            except distributed.KilledWorker as exc:
                what = names[i] if names is not None else f"task {future.key}"
                msg = f"{what}: lost with every Dask worker that ran it ({exc})"
                raise ClusterError(msg) from None
            pending.discard(i)
            futures[i] = None  # release the result on the cluster
            del future
            yield i, result
    finally:
        if pending:  # an error, or the caller stopped early: free the cluster
            client.cancel([futures[i] for i in pending])
