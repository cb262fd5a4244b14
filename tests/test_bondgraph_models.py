"""The built-in bond-graph models reproduce today's hand-written models to 1e-9.

References: ``validate.model``'s quarter car (the seed's appendix in matrix form), its 7-DOF
full car (Lagrange's equations in ``full_car.py``) and its unilateral tire
(``contact.simulate_unilateral``, run here at rtol 1e-12).
"""

from __future__ import annotations

import numpy as np
import pytest

from validate.bondgraph import builtin_bond_graph, load_bond_graph
from validate.model import FullCarParams, HalfSineBump, QuarterCarParams, simulate, simulate_sweep
from validate.model.contact import simulate_unilateral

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
    hand = simulate(params, BUMP, speed, fs=5000.0, duration=1.5)
    assert list(graph.columns) == list(hand.columns)  # all five, in the same order
    assert_same(graph, hand, hand.columns)


@pytest.mark.parametrize("track", ["both", "left", "right"])
def test_full_car(track):
    params = FullCarParams.xuv500()
    g = load_bond_graph("builtin:full-car")
    graph = simulate(g, BUMP, 30.0, fs=4000.0, duration=2.0, track=track)
    hand = simulate(params, BUMP, 30.0, fs=4000.0, duration=2.0, track=track)
    assert list(graph.columns) == list(hand.columns)
    # a bump across both tracks excites no roll: compare roll with the pitch's scale there
    columns = [c for c in hand.columns if not (track == "both" and c == "roll_acceleration")]
    assert_same(graph, hand, columns)
    if track == "both":
        roll = np.abs(graph["roll_acceleration"] - hand["roll_acceleration"]).max()
        assert roll <= 1e-9 * np.abs(hand["pitch_acceleration"]).max()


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
        hand = simulate_sweep(
            params, BUMP, speeds, fs=2000.0, duration=1.5, output=output, track="left"
        )
        assert np.abs(graph - hand).max() <= 1e-9 * np.abs(hand).max()


@pytest.mark.parametrize("speed", [25.0, 70.0])
def test_unilateral_quarter_car(speed):
    params = QuarterCarParams.seed_table_5_1()
    g = load_bond_graph("builtin:quarter-car-unilateral")
    graph = simulate(g, BUMP, speed, fs=5000.0, duration=1.0)
    hand = simulate_unilateral(params, BUMP, speed, fs=5000.0, duration=1.0, rtol=1e-12)
    if speed < 60:
        assert graph.attrs["mode_changes"] >= 2  # the wheel leaves the road and lands
    # tire_deflection is left out of the graph: contact.py clips it in flight, while the
    # graph's displacement:C11 would be the tire's actual (negative) compression
    assert_same(graph, hand, list(graph.columns))
