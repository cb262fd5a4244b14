"""Unit strings: normalisation and conversion to SI.

Readers call :func:`to_si` on the unit they find in a file; the result says which SI unit the
samples are converted to and how (``SI = raw * scale + offset``), and the reader keeps the
original unit in the signal's metadata.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = [
    "STANDARD_GRAVITY",
    "UnitConversion",
    "a_quantity",
    "normalise_unit",
    "quantity_of",
    "si_unit",
    "to_si",
]

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity in m/s² (CGPM 1901); ``1 g`` is this many m/s²."""

_SUPERSCRIPTS = str.maketrans({"²": "^2", "³": "^3", "⁴": "^4", "·": "*", "µ": "u", "μ": "u"})

# normalised spelling -> (SI unit, scale to SI, quantity)
_UNITS: dict[str, tuple[str, float, str]] = {
    "m/s^2": ("m/s^2", 1.0, "acceleration"),
    "mm/s^2": ("m/s^2", 1e-3, "acceleration"),
    "g": ("m/s^2", STANDARD_GRAVITY, "acceleration"),
    "mg": ("m/s^2", STANDARD_GRAVITY * 1e-3, "acceleration"),
    "m/s": ("m/s", 1.0, "velocity"),
    "mm/s": ("m/s", 1e-3, "velocity"),
    "km/h": ("m/s", 1.0 / 3.6, "velocity"),
    "kph": ("m/s", 1.0 / 3.6, "velocity"),
    "mph": ("m/s", 0.44704, "velocity"),  # the international mile, 1609.344 m, an hour
    "mi/h": ("m/s", 0.44704, "velocity"),
    "m": ("m", 1.0, "displacement"),
    "mm": ("m", 1e-3, "displacement"),
    "um": ("m", 1e-6, "displacement"),
    "cm": ("m", 1e-2, "displacement"),
    "n": ("N", 1.0, "force"),
    "kn": ("N", 1e3, "force"),
    "pa": ("Pa", 1.0, "pressure"),
    "kpa": ("Pa", 1e3, "pressure"),
    "bar": ("Pa", 1e5, "pressure"),
    "v": ("V", 1.0, "voltage"),
    "mv": ("V", 1e-3, "voltage"),
    "s": ("s", 1.0, "time"),
    "ms": ("s", 1e-3, "time"),
    "rad": ("rad", 1.0, "angle"),
    "deg": ("rad", 3.141592653589793 / 180.0, "angle"),
    "rad/s^2": ("rad/s^2", 1.0, "angular acceleration"),
    "": ("", 1.0, "unknown"),
}

_SI_SPELLING = {"n": "N", "pa": "Pa", "v": "V"}


@dataclass(frozen=True, kw_only=True)
class UnitConversion:
    """How samples in ``original`` are converted to ``si``: ``SI = raw * scale + offset``."""

    original: str
    si: str
    scale: float
    offset: float = 0.0
    quantity: str = "unknown"


def normalise_unit(unit: str) -> str:
    """Return the normalised spelling of a unit string.

    Parameters
    ----------
    unit : str
        A unit as written in a file: ``"m/s2"``, ``"m/s^2"``, ``"m/s²"``, ``"m/s**2"``,
        ``"m.s-2"``, ``"G"``, ``" g "``.

    Returns
    -------
    str
        ``"m/s^2"`` for all spellings of metres per second squared, ``"g"`` for gravity units,
        other units lower-cased with the SI capitals restored (``N``, ``Pa``, ``V``); unknown
        units come back stripped but otherwise unchanged.
    """
    raw = unit.strip().translate(_SUPERSCRIPTS)
    u = raw.replace(" ", "").replace("**", "^")
    u = re.sub(r"^([a-z]*m)\.s-2$", r"\1/s^2", u, flags=re.IGNORECASE)
    u = re.sub(r"/s2$", "/s^2", u, flags=re.IGNORECASE)
    u = re.sub(r"\[|\]|\(|\)", "", u)
    low = u.lower()
    if low in {"g", "gn", "g0"}:
        return "g"
    if low in _UNITS:
        if low in _SI_SPELLING:
            return _SI_SPELLING[low]
        return "mg" if u in {"mg", "mG"} else low
    return raw


def quantity_of(unit: str) -> str:
    """Return the physical quantity a (normalised or raw) unit measures, or ``"unknown"``."""
    entry = _UNITS.get(normalise_unit(unit).lower())
    return entry[2] if entry else "unknown"


_SI_OF_QUANTITY = {quantity: si for si, _, quantity in _UNITS.values() if quantity != "unknown"}


def a_quantity(quantity: str) -> str:
    """A quantity's word with its article, for messages: ``an acceleration``, ``a
    displacement``, ``an angular acceleration``."""
    return f"{'an' if quantity[:1] in tuple('aeiou') else 'a'} {quantity}"


def si_unit(quantity: str) -> str:
    """The SI unit of a physical quantity as :func:`quantity_of` names it (``"displacement"``
    -> ``"m"``); ``""`` for ``"unknown"`` or a quantity this module does not know."""
    return _SI_OF_QUANTITY.get(quantity, "")


def to_si(unit: str) -> UnitConversion:
    """Return the conversion of samples in ``unit`` to SI.

    Parameters
    ----------
    unit : str
        The unit as found in a file or given by the user.

    Returns
    -------
    UnitConversion
        ``si`` is the normalised SI unit and ``SI = raw * scale``. A unit this module does not
        know is kept as it is (scale 1, quantity ``"unknown"``); the reader records that.

    Notes
    -----
    ``g`` means the standard acceleration of gravity, 9.80665 m/s².
    """
    norm = normalise_unit(unit)
    entry = _UNITS.get(norm.lower())
    if entry is None:
        return UnitConversion(original=unit, si=norm, scale=1.0, quantity="unknown")
    si, scale, quantity = entry
    return UnitConversion(original=unit, si=si, scale=scale, quantity=quantity)
