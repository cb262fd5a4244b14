"""Plain formatting helpers of the report: numbers, anchors, verdicts, parameter lists.

No jinja2 and no matplotlib here: these are pure functions the templates call as filters
and the tests call to know what the report prints.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from validate.units import quantity_of

__all__ = [
    "MISSING",
    "SHORT_TEXT",
    "SIGNIFICANT_DIGITS",
    "anchor_ids",
    "clean_text",
    "css_string",
    "display_unit",
    "format_at",
    "format_beside",
    "format_limit",
    "format_number",
    "format_percent",
    "format_uncertain",
    "format_uncertainty",
    "format_value",
    "is_missing",
    "merge_texts",
    "quantity_label",
    "run_anchor",
    "shorten",
    "spectrum_unit",
    "text_key",
    "verdict",
    "verdict_class",
]

SIGNIFICANT_DIGITS = 4
"""Significant digits of every number the report prints (``format(x, ".4g")``)."""


def display_unit(unit: str) -> str:
    """An SI unit as printed: ``m/s^2`` → ``m/s²`` (other exponents stay ``^``)."""
    return unit.replace("^2", "²").replace("^3", "³")


def quantity_label(unit: str) -> str:
    """An axis label for values in the SI ``unit``: its quantity and the unit as printed
    (``m/s^2`` → ``acceleration (m/s²)``, ``m`` → ``displacement (m)``; ``value`` for a unit
    :mod:`validate.units` does not know)."""
    quantity = quantity_of(unit)
    name = "value" if quantity == "unknown" else quantity
    return f"{name} ({display_unit(unit)})" if unit else name


_TIMES_SECOND = {"m/s^2": "m/s", "m/s": "m", "rad/s^2": "rad/s"}


def spectrum_unit(unit: str) -> str:
    """The unit of a Fourier-transform magnitude |X(f)| = |Δt Σ x_n e^(−j2πfnΔt)| of values in
    ``unit``: ``unit`` times a second, as printed (``m/s^2`` → ``m/s``, ``m`` → ``m s``)."""
    if unit in _TIMES_SECOND:
        return display_unit(_TIMES_SECOND[unit])
    return f"{display_unit(unit)} s" if unit else "s"


MISSING = "—"
"""What the report prints for a missing value (None, NaN, an empty cell)."""

SHORT_TEXT = 72
"""Longest warning, in characters, that the summary table shows whole on screen
(:func:`shorten`); the run's section and the printed page show every warning whole."""

_ANCHOR_BAD = re.compile(r"[^A-Za-z0-9_-]")
_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?(?![\w])")
"""A number in a sentence: not part of a word (``v20a``, ``s^2`` keeps its ``2``)."""
_CLAUSE_END = re.compile(r": | \(|; |, | — ")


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


def format_percent(value: Any, *, signed: bool = True) -> str:
    """A fraction shown in percent: ``100 * value`` to :data:`SIGNIFICANT_DIGITS` significant
    digits, with an explicit ``+`` on a positive signed value (``0.08588`` prints as
    ``+8.588``), or :data:`MISSING`. The unit (``%``) goes in the header or after the number;
    the files keep the fraction (display only)."""
    if is_missing(value):
        return MISSING
    text = format_number(100 * float(value))
    return f"+{text}" if signed and float(value) > 0 and text[0].isdigit() else text


def format_beside(
    value: Any,
    limit: Any = None,
    *,
    percent: bool = False,
    signed: bool = False,
    absolute: bool = False,
    decimals: int | None = None,
) -> str:
    """:func:`format_number` of ``value`` (:func:`format_percent` with ``percent``; with
    ``decimals``, that many decimals instead of significant digits: the terminal's table),
    with as many more digits as it takes to show it on its own side of ``limit`` (of
    ``|value|`` with ``absolute``), or at it only when it is at it: ``0.050225`` against
    ``0.05`` prints ``+5.023`` in percent, not ``+5.0``, and ``0.0505562`` against
    ``0.0505558`` ``+5.05562``, not ``+5.056`` beside a limit of ``5.056``. Was: a failing
    value printed as its limit. :data:`MISSING` for a missing value; as
    :func:`format_number` without a limit."""
    scale = 100.0 if percent else 1.0
    if decimals is not None and not is_missing(value):
        base = format(scale * float(value), f"{'+' if signed else ''}.{decimals}f")
    else:
        base = format_percent(value, signed=signed) if percent else format_number(value)
    if is_missing(value) or is_missing(limit) or not math.isfinite(float(value)):
        return base
    x, bound = float(value), float(limit)

    def side(v: float) -> int:
        t = abs(v) if absolute else v
        return (t > bound) - (t < bound)

    wanted = side(x)
    first = SIGNIFICANT_DIGITS if decimals is None else decimals
    text = base
    for digits in range(first, first + 14):
        text = format(scale * x, f".{digits}{'g' if decimals is None else 'f'}")
        if side(float(text) / scale) == wanted:
            break
    return f"+{text}" if signed and x > 0 and text[0].isdigit() else text


def format_limit(limit: Any, *, percent: bool = False) -> str:
    """A criterion's limit as the manifest gives it, every digit (``0.0505558`` in percent:
    ``5.05558``; :data:`MISSING` for none): a limit is a number a reviewer checks, not a
    measured one to round."""
    if is_missing(limit):
        return MISSING
    return format(float(limit) * (100.0 if percent else 1.0), ".12g")


