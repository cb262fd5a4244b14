"""The built-in bond-graph models reproduce the hand-written models they replaced to 1e-9.

``validate.model`` simulates QuarterCarParams and FullCarParams with the built-in graphs; the
references are the hand-written forms kept in ``tests/_hand_models.py``: the quarter car (the
seed's appendix in matrix form), the 7-DOF full car (Lagrange's equations) and the unilateral
tire (an event-driven DOP853 integration of the Newtonian equations, run at rtol 1e-12).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import _hand_models as hand_models
from test_bondgraph import ISSUE_FILE
from validate.bondgraph import builtin_bond_graph, load_bond_graph, parse_bond_graph
from validate.model import (
    FullCarParams,
    HalfSineBump,
    QuarterCarParams,
    peak_table,
    simulate,
    simulate_sweep,
    state_space,
)

BUMP = HalfSineBump(0.05, 0.4)


def quarter_parameters(p: QuarterCarParams) -> dict[str, float]:
    return {
        "M3": p.sprung_mass,
        "M9": p.unsprung_mass,
        "K6": p.suspension_stiffness,
        "R7": p.suspension_damping,
        "K11": p.tire_stiffness,
    }


def full_parameters(p: FullCarParams) -> dict[str, float]:
    return {
        "ms": p.sprung_mass,
        "Jp": p.pitch_inertia,
        "Jr": p.roll_inertia,
        "a": p.cg_to_front,
        "b": p.cg_to_rear,
        "w": p.track,
        "mus": p.unsprung_mass,
        "ks": p.suspension_stiffness,
        "bs": p.suspension_damping,
        "kt": p.tire_stiffness,
        "kaf": p.anti_roll_front,
        "kar": p.anti_roll_rear,
    }


def assert_same(graph, hand, columns, tol=1e-9):
    assert graph.index.equals(hand.index)
    for column in columns:
        scale = np.abs(hand[column]).max()
        assert np.abs(graph[column] - hand[column]).max() <= tol * scale, column


OTHER_QUARTER = QuarterCarParams(
    sprung_mass=455.0,
    unsprung_mass=45.0,
    suspension_stiffness=22000.0,
    suspension_damping=1300.0,
    tire_stiffness=210000.0,
)


@pytest.mark.parametrize("params", [QuarterCarParams.seed_table_5_1(), OTHER_QUARTER])
@pytest.mark.parametrize("speed", [12.0, 50.0])
def test_quarter_car(params, speed):
    g = builtin_bond_graph("quarter-car", quarter_parameters(params))
    graph = simulate(g, BUMP, speed, fs=5000.0, duration=1.5)
    vehicle = simulate(params, BUMP, speed, fs=5000.0, duration=1.5)
    hand = by_hand(params, speed, fs=5000.0, duration=1.5)
    assert list(graph.columns) == list(hand.columns)  # all five, in the same order
    assert_same(graph, hand, hand.columns)
    assert_same(vehicle, hand, hand.columns)


def by_hand(params, speed, *, fs, duration, **options):
    """The hand-written model's run as a DataFrame like simulate()'s."""
    rows = hand_models.simulate_by_hand(params, BUMP, [speed], fs=fs, duration=duration, **options)
    index = pd.Index(np.arange(round(fs * duration)) / fs, name="time")
    return pd.DataFrame({name: y[0] for name, y in rows.items()}, index=index)


def test_quarter_car_matrices_against_the_seed_appendix():
    params = OTHER_QUARTER
    graph = state_space(params, road_input="displacement")
    hand = hand_models.quarter_car_state_space(params, road_input="displacement")
    freqs = np.array([0.5, 1.3, 4.0, 11.0, 30.0])
    np.testing.assert_allclose(
        graph.frequency_response(freqs), hand.frequency_response(freqs), rtol=1e-10
    )
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(graph.A)),
        np.sort_complex(np.linalg.eigvals(hand.A)),
        rtol=1e-10,
    )


@pytest.mark.parametrize("track", ["both", "left", "right"])
def test_full_car(track):
    params = FullCarParams.xuv500()
    g = load_bond_graph("builtin:full-car")
    graph = simulate(g, BUMP, 30.0, fs=4000.0, duration=2.0, track=track)
    vehicle = simulate(params, BUMP, 30.0, fs=4000.0, duration=2.0, track=track)
    hand = by_hand(params, 30.0, fs=4000.0, duration=2.0, track=track)
    assert list(graph.columns) == list(hand.columns) == list(vehicle.columns)
    # a bump across both tracks excites no roll: compare roll with the pitch's scale there
    columns = [c for c in hand.columns if not (track == "both" and c == "roll_acceleration")]
    assert_same(graph, hand, columns)
    assert_same(vehicle, hand, columns)
    if track == "both":
        roll = np.abs(graph["roll_acceleration"] - hand["roll_acceleration"]).max()
        assert roll <= 1e-9 * np.abs(hand["pitch_acceleration"]).max()


def test_full_car_transfer_functions_and_modes_against_lagrange():
    params = FullCarParams.xuv500()
    for sensor in (None, (0.3, -0.4)):
        graph = state_space(params, sensor=sensor)
        hand = hand_models.full_car_state_space(params, sensor=sensor)
        assert graph.outputs == hand.outputs
        assert graph.A.shape == hand.A.shape == (14, 14)  # the 3 free integrators removed
        freqs = np.array([0.7, 1.4, 3.0, 9.0, 12.5, 40.0])
        np.testing.assert_allclose(
            graph.frequency_response(freqs),
            hand.frequency_response(freqs),
            rtol=1e-9,
            atol=1e-9 * np.abs(hand.frequency_response(freqs)).max(),
        )
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(graph.A)),
        np.sort_complex(np.linalg.eigvals(hand.A)),
        rtol=1e-9,
    )


def test_full_car_with_other_parameters_and_a_sweep():
    params = FullCarParams(
        sprung_mass=1700.0,
        pitch_inertia=2900.0,
        roll_inertia=700.0,
        cg_to_front=1.3,
        cg_to_rear=1.5,
        track=1.6,
        unsprung_mass=45.0,
        suspension_stiffness=25000.0,
        suspension_damping=1800.0,
        tire_stiffness=200000.0,
        anti_roll_front=30000.0,
        anti_roll_rear=12000.0,
    )
    g = builtin_bond_graph("full-car", full_parameters(params))
    speeds = [20.0, 45.0, 80.0]
    for output in ("sensor_acceleration", "tire_force_rr", "suspension_deflection_fr"):
        graph = simulate_sweep(
            g, BUMP, speeds, fs=2000.0, duration=1.5, output=output, track="left"
        )
        hand = hand_models.simulate_by_hand(
            params, BUMP, speeds, fs=2000.0, duration=1.5, track="left"
        )[output]
        assert np.abs(graph - hand).max() <= 1e-9 * np.abs(hand).max()
        # the vehicle's own path: FullCarParams -> the graph's parameter names -> the graph
        vehicle = simulate_sweep(
            params, BUMP, speeds, fs=2000.0, duration=1.5, output=output, track="left"
        )
        assert np.abs(vehicle - hand).max() <= 1e-9 * np.abs(hand).max()


@pytest.mark.parametrize("graph", ["builtin:quarter-car", "builtin:quarter-car-unilateral"])
def test_the_quarter_cars_tire_carries_the_whole_weight_at_rest(graph):
    """The built-in quarter car's tire C holds (M3 + M9) g at equilibrium, the closed form
    (the wheel's own weight, SE8, included)."""
    from validate.model.quarter_car import quarter_car_graph

    params = OTHER_QUARTER
    g = quarter_car_graph(params, unilateral=graph.endswith("unilateral"))
    assert g.equilibrium().efforts["C11"] == pytest.approx((455.0 + 45.0) * 9.80665, rel=1e-12)
    assert params.static_tire_load == pytest.approx((455.0 + 45.0) * 9.80665, rel=1e-15)


def test_the_full_cars_tires_carry_the_corner_weights_at_rest():
    """Each tire C of the built-in full car holds its corner's share of the body's weight
    (by the CG position) plus the wheel's, at equilibrium: the closed form."""
    from validate.model.full_car import full_car_graph

    p = FullCarParams.xuv500()
    a, b = p.cg_to_front, p.cg_to_rear
    front = (p.sprung_mass * b / (2 * (a + b)) + p.unsprung_mass) * 9.80665
    rear = (p.sprung_mass * a / (2 * (a + b)) + p.unsprung_mass) * 9.80665
    efforts = full_car_graph(p).equilibrium().efforts
    for corner, load in (("fl", front), ("fr", front), ("rl", rear), ("rr", rear)):
        assert efforts[f"Ct_{corner}"] == pytest.approx(load, rel=1e-9)


@pytest.mark.parametrize("speed", [25.0, 70.0])
def test_unilateral_quarter_car(speed):
    params = QuarterCarParams.seed_table_5_1()
    g = load_bond_graph("builtin:quarter-car-unilateral")
    graph = simulate(g, BUMP, speed, fs=5000.0, duration=1.0)
    hand = hand_models.simulate_unilateral(params, BUMP, speed, fs=5000.0, duration=1.0, rtol=1e-12)
    vehicle = simulate(params, BUMP, speed, fs=5000.0, duration=1.0, unilateral_tire=True)
    assert_same(vehicle, hand, list(hand.columns))
    assert vehicle.attrs["contact_changes"] == hand.attrs["contact_changes"]
    assert graph.attrs["mode_changes"] == hand.attrs["contact_changes"]
    if speed < 60:
        assert graph.attrs["mode_changes"] >= 2  # the wheel leaves the road and lands
    # tire_deflection is left out of the graph: contact.py clips it in flight, while the
    # graph's displacement:C11 would be the tire's actual (negative) compression
    assert_same(graph, hand, list(graph.columns))


def test_peak_table_of_a_graph_checks_its_tire_against_its_own_static_load():
    params = QuarterCarParams.seed_table_5_1()
    speeds = [10.0, 30.0, 60.0]
    graph = builtin_bond_graph("quarter-car", quarter_parameters(params))
    table = peak_table(graph, BUMP, speeds, fs=2000.0, duration=1.5)
    reference = hand_models.simulate_by_hand(params, BUMP, speeds, fs=2000.0, duration=1.5)
    np.testing.assert_allclose(
        table["peak_sprung_acceleration"],
        np.abs(reference["sprung_acceleration"]).max(axis=1),
        rtol=1e-9,
    )
    # lift-off: the dynamic tire force below minus the static load (M3 + M9) g, by hand
    load = (params.sprung_mass + params.unsprung_mass) * 9.80665
    lifted = (reference["tire_force"] <= -load * (1 - 1e-9)).any(axis=1)
    assert list(table["lift_off"]) == list(lifted)
    assert lifted.any() and not lifted.all()  # the bump lifts the wheel at some speeds only
    # the issue's graph leaves out the wheel's weight: its tire carries M3 g only
    lighter = parse_bond_graph(ISSUE_FILE)
    assert lighter.effort_element("tire_force").name == "C11"
    light = peak_table(lighter, BUMP, speeds, fs=2000.0, duration=1.5)
    assert list(light["lift_off"]) == list(
        (reference["tire_force"] <= -params.sprung_mass * 9.80665).any(axis=1)
    )


def test_peak_table_of_a_graph_without_a_tire_force_says_lift_off_is_unknown():
    text = ISSUE_FILE.replace('tire_force = "effort:C11"\n', "")
    table = peak_table(parse_bond_graph(text), BUMP, [30.0], fs=2000.0, duration=1.0)
    assert np.isnan(table["lift_off"]).all()


def test_a_graphs_set_parameters_passed_on_keep_its_expressions():
    """Was: calibrate wrote, and the workers received, every parameter's value, so a fitted
    ``a`` came with ``sensor_x = <the old a>`` frozen beside it. The parameters given as
    numbers are passed on; those defined by an expression follow them."""
    from validate.model.full_car import full_car_graph

    g = full_car_graph(FullCarParams.xuv500())
    assert {"sensor_x", "sensor_y"} <= set(g.parameters)
    assert not {"sensor_x", "sensor_y"} & set(g.set_parameters)
    moved = g.with_parameters({**g.set_parameters, "a": 1.3, "w": 1.7})
    assert (moved.parameters["sensor_x"], moved.parameters["sensor_y"]) == (1.3, 0.85)
    pinned = g.with_parameters({"sensor_x": 0.5})  # an override of one is kept as given
    assert pinned.set_parameters["sensor_x"] == 0.5
    assert pinned.with_parameters({**pinned.set_parameters, "a": 1.3}).parameters["sensor_x"] == 0.5


def _quarter_car_like_graphs():
    from importlib.resources import files

    from validate.bondgraph import load_bond_graph

    models = files("validate") / "examples" / "models"
    shipped = [
        load_bond_graph(str(models / name))
        for name in sorted(p.name for p in models.iterdir() if p.name.endswith(".toml"))
    ]
    builtin = [load_bond_graph(f"builtin:{n}") for n in ("quarter-car", "quarter-car-unilateral")]
    return builtin + shipped


@pytest.mark.parametrize("graph", _quarter_car_like_graphs(), ids=lambda g: g.name)
def test_the_tire_carries_the_weight_of_every_mass_at_rest(graph):
    """The tire C11 of a shipped quarter-car graph carries all the masses above the road at
    rest, K11 q_C11 = g Σ M: the static load its lift-off check compares with. Was: the seat
    example left out the wheel's weight SE8 (4592 N instead of 4969 N)."""
    masses = sum(
        graph.parameters[e["inertia"]]
        for e in graph.spec.document["elements"].values()
        if e.get("type") == "I"
    )
    load = graph.parameters["K11"] * graph.equilibrium().states["q_C11"]
    assert load == pytest.approx(9.80665 * masses, rel=1e-9)
