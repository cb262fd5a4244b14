"""Reader throughput and memory on 100 MB files, against pandas.read_csv in the same run.

Run ``python benchmarks/bench_read.py [--mb 100]``. Each read runs in a fresh subprocess so
that its peak resident memory (``VmHWM``) can be measured; the memory figure is the rise of
the peak above the process's resident size just before the read, divided by the float64
payload (8 bytes per sample).

Baseline: ``pandas.read_csv`` (C engine) reading the same numbers from a plain one-column
text file (for NVGate) or a whitespace-separated six-column file (for UFF 58 ASCII).

The irregular-CSV case is a phone's log (``;``, decimal commas, clock times with four
sub-second digits, ~200 Hz irregular steps with bursts and pauses, a tilted 3-axis sensor in
g, a GPS speed column with missing fixes): the whole ``validate ingest`` of one run with the
reader keys ``time_format``, ``unit``, ``axes`` (channel ``vertical``), ``resample = 200``,
``speed_channel`` (parse, time stamps, gravity estimate, projection, resampling, saturation
check, speed track, both SHA-256 passes, the Parquet write and read-back, the catalog),
against ``pandas.read_csv(path, sep=";", decimal=",")`` of the same file (all five columns:
the clock times as strings, the numbers as float64 with the decimal comma). As for the
imports, the compiled kernels (numba's on-disk cache) are loaded before the clock starts.
Two lines before it take the ingest apart: the table alone (``csv_timed.read_table``: the
parse, the clock times, the units) and ``validate.read`` with the run's reader keys (the
table, the gravity estimate, the projection, the resampling, the speed track, the checks:
everything but the store's hashes and files).

Each line gives the wall-time ratio and the ratio of the processes' CPU time (all threads):
on a shared machine the wall time of either side depends on what else runs, the CPU time
much less.
"""

from __future__ import annotations

import argparse
import functools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import json, sys, time
import numpy as np, pandas as pd
import validate
import validate.io
kind, path = sys.argv[1], sys.argv[2]
if kind.startswith("validate"):  # the modules and numba's cached kernels, not the work
    import validate.campaign.ingest
    from validate.io._fast_table import parse_table, scan
    from validate.irregular import resample_irregular
    resample_irregular(np.arange(50) * 0.003, np.zeros(50), 100.0)
    parse_table(scan(b"t;a\n00:00:00:0000;1,0\n", 1), ncols=2, sep=";", decimal_comma=True,
                text_column=0)
    parse_table(scan(b"a\n1.0\n", 1), ncols=1, sep=",", decimal_comma=False)

def hwm_kib():  # peak RSS of this process image (ru_maxrss survives fork+exec on Linux)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

before = hwm_kib()
start, cpu = time.perf_counter(), time.process_time()
if kind == "validate":
    n = sum(s.npts for s in validate.io.read(path))
elif kind == "validate-chunked":
    import validate.io._common as common
    common.CHUNKED_ABOVE_BYTES = 0
    n = sum(s.npts for s in validate.io.read(path))
elif kind == "validate-ingest":
    import shutil
    from pathlib import Path
    campaign = Path(path)
    shutil.rmtree(campaign / ".validate", ignore_errors=True)
    before = hwm_kib()
    start, cpu = time.perf_counter(), time.process_time()
    result = validate.ingest(campaign)
    n = result.added[0].npts
elif kind == "validate-table":  # the phone log's table: parse, clock times, units
    from validate.io.csv_timed import read_table
    n = read_table(path, unit="g", time_format="%H:%M:%S:%f",
                   missing_ok=frozenset({"speed"})).time.size
elif kind == "validate-keys":  # validate.read with the run's reader keys: no store, no hash
    n = validate.read(path, time_format="%H:%M:%S:%f", unit="g", axes=["gFx", "gFy", "gFz"],
                      resample=200.0, speed_channel="speed", speed_unit="m/s",
                      channel="vertical")[0].npts
elif kind == "pandas-phone":
    n = pd.read_csv(path, sep=";", decimal=",").shape[0]
elif kind == "pandas-1col":
    n = pd.read_csv(path, header=None, dtype=np.float64, engine="c").to_numpy().size
else:
    n = int(np.isfinite(pd.read_csv(path, header=None, sep=r"\s+", dtype=np.float64,
                                    engine="c").to_numpy()).sum())
elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
peak = hwm_kib()
print(json.dumps({"seconds": elapsed, "cpu": cpu, "n": n, "rss_rise_kib": peak - before}))
"""


@functools.cache
def measure(kind: str, path: Path, repeat: int) -> dict:
    """The best of ``repeat`` runs, each figure its own minimum (a baseline shared by several
    cases is measured once)."""
    runs = [
        json.loads(
            subprocess.run(
                [sys.executable, "-c", CHILD, kind, str(path)],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )
        for _ in range(repeat)
    ]
    return {key: min(r[key] for r in runs) for key in runs[0]}


def write_files(folder: Path, megabytes: float) -> dict[str, Path]:
    from validate.io import nvgate, uff
    from validate.signal import Signal

    rng = np.random.default_rng(0)
    n_nv = int(megabytes * 1e6 / 13)  # "-0.123456789\n" is about 13 bytes
    x = np.round(rng.normal(0, 0.3, n_nv), 9)
    nv = folder / "big_nvgate.txt"
    nvgate.write(
        nv, [Signal(data=x * 9.80665, fs=4096.0, name="Input 1", quantity="acceleration")], unit="g"
    )
    plain = folder / "big_nvgate_numbers.csv"
    plain.write_text("\n".join(f"{v:.9f}" for v in x) + "\n")

    n_uff = int(megabytes * 1e6 / 79 * 6)  # 6E13.5 per 79-byte line (with LF)
    y = rng.normal(0, 3.0, n_uff)
    uf = folder / "big_uff58.uff"
    uff.write(uf, [Signal(data=y, fs=65536.0, name="acc", quantity="acceleration")], double=False)
    six = folder / "big_uff_numbers.txt"
    with open(uf) as src, open(six, "w") as dst:
        lines = src.readlines()[13:-1]
        dst.writelines(
            " ".join(line[i : i + 13] for i in range(0, len(line.rstrip("\n")), 13)) + "\n"
            for line in lines
        )
    return {"nvgate": nv, "nvgate_baseline": plain, "uff": uf, "uff_baseline": six}


PHONE_RUN = """
[campaign]
name = "bench-phone"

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
id = "phone"
speed_kmh = 30
file = "raw/phone.csv"
channel = "vertical"
time_format = "%H:%M:%S:%f"
unit = "g"
axes = ["gFx", "gFy", "gFz"]
resample = 200.0
speed_channel = "speed"
speed_unit = "m/s"
"""


def write_phone_campaign(folder: Path, megabytes: float) -> tuple[Path, Path]:
    """A campaign holding one phone-style CSV of about ``megabytes`` MB."""
    import pandas as pd

    rng = np.random.default_rng(1)
    n = int(megabytes * 1e6 / 43)  # "19:00:25:0160;0,6119;-0,2113;0,7832;8,31\n"
    steps = rng.uniform(0.004, 0.006, n)
    steps[rng.random(n) < 0.02] = 0.001
    steps[rng.random(n) < 0.004] = 0.158
    t = np.concatenate([[0.0], np.cumsum(steps[:-1])])
    ticks = np.floor((19 * 3600 + t) * 1e4).astype(np.int64) % (86_400 * 10_000)
    h, rest = np.divmod(ticks, 36_000_000)
    m, rest = np.divmod(rest, 600_000)
    sec, frac = np.divmod(rest, 10_000)
    parts = [np.char.zfill(v.astype(str), w) for v, w in ((h, 2), (m, 2), (sec, 2), (frac, 4))]
    clock = parts[0]
    for part in parts[1:]:
        clock = np.char.add(np.char.add(clock, ":"), part)
    tilt = np.radians(35.0)
    vertical = 0.2 * rng.normal(size=n) + 0.5 * np.sin(2 * np.pi * 1.3 * t)
    up = 1.0 + vertical / 9.80665
    frame = pd.DataFrame(
        {
            "time": clock,
            "gFx": np.clip(np.sin(tilt) * up + 0.01 * rng.normal(size=n), -2, 2),
            "gFy": 0.01 * rng.normal(size=n),
            "gFz": np.clip(np.cos(tilt) * up, -2, 2),
            "speed": np.where(rng.random(n) < 0.05, -1.0, 8.3),
        }
    )
    campaign = folder / "phone-campaign"
    (campaign / "raw").mkdir(parents=True)
    csv = campaign / "raw" / "phone.csv"
    frame.to_csv(csv, sep=";", decimal=",", index=False, float_format="%.4f")
    (campaign / "campaign.toml").write_text(PHONE_RUN)
    return campaign, csv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=100.0, help="size of each file in MB")
    parser.add_argument("--repeat", type=int, default=2, help="best of this many reads")
    parser.add_argument(
        "--only", choices=["nvgate", "uff", "phone"], help="run this case alone (default: all)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        files: dict[str, Path] = {}
        if args.only != "phone":
            files.update(write_files(Path(tmp), args.mb))
        if args.only in (None, "phone"):
            files["phone"], files["phone_baseline"] = write_phone_campaign(Path(tmp), args.mb)
        print(f"wrote test files in {time.perf_counter() - start:.1f} s")
        cases = (
            ("nvgate", "validate", "pandas-1col"),
            ("nvgate", "validate-chunked", "pandas-1col"),
            ("uff", "validate", "pandas-6col"),
            ("phone", "validate-table", "pandas-phone"),
            ("phone", "validate-keys", "pandas-phone"),
            ("phone", "validate-ingest", "pandas-phone"),
        )
        for fmt, kind, baseline_kind in cases:
            if args.only is not None and fmt != args.only:
                continue
            path, base = files[fmt], files[f"{fmt}_baseline"]
            if kind in ("validate-table", "validate-keys"):
                path = base  # the CSV file itself, not its campaign
            ours = measure(kind, path, args.repeat)
            ref = measure(baseline_kind, base, args.repeat)
            size = (base if fmt == "phone" else path).stat().st_size / 1e6
            payload_kib = ours["n"] * 8 / 1024
            label = f"{fmt}{' (chunked mode)' if kind.endswith('chunked') else ''}"
            if fmt == "phone":
                label = {
                    "validate-table": "phone CSV, table",
                    "validate-keys": "phone CSV, read+keys",
                    "validate-ingest": "phone CSV, ingest",
                }[kind]
            print(
                f"{label:22s} {size:6.1f} MB, {ours['n']:,} samples: {ours['seconds']:.2f} s "
                f"({size / ours['seconds']:.0f} MB/s), pandas.read_csv {ref['seconds']:.2f} s "
                f"-> ratio {ours['seconds'] / ref['seconds']:.2f}x (CPU time {ours['cpu']:.2f} "
                f"s vs {ref['cpu']:.2f} s: {ours['cpu'] / ref['cpu']:.2f}x); peak memory rise "
                f"{ours['rss_rise_kib'] / 1024:.0f} MiB = "
                f"{ours['rss_rise_kib'] / payload_kib:.2f}x the float64 payload "
                f"(pandas {ref['rss_rise_kib'] / payload_kib:.2f}x)"
            )


if __name__ == "__main__":
    main()
