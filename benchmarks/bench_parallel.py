"""Parallel comparison: a 40-run synthetic campaign compared with --jobs 1 and --jobs 2.

Run ``python benchmarks/bench_parallel.py [--runs 40] [--jobs 2] [--repeats 5] [--dask]``.
Prints both wall times, the speed-up, and whether the two results.json files are identical
apart from created_at: first through the command line, ``validate report --jobs N`` in a new
process (the imports, the workers' start and the rendering included, as a user waits for
them; ``--repeats`` pairs, run alternately, the speed-up being the median of the pairs'
ratios, beside the best time of each: this machine's speed varies by 15 % from minute to
minute, so that a ratio of two best times mixes two machine states), then
``compare()`` in this process. With ``--dask`` the same comparison runs on a Dask
``LocalCluster`` of ``--jobs`` worker processes as well (started, and its workers' import of
validate done, before the clock starts: a lab's cluster is already running).

The package's bytecode is compiled first (:mod:`compileall`), as an installed package has it
and as Python writes it at a first import: where ``PYTHONDONTWRITEBYTECODE`` is set (this
machine's image sets it), every new process would otherwise compile validate's sources again,
about 0.35 s, which ``--jobs 2`` pays twice (the command and the fork server).
"""

from __future__ import annotations

import argparse
import compileall
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

# one BLAS thread here too, as in the worker processes (and the tests' conftest): a threaded
# BLAS sums in another order, which moves the last bits of the free-decay modes fit
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import validate
from _campaigns import model_record, write_campaign
from validate.campaign import ingest
from validate.campaign.compare import compare
from validate.campaign.results import results_files


def _warm() -> None:
    import validate.campaign.compare  # noqa: F401  (the workers' first import, off the clock)


def _timed(root: Path, **how: Any) -> tuple[float, list[str]]:
    """Wall time of compare(root, **how) and its results.json without created_at."""
    start = time.perf_counter()
    result = compare(root, **how)
    elapsed = time.perf_counter() - start
    text = results_files(result)["results.json"].decode().splitlines()
    return elapsed, [x for x in text if '"created_at"' not in x]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--dask", action="store_true", help="also on a Dask LocalCluster")
    parser.add_argument(
        "--repeats", type=int, default=5, help="command-line pairs (--jobs 1, then --jobs N)"
    )
    args = parser.parse_args()
    compileall.compile_dir(Path(validate.__file__).parent, quiet=1)
    rng = np.random.default_rng(40)
    speeds = [20, 30, 40, 50]
    runs = [
        {
            "id": f"r{k:02d}",
            "nominal": speeds[k % 4],
            "data": model_record(
                speeds[k % 4] * rng.uniform(0.97, 1.03),
                bump_time=rng.uniform(2, 3),
                duration=6.0,
                rng=rng,
                rear=0.6,
            ),
        }
        for k in range(args.runs)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        root = write_campaign(Path(tmp) / "c", runs)
        ingest(root)
        cli: dict[int, tuple[float, Any]] = {}
        pairs = []
        for _ in range(args.repeats):  # alternately, so that both see the same machine states
            times = {}
            for jobs in (1, args.jobs):
                out = Path(tmp) / f"report-{jobs}"
                command = [sys.executable, "-m", "validate", "report", "--quiet", "--allow-fail"]
                start = time.perf_counter()
                subprocess.run(
                    [*command, "--jobs", str(jobs), "--out", str(out), str(root)],
                    check=True,
                    stdout=subprocess.DEVNULL,
                )
                times[jobs] = time.perf_counter() - start
                payload = json.loads((out / "results.json").read_text())
                payload.pop("created_at", None)
                best = cli.get(jobs, (math.inf, None))[0]
                cli[jobs] = (min(best, times[jobs]), payload)
            pairs.append(times[1] / times[args.jobs])
        (t1, r1), (tn, rn) = cli[1], cli[args.jobs]
        print(
            f"{args.runs} runs, validate report: speed-up {statistics.median(pairs):.2f}x "
            f"(median of {args.repeats} pairs: {', '.join(f'{r:.2f}x' for r in pairs)}); "
            f"best times --jobs 1 {t1:.1f} s, --jobs {args.jobs} {tn:.1f} s; "
            f"results identical: {r1 == rn}"
        )
        serial, one = _timed(root, jobs=1)
        pool, many = _timed(root, jobs=args.jobs)
        print(
            f"{args.runs} runs, compare(): --jobs 1 {serial:.1f} s, --jobs {args.jobs} "
            f"{pool:.1f} s, "
            f"speed-up {serial / pool:.2f}x; results identical: {one == many}"
        )
        if args.dask:
            from distributed import Client, LocalCluster

            with (
                LocalCluster(
                    n_workers=args.jobs, threads_per_worker=1, dashboard_address=":0"
                ) as cluster,
                Client(cluster) as client,
            ):
                client.run(_warm)
                cluster_time, remote = _timed(root, client=client)
            print(
                f"{args.runs} runs: LocalCluster of {args.jobs} workers {cluster_time:.1f} s, "
                f"speed-up {serial / cluster_time:.2f}x against --jobs 1, "
                f"{pool / cluster_time:.2f}x against --jobs {args.jobs}; "
                f"results identical: {one == remote}"
            )


if __name__ == "__main__":
    main()
