"""Number parsing and conversions the readers share: header numbers, SI conversion, the
sample rate behind a rounded increment, and the check for a file cut mid-line."""

from __future__ import annotations

import math
import os
import re

import numpy as np

from validate.errors import FormatError
from validate.io.raw_bytes import open_binary

__all__ = ["check_last_line", "convert_to_si", "parse_number", "round_sample_rate"]


_NUMBER = re.compile(
    r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)", re.IGNORECASE
)


def parse_number(text: str, *, decimal_comma: bool = False) -> float:
    """Parse one number as written in a header (``4.09600e+003`` or ``4,09600e+003``).

    Only the decimal syntax of the exports is accepted (and ``nan``/``inf``, which the callers
    refuse as non-finite): not Python's extras such as ``2_048``.

    Raises ``ValueError`` when ``text`` is not a number.
    """
    text = text.strip()
    if decimal_comma:
        text = text.replace(",", ".")
    if not _NUMBER.fullmatch(text):
        msg = f"not a number: {text[:40]!r}"
        raise ValueError(msg)
    return float(text)


def convert_to_si(
    values: np.ndarray, scale: float, offset: float, where: str, *, inplace: bool = False
) -> np.ndarray:
    """``values * scale + offset``, refusing a result that is not finite.

    With ``inplace`` (the caller owns a writable ``values``, e.g. a freshly parsed column)
    the conversion overwrites ``values`` instead of allocating a second array, unless the
    result would be out of range (then ``values`` is left as it was).

    Raises
    ------
    FormatError
        ``"<where>: sample i (v) is out of range after the conversion to SI ..."`` when a
        finite value overflows (a huge value, or a tiny ``Coef_A``).
    """
    inplace = inplace and values.flags.writeable and values.size > 0
    if inplace:  # a result out of range is converted afresh, so the message shows the sample
        with np.errstate(over="ignore", invalid="ignore"):
            peak = max(abs(float(values.max())), abs(float(values.min()))) * abs(scale)
            inplace = math.isfinite(peak + abs(offset))
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.multiply(values, scale, out=values if inplace else None)
        if offset != 0.0:
            out += offset
    if not np.all(np.isfinite(out)):
        bad = int(np.flatnonzero(~np.isfinite(out))[0])
        shown = "" if inplace else f" ({float(values[bad]):g})"
        msg = (
            f"{where}: sample {bad}{shown} is out of range after the "
            f"conversion to SI (x {scale:g} + {offset:g})"
        )
        raise FormatError(msg)
    return out


def check_last_line(path: os.PathLike[str] | str) -> None:
    """Refuse a text export whose last line has no line end: it was cut mid-line.

    A file cut in the middle of its last number still has the declared number of values
    (``0.8880885`` cut to ``0.88``), so only the missing line end shows the truncation.

    Raises
    ------
    FormatError
        Naming the last line.
    """
    with open_binary(path) as fh:
        fh.seek(0, os.SEEK_END)
        if fh.tell() == 0:
            return
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) in (b"\n", b"\r"):
            return
        fh.seek(0)
        lines = 1 + sum(chunk.count(b"\n") for chunk in iter(lambda: fh.read(1 << 20), b""))
    msg = (
        f"{path}: line {lines}: the file ends without a line end after the last value "
        "(truncated mid-line?)"
    )
    raise FormatError(msg)


def round_sample_rate(fs: float, rel_tol: float = 5e-6) -> float:
    """Return the shortest decimal sample rate consistent with a rounded increment.

    Parameters
    ----------
    fs : float
        ``1 / dx`` where the increment ``dx`` was stored with limited precision.
    rel_tol : float
        Relative precision of the stored increment: ``5e-6`` for the six significant digits
        of a Fortran ``E13.5`` field (half a unit in the last digit).

    Returns
    -------
    float
        ``round(fs, d)`` for the smallest ``d`` in 0..3 with
        ``|round(fs, d) - fs| <= rel_tol * fs``; ``fs`` itself when none is close enough.

    Notes
    -----
    An increment of 1/65536 s written as ``1.52588E-05`` reads back as 65535.95 Hz; the
    written value is within 3.4e-6 (relative) of 1/65536, so this returns 65536.0. A true rate
    of 2560.5 Hz stays 2560.5: the nearest integers are 2e-4 away.
    """
    if not math.isfinite(fs) or fs <= 0:
        return fs
    for digits in range(4):
        candidate = round(fs, digits)
        if candidate > 0 and abs(candidate - fs) <= rel_tol * fs:
            return float(candidate)
    return float(fs)
