"""Simulate a vehicle model over a road at given speeds: exact discrete-time solution.

Time 0 is the instant the (front) wheel reaches the bump. Speeds are km/h at this interface
and m/s inside. Linear models are solved with the matrix exponential and a first-order hold
on the road displacement (:mod:`validate.system.linear`): the output grid is ``t = k/fs``,
and while the road under a wheel changes the recursion sub-steps so that every
``max_step_length`` of road (1/1000 of a half-sine bump) gets at least one step.

Besides the built-in parameter objects, :func:`simulate` and :func:`simulate_sweep` take any
:class:`~validate.system.dynamics.DynamicModel` (a bond graph): a linear one runs on the same
exact solution, a nonlinear one on an adaptive integrator (:mod:`validate.model.dynamic_run`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pandas as pd

from validate.errors import ModelError
from validate.model.contact import simulate_unilateral
from validate.model.dynamic_run import simulate_dynamic, sweep_dynamic
from validate.model.full_car import full_car_graph, full_car_sensor, full_car_state_space
from validate.model.params import FullCarParams, QuarterCarParams
from validate.model.quarter_car import quarter_car_graph, quarter_car_state_space
from validate.model.road import Road
from validate.model.run_checks import MIN_BUMP_SAMPLES, check_run, speeds_ms
from validate.system.dynamics import DynamicModel
from validate.system.linear import StateSpace

__all__ = ["MIN_BUMP_SAMPLES", "simulate", "simulate_sweep", "state_space", "vehicle_model"]

Track = Literal["both", "left", "right"]


def state_space(
    params: QuarterCarParams | FullCarParams | DynamicModel,
    *,
    sensor: tuple[float, float] | None = None,
    road_input: Literal["velocity", "displacement"] | None = None,
) -> StateSpace:
    """Return the state-space form (A, B, C, D and names) of a linear model.

    Parameters
    ----------
    params : QuarterCarParams, FullCarParams or a linear bond graph
        The vehicle. A bond graph (anything with ``state_space()``) gives its own form,
        driven by the road velocities.
    sensor : (float, float), optional
        Full car only: body point (x forward, y left) from the CG for
        ``sensor_acceleration``; default the front-left strut top (a, w/2).
    road_input : {"velocity", "displacement"}, optional
        Quarter car: ``velocity`` (default) gives the bond graph's form, states
        p_I3, q_C6, p_I9, q_C11 driven by ṙ; ``displacement`` the equivalent form driven by r.
        The full car is always driven by the four road displacements.

    Returns
    -------
    StateSpace
        Unpacks as ``A, B, C, D``.

    Raises
    ------
    ModelError
        For an unknown parameter type, a sensor given for the quarter car, a road input
        the model does not offer, or a nonlinear bond graph.
    """
    if isinstance(params, QuarterCarParams):
        _no_sensor(sensor)
        return quarter_car_state_space(params, road_input=road_input or "velocity")
    if isinstance(params, FullCarParams):
        if road_input not in (None, "displacement"):
            msg = f"the full car is driven by road displacement only, got road_input={road_input!r}"
            raise ModelError(msg)
        return full_car_state_space(params, sensor=sensor)
    graph_form = getattr(params, "state_space", None)
    if callable(graph_form) and isinstance(params, DynamicModel):
        _no_vehicle_options(sensor=sensor, unilateral_tire=False)
        if road_input not in (None, "velocity"):
            msg = f"a bond graph's state space is driven by road velocity, got {road_input!r}"
            raise ModelError(msg)
        ss = graph_form()
        if not isinstance(ss, StateSpace):
            msg = f"{type(params).__name__}.state_space() returned {type(ss).__name__}"
            raise ModelError(msg)
        return ss
    msg = (
        "params must be QuarterCarParams or FullCarParams, or a linear bond graph, got "
        f"{type(params).__name__}"
    )
    raise ModelError(msg)


def _no_sensor(sensor: object) -> None:
    if sensor is not None:
        msg = "sensor=(x, y) applies to the full car only; the quarter car has one body point"
        raise ModelError(msg)


def vehicle_model(
    params: QuarterCarParams | FullCarParams,
    *,
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
    unilateral_tire: bool = False,
) -> DynamicModel:
    """The built-in bond graph that simulates ``params`` (compiled once per value set).

    Raises
    ------
    ModelError
        For a sensor or a track given to the quarter car, or a unilateral tire on the full car.
    """
    if isinstance(params, QuarterCarParams):
        _no_sensor(sensor)
        if track != "both":
            msg = f"track={track!r} applies to the full car only"
            raise ModelError(msg)
        return quarter_car_graph(params, unilateral=bool(unilateral_tire))
    if isinstance(params, FullCarParams):
        if unilateral_tire:
            msg = "unilateral_tire=True is available for the quarter car only"
            raise ModelError(msg)
        if track not in ("both", "left", "right"):
            msg = (
                "track must be 'both', 'left' or 'right' (the bump's lateral extent), "
                f"got {track!r}"
            )
            raise ModelError(msg)
        return full_car_graph(params, None if sensor is None else full_car_sensor(sensor))
    msg = f"params must be QuarterCarParams or FullCarParams, got {type(params).__name__}"
    raise ModelError(msg)


def _no_vehicle_options(*, sensor: object, unilateral_tire: bool) -> None:
    """Refuse the options that only the built-in parameter objects take."""
    if sensor is not None:
        msg = "sensor=(x, y) applies to FullCarParams; declare the sensor as a model output"
        raise ModelError(msg)
    if unilateral_tire:
        msg = "unilateral_tire=True applies to QuarterCarParams; declare the C unilateral"
        raise ModelError(msg)


def simulate(
    params: QuarterCarParams | FullCarParams | DynamicModel,
    road: Road,
    speed_kmh: float,
    *,
    fs: float,
    duration: float,
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
    unilateral_tire: bool = False,
) -> pd.DataFrame:
    """Simulate one pass over ``road`` at ``speed_kmh``, starting at rest at equilibrium.

    Parameters
    ----------
    params : QuarterCarParams, FullCarParams or DynamicModel
        The vehicle model: a built-in one, or a model with ``dynamics()`` (a
        :class:`~validate.bondgraph.BondGraph`), whose declared outputs become the columns.
    road : Road
        The road input (:class:`HalfSineBump`, :class:`TrapezoidalBump`,
        :class:`RoadProfile`, :class:`ISO8608Road`).
    speed_kmh : float
        Vehicle speed, km/h, > 0.
    fs : float
        Output sampling frequency, Hz; must put at least 10 samples on a bump.
    duration : float
        Length of the run, s; ``round(duration·fs)`` samples at ``t = k/fs``.
    sensor : (float, float), optional
        Full car: body point (x forward, y left, m from the CG) whose acceleration is
        ``sensor_acceleration`` and ``sprung_acceleration``; default front-left strut top.
    track : {"both", "left", "right"}
        Full car (or a model with left/right road inputs): the bump spans the road, or lies
        under the left or right wheels only.
    unilateral_tire : bool
        Quarter car: let the tire leave the road (no tension) and integrate the switching
        model with event detection (:func:`validate.model.contact.simulate_unilateral`).

    Returns
    -------
    pandas.DataFrame
        Indexed by ``time`` (s, 0 = the front wheel reaches the bump). Quarter car columns:
        ``sprung_acceleration``, ``unsprung_acceleration`` (m/s²), ``suspension_deflection``,
        ``tire_deflection`` (m, compression positive), ``tire_force`` (N, dynamic). Full car:
        ``body_acceleration_cg``, ``sensor_acceleration``, ``sprung_acceleration``,
        ``pitch_acceleration``, ``roll_acceleration`` (rad/s²) and per corner
        (``fl``, ``fr``, ``rl``, ``rr``) ``suspension_deflection_*``, ``wheel_acceleration_*``,
        ``tire_deflection_*``, ``tire_force_*``. ``df.attrs`` records the model and settings.
        A DynamicModel: its declared outputs; ``df.attrs["solver"]`` says how it was solved.

    Raises
    ------
    ModelError
        For a speed <= 0 or not finite, fs or duration <= 0, fs too low to put 10 samples on
        the bump (the message gives the fs that would work), or a road too short for the run.
    """
    n = check_run(fs, duration)
    speeds = speeds_ms(speed_kmh)
    if speeds.size != 1:
        msg = "simulate takes one speed; use simulate_sweep for several"
        raise ModelError(msg)
    model: DynamicModel
    if isinstance(params, QuarterCarParams | FullCarParams):
        model = vehicle_model(params, sensor=sensor, track=track, unilateral_tire=unilateral_tire)
    else:
        _no_vehicle_options(sensor=sensor, unilateral_tire=unilateral_tire)
        model = params
    if isinstance(params, QuarterCarParams) and unilateral_tire:
        return simulate_unilateral(params, road, float(speed_kmh), fs=fs, duration=duration)
    df = simulate_dynamic(
        model, road, float(speeds[0]), speed_kmh=float(speed_kmh), fs=float(fs), n=n, track=track
    )
    if isinstance(params, QuarterCarParams | FullCarParams):
        name = "quarter_car" if isinstance(params, QuarterCarParams) else "full_car"
        df.attrs.update({"model": name, "unilateral_tire": False})
    return df


def simulate_sweep(
    params: QuarterCarParams | FullCarParams | DynamicModel,
    road: Road,
    speeds_kmh: Sequence[float] | np.ndarray,
    *,
    fs: float,
    duration: float,
    output: str = "sprung_acceleration",
    sensor: tuple[float, float] | None = None,
    track: Track = "both",
    unilateral_tire: bool = False,
) -> np.ndarray:
    """Simulate many speeds at once and return one output for each.

    Parameters
    ----------
    params, road, fs, duration, sensor, track, unilateral_tire
        As for :func:`simulate`.
    speeds_kmh : sequence of float
        Speeds, km/h, each > 0.
    output : str
        Output name (a column of :func:`simulate`).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(speeds_kmh), round(duration·fs))``; row i equals
        ``simulate(params, road, speeds_kmh[i], ...)[output]``.

    Notes
    -----
    All speeds share the discrete-time model (``e^{Ah}`` does not depend on speed), so the
    modal recursion runs over a (speeds × samples) array at once, and after the bump the
    decay of every mode is one matrix product for all speeds. The unilateral tire switches
    model where the wheel leaves and regains the road, at times that depend on the speed: its
    graph's rows are one event-driven run each, as :func:`~validate.model.contact.
    simulate_unilateral` runs it.
    """
    n = check_run(fs, duration)
    speeds = speeds_ms(speeds_kmh)
    model: DynamicModel
    if isinstance(params, QuarterCarParams | FullCarParams):
        model = vehicle_model(params, sensor=sensor, track=track, unilateral_tire=unilateral_tire)
    else:
        _no_vehicle_options(sensor=sensor, unilateral_tire=unilateral_tire)
        model = params
    if isinstance(params, QuarterCarParams) and unilateral_tire and output == "tire_deflection":
        # the graph's C deflection is not the tire's compression while airborne: from the
        # force, as simulate_unilateral derives it
        force = sweep_dynamic(
            model, road, speeds, fs=float(fs), n=n, output="tire_force", track=track
        )
        return force / params.tire_stiffness
    return sweep_dynamic(model, road, speeds, fs=float(fs), n=n, output=output, track=track)
