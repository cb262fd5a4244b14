"""Plain formatting helpers of the report: numbers, anchors, verdicts, parameter lists.

No jinja2 and no matplotlib here: these are pure functions the templates call as filters
and the tests call to know what the report prints.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

__all__ = [
    "MISSING",
    "SIGNIFICANT_DIGITS",
    "anchor_ids",
    "clean_text",
    "format_number",
    "format_value",
    "is_missing",
    "run_anchor",
    "verdict",
    "verdict_class",
]

SIGNIFICANT_DIGITS = 4
"""Significant digits of every number the report prints (``format(x, ".4g")``)."""

MISSING = "—"
"""What the report prints for a missing value (None, NaN, an empty cell)."""

_ANCHOR_BAD = re.compile(r"[^A-Za-z0-9_-]")


def is_missing(value: Any) -> bool:
    """True for None, NaN (float or numpy), ``pandas.NA``/``NaT`` and the empty string."""
    if value is None:
        return True
    if isinstance(value, str):
        return value == ""
    try:
        return bool(value != value)  # NaN, NA-like
    except (TypeError, ValueError):
        return False


def format_number(value: Any, digits: int = SIGNIFICANT_DIGITS) -> str:
    """Format a number with ``digits`` significant digits, or :data:`MISSING`.

    Parameters
    ----------
    value : float, int, numpy scalar or None
        The value.
    digits : int
        Significant digits (default :data:`SIGNIFICANT_DIGITS`).

    Returns
    -------
    str
        ``format(float(value), f".{digits}g")`` (ASCII minus, exponent form only for very
        large or small values, e.g. ``1.235e+06``), ``"inf"``/``"-inf"`` for infinities,
        :data:`MISSING` for None or NaN. Booleans print as ``"yes"``/``"no"``.
    """
    if is_missing(value):
        return MISSING
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    out = format(x, f".{digits}g")
    return "0" if out == "-0" else out


def format_value(value: Any) -> str:
    """Format a parameter value of any type for the provenance tables.

    Floats print with up to 12 significant digits (``format(x, ".12g")``: a parameter
    shows as given, 14900.0 as ``14900``), integers as they are; strings are returned
    as they are (the template escapes them); sequences and mappings element-wise.
    """
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return format(float(value), ".12g")  # parameters as given, not rounded to 4 digits
    if isinstance(value, str):
        return value
    if isinstance(value, Mapping):
        return ", ".join(f"{k} = {format_value(v)}" for k, v in value.items())
    if isinstance(value, Iterable):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def run_anchor(run_id: str) -> str:
    """The HTML id of a run's section: ``"run-" + re.sub(r"[^A-Za-z0-9_-]", "-", run_id)``."""
    return "run-" + _ANCHOR_BAD.sub("-", str(run_id))


def anchor_ids(run_ids: Iterable[str]) -> list[str]:
    """:func:`run_anchor` of each id, made unique with ``-2``, ``-3`` ... suffixes.

    Two ids that differ only in characters outside ``[A-Za-z0-9_-]`` (``"a b"`` and
    ``"a-b"``) would otherwise share an anchor.
    """
    seen: set[str] = set()
    out = []
    for run_id in run_ids:
        base = anchor = run_anchor(run_id)
        n = 1
        while anchor in seen:
            n += 1
            anchor = f"{base}-{n}"
        seen.add(anchor)
        out.append(anchor)
    return out


_UNSAFE = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""Control characters (C0 but tab and line ends, DEL) and the bidirectional overrides and
isolates (U+202A-U+202E, U+2066-U+2069, LRM/RLM) that could hide or reorder text."""


def clean_text(text: str) -> str:
    """``text`` with :data:`_UNSAFE` characters replaced by U+FFFD. Applied to every value the
    report's templates print, so a title or file name from a manifest cannot reorder or hide
    text."""
    return _UNSAFE.sub("\ufffd", text)


def verdict(value: str | None) -> str:
    """A run's verdict as shown: one of ``VERDICTS`` (``"not compared"`` when missing)."""
    if is_missing(value):
        return "not compared"
    return str(value)


def verdict_class(value: str | None) -> str:
    """CSS class of a verdict: ``pass``, ``fail`` (failed or not compared) or ``none``."""
    shown = verdict(value)
    if shown == "pass":
        return "pass"
    return "none" if shown == "no criteria" else "fail"
