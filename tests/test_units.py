"""Unit normalisation and conversion to SI."""

from __future__ import annotations

import pytest

from validate.units import STANDARD_GRAVITY, normalise_unit, quantity_of, to_si


@pytest.mark.parametrize(
    "spelling", ["m/s2", "m/s^2", "m/s²", "m/s**2", "m.s-2", " m/s^2 ", "[m/s^2]", "M/S2"]
)
def test_acceleration_spellings(spelling):
    assert normalise_unit(spelling) == "m/s^2"
    conversion = to_si(spelling)
    assert (conversion.si, conversion.scale, conversion.quantity) == ("m/s^2", 1.0, "acceleration")


def test_gravity_and_scaled_units():
    assert STANDARD_GRAVITY == 9.80665
    assert to_si("g").scale == 9.80665
    assert to_si("G").si == "m/s^2"
    assert to_si("mg").scale == pytest.approx(9.80665e-3)
    assert to_si("mm").scale == pytest.approx(1e-3)
    assert to_si("kPa").si == "Pa"
    assert to_si("ms").scale == pytest.approx(1e-3)
    assert quantity_of("N") == "force"


def test_speeds_of_gps_loggers():
    """A GPS logger writes km/h, kph or mph. Was: mph "not a speed"."""
    assert to_si("km/h").scale == to_si("kph").scale == pytest.approx(1000.0 / 3600.0)
    assert to_si("mph").scale == pytest.approx(1609.344 / 3600.0, rel=1e-15)  # the mile
    assert {to_si(u).quantity for u in ("km/h", "kph", "mph", "MPH", "m/s")} == {"velocity"}


def test_unknown_unit_kept_as_written():
    conversion = to_si("furlong/fortnight")
    assert (conversion.si, conversion.scale, conversion.quantity) == (
        "furlong/fortnight",
        1.0,
        "unknown",
    )
