"""The exact motion of a hybrid model where the road is flat (validate.model.flat_road).

Checked against an independent integration of the same mode (solve_ivp, DOP853 at rtol 1e-13,
its event located by solve_ivp itself), against the adaptive integration it replaces in
``run_hybrid``, and for a property the exact motion must have: the run does not depend on how
densely it is sampled (a flight between two output samples is found all the same). Newton's
equations of the quarter car with a unilateral tire are in tests/test_bondgraph_nonlinear.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import validate.model.hybrid_run as hybrid_run
from validate.bondgraph import load_bond_graph
from validate.model import HalfSineBump, QuarterCarParams, TrapezoidalBump, simulate
from validate.model.flat_road import flat_mode, flat_piece

SEED = QuarterCarParams.seed_table_5_1()
STILL = np.zeros(1)


def _reference(dyn, mode, x0, t_out, t_end):
    """solve_ivp of ``mode`` from x0 at 0: the states at t_out and the first guard event."""

    def guard(i):
        def g(t, x):
            return float(dyn.guards(x, STILL, mode)[i])

        g.terminal, g.direction = True, -1.0
        return g

    events = [guard(i) for i in range(dyn.guards(x0, STILL, mode).size)]
    sol = solve_ivp(
        lambda t, x: dyn.rhs(x, STILL, mode),
        (0.0, t_end),
        x0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        events=events,
        dense_output=True,
    )
    t1 = float(sol.t[-1])
    which = [i for i, te in enumerate(sol.t_events) if te.size]
    return t1, (which[0] if which else None), sol.y[:, -1], sol.sol(t_out[t_out <= t1])


def test_a_wheel_thrown_up_leaves_the_road_and_lands_as_integrated():
    """From rest with the wheel given 3 m/s upwards (its wheel-hop swing, 3/65 m, beats the
    tire's static compression, 27 mm): the contact mode ends when the tire force reaches
    zero, the airborne mode (whose state matrix is singular: the tire's state integrates the
    wheel's velocity) when the tire touches again."""
    dyn = load_bond_graph("builtin:quarter-car-unilateral").dynamics()
    x = np.array(dyn.x_rest, dtype=float)
    x[dyn.states.index("p_I9")] += SEED.unsprung_mass * 3.0
    t_out = np.arange(4000) / 2000.0
    mode, t0, phases = dyn.mode(x, STILL), 0.0, []
    for _ in range(2):  # lift-off, then the landing
        flat = flat_mode(dyn, mode, x)
        assert flat is not None
        piece = flat_piece(flat, x, t0, float(t_out[-1]), t_out)
        assert piece is not None and piece.guard is not None
        t1, guard, x1, states = _reference(dyn, mode, x, t_out - t0, float(t_out[-1]) - t0)
        assert piece.t1 == pytest.approx(t0 + t1, abs=1e-11)
        assert piece.guard == guard
        np.testing.assert_allclose(piece.x1, x1, rtol=0, atol=1e-9 * np.abs(x1).max())
        inside = np.flatnonzero((t_out >= t0) & (t_out <= piece.t1))
        assert piece.samples.tolist() == inside.tolist()
        np.testing.assert_allclose(piece.states, states[:, -piece.samples.size :], atol=1e-9)
        phases.append(piece.t1 - t0)
        x, t0 = piece.x1, piece.t1
        mode = dyn.crossed(mode, piece.guard, x, STILL)
    assert 0.0 < phases[0] < phases[1]  # the push up, then a flight of 30 ms (60 samples)
    assert phases[1] > 0.02


ROADS = {
    "half-sine, two flights": (HalfSineBump(0.1, 0.4), 20.0),
    "half-sine, fast": (HalfSineBump(0.05, 0.4), 60.0),
    "trapezoid with a flat top": (TrapezoidalBump(0.08, 0.2, 0.6), 40.0),
    "rounded trapezoid": (TrapezoidalBump(0.08, 0.2, 0.6, rounded=True), 30.0),
}


@pytest.mark.parametrize("case", ROADS)
def test_the_run_equals_the_adaptive_integration_it_replaces(case, monkeypatch):
    road, speed = ROADS[case]
    real, used = hybrid_run.flat_piece, []

    def counted(*args, **kwargs):
        piece = real(*args, **kwargs)
        used.append(piece is not None)
        return piece

    monkeypatch.setattr(hybrid_run, "flat_piece", counted)
    exact = simulate(SEED, road, speed, fs=2000.0, duration=3.0, unilateral_tire=True)
    assert any(used)  # the closed form ran (else this compares the integrator with itself)
    monkeypatch.setattr(hybrid_run, "flat_piece", lambda *args, **kwargs: None)
    integrated = simulate(SEED, road, speed, fs=2000.0, duration=3.0, unilateral_tire=True)
    assert exact.attrs["contact_changes"] == integrated.attrs["contact_changes"] >= 2
    for name in integrated.columns:  # the integrator's rtol is 1e-10
        scale = float(integrated[name].abs().max())
        assert float((exact[name] - integrated[name]).abs().max()) <= 1e-8 * scale, name


def test_a_run_does_not_depend_on_how_densely_it_is_sampled():
    """The wheel's flights and landings happen between the samples of a 300 Hz record as they
    do at 6 kHz: the coarse run is the fine run at the common instants."""
    road = HalfSineBump(0.1, 0.4)
    coarse = simulate(SEED, road, 20.0, fs=300.0, duration=3.0, unilateral_tire=True)
    fine = simulate(SEED, road, 20.0, fs=6000.0, duration=3.0, unilateral_tire=True)
    assert coarse.attrs["contact_changes"] == fine.attrs["contact_changes"] >= 4
    for name in coarse.columns:
        scale = float(fine[name].abs().max())
        np.testing.assert_allclose(
            coarse[name].to_numpy(), fine[name].to_numpy()[::20], rtol=0, atol=1e-8 * scale
        )


@pytest.mark.parametrize("fs", [100.0, 120.0, 240.0, 1000.0])
def test_a_flight_shorter_than_the_first_output_step_lands(fs):
    """The reviewer's case: after a 10.7 cm bump at 10 km/h the wheel flies 2 ms (0.2561 to
    0.2582 s, Newton's equations with events), less than the time to the next output sample.
    Was: at 100-240 Hz the landing was not found, and the car fell through the road at -g."""
    run = simulate(
        SEED, HalfSineBump(0.10725, 0.5), 10.0, fs=fs, duration=1.5, unilateral_tire=True
    )
    assert run.attrs["contact_changes"] == 2
    assert abs(run["sprung_acceleration"].iloc[-1]) < 2.0  # on its springs, not falling
    fine = simulate(
        SEED, HalfSineBump(0.10725, 0.5), 10.0, fs=12000.0, duration=1.5, unilateral_tire=True
    )
    step = round(12000.0 / fs)
    for name in run.columns:
        scale = float(fine[name].abs().max())
        np.testing.assert_allclose(
            run[name].to_numpy(), fine[name].to_numpy()[::step][: len(run)], atol=1e-7 * scale
        )
