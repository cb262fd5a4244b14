"""``validate.campaign.fleet``: several campaigns compared in one go.

:func:`load_fleet` checks every campaign before anything is computed or written (each
manifest, each run's raw file, each store; no two campaigns of one name, since their reports
would share a folder). :func:`compare_fleet` then submits every run of every campaign at once
(to a local process pool or a Dask cluster, :func:`~validate.campaign.compare.iter_compare`),
so the workers stay busy across campaigns, and yields each campaign's comparison as soon as
its own runs are done: the caller writes that report and drops it while the workers go on.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from validate.campaign.compare import AfterRun, CampaignWork, iter_compare
from validate.campaign.executors import worker_pool
from validate.campaign.ingest import _check_raw_file  # the one raw-file check ingest makes
from validate.campaign.manifest import Manifest, load_manifest
from validate.campaign.results import CampaignComparison, RunComparison
from validate.campaign.store import Store
from validate.errors import CampaignError

__all__ = ["compare_fleet", "load_fleet"]


def load_fleet(campaign_dirs: Sequence[str | os.PathLike[str]]) -> tuple[Manifest, ...]:
    """Load and check the campaigns of a fleet, in order; nothing is computed or written.

    Parameters
    ----------
    campaign_dirs : sequence of path-like
        The campaign folders (or their ``campaign.toml``).

    Returns
    -------
    tuple of Manifest
        One per folder, in the given order.

    Raises
    ------
    ManifestError
        For the first bad manifest (naming its file).
    CampaignError
        For the first missing raw file (or one that is not a regular file), when no campaign
        is given, or when two campaigns have the same name (their reports would share a
        folder).
    StoreError
        When a campaign's store is unusable (a symbolic link in it, a file where a folder
        belongs).
    """
    if not campaign_dirs:
        msg = "no campaign given"
        raise CampaignError(msg)
    manifests: list[Manifest] = []
    seen: dict[str, Manifest] = {}
    for folder in campaign_dirs:
        manifest = load_manifest(folder)
        other = seen.get(manifest.name)
        if other is not None and Path(other.path).resolve() == Path(manifest.path).resolve():
            msg = f"{folder}: the campaign {other.path} is given twice; give it once"
            raise CampaignError(msg)
        if other is not None:
            msg = (
                f"{manifest.path}: campaign name {manifest.name!r} is also that of "
                f"{other.path}; their reports would be written to one folder: give each "
                "campaign a name of its own ([campaign] name)"
            )
            raise CampaignError(msg)
        seen[manifest.name] = manifest
        for run in manifest.runs:
            _check_raw_file(run)
        Store(manifest.root).check()
        manifests.append(manifest)
    return tuple(manifests)


def compare_fleet(
    works: Sequence[CampaignWork],
    *,
    jobs: int = 1,
    client: Any = None,
    progress: Callable[[str], None] | None = None,
    command: str = "",
    then: Sequence[AfterRun | None] | None = None,
) -> Iterator[tuple[int, CampaignComparison, tuple[Any, ...]]]:
    """Compare the runs of every campaign at once; yield ``(index in works, comparison,
    extras)`` as each campaign's runs are all compared.

    Parameters
    ----------
    works : sequence of CampaignWork
        The campaigns, checked (:func:`~validate.campaign.compare.prepare`, after ingest).
    jobs : int
        Compare this many runs at once in local worker processes.
    client : distributed.Client, optional
        Compare the runs on this Dask cluster instead (``jobs`` not used).
    progress : callable, optional
        Called with the run id after each run comparison (of every campaign; a campaign
        compared with its ``calibrated.toml`` as well counts each run twice:
        :attr:`~validate.campaign.compare.CampaignWork.comparisons`).
    command : str
        The command line, kept in each report.
    then : sequence of callable or None, optional
        One per batch of every work in order (:meth:`CampaignWork.batches`): called by the
        local workers on each run of that batch they compared (``then(task, run)``):
        :func:`~validate.campaign.compare.iter_compare`.

    Yields
    ------
    (int, CampaignComparison, tuple)
        In order of completion; each campaign exactly once. Every comparison equals that of
        :func:`~validate.campaign.compare.compare` with ``jobs=1`` but for ``created_at``.
        ``extras``: what ``then`` gave for each of the campaign's runs (nominal comparison,
        task order); None for each where ``then`` did not run (no ``then``, ``jobs=1``, a
        cluster).
    """
    local = client is None and jobs > 1
    with worker_pool(jobs) if local else contextlib.nullcontext() as pool:
        yield from _fleet(works, jobs, client, progress, command, then, pool)


def _fleet(
    works: Sequence[CampaignWork],
    jobs: int,
    client: Any,
    progress: Callable[[str], None] | None,
    command: str,
    then: Sequence[AfterRun | None] | None,
    pool: ProcessPoolExecutor | None,
) -> Iterator[tuple[int, CampaignComparison, tuple[Any, ...]]]:
    """:func:`compare_fleet` with its one pool of local workers (None: in this process or on
    a cluster), which compares the runs and then every campaign's input uncertainty."""
    batches = [batch for work in works for batch in work.batches()]
    owner = [k for k, work in enumerate(works) for _ in work.batches()]
    first = [owner.index(k) for k in range(len(works))]
    results: list[list[RunComparison | None]] = [[None] * len(tasks) for _, tasks in batches]
    extras: list[list[Any]] = [[None] * len(tasks) for _, tasks in batches]
    remaining = [work.comparisons for work in works]  # >= 1: a manifest has runs
    compared = iter_compare(batches, jobs=jobs, client=client, then=then, pool=pool)
    for b, t, result, extra in compared:
        results[b][t] = result
        extras[b][t] = extra
        if progress is not None:
            progress(result.run_id)
        k = owner[b]
        remaining[k] -= 1
        if remaining[k] == 0:
            mine = range(first[k], first[k] + len(works[k].batches()))
            runs = [[r for r in results[i] if r is not None] for i in mine]
            own = tuple(extras[first[k]])
            for i in mine:
                results[i], extras[i] = [], []  # the comparison holds them; drop them with it
            comparison = works[k].assemble(
                runs, command=command, jobs=jobs if client is None else 1, pool=pool
            )
            yield k, comparison, own
