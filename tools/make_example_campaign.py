"""Write the bundled example campaign (SYNTHETIC data), deterministically.

``python tools/make_example_campaign.py [OUT_DIR]`` writes ``campaign.toml`` and ``raw/``
into ``src/validate/examples/xuv500/`` (shipped as package data, so ``validate demo`` works
after a plain ``pip install .``; ``data/example-xuv500`` links to it).

The "measurement" is NOT the model being validated: it is the 7-DOF full car with the
thesis' Table 5.1 values, read at the front-left strut top, at actual speeds a few percent off
the nominal ones, so both axle hits are in it; an ISO 8608 class A or B road before and after
the bump; an engine tone with its second order; sensor noise; AC coupling (first-order
high-pass at 0.5 Hz, causal, as the analyzer's input stage); a DC offset; a random bump instant
in a 10-15 s record; 24-bit quantisation over the input range; written in g at 2048 Hz. Six
runs are NVGate text exports (tabs/CRLF, spaces, decimal comma), one is UFF 58 ASCII and one
UFF 58b, so every importer is on the main path. The validated model is the quarter car.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy import signal as sps

from validate.io import nvgate, uff
from validate.model import FullCarParams, HalfSineBump, ISO8608Road, RoadProfile, simulate
from validate.signal import Signal
from validate.units import STANDARD_GRAVITY

SEED = 500
FS = 2048.0
RANGE_G = 5.0
SENSOR = (1.17, 0.77)  # front-left strut top: a ahead of the CG, half the track to the left
BUMP = HalfSineBump(height=0.05, length=0.4)
# id, nominal km/h, writer
RUNS = [
    ("v20a", 20, "nvgate_crlf"),
    ("v20b", 20, "nvgate_comma"),
    ("v30a", 30, "uff58"),
    ("v30b", 30, "nvgate_spaces"),
    ("v40a", 40, "nvgate_crlf"),
    ("v40b", 40, "uff58b"),
    ("v50a", 50, "nvgate_crlf"),
    ("v50b", 50, "nvgate_comma"),
]
EXTENSION = {"uff58": "uff", "uff58b": "uff"}

MANIFEST = """\
# SYNTHETIC example campaign written by tools/make_example_campaign.py (seed {seed}).
# The "measurements" come from the 7-DOF full car with the thesis' Table 5.1 values (sensor at
# the front-left strut top, speeds a few percent off nominal, ISO 8608 road, engine tone,
# noise, AC coupling, offset, 24-bit quantisation); the model validated is the quarter car.
[campaign]
name = "example-xuv500"
title = "SYNTHETIC example: XUV 500-like car over a 50 mm x 0.4 m half-sine bump"

[vehicle]                       # quarter car: Table 5.1 with a quarter of the sprung mass
sprung_mass = 378.25            # kg (1513 / 4)
unsprung_mass = 38.42           # kg
suspension_stiffness = 14900.0  # N/m
suspension_damping = 475.0      # N s/m
tire_stiffness = 150000.0       # N/m
wheelbase = 2.85                # m, a + b: for the speed from the axle-hit delay

[road]
type = "half_sine_bump"         # seed eq. 5.1/5.2
height = 0.05
length = 0.4

[full_car]                      # the thesis' Table 5.1 (anti-roll bar as printed, 1.5e6)
preset = "xuv500"
sensor = [1.17, 0.77]           # x forward, y left of the CG, m: front-left strut top

[sensor]                        # the analyzer's input stage, applied to the simulation too
coupling = "AC"                 # first-order high-pass
ac_corner_hz = 0.5              # Hz

[processing]
chain = [
  {{ step = "detrend", method = "constant" }},
  {{ step = "lowpass", cutoff = 20.0, order = 4 }},
]
speed_source = "measured"       # simulate at the speed from the axle-hit delay
window_pre = 0.25
window_post = 2.5
max_lag_s = 0.15

[acceptance]                    # tight enough to reject k_s x 1.5 and b_s x 0.5 (a test shows it)
peak_error_max = 0.17
sprague_geers_max = 0.23
iso18571_min = 0.58

