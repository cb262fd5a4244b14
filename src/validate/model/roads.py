"""The road registry: the manifest's ``[road] type`` → the road class.

Each class declares its manifest keys (:meth:`~validate.model.road.Road.parameters`: label,
unit, bounds, default) and describes itself (:meth:`~validate.model.road.Road.describe`), so
the manifest parser, the report's parameter tables and its method section work for every
road listed here. A new road type is its :class:`~validate.model.road.Road` subclass and one
line below.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from validate.model.profile import RoadProfile
from validate.model.random_road import ISO8608Road
from validate.model.road import HalfSineBump, Road, TrapezoidalBump

__all__ = ["ROADS"]

ROADS: Mapping[str, type[Road]] = MappingProxyType(
    {
        "half_sine_bump": HalfSineBump,
        "trapezoidal_bump": TrapezoidalBump,
        "profile": RoadProfile,
        "iso8608": ISO8608Road,
    }
)
"""Road types by their ``[road] type`` in ``campaign.toml``."""