def _gum_place(uncertainty: Any, digits: int) -> tuple[int, float] | None:
    """The decimal place that keeps ``digits`` significant digits of ``uncertainty`` (GUM
    7.2.6), and the uncertainty rounded there; None for a missing, zero or infinite one."""
    if is_missing(uncertainty) or float(uncertainty) == 0 or not math.isfinite(float(uncertainty)):
        return None
    u = float(uncertainty)
    place = digits - 1 - math.floor(math.log10(abs(u)))
    u_rounded = round(u, place)
    if u_rounded and math.floor(math.log10(abs(u_rounded))) > math.floor(math.log10(abs(u))):
        place -= 1  # 0.0996 -> 0.10: still two significant digits
        u_rounded = round(u, place)
    return place, u_rounded


def format_uncertainty(uncertainty: Any, digits: int = 2) -> str:
    """An uncertainty printed alone, to ``digits`` significant digits as GUM 7.2.6 asks,
    trailing zeros kept (``0.0400`` prints as ``0.040``, not ``0.04``), or :data:`MISSING`."""
    gum = _gum_place(uncertainty, digits)
    if gum is None:
        return format_number(uncertainty)
    place, u_rounded = gum
    return f"{u_rounded:.{max(place, 0)}f}"


def format_at(value: Any, uncertainty: Any, digits: int = 2) -> str:
    """``value`` rounded to the decimal place of ``uncertainty`` at ``digits`` significant
    digits (GUM 7.2.6: the bounds of an interval ``E ± U`` at the place of ``U``)."""
    gum = _gum_place(uncertainty, digits)
    if gum is None or is_missing(value):
        return format_number(value)
    return f"{round(float(value), gum[0]) + 0.0:.{max(gum[0], 0)}f}"


def format_uncertain(value: Any, uncertainty: Any, digits: int = 2) -> str:
    """``value ± uncertainty`` rounded as GUM 7.2.6 asks: the uncertainty to ``digits``
    significant digits, the value to the same decimal place (``5.045 ± 0.08719`` prints as
    ``5.045 ± 0.087``; ``12.3456 ± 1.26`` as ``12.3 ± 1.3``).

    A missing value prints :data:`MISSING`; a missing, zero or infinite uncertainty leaves
    the value at :data:`SIGNIFICANT_DIGITS` and prints the uncertainty as is.
    """
    if is_missing(value):
        return MISSING
    if is_missing(uncertainty):
        return format_number(value)
    return f"{format_at(value, uncertainty, digits)} ± {format_uncertainty(uncertainty, digits)}"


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


def shorten(text: str, limit: int = SHORT_TEXT) -> str:
    """``text`` cut for a table cell: whole when it has at most ``limit`` characters, else up
    to the end of its first clause (``": "``, ``" ("``, ``"; "``, ``", "``) when that ends
    after a third of ``limit``, else at the last space before ``limit``; then ``" …"``.

    Examples: ``"tire lift-off in the quarter car at 20.1 km/h (dynamic unloading ...) ..."``
    gives ``"tire lift-off in the quarter car at 20.1 km/h …"``.
    """
    if len(text) <= limit:
        return text
    for m in _CLAUSE_END.finditer(text):
        if m.start() > limit:
            break
        if m.start() >= limit // 3:
            return text[: m.start()].rstrip() + " …"
    cut = text.rfind(" ", 0, limit)
    return text[: cut if cut > 0 else limit].rstrip() + " …"


def text_key(text: str) -> str:
    """``text`` with each number replaced by ``#``: warnings of several runs that differ only
    in their numbers (a speed, a force) share a key (:func:`merge_texts`)."""
    return _NUMBER.sub("#", text)


def merge_texts(texts: Sequence[str]) -> str:
    """Texts that share one :func:`text_key` written once, each number as the range it takes.

    Parameters
    ----------
    texts : sequence of str
        Non-empty; all with the same :func:`text_key`.

    Returns
    -------
    str
        The common text; where the texts hold different numbers, ``"lo–hi"`` (``"lo to hi"``
        when ``lo`` is negative) with the numbers as written: ``"at 20.1 km/h"`` and ``"at
        46.9 km/h"`` give ``"at 20.1–46.9 km/h"``.

    Raises
    ------
    ValueError
        When ``texts`` is empty or their keys differ.
    """
    if not texts or len({text_key(t) for t in texts}) != 1:
        msg = f"merge_texts needs texts of one key, got {len(texts)} text(s) of different keys"
        raise ValueError(msg)
    numbers = [_NUMBER.findall(t) for t in texts]
    slots = iter(list(zip(*numbers, strict=True)))

    def slot(_: re.Match[str]) -> str:
        values = next(slots)
        if len(set(values)) == 1:
            return values[0]
        lo = min(values, key=float)
        hi = max(values, key=float)
        return f"{lo} to {hi}" if float(lo) < 0 else f"{lo}–{hi}"

    return _NUMBER.sub(slot, texts[0])


def css_string(text: str) -> str:
    """``text`` as the body of a CSS string (``content: "..."``): every character but ASCII
    letters and digits written as a CSS hex escape and its terminating space (``<`` as
    ``\\3c ``, a space as ``\\20 ``), so that nothing in it can end the string, the rule or
    the ``<style>`` element."""
    return "".join(ch if ch.isascii() and ch.isalnum() else f"\\{ord(ch):x} " for ch in text)


def verdict(value: str | None) -> str:
    """A run's verdict as shown: one of ``VERDICTS`` (``"not_compared"`` when missing)."""
    if is_missing(value):
        return "not_compared"
    return str(value)


def verdict_class(value: str | None) -> str:
    """CSS class of a verdict: ``pass``, ``fail`` (failed, outside the validity domain or not
    compared) or ``none`` (no criteria)."""
    shown = verdict(value)
    if shown == "pass":
        return "pass"
    return "none" if shown == "no_criteria" else "fail"
