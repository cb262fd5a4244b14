"""Synthetic campaigns generated from a known model, for the comparison tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from _files import nvgate_text, write_text
from validate.model import HalfSineBump, QuarterCarParams, simulate

UPSAMPLE = 64
FS = 2048.0
PARAMS = QuarterCarParams.seed_table_5_1()
BUMP = HalfSineBump(height=0.05, length=0.4)
"""The bump of the synthetic campaigns: the linear tire leaves the road on it (at 20-50 km/h),
so their runs are ``outside_validity`` unless a test chooses a lower bump (``height``)."""
LOW_BUMP_HEIGHT = 0.02
"""A bump the linear tire stays on at 20-50 km/h (unloading at most 3.7 kN of 4.1 kN)."""
HEAD = """\
[campaign]
name = "synthetic"
title = "Synthetic runs from the quarter car"

[vehicle]
sprung_mass = 378.25
unsprung_mass = 38.42
suspension_stiffness = 14900.0
suspension_damping = 475.0
tire_stiffness = 150000.0
wheelbase = {wheelbase}

[road]
type = "half_sine_bump"
height = {height}
length = 0.4
"""


def model_record(
    speed_kmh: float,
    *,
    bump_time: float,
    duration: float,
    rng,
    noise: float = 0.02,
    rear: float = 0.0,
    wheelbase: float = 2.85,
    engine: float = 0.0,
    height: float = BUMP.height,
) -> np.ndarray:
    """A record at FS holding the quarter car's sprung acceleration with the bump met at
    ``bump_time`` (any real time: the model is sampled exactly at UPSAMPLE * FS and picked
    at the right fractional offset), plus a rear-axle hit scaled by ``rear``."""
    fine = FS * UPSAMPLE
    bump = HalfSineBump(height=height, length=BUMP.length)
    response = simulate(PARAMS, bump, speed_kmh, fs=fine, duration=duration)
    a = response["sprung_acceleration"].to_numpy()
    n = int(duration * FS)
    t = np.arange(n) / FS
    out = np.zeros(n)
    delays = [(bump_time, 1.0)]
    if rear:
        delays.append((bump_time + wheelbase / (speed_kmh / 3.6), rear))
    for start, gain in delays:
        k = np.round((t - start) * fine).astype(int)
        inside = (k >= 0) & (k < a.size)
        out[inside] += gain * a[k[inside]]
    out += noise * rng.standard_normal(n)
    if engine:
        out += engine * np.sin(2 * np.pi * 43.0 * t)
    return out


def write_campaign(
    root: Path,
    runs: list[dict],
    *,
    wheelbase: float = 2.85,
    extra: str = "",
    height: float = BUMP.height,
) -> Path:
    """Write NVGate files (in g) for ``runs`` = [{"id", "nominal", "data"}] and the manifest
    (a run's optional ``"bump_time"``: its trigger, the common time origin that the ISO 18571
    rating and the phase metrics need)."""
    raw = root / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    text = HEAD.format(wheelbase=wheelbase, height=height) + extra
    for run in runs:
        name = f"{run['id']}.txt"
        write_text(raw / name, nvgate_text([run["data"] / 9.80665], fs=FS))
        text += (
            f'\n[[runs]]\nid = "{run["id"]}"\nspeed_kmh = {run["nominal"]}\nfile = "raw/{name}"\n'
        )
        if "bump_time" in run:
            text += f"bump_time = {run['bump_time']!r}\n"
    (root / "campaign.toml").write_text(text, encoding="utf-8")
    return root
