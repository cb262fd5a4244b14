"""Tire lift-off detection and the unilateral (no-tension) tire."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from validate.errors import ModelError
from validate.model import (
    FullCarParams,
    HalfSineBump,
    LiftOff,
    QuarterCarParams,
    simulate,
    tire_lift_off,
)
from validate.model.contact import lift_off_intervals

SEED = QuarterCarParams.seed_table_5_1()
G = 9.80665


def test_lift_off_intervals_interpolate_crossings():
    t = np.arange(6.0)
    f = np.array([0.0, -50.0, -150.0, -150.0, -50.0, 0.0])
    assert lift_off_intervals(t, f, 100.0) == ((1.5, 3.5),)
    assert lift_off_intervals(t, f, 200.0) == ()
    assert lift_off_intervals(t, np.full(6, -300.0), 100.0) == ((0.0, 5.0),)


def test_gentle_bump_stays_on_the_road():
    df = simulate(SEED, HalfSineBump(0.01, 1.0), 30.0, fs=2000.0, duration=2.0)
    lo = tire_lift_off(df, SEED)
    assert isinstance(lo, LiftOff)
    assert not lo.lifted
    assert lo.static_load == pytest.approx((378.25 + 38.42) * G)
    assert lo.peak_force == pytest.approx(-df["tire_force"].min())
    assert lo.margin > 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        lo.peak_force = 0.0  # type: ignore[misc]


def test_seed_bump_lifts_the_wheel_in_the_linear_model():
    df = simulate(SEED, HalfSineBump(0.05, 0.4), 30.0, fs=10000.0, duration=2.0)
    lo = tire_lift_off(df, SEED)
    assert lo.lifted
    assert lo.peak_force > lo.static_load
    total = lo.static_load + df["tire_force"]
    for t0, t1 in lo.intervals:
        inside = total[(total.index > t0 + 1e-4) & (total.index < t1 - 1e-4)]
        assert (inside < 0).all()
    assert (total[total.index < lo.intervals[0][0] - 1e-4] > 0).all()


def test_unilateral_tire_equals_linear_when_in_contact():
    bump = HalfSineBump(0.01, 1.0)
    lin = simulate(SEED, bump, 30.0, fs=1000.0, duration=1.5)
    uni = simulate(SEED, bump, 30.0, fs=1000.0, duration=1.5, unilateral_tire=True)
    assert uni.attrs["contact_changes"] == 0
    scale = lin.abs().max()
    assert ((uni - lin).abs().max() / scale).max() < 1e-5


def test_unilateral_tire_differs_after_lift_off():
    bump = HalfSineBump(0.05, 0.4)
    lin = simulate(SEED, bump, 40.0, fs=5000.0, duration=1.5)
    uni = simulate(SEED, bump, 40.0, fs=5000.0, duration=1.5, unilateral_tire=True)
    lo_lin = tire_lift_off(lin, SEED)
    assert lo_lin.lifted
    f0 = SEED.static_tire_load
    # no tension: total tire force never negative, and zero in flight
    assert (uni["tire_force"] >= -f0 * (1 + 1e-12)).all()
    assert (lin["tire_force"] < -f0).any()
    assert uni.attrs["contact_changes"] >= 2
    lo_uni = tire_lift_off(uni, SEED)
    assert lo_uni.lifted
    # identical until the wheel first leaves the road, different afterwards
    t_off = lo_lin.intervals[0][0]
    before = lin.index < t_off - 1e-3
    np.testing.assert_allclose(
        uni["sprung_acceleration"][before], lin["sprung_acceleration"][before], atol=1e-5
    )
    assert np.abs(uni["sprung_acceleration"] - lin["sprung_acceleration"]).max() > 0.1
    # in flight the wheel falls freely on the suspension: M_us a_us = suspension force - F0
    flight = uni["tire_force"] <= -f0 * (1 - 1e-12)
    assert flight.sum() > 10
    # Newton for the whole car: Ms as + Mus aus = dynamic tire force, in and out of contact
    lhs = (
        SEED.sprung_mass * uni["sprung_acceleration"]
        + SEED.unsprung_mass * uni["unsprung_acceleration"]
    )
    assert np.abs(lhs - uni["tire_force"]).max() < 1e-6 * f0


def test_lift_off_input_errors():
    with pytest.raises(ModelError, match="DataFrame"):
        tire_lift_off(np.zeros(3), SEED)  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="tire_force"):
        tire_lift_off(pd.DataFrame({"x": [0.0]}), SEED)
    with pytest.raises(ModelError, match="tire_force_fl"):
        tire_lift_off(pd.DataFrame({"tire_force": [0.0]}), FullCarParams.xuv500())
    with pytest.raises(ModelError, match="quarter car only"):
        simulate(
            FullCarParams.xuv500(),
            HalfSineBump(0.05, 0.4),
            30.0,
            fs=1000.0,
            duration=1.0,
            unilateral_tire=True,
        )


def test_every_flight_ends_in_a_landing_and_the_peak_is_continuous_in_the_height():
    """Regression: a phase starting on the switching surface with the tire force at +0.0 hid
    the landing (the wheel flew on through the road, a spurious -14 m/s^2 peak at H = 44 mm,
    20 km/h), and a grazing point at H = 46.9 mm, 30 km/h made the solver return a phase of
    no length (a crash). Property: the wheel is back on the road after each flight, and the
    peak moves little between neighbouring heights (a missed landing makes it jump)."""
    f0 = SEED.static_tire_load
    heights = np.linspace(0.036, 0.050, 8)
    peaks = []
    for h in heights:
        df = simulate(
            SEED, HalfSineBump(float(h), 0.4), 20.0, fs=512.0, duration=1.0, unilateral_tire=True
        )
        airborne = df["tire_force"].to_numpy() <= -f0 * (1 - 1e-12)
        assert airborne.any() and not airborne[-50:].any(), h  # lifted off, landed again
        peaks.append(df["sprung_acceleration"].abs().max())
    steps = np.abs(np.diff(peaks)) / np.max(peaks)
    assert steps.max() < 2 * (heights[1] - heights[0]) / heights[-1]
    graze = simulate(
        SEED,
        HalfSineBump(0.04691531848724356, 0.4),
        30.0,
        fs=1024.0,
        duration=1.0,
        unilateral_tire=True,
    )
    assert np.isfinite(graze.to_numpy()).all()
