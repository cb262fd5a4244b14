"""Large recordings: ingest a ~1 GB NVGate text file in bounded memory, and compare a
60-minute recording.

Run ``python benchmarks/bench_large.py [--mb 1000] [--minutes 60]``. Prints:

- the ingest's wall time and throughput (MB/s) against ``pandas.read_csv`` (C engine) parsing
  the same file in the same run, and the peak resident memory of each (a fresh child process,
  ``ru_maxrss`` of the children of a tiny launcher), against the 1.5 GB aim;
- for a 60-minute recording with several bump passages, the events found and the time of a
  ``validate report``-style comparison.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

LAUNCHER = (
    "import resource, subprocess, sys, time\n"
    "t = time.perf_counter()\n"
    "rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode\n"
    "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, rc)\n"
)
PANDAS = (
    "import sys, numpy as np, pandas as pd\n"
    "n = pd.read_csv(sys.argv[1], skiprows=int(sys.argv[2]), header=None, dtype=np.float64,"
    " engine='c').shape[0]\n"
)
HEADER_LINES = 13
MANIFEST = """\
[campaign]
name = "large"
[vehicle]
sprung_mass = 378.25
unsprung_mass = 38.42
suspension_stiffness = 14900.0
suspension_damping = 475.0
tire_stiffness = 150000.0
[road]
type = "half_sine_bump"
height = 0.05
length = 0.4
[[runs]]
id = "long"
speed_kmh = 30.0
file = "raw/long.txt"
"""


def measured(*command: str) -> tuple[float, float, int]:
    """(seconds, peak RSS in MiB, exit code) of a command run in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-c", LAUNCHER, *command], check=True, capture_output=True, text=True
    ).stdout.split()
    return float(out[0]), int(out[1]) / 1024, int(out[2])


def write_nvgate(
    path: Path,
    samples: np.ndarray | None,
    *,
    n: int,
    fs: float,
    chunk: int = 1 << 20,
    rng: np.random.Generator | None = None,
) -> None:
    """An NVGate text export (one track, g), written chunk by chunk."""
    header = [
        "Sampling_frequency\t" + f"{fs:.5e}",
        "Number_of_tracks\t1",
        f"Number_of_points\t{n}",
        "Track\t1",
        "Name\tInput 1",
        "Magnitude\tAcceleration",
        "Unit\tg",
        "Coef_A\t1.019716213e-01",
        "Coef_B\t0.00000e+00",
        "Type\tANALOG",
        "Coupling\tAC",
        "END_INFO",
        "BEGIN_DATA",
    ]
    assert len(header) == HEADER_LINES
    with open(path, "w", encoding="latin-1") as fh:
        fh.write("\n".join(header) + "\n")
        for start in range(0, n, chunk):
            stop = min(n, start + chunk)
            if samples is None:
                values = rng.normal(0.0, 0.05, stop - start)
            else:
                values = samples[start:stop] / 9.80665
            fh.write("\n".join(f"{v:.9f}" for v in values))
            fh.write("\n")


def bench_ingest(folder: Path, megabytes: float) -> None:
    campaign = folder / "large"
    (campaign / "raw").mkdir(parents=True)
    (campaign / "campaign.toml").write_text(MANIFEST)
    path = campaign / "raw" / "long.txt"
    n = int(megabytes * 1e6 / 13)
    start = time.perf_counter()
    write_nvgate(path, None, n=n, fs=2048.0, rng=np.random.default_rng(0))
    size = path.stat().st_size / 1e6
    print(f"wrote {size:.0f} MB ({n:,} samples) in {time.perf_counter() - start:.0f} s")
    t_pd, rss_pd, _ = measured(sys.executable, "-c", PANDAS, str(path), str(HEADER_LINES))
    t_in, rss_in, rc = measured(
        sys.executable, "-m", "validate", "ingest", "--quiet", str(campaign)
    )
    assert rc == 0, "ingest failed"
    payload = n * 8 / 2**20
    print(
        f"validate ingest: {t_in:.1f} s = {size / t_in:.0f} MB/s, peak RSS {rss_in:.0f} MiB "
        f"({rss_in / payload:.2f}x the {payload:.0f} MiB float64 payload; aim < 1536 MiB)"
    )
    print(f"pandas.read_csv: {t_pd:.1f} s = {size / t_pd:.0f} MB/s, peak RSS {rss_pd:.0f} MiB")
    print(
        f"ingest / pandas time ratio {t_in / t_pd:.2f}x (ingest also hashes the file twice, "
        "checks every sample and writes Parquet)"
    )


def bench_long_recording(folder: Path, minutes: float) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from _campaigns import model_record
    from validate.campaign import ingest
    from validate.campaign.compare import compare

    fs = 2048.0
    rng = np.random.default_rng(1)
    n = int(minutes * 60 * fs)
    passes = [float(t) for t in np.linspace(60.0, minutes * 60 - 60.0, 6)]
    one = model_record(30.0, bump_time=1.0, duration=6.0, rng=rng, noise=0.0)
    data = 0.02 * rng.standard_normal(n)
    for when in passes:
        i = int((when - 1.0) * fs)
        data[i : i + one.size] += one[: n - i]
    campaign = folder / "hour"
    (campaign / "raw").mkdir(parents=True)
    (campaign / "campaign.toml").write_text(MANIFEST)
    write_nvgate(campaign / "raw" / "long.txt", data, n=n, fs=fs)
    start = time.perf_counter()
    ingest(campaign)
    result = compare(campaign)
    elapsed = time.perf_counter() - start
    run = result.runs[0]
    found = [round(e.onset, 2) for e in run.detected.detection.events]
    print(
        f"{minutes:g}-minute recording ({n:,} samples): {len(found)} events found at {found} s "
        f"(bumps at {[round(p, 2) for p in passes]} s); ingest + compare {elapsed:.1f} s; "
        f"compared the largest, bump at {run.row['bump_time_s']:.3f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=1000.0, help="size of the large file, MB")
    parser.add_argument("--minutes", type=float, default=60.0, help="long recording, minutes")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_ingest(Path(tmp), args.mb)
    with tempfile.TemporaryDirectory() as tmp:
        bench_long_recording(Path(tmp), args.minutes)


if __name__ == "__main__":
    main()
