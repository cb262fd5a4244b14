"""Benchmark: the compiled DTW scan of ISO 18571 against the vectorised anti-diagonal scan it
replaced, and a whole rating, on one 27 500-sample pair (a 2.75 s window at 10 kHz).

Run as ``python benchmarks/bench_iso18571.py``. Both are measured in this run on this machine
(best of 3, after one warm-up call that loads the compiled kernel); the sums must be equal.
"""

from __future__ import annotations

import time

import numpy as np

from validate.dtw_kernel import dtw_path_sums
from validate.iso18571 import _dtw_scan, iso18571


def best_of(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    fs, n = 10_000.0, 27_500
    t = np.arange(n) / fs
    measured = np.exp(-2.0 * t) * np.sin(2 * np.pi * 1.5 * t)
    simulated = 1.1 * np.exp(-2.1 * t) * np.sin(2 * np.pi * 1.55 * t + 0.1)
    band = n // 10
    assert (
        dtw_path_sums(measured, simulated, band)
        == _dtw_scan(measured, simulated, band, keep_path=False)[1:]
    )
    vectorised = best_of(lambda: _dtw_scan(measured, simulated, band, keep_path=False))
    compiled = best_of(lambda: dtw_path_sums(measured, simulated, band))
    rating = best_of(lambda: iso18571(measured, simulated, fs))
    cells = n * (2 * band + 1)
    print(
        f"DTW scan, {cells:.3g} band cells: vectorised {vectorised:.3f} s, "
        f"compiled {compiled:.3f} s"
    )
    print(
        f"  compiled / vectorised = {compiled / vectorised:.3f} "
        f"({1e9 * compiled / cells:.2f} ns a cell)"
    )
    print(f"whole ISO 18571 rating: {rating:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
