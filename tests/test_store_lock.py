"""The store lock under simultaneous starts: processes released together by a barrier."""

from __future__ import annotations

import hashlib
import itertools
import multiprocessing
import os
import sqlite3
import time
from pathlib import Path

import pytest

from conftest import make_campaign
from validate.campaign import Store, ingest
from validate.campaign.store import StoreLock
from validate.errors import StoreError

PROCESSES = 3
LOCK_TRIALS = 50
INGEST_TRIALS = 12
HOLD_S = 0.002
TRIAL_S = 0.02


def _take_lock(root: str, barrier, trials: int, queue) -> None:
    """Worker: at each trial wait for the others, then for TRIAL_S try the lock again and
    again, holding it HOLD_S each time it is got: every release is raced for. (The barrier of
    trial k + 1 opens only when every worker is done with trial k.)"""
    store = Store(root)
    held = []
    for trial in range(trials):
        barrier.wait()
        deadline = time.monotonic() + TRIAL_S
        while time.monotonic() < deadline:
            try:
                with StoreLock(store):
                    enter = time.monotonic_ns()
                    time.sleep(HOLD_S)
                    held.append((trial, os.getpid(), enter, time.monotonic_ns()))
            except StoreError:
                pass  # another worker holds it
    queue.put(held)


def _ingest_trials(roots: list[str], barrier, queue) -> None:
    """Worker: at each trial ingest the trial's campaign at the same moment as the others."""
    outcome = []
    for root in roots:
        barrier.wait()
        try:
            ingest(root)
            outcome.append("ok")
        except StoreError as exc:
            outcome.append(str(exc))
    queue.put(outcome)


def _run(target, args_for) -> list:
    context = multiprocessing.get_context("spawn")
    barrier = context.Barrier(PROCESSES)
    queue = context.Queue()
    workers = [
        context.Process(target=target, args=(*args_for(barrier), queue)) for _ in range(PROCESSES)
    ]
    for worker in workers:
        worker.start()
    results = [queue.get(timeout=120) for _ in workers]
    for worker in workers:
        worker.join(timeout=60)
        assert worker.exitcode == 0
    queue.close()
    queue.join_thread()
    return results


@pytest.mark.slow
def test_no_two_holders_when_processes_start_together(tmp_path):
    root = tmp_path / "campaign"
    root.mkdir()
    results = _run(_take_lock, lambda barrier: (str(root), barrier, LOCK_TRIALS))
    held = sorted(h for worker in results for h in worker)
    trials_with_a_holder = {h[0] for h in held}
    assert trials_with_a_holder == set(range(LOCK_TRIALS))  # somebody always gets it
    # the holding intervals, in time order: each ends before the next begins
    by_time = sorted(held, key=lambda h: h[2])
    overlaps = [(a, b) for a, b in itertools.pairwise(by_time) if b[2] < a[3]]
    assert overlaps == []


@pytest.mark.slow
def test_concurrent_ingests_leave_a_consistent_catalog(tmp_path):
    roots = [str(make_campaign(tmp_path / f"c{k}")) for k in range(INGEST_TRIALS)]
    results = _run(_ingest_trials, lambda barrier: (roots, barrier))
    for k, root in enumerate(roots):
        outcomes = [worker[k] for worker in results]
        assert "ok" in outcomes
        assert all(o == "ok" or "locked by another validate process" in o for o in outcomes)
        con = sqlite3.connect(Path(root) / ".validate" / "catalog.sqlite")
        try:
            files = con.execute("SELECT file FROM signals").fetchall()
            versions = con.execute("SELECT COUNT(*) FROM versions").fetchone()[0]
        finally:
            con.close()
        store = Path(root) / ".validate"
        missing = [f for (f,) in files if not (store / f).is_file()]
        assert missing == []
        assert versions == 3
        con = sqlite3.connect(store / "catalog.sqlite")
        try:
            hashes = con.execute("SELECT file, sha256, bytes FROM signals").fetchall()
        finally:
            con.close()
        for file, sha, size in hashes:
            data = (store / file).read_bytes()
            assert (hashlib.sha256(data).hexdigest(), len(data)) == (sha, size)
        on_disk = {p.relative_to(store).as_posix() for p in store.rglob("*.parquet")}
        assert on_disk == {f for (f,) in files}
