"""Writers of synthetic logger files (phones, GPS loggers, data-logger boxes) for the tests of
real-world recordings, independent of validate: the defects users meet, written by hand.

Everything is generated from a known truth (the car's vertical acceleration, the sensor's
tilt, the speed), so that the tests compare what validate stores with that truth or with an
independent computation, never with validate's own output.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

G = 9.80665

PHONE_RUN = """
[[runs]]
id = "phone"
speed_kmh = 30
file = "raw/phone.csv"
channel = "vertical"
time_format = "%H:%M:%S:%f"
units = { gFx = "g", gFy = "g", gFz = "g" }
axes = ["gFx", "gFy", "gFz"]
resample = 200.0
"""
"""The ``[[runs]]`` entry of a phone log written by :func:`write_phone_csv` as ``raw/phone.csv``."""


def rotation(about_x_deg: float, about_y_deg: float) -> np.ndarray:
    """A sensor tilted about the car's x then y axis: ``f_sensor = R @ f_car``."""
    a, b = np.radians(about_x_deg), np.radians(about_y_deg)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    return ry @ rx


def android_times(rng: np.random.Generator, seconds: float) -> np.ndarray:
    """Android-logger stamps at ~200 Hz: 4-6 ms steps, 2 % bursts of 1 ms, 0.4 % of 158 ms."""
    n = int(seconds / 0.005) + 10
    steps = rng.uniform(0.004, 0.006, n)
    steps[rng.random(n) < 0.02] = 0.001
    steps[rng.random(n) < 0.004] = 0.158
    t = np.concatenate([[0.0], np.cumsum(steps)])
    return t[t <= seconds]


def iphone_times(rng: np.random.Generator, seconds: float) -> np.ndarray:
    """An iPhone logger at ~5 Hz: 0.1, 0.2 and 0.3 s steps."""
    n = int(seconds / 0.2) + 10
    steps = rng.choice([0.1, 0.2, 0.3], size=n, p=[0.2, 0.6, 0.2])
    t = np.concatenate([[0.0], np.cumsum(steps)])
    return t[t <= seconds]


def road_vertical(t: np.ndarray, bumps: tuple[float, ...], *, hop: float = 30.0) -> np.ndarray:
    """A vertical dynamic acceleration (m/s²): road texture from 0.7 to 17.5 Hz and, at each
    bump, a 1.3 Hz body bounce and an 11 Hz wheel hop (``hop`` m/s² at its start)."""
    v = np.zeros_like(t)
    for k, f in enumerate((0.7, 1.9, 3.1, 5.3, 8.2, 13.0, 17.5)):
        v += 0.4 * np.sin(2 * np.pi * f * t + k)
    for tb in bumps:
        s = np.clip(t - tb, 0.0, None)
        on = t >= tb
        v += on * 9.0 * np.exp(-1.5 * s) * np.sin(2 * np.pi * 1.3 * s)
        v += on * hop * np.exp(-6.0 * s) * np.sin(2 * np.pi * 11.0 * s)
    return v


def manoeuvres(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Braking, accelerating and turning (m/s² along and across the car) in 18 s of 40: a
    long left-hand bend, so that they do not average out."""
    along = np.where((t > 8) & (t < 12), -3.0, 0.0) + np.where((t > 25) & (t < 28), 2.0, 0.0)
    across = np.where((t > 15) & (t < 23), 3.5, 0.0) + np.where((t > 30) & (t < 33), -3.5, 0.0)
    return along, across


def clock_text(seconds: np.ndarray) -> list[str]:
    """``HH:MM:SS:ffff`` (four sub-second digits, truncated to 0.1 ms), past midnight as 00."""
    ticks = np.floor(np.round(seconds * 1e4, 3)).astype(np.int64) % (86_400 * 10_000)
    out = []
    for tick in ticks:
        h, rest = divmod(int(tick), 36_000_000)
        m, rest = divmod(rest, 600_000)
        s, f = divmod(rest, 10_000)
        out.append(f"{h:02d}:{m:02d}:{s:02d}:{f:04d}")
    return out


def write_phone_csv(
    path: Path,
    *,
    seconds: float = 40.0,
    clock_start: float = 23 * 3600 + 59 * 60 + 50.0,
    tilt: tuple[float, float] = (12.0, 38.0),
    bumps: tuple[float, ...] = (6.0, 22.0, 35.0),
    seed: int = 5,
    slid: tuple[float, float] | None = None,
) -> dict[str, np.ndarray]:
    """A phone's accelerometer log: ``;`` separators, decimal commas, clock times with four
    sub-second digits starting 10 s before midnight, ~200 Hz irregular steps, a sensor tilted
    so that gravity is split between x and z, braking and turning, ±2 g clipping, values in g
    with no unit in the header (``time;gFx;gFy;gFz``). With ``slid = (when, degrees)`` the
    phone turns in its holder at ``when`` (s) by ``degrees`` about the car's length.

    Returns the truth: ``t`` (s from the first stamp, as written: 0.1 ms), ``vertical``
    (m/s²), ``R`` (the tilt) and ``sensor`` (the values written, g).
    """
    rng = np.random.default_rng(seed)
    t = android_times(rng, seconds)
    written = np.floor(np.round((clock_start + t) * 1e4, 3)) / 1e4 - clock_start
    vertical = road_vertical(t, bumps)
    along, across = manoeuvres(t)
    R = rotation(*tilt)
    sensor = (R @ np.stack([along, across, G + vertical])).T / G
    if slid is not None:
        after = t >= slid[0]
        sensor[after] = sensor[after] @ (R @ rotation(slid[1], 0.0) @ R.T).T
    sensor += rng.normal(0.0, 0.002, sensor.shape)
    sensor = np.clip(np.round(sensor, 4), -2.0, 2.0)
    lines = ["time;gFx;gFy;gFz"]
    for stamp, (x, y, z) in zip(clock_text(clock_start + t), sensor, strict=True):
        lines.append(f"{stamp};{x:.4f};{y:.4f};{z:.4f}".replace(".", ","))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return {"t": written, "vertical": vertical, "R": R, "sensor": sensor}


def read_phone_csv_by_hand(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The test's own parser of :func:`write_phone_csv`'s files: seconds from the first
    stamp (midnight unwrapped) and the (n, 3) values in m/s²."""
    times, values = [], []
    for line in path.read_text(encoding="utf-8").splitlines()[1:]:
        stamp, *cells = line.split(";")
        h, m, s, f = (int(p) for p in stamp.split(":"))
        times.append(h * 3600 + m * 60 + s + f / 1e4)
        values.append([float(c.replace(",", ".")) * G for c in cells])
    t = np.array(times)
    t[1:] += 86_400.0 * np.cumsum(np.diff(t) < -43_200.0)
    return t - t[0], np.array(values)
