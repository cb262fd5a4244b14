"""Nonlinear bond graphs against Newton's equations written here and integrated by solve_ivp.

The references integrate the two-mass equations in positions and velocities (deviations from
the static equilibrium) with DOP853 at rtol 1e-12, the bump's ends as integration limits; the
curves are evaluated with ``np.interp`` plus the linear extrapolation written out here.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from test_bondgraph import ISSUE_FILE, K6, K11, M3, M9, R7
from validate.bondgraph import load_bond_graph, parse_bond_graph
from validate.errors import ModelError
from validate.model import HalfSineBump, simulate, simulate_sweep
from validate.model.hybrid_run import choose_solver

G = 9.80665
BUMP = HalfSineBump(0.05, 0.4)
FS, DURATION = 2000.0, 0.8


def interp_extrapolated(x, points):
    """Piecewise-linear through ``points``, continued with the end segments' slopes."""
    px, py = np.array(points, dtype=float).T
    y = np.interp(x, px, py)
    lo = (py[1] - py[0]) / (px[1] - px[0])
    hi = (py[-1] - py[-2]) / (px[-1] - px[-2])
    return np.where(
        x < px[0], py[0] + lo * (x - px[0]), np.where(x > px[-1], py[-1] + hi * (x - px[-1]), y)
    )


def newton(damper, spring, tire, speed_kmh):
    """Quarter car y = [xs, xus, vs, vus] from rest; returns (t, y, accelerations (2, n)).

    damper(f): force for compression rate f = vus − vs; spring(d): force for compression
    d = xus − xs (deviation); tire(c): dynamic tire force for compression c = r − xus.
    """
    v = speed_kmh / 3.6
    t = np.arange(round(FS * DURATION)) / FS

    def rhs(tt, y):
        xs, xus, vs, vus = y
        r = float(BUMP.displacement(np.array(tt), speed=v))
        fs_ = spring(xus - xs) + damper(vus - vs)
        return [vs, vus, fs_ / M3, (-fs_ + tire(r - xus)) / M9]

    t_end_bump = BUMP.length / v
    ys = []
    y0 = np.zeros(4)
    for a, b in ((0.0, t_end_bump), (t_end_bump, t[-1])):
        sel = (t >= a) & (t < b) if b < t[-1] else (t >= a)
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
        ys.append((sel, sol.sol(t[sel])))
        y0 = sol.y[:, -1]
    y = np.empty((4, t.size))
    for sel, part in ys:
        y[:, sel] = part
    acc = np.array([rhs(tt, yy)[2:] for tt, yy in zip(t, y.T, strict=True)]).T
    return t, y, acc


DAMPER = [[-2.0, -3000.0], [-0.3, -600.0], [0.0, 0.0], [0.3, 200.0], [2.0, 1200.0]]


def test_asymmetric_damper_against_newton():
    text = ISSUE_FILE.replace(
        'R7   = { type = "R", resistance = "R7" }',
        f'R7   = {{ type = "R", curve = {DAMPER} }}',
    )
    g = parse_bond_graph(text)
    assert not g.is_linear
    df = simulate(g, BUMP, 30.0, fs=FS, duration=DURATION)
    assert df.attrs["solver"] == "DOP853"
    assert df.attrs["mode_changes"] >= 2  # rebound and compression segments are crossed
    _, y, acc = newton(
        lambda f: float(interp_extrapolated(f, DAMPER)),
        lambda d: K6 * d,
        lambda c: K11 * c,
        30.0,
    )
    np.testing.assert_allclose(
        df["sprung_acceleration"], acc[0], rtol=0, atol=1e-7 * np.abs(acc[0]).max()
    )
    np.testing.assert_allclose(
        df["unsprung_acceleration"], acc[1], rtol=0, atol=1e-7 * np.abs(acc[1]).max()
    )
    d = y[1] - y[0]
    np.testing.assert_allclose(df["suspension_deflection"], d, rtol=0, atol=1e-7 * np.abs(d).max())
    assert any(
        line.startswith("curve_R7(f) = piecewise linear through (-2, -3000)")
        for line in g.equations()
    )


SPRING = [[0.0, 0.0], [0.2, 2000.0], [0.4, 8000.0]]


def test_progressive_spring_equilibrium_and_run_against_newton():
    text = ISSUE_FILE.replace(
        'C6   = { type = "C", stiffness = "K6" }',
        f'C6   = {{ type = "C", curve = {SPRING} }}',
    )
    g = parse_bond_graph(text)
    static = M3 * G  # the sprung weight sits on the curve's second segment, slope 30 000 N/m
    q0 = 0.2 + (static - 2000.0) / 30000.0
    assert g.equilibrium().states["q_C6"] == pytest.approx(q0, rel=1e-12)
    df = simulate(g, BUMP, 40.0, fs=FS, duration=DURATION)
    t, y, acc = newton(
        lambda f: R7 * f,
        lambda d: float(interp_extrapolated(q0 + d, SPRING)) - static,
        lambda c: K11 * c,
        40.0,
    )
    np.testing.assert_allclose(
        df["sprung_acceleration"], acc[0], rtol=0, atol=1e-7 * np.abs(acc[0]).max()
    )
    np.testing.assert_allclose(
        df["tire_force"],
        K11 * (BUMP.displacement(t, speed=40 / 3.6) - y[1]),
        atol=1e-6 * K11 * 0.05,
    )


