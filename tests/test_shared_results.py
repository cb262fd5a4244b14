"""``--jobs N`` is this process and N - 1 workers sharing one list of calls
(:func:`validate.campaign.executors.shared_results`): every call is computed once, by one of
them, and both take part."""

from __future__ import annotations

import os
import time

import pytest

from validate.campaign.executors import shared_results, worker_pool


def _square(k: int, pause: float) -> tuple[int, int]:
    time.sleep(pause)
    return os.getpid(), k * k


def _fails(k: int) -> int:
    if k == 3:
        msg = f"call {k} fails"
        raise ValueError(msg)
    time.sleep(0.01)
    return k


@pytest.mark.parametrize("jobs", [2, 3])
def test_every_call_once_by_this_process_or_a_worker(jobs):
    calls = [(k, 0.02) for k in range(30)]
    mine: list[int] = []

    def here(k: int) -> tuple[int, int]:
        mine.append(k)
        return _square(*calls[k])

    with worker_pool(jobs) as pool:
        got = list(shared_results(here, _square, calls, pool=pool, jobs=jobs))
    assert sorted(i for i, _ in got) == list(range(30))  # each once
    assert all(value == i * i for i, (_, value) in got)
    pids = {pid for _, (pid, _) in got}
    assert os.getpid() in pids and len(pids - {os.getpid()}) >= 1  # both took part
    assert mine == sorted(mine, reverse=True) and mine[0] == 29  # this one from the end
    workers = sorted(i for i, (pid, _) in got if pid != os.getpid())
    assert workers == list(range(len(workers)))  # the workers from the front


def test_two_calls_are_shared_too():
    """A pool handed every call at once would queue both (its call queue holds one more than
    its workers), leaving this process idle: here it computes one of them."""
    calls = [(k, 0.2) for k in range(2)]
    with worker_pool(2) as pool:
        got = dict(shared_results(lambda k: _square(*calls[k]), _square, calls, pool=pool, jobs=2))
    assert sorted(got) == [0, 1]
    assert {pid for pid, _ in got.values()} - {os.getpid()} and got[1][0] == os.getpid()


def test_a_failing_call_stops_the_rest():
    calls = [(k,) for k in range(40)]
    with worker_pool(2) as pool, pytest.raises(ValueError, match="call 3 fails"):
        for _ in shared_results(lambda k: _fails(*calls[k]), _fails, calls, pool=pool, jobs=2):
            pass


def test_a_pool_is_for_two_jobs_or_more():
    with pytest.raises(ValueError, match="jobs >= 2"), worker_pool(1):
        pass