[uncertainty]                   # standard uncertainties (k = 1) of the model's inputs, for V&V 20
sprung_mass = "5%"              # the corner's share of the body, weighed with 4 persons +- 1
suspension_stiffness = "5%"     # spring rate tolerance
suspension_damping = {{ u = "10%", dist = "lognormal" }}  # damper at its test velocity
tire_stiffness = "5%"           # with the tire pressure
height = 0.002                  # m, the bump as surveyed
speed = "measured"              # each run's speed estimate and its own uncertainty
{references}"""

TABLE_6_1 = [(20, "2.40"), (30, "3.34"), (40, "3.25"), (50, "2.82")]
TABLE_6_2 = [(20, "2.7153"), (30, "3.6473"), (40, "3.7067"), (50, "2.7960")]
SECTION_5_8 = [(20, "11.2234"), (40, "9.4244"), (60, "11.1872"), (80, "7.2710"), (100, "9.6839")]


def references() -> str:
    blocks = []
    sources = [
        (
            TABLE_6_1,
            "measured",
            "Thesis Table 6.1 (OROS measurement, quarter car)",
            "quarter",
            "peak |a| at the strut top, filtering not stated",
        ),
        (
            TABLE_6_2,
            "simulated",
            "Thesis Table 6.2 (SYMBOLS bond-graph simulation)",
            "quarter",
            "peak |a| of the unfiltered simulation",
        ),
        (
            SECTION_5_8,
            "simulated",
            "Thesis section 5.8, Figs. 5.26-5.30 (full car)",
            "full",
            "peak |a| of the unfiltered simulation",
        ),
    ]
    for values, kind, source, model, quantity in sources:
        for speed, text in values:
            blocks.append(
                f'\n[[reference]]\nsource = "{source}"\nspeed_kmh = {speed}\n'
                f'value = "{text}"\nkind = "{kind}"\nmodel = "{model}"\n'
                f'quantity = "{quantity}"\n'
            )
    return "".join(blocks)


def recording(speed_kmh: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """One synthetic strut-top acceleration record in m/s² and the bump instant (s)."""
    duration = float(rng.uniform(10.0, 15.0))
    bump_time = float(rng.uniform(3.0, duration - 6.0))
    v = speed_kmh / 3.6
    road = ISO8608Road(
        str(rng.choice(["A", "B"])), length=v * duration + 20.0, seed=int(rng.integers(1 << 31))
    )
    x = np.arange(0.0, v * duration + 10.0, 0.01)
    height = road.elevation(x) + BUMP.elevation(x - v * bump_time)
    profile = RoadProfile(distance=x, height=height, source="synthetic ISO 8608 road + bump")
    frame = simulate(
        FullCarParams.xuv500(), profile, speed_kmh, fs=FS, duration=duration, sensor=SENSOR
    )
    a = frame["sprung_acceleration"].to_numpy()
    t = np.arange(a.size) / FS
    engine_hz = float(rng.uniform(26.0, 34.0))
    a = a + 0.06 * np.sin(2 * np.pi * engine_hz * t + rng.uniform(0, 2 * np.pi))
    a = a + 0.03 * np.sin(4 * np.pi * engine_hz * t + rng.uniform(0, 2 * np.pi))
    a = a + 0.02 * rng.standard_normal(a.size)  # sensor and electronics noise
    b, den = sps.butter(1, 0.5, btype="highpass", fs=FS)  # AC coupling
    a = sps.lfilter(b, den, a)
    a = a + 0.015 * STANDARD_GRAVITY  # offset
    lsb = 2 * RANGE_G * STANDARD_GRAVITY / 2**24
    return np.round(a / lsb) * lsb, bump_time


def write_run(path: Path, writer: str, data: np.ndarray) -> None:
    signal = Signal(data=data, fs=FS, name="Input 1", quantity="acceleration")
    peak = RANGE_G * STANDARD_GRAVITY
    if writer == "nvgate_crlf":
        nvgate.write(path, [signal], unit="g", range_peak=peak, line_end="\r\n")
    elif writer == "nvgate_comma":
        nvgate.write(path, [signal], unit="g", range_peak=peak, decimal_comma=True)
    elif writer == "nvgate_spaces":
        nvgate.write(path, [signal], unit="g", range_peak=peak, sep=" ")
    elif writer == "uff58":
        uff.write(path, [signal], double=False, unit="g")
    else:
        uff.write(path, [signal], binary=True, unit="g")


def main(out: Path) -> None:
    raw = out / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    runs = []
    for run_id, nominal, writer in RUNS:
        actual = nominal * float(1 + rng.uniform(-0.05, 0.05))
        data, bump_time = recording(actual, rng)
        name = f"{run_id}_{nominal}kmh.{EXTENSION.get(writer, 'txt')}"
        write_run(raw / name, writer, data)
        runs.append(
            f'\n[[runs]]\nid = "{run_id}"\nspeed_kmh = {nominal:.1f}\n'
            f'file = "raw/{name}"\nlocation = "strut"  # the strut top: no ISO 2631-1 comfort\n'
            f"bump_time = {bump_time:.4f}  # s: the trigger at the bump, a common time origin\n"
            f"# truth: {actual:.3f} km/h\n"
        )
    text = MANIFEST.format(seed=SEED, references=references()) + "".join(runs)
    (out / "campaign.toml").write_text(text, encoding="utf-8")


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[1] / "src" / "validate" / "examples" / "xuv500"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default)
