"""Vehicle models (quarter car, 7-DOF full car), road inputs and their exact simulation.

Public names::

    QuarterCarParams, FullCarParams          frozen, validated parameter objects
    VEHICLE_PARAMETERS, Parameter            each parameter's key, label, unit and bounds
    Road                                     the interface of every road input
    HalfSineBump, TrapezoidalBump,           road inputs (height over distance, zero
    RoadProfile, ISO8608Road                 before the bump)
    ROADS                                    the road registry: [road] type -> class
    state_space(params)                      A, B, C, D with named states and outputs
    simulate(params, road, speed_kmh, ...)   DataFrame indexed by time (s)
    simulate_sweep(params, road, speeds)     (speeds, samples) array, vectorised
    peak_table(params, road, speeds, ...)    one row of peaks per speed
    tire_lift_off(df, params)                LiftOff: when the tire would leave the road
    DynamicModel, LinearDynamics,            the protocol simulate() accepts besides the
    HybridDynamics, RoadInput                parameter objects (a bond graph implements it)

Speeds are km/h at this interface and m/s inside; time 0 is the instant the (front) wheel
reaches the bump; all outputs are dynamic (zero at the static equilibrium).
"""

from __future__ import annotations

from validate.model.contact import (
    LiftOff,
    simulate_unilateral,
    tire_lift_off,
    tire_lift_off_at,
    worst_tire,
)
from validate.model.full_car import CORNERS
from validate.model.params import (
    SEED_ANTI_ROLL_AS_PRINTED,
    VEHICLE_PARAMETERS,
    FullCarParams,
    Parameter,
    QuarterCarParams,
)
from validate.model.peaks import peak_table
from validate.model.profile import RoadProfile
from validate.model.quarter_car import StaticEquilibrium, static_equilibrium
from validate.model.random_road import ISO8608Road
from validate.model.road import HalfSineBump, Road, TrapezoidalBump
from validate.model.roads import ROADS
from validate.model.simulation import MIN_BUMP_SAMPLES, simulate, simulate_sweep, state_space
from validate.system.dynamics import DynamicModel, HybridDynamics, LinearDynamics, RoadInput
from validate.system.linear import StateSpace

__all__ = [
    "CORNERS",
    "MIN_BUMP_SAMPLES",
    "ROADS",
    "SEED_ANTI_ROLL_AS_PRINTED",
    "VEHICLE_PARAMETERS",
    "DynamicModel",
    "FullCarParams",
    "HalfSineBump",
    "HybridDynamics",
    "ISO8608Road",
    "LiftOff",
    "LinearDynamics",
    "Parameter",
    "QuarterCarParams",
    "Road",
    "RoadInput",
    "RoadProfile",
    "StateSpace",
    "StaticEquilibrium",
    "TrapezoidalBump",
    "peak_table",
    "simulate",
    "simulate_sweep",
    "simulate_unilateral",
    "state_space",
    "static_equilibrium",
    "tire_lift_off",
    "tire_lift_off_at",
    "worst_tire",
]
