"""Limits on every size and number that comes from input, each declared once with its reason.

A header field, a manifest number or a command-line option can ask for anything: 10^12
samples, a sampling rate of 1e300 Hz, a 1e308 m bump. Each such value is checked against a
limit below *before* anything is allocated or computed from it, and a value outside raises
the caller's :class:`~validate.errors.ValidateError` subclass with one line that names the
place, the value and the limit. The limits are generous for vehicle tests (a 60-minute
recording at 102.4 kHz, UFF files at 1 MHz, speeds up to 400 km/h pass) and refuse only what
is a wrong unit, a corrupt header or a typo.

This module imports nothing from ``campaign``, ``report`` or ``cli``: the readers, the
processing chain and the models use it as well as the manifest checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from validate.errors import ValidateError

__all__ = [
    "DAMPING_N_S_M",
    "FACTOR",
    "FILTER_CORNER_HZ",
    "FILTER_CORNER_MIN_RATIO",
    "FRACTION",
    "HEIGHT_M",
    "INERTIA_KG_M2",
    "LENGTH_M",
    "MASS_KG",
    "MAX_ABS_START_S",
    "MAX_DURATION_S",
    "MAX_MODEL_BYTES",
    "MAX_NAME_LENGTH",
    "MAX_RESAMPLE_TERM",
    "MAX_SAMPLES",
    "MAX_SIMULATION_VALUES",
    "MAX_TABLE_EXPANSION",
    "MAX_WINDOW_S",
    "MIN_BYTES_PER_VALUE",
    "ROLL_STIFFNESS_N_M_RAD",
    "SAMPLE_RATE_HZ",
    "SPEED_KMH",
    "STIFFNESS_N_M",
    "TIME_PARAMETER_S",
    "VEHICLE_LENGTH_M",
    "Range",
    "check_duration",
    "check_fits_file",
    "check_range",
    "check_sample_rate",
    "check_samples",
    "check_start_time",
    "short_repr",
]


@dataclass(frozen=True)
class Range:
    """A closed interval ``[lo, hi]`` of allowed magnitudes, with its unit for messages."""

    lo: float
    hi: float
    unit: str = ""

    def text(self) -> str:
        """``"0.0001 .. 10000 m"``."""
        return f"{self.lo:g} .. {self.hi:g}{' ' + self.unit if self.unit else ''}"

    def __contains__(self, value: object) -> bool:
        """``lo <= |value| <= hi`` for a finite number."""
        return (
            isinstance(value, int | float)
            and not isinstance(value, bool)
            and math.isfinite(value)
            and self.lo <= abs(value) <= self.hi
        )


# ------------------------------------------------------------------------------------ sizes
MAX_SAMPLES = 2**31
"""Most values of any one array built from input: a signal read from a file, a parsed data
table (rows x columns), a resampled signal. 2^31 float64 values are 16 GiB; a 60-minute
recording at 102.4 kHz (NVGate's top rate) holds 3.7e8 samples, a sixth of it, and at
65 536 Hz 2.4e8. Beyond 2^31, 32-bit offsets (Parquet pages, some scipy paths) overflow."""

MAX_RESAMPLED_VALUES = 2**26
"""Most values of the fine grid a resampling of irregular time stamps builds (rate x span x
oversampling): its intermediates hold about ten arrays of it (measured: 78 bytes per value,
23 GiB for 3e8), 5 GiB at this limit. A 60-minute phone log resampled to 1 kHz with the
largest oversampling (4) is 1.4e7 values. Was: :data:`MAX_SAMPLES`, and a 30 s log resampled
to 10 MHz took the machine's memory until the kernel killed the process."""

MAX_SIMULATION_VALUES = 2**28
"""Most values one simulation may produce, outputs x speeds x samples: 2 GiB of float64 (the
solver's working memory is a few times that). A comparison simulates its window plus 0.5 s
at the recording's rate: over the default 3.15 s at 1 MHz that is 1.6e7 values for the
quarter car's 5 outputs; over the longest window (60.5 s) at 102.4 kHz 3.1e7, or 1.3e8 for
the full car's 21 outputs."""

MAX_MODEL_BYTES = 1 << 20
"""Largest bond-graph file read (1 MiB): the thesis' full car is 6 kB; a larger file is not a
model someone wrote (a device or a log named by mistake)."""

MIN_BYTES_PER_VALUE = 2
"""Fewest bytes one value takes in a text export: one digit and a separator or line end. A
declared point count above ``file size / 2`` cannot be in the file; it is refused before any
array of that size is allocated."""

MAX_TABLE_EXPANSION = 8
"""Most cells a parsed text table (data lines x columns) may have, as a multiple of the values
the file can hold (size / :data:`MIN_BYTES_PER_VALUE`). The parser pads a line shorter than
the column count with NaN, so a 1 MB file of one-value lines under a 2000-column header would
become an 8 GB table. Real exports are at 1 (every line full) or a little above (NVGate tracks
at lower rates end early: eight tracks of which seven at 1/64 of the rate stay below 2)."""

MAX_NAME_LENGTH = 64
"""Longest campaign name and run id: both become file and folder names in the store and the
report (a 5000-character id fails deep inside ingest with "File name too long"); 64
characters are plenty for ``v40b_rear_2024-06-12``-style ids."""

# ----------------------------------------------------------------------------------- time
SAMPLE_RATE_HZ = Range(1e-3, 1e7, "Hz")
"""Sampling rates accepted anywhere (files, resampling, simulation): 1 mHz to 10 MHz. Real
rates are 1-102.4 kHz (NVGate) and up to a few MHz (UFF from fast analysers); a rate outside
is a corrupt header or an increment in the wrong unit (1e300 Hz ingests and fails later in
a filter design)."""

MAX_DURATION_S = 86_400.0
"""Longest recording or simulation, 24 hours: bump tests last minutes; a longer time column is
usually milliseconds read as seconds."""

MAX_ABS_START_S = 1e10
"""Largest magnitude of a start time (UFF abscissa minimum, a CSV's first time): admits Unix
time stamps (1.7e9 s) while float64 still resolves microseconds there (spacing 2e-6 s at
1e10 s); 1e300 would make every sample time equal."""

MAX_WINDOW_S = 60.0
"""Longest compared window, ``window_pre + window_post + max_lag_s`` (and the upper end of
each detection time). A bump event is the front and rear axle hits, (a + b)/V apart (2.85 m
at 10 km/h: 1 s), and the body's decay after them (about 3 s for a body mode near 1.2 Hz
with 25 % damping); 60 s holds that at walking pace and bounds the simulation a comparison
runs (``window_post + max_lag_s + 0.5`` s)."""

TIME_PARAMETER_S = Range(1e-6, MAX_WINDOW_S, "s")
"""Non-zero time parameters (``window_pre``, ``window_post``, ``max_lag_s``, the detection's
``lookback``, ``pre``, ``post``, ``quiet``, separations): from 1 µs (a sample at 1 MHz) to
:data:`MAX_WINDOW_S`."""

# ----------------------------------------------------------------------------- frequencies
FILTER_CORNER_HZ = Range(1e-4, SAMPLE_RATE_HZ.hi / 2, "Hz")
"""Filter corners written in a chain: 0.1 mHz (a drift high-pass) up to the Nyquist frequency
of the highest rate. 1e-300 Hz would reach scipy's filter design and fail there."""

FILTER_CORNER_MIN_RATIO = 1e-7
"""Smallest corner / sampling-rate ratio a Butterworth design gets: below about 1e-9 the
second-order sections are singular (LinAlgError in ``sosfiltfilt``) for any order 1-12; 1e-7
keeps a factor of 100 and still allows a 0.01 Hz high-pass on 102.4 kHz data."""

MAX_RESAMPLE_TERM = 1_000_000
"""Largest ``up`` or ``down`` of a resampling ratio (and ``max_denominator``): the polyphase
filter has ``20 * max(up, down) + 1`` taps, 20 million (160 MB) at this limit."""

# ---------------------------------------------------------------------------------- speed
SPEED_KMH = Range(0.1, 400.0, "km/h")
"""Vehicle speeds: walking pace to above any road vehicle. 1e-300 km/h makes the bump last
longer than any float holds; 1e308 km/h overflows the distance covered."""

# --------------------------------------------------------------------------------- lengths
LENGTH_M = Range(1e-4, 1e4, "m")
"""Road lengths: bump, ramp and plateau lengths, profile spacing and extent, random-road length
and spacing. 0.1 mm (below any bump or profile spacing) to 10 km (a long random road)."""

HEIGHT_M = Range(1e-4, 10.0, "m")
"""Road heights: a non-zero bump height is at least 0.1 mm; no road height (bump or profile
point) exceeds 10 m in magnitude (a kerb is 0.15 m)."""

# ------------------------------------------------------------------------ vehicle parameters
VEHICLE_LENGTH_M = Range(1e-2, 100.0, "m")
"""Vehicle dimensions (wheelbase, CG to axles, track, CG height, sensor position): 1 cm to
100 m (a road train is about 50 m long)."""

MASS_KG = Range(1e-2, 1e6, "kg")
"""Masses: 10 g (a sensor) to 1000 t; 1e-300 kg overflows the state matrices."""

INERTIA_KG_M2 = Range(1e-3, 1e8, "kg m^2")
"""Pitch and roll inertias (the seed's car: 637 and 2443 kg m^2)."""

STIFFNESS_N_M = Range(1.0, 1e10, "N/m")
"""Spring and tire rates (the seed's car: 14 900 and 150 000 N/m); 1e308 overflows."""

DAMPING_N_S_M = Range(1e-3, 1e8, "N s/m")
"""Damper rates (zero allowed: undamped); the seed's car: 475 N s/m."""

ROLL_STIFFNESS_N_M_RAD = Range(1.0, 1e10, "N m/rad")
"""Anti-roll bar rates (zero allowed); the seed prints 1.5e6."""

# -------------------------------------------------------------------------- dimensionless
FACTOR = Range(1e-6, 1e3)
"""Dimensionless detection factors (``threshold_factor``, ``min_ratio``, ``end_factor``):
zero or 1e-6 to 1000 times the noise spread or floor (defaults 8, 2, 3)."""

FRACTION = Range(1e-6, 1.0)
"""Fractions (``hit_prominence``): zero or 1e-6 to 1; above 1 no hit can qualify."""


# --------------------------------------------------------------------------------- helpers
def _prefix(where: str) -> str:
    return f"{where}: " if where else ""


def check_range(
    value: Any,
    limit: Range,
    what: str,
    where: str = "",
    *,
    error: type[ValidateError] = ValidateError,
    zero: bool = False,
    signed: bool = False,
) -> float:
    """Return ``value`` as a float if its magnitude lies in ``limit`` (or it is 0 and ``zero``).

    Parameters
    ----------
    value : number
        The value to check (a bool or a non-number is refused).
    limit : Range
        Allowed magnitudes.
    what : str
        The quantity's name in the message (``"length"``).
    where : str
        The place, file first (``"campaign.toml: [road]"``); may be empty.
    error : type
        The :class:`ValidateError` subclass to raise.
    zero : bool
        Also accept exactly 0.
    signed : bool
        Accept negative values (their magnitude is checked); otherwise a value < 0 is refused.

    Raises
    ------
    ValidateError
        ``error("<where>: <what> must be ... , found <value>")``.
    """
    if isinstance(value, bool | str | bytes):
        msg = f"{_prefix(where)}{what} must be a number, found {short_repr(value)}"
        raise error(msg)
    try:
        number = float(value)
    except OverflowError:  # an int beyond the float range
        msg = (
            f"{_prefix(where)}{what} must be at most {limit.hi:g}, found an integer of "
            f"{len(str(value))} digits"
        )
        raise error(msg) from None
    except (TypeError, ValueError):
        msg = f"{_prefix(where)}{what} must be a number, found {short_repr(value)}"
        raise error(msg) from None
    if not math.isfinite(number):
        msg = f"{_prefix(where)}{what} must be finite, found {number!r}"
        raise error(msg)
    if number == 0 and zero:
        return 0.0
    if number < 0 and not signed:
        msg = f"{_prefix(where)}{what} must be {'>= 0' if zero else '> 0'}, found {number:g}"
        raise error(msg)
    if not limit.lo <= abs(number) <= limit.hi:
        span = f"±{limit.hi:g} {limit.unit}".strip() if limit.lo == 0 else limit.text()
        allowed = (
            ("0 or " if zero else "") + "within " + ("±" if signed and limit.lo else "") + span
        )
        msg = f"{_prefix(where)}{what} must be {allowed}, found {number:g}"
        raise error(msg)
    return number


def check_samples(
    n: float,
    what: str,
    where: str = "",
    *,
    error: type[ValidateError] = ValidateError,
    limit: int = MAX_SAMPLES,
) -> int:
    """Return ``n`` as an int if ``0 <= n <= limit`` (default :data:`MAX_SAMPLES`).

    Call it with the size an array *would* have, before allocating it.

    Raises
    ------
    ValidateError
        ``error("<where>: <what> would hold N values, above the limit of L (...)")``.
    """
    try:
        value = float(n)
    except OverflowError:  # an int beyond the float range
        value = math.inf
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(n, bool) or math.isnan(value) or value < 0:
        msg = f"{_prefix(where)}{what}: {n!r} is not a usable number of values"
        raise error(msg)
    if value > limit:
        shown = f"{int(value)}" if value < 1e15 and value.is_integer() else f"{value:.4g}"
        msg = (
            f"{_prefix(where)}{what} would hold {shown} values, above the limit of "
            f"{limit} ({limit * 8 / 2**30:g} GiB of float64)"
        )
        raise error(msg)
    return int(value)


def check_sample_rate(
    fs: Any, what: str, where: str = "", *, error: type[ValidateError] = ValidateError
) -> float:
    """Return ``fs`` as a float if it lies in :data:`SAMPLE_RATE_HZ`.

    Raises
    ------
    ValidateError
        ``error("<where>: <what> must be 0.001 .. 1e+07 Hz, found 1e+300")``.
    """
    return check_range(fs, SAMPLE_RATE_HZ, what, where, error=error)


def check_duration(
    seconds: float, what: str, where: str = "", *, error: type[ValidateError] = ValidateError
) -> float:
    """Refuse a recording or run longer than :data:`MAX_DURATION_S`.

    Raises
    ------
    ValidateError
        ``error("<where>: <what> last(s) 1e+05 s, above the limit of 86400 s (24 h) ...")``.
    """
    if not (math.isfinite(seconds) and seconds <= MAX_DURATION_S):
        msg = (
            f"{_prefix(where)}{what}: {seconds:g} s, above the limit of {MAX_DURATION_S:g} s "
            f"({MAX_DURATION_S / 3600:g} h); is a time or rate in the wrong unit?"
        )
        raise error(msg)
    return seconds


def check_start_time(
    t0: Any, what: str, where: str = "", *, error: type[ValidateError] = ValidateError
) -> float:
    """Return ``t0`` as a float if finite with ``|t0| <= MAX_ABS_START_S``."""
    value = check_range(t0, Range(0.0, MAX_ABS_START_S, "s"), what, where, error=error, signed=True)
    return value


def check_fits_file(
    values: int,
    size: int,
    what: str,
    where: str = "",
    *,
    error: type[ValidateError] = ValidateError,
    bytes_per_value: int = MIN_BYTES_PER_VALUE,
) -> int:
    """Refuse a declared count of ``values`` that a file of ``size`` bytes cannot hold.

    Also checks ``values`` against :data:`MAX_SAMPLES`.

    Raises
    ------
    ValidateError
        ``error("<where>: <what> declares N values; the file (S bytes) can hold at most M
        (corrupt header or truncated file)")``.
    """
    check_samples(values, what, where, error=error)
    room = max(0, size) // bytes_per_value
    if values > room:
        msg = (
            f"{_prefix(where)}{what} declares {values} values, but the file ({size} bytes) "
            f"can hold at most {room} (truncated file or corrupt header)"
        )
        raise error(msg)
    return values


def short_repr(value: Any) -> str:
    """``repr(value)``, cut to 60 characters for messages."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