def test_unilateral_tire_against_newton():
    g = load_bond_graph("builtin:quarter-car-unilateral")
    f0 = (M3 + M9) * G
    df = simulate(g, BUMP, 40.0, fs=FS, duration=DURATION)
    assert df.attrs["mode_changes"] >= 2  # leaves the road and lands again
    t, y, acc = newton(
        lambda f: R7 * f,
        lambda d: K6 * d,
        lambda c: max(f0 + K11 * c, 0.0) - f0,
        40.0,
    )
    for k, name in enumerate(("sprung_acceleration", "unsprung_acceleration")):
        np.testing.assert_allclose(df[name], acc[k], rtol=0, atol=1e-6 * np.abs(acc[k]).max())
    r = BUMP.displacement(t, speed=40 / 3.6)
    tire = np.maximum(f0 + K11 * (r - y[1]), 0.0) - f0
    np.testing.assert_allclose(df["tire_force"], tire, rtol=0, atol=1e-6 * f0)
    assert (df["tire_force"] >= -f0 * (1 + 1e-12)).all()
    assert (df["tire_force"] <= -f0 * (1 - 1e-9)).sum() > 10  # airborne for a while


def test_sweep_of_a_nonlinear_graph_equals_single_runs():
    g = load_bond_graph("builtin:quarter-car-unilateral")
    speeds = [25.0, 50.0]
    rows = simulate_sweep(g, BUMP, speeds, fs=FS, duration=0.6, output="tire_force")
    for v, row in zip(speeds, rows, strict=True):
        np.testing.assert_array_equal(row, simulate(g, BUMP, v, fs=FS, duration=0.6)["tire_force"])


STIFF_SEAT = (
    ISSUE_FILE.replace("K11 = 150000.0\n", "K11 = 150000.0\nms = 0.001\nks = 5.0e4\ncs = 900.0\n")
    .replace(
        'C11  = { type = "C", stiffness = "K11" }',
        'C11  = { type = "C", stiffness = "K11", unilateral = true }',
    )
    .replace(
        't0   = { type = "0" }\n',
        't0   = { type = "0" }\nIseat = { type = "I", inertia = "ms" }\nseat = { type = "1" }\n'
        'ds = { type = "0" }\nrs = { type = "1" }\nCseat = { type = "C", stiffness = "ks" }\n'
        'Rseat = { type = "R", resistance = "cs" }\n',
    )
    .replace(
        '["SF10", "t0"], ["t0", "C11"],\n',
        '["SF10", "t0"], ["t0", "C11"],\n'
        '  ["s1", "ds"], ["ds", "rs"], ["rs", "Cseat"], ["rs", "Rseat"],\n'
        '  ["ds", "seat"], ["seat", "Iseat"],\n',
    )
)


def test_stiff_graph_runs_on_radau_and_matches_the_exact_linear_run():
    g = parse_bond_graph(STIFF_SEAT)
    assert choose_solver(g.dynamics(), 0.2) == "Radau"  # a 1 g seat on 900 N s/m: λ ≈ -9e5 /s
    gentle = HalfSineBump(0.01, 1.0)  # the tire stays on the road: the run is linear
    radau = simulate(g, gentle, 30.0, fs=FS, duration=0.2)
    assert radau.attrs["solver"] == "Radau"
    assert radau.attrs["mode_changes"] == 0
    linear = parse_bond_graph(STIFF_SEAT.replace(", unilateral = true", ""))
    exact = simulate(linear, gentle, 30.0, fs=FS, duration=0.2)
    # the linear run holds the road displacement first-order over 1 mm steps: its error is
    # h²/8 · r'' ≈ 1e-8 m on this 10 mm bump, a few 1e-7 of the peak response
    for name in ("sprung_acceleration", "tire_force", "suspension_deflection"):
        scale = np.abs(exact[name]).max()
        np.testing.assert_allclose(radau[name], exact[name], rtol=0, atol=2e-6 * scale)


def test_a_forced_radau_agrees_with_dop853():
    uni = load_bond_graph("builtin:quarter-car-unilateral")
    forced = parse_bond_graph(
        uni.spec.document | {"bond_graph": {"name": "radau", "solver": "Radau", "rtol": 1e-9}}
    )
    a = simulate(uni, BUMP, 40.0, fs=FS, duration=0.15)
    b = simulate(forced, BUMP, 40.0, fs=FS, duration=0.15)
    assert (a.attrs["solver"], b.attrs["solver"]) == ("DOP853", "Radau")
    for name in a.columns:
        np.testing.assert_allclose(b[name], a[name], rtol=0, atol=1e-7 * np.abs(a[name]).max())


def test_bad_solver_settings_are_refused():
    with pytest.raises(ModelError, match='solver must be "auto", "DOP853" or "Radau"'):
        parse_bond_graph(ISSUE_FILE.replace('title = "', 'solver = "Euler"\ntitle = "'))
    with pytest.raises(ModelError, match=r"rtol must be a number in \[1e-13, 1e-3\]"):
        parse_bond_graph(ISSUE_FILE.replace('title = "', 'rtol = 0.1\ntitle = "'))
