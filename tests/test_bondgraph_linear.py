"""Linear bond graphs against equations written out here (Newton's second law per mass).

Each graph's state space is compared through its frequency response with the transfer
function of the Newtonian model ``M q̈ + C q̇ + K q = F r`` written in the test: that response
does not depend on the choice of states, so the bond graph's p/q states and the Newtonian
positions can be compared directly.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_bondgraph import ISSUE_FILE, K6, K11, M3, M9, R7
from validate.bondgraph import load_bond_graph, parse_bond_graph
from validate.errors import ModelError
from validate.model import HalfSineBump, simulate, simulate_sweep

G = 9.80665
FREQS = np.array([0.2, 1.1, 1.6, 4.0, 9.5, 13.0, 40.0])


def newton_velocity_response(m, c, k, f, freqs, rows):
    """Accelerations ``s² q_rows`` per road velocity ``ṙ`` of ``M q̈ + C q̇ + K q = F r``:
    with ``r = ṙ/s``, ``s² Q = s (M s² + C s + K)⁻¹ F ṙ``. Returns (len(f), len(rows), inputs)."""
    out = []
    for fi in freqs:
        s = 2j * np.pi * fi
        q = np.linalg.solve(m * s**2 + c * s + k, f)
        out.append(s * q[rows])
    return np.array(out)


SEAT = (
    ISSUE_FILE.replace(
        "K11 = 150000.0\n",
        "K11 = 150000.0\nms = 80.0\nks = 60000.0\ncs = 900.0\n",
    )
    .replace(
        't0   = { type = "0" }\n',
        't0   = { type = "0" }\nIseat = { type = "I", inertia = "ms" }\nseat = { type = "1" }\n'
        'SEs = { type = "Se", effort = "-ms * g" }\nds = { type = "0" }\nrs = { type = "1" }\n'
        'Cseat = { type = "C", stiffness = "ks" }\nRseat = { type = "R", resistance = "cs" }\n',
    )
    .replace(
        '["SF10", "t0"], ["t0", "C11"],\n',
        '["SF10", "t0"], ["t0", "C11"],\n'
        '  ["s1", "ds"], ["ds", "rs"], ["rs", "Cseat"], ["rs", "Rseat"],\n'
        '  ["ds", "seat"], ["seat", "Iseat"], ["SEs", "seat"],\n',
    )
    .replace(
        "[outputs]               # QUANTITY:ELEMENT\n",
        '[outputs]               # QUANTITY:ELEMENT\nseat_acceleration = "acceleration:Iseat"\n',
    )
)


def test_seat_model_against_newton():
    g = parse_bond_graph(SEAT)
    ss = g.state_space()
    assert len(ss.states) == 6
    ms, ks, cs = 80.0, 60000.0, 900.0
    # q = [x_s, x_us, x_seat], up positive:
    #   M3 ẍs = -K6(xs-xus) - R7(ẋs-ẋus) + ks(xseat-xs) + cs(ẋseat-ẋs)
    #   M9 ẍus = K6(xs-xus) + R7(ẋs-ẋus) - K11(xus - r)
    #   ms ẍseat = -ks(xseat-xs) - cs(ẋseat-ẋs)
    m = np.diag([M3, M9, ms])
    k = np.array([[K6 + ks, -K6, -ks], [-K6, K6 + K11, 0.0], [-ks, 0.0, ks]])
    c = np.array([[R7 + cs, -R7, -cs], [-R7, R7, 0.0], [-cs, 0.0, cs]])
    f = np.array([[0.0], [K11], [0.0]])
    want = newton_velocity_response(m, c, k, f, FREQS, [2, 0, 1])
    rows = [ss.output_index(n) for n in ("seat_acceleration", "sprung_acceleration")]
    rows.append(ss.output_index("unsprung_acceleration"))
    got = ss.frequency_response(FREQS)[:, rows, :]
    np.testing.assert_allclose(got, want, rtol=1e-10)
    eq = g.equilibrium()
    assert eq.states["q_Cseat"] == pytest.approx(ms * G / ks, rel=1e-12)
    assert eq.states["q_C6"] == pytest.approx((M3 + ms) * G / K6, rel=1e-12)


def test_full_car_against_newton():
    g = load_bond_graph("builtin:full-car")
    p = g.parameters
    a, b, w = p["a"], p["b"], p["w"]
    pos = [(a, w / 2), (a, -w / 2), (-b, w / 2), (-b, -w / 2)]
    # q = [z, θ, φ, z_fl, z_fr, z_rl, z_rr]; strut extension e_i = z + x_i θ + y_i φ - z_i,
    # strut tension F_i = ks e_i + bs ė_i ± (anti-roll torque)/w with the torque
    # k_axle (e_L - e_R)/w; ms z̈ = -Σ F_i, Jp θ̈ = -Σ x_i F_i, Jr φ̈ = -Σ y_i F_i,
    # mus z̈_i = F_i - kt (z_i - r_i)
    s = np.zeros((4, 7))
    for i, (x, y) in enumerate(pos):
        s[i, :3] = [1.0, x, y]
        s[i, 3 + i] = -1.0
    ks_mat = p["ks"] * np.eye(4)
    for left, right, ka in ((0, 1, p["kaf"]), (2, 3, p["kar"])):
        d = np.zeros(4)
        d[left], d[right] = 1.0, -1.0
        ks_mat += ka / w**2 * np.outer(d, d)
    force = np.vstack([-np.array([[1.0, x, y] for x, y in pos]).T, np.eye(4)])  # 7 x 4
    k = -force @ ks_mat @ s
    k[3:, 3:] += p["kt"] * np.eye(4)
    c = -force @ (p["bs"] * np.eye(4)) @ s
    m = np.diag([p["ms"], p["Jp"], p["Jr"]] + [p["mus"]] * 4)
    f = np.vstack([np.zeros((3, 4)), p["kt"] * np.eye(4)])
    want = newton_velocity_response(m, c, k, f, FREQS, list(range(7)))
    ss = g.state_space()
    names = [
        "body_acceleration_cg",
        "pitch_acceleration",
        "roll_acceleration",
        *(f"wheel_acceleration_{c}" for c in ("fl", "fr", "rl", "rr")),
    ]
    got = ss.frequency_response(FREQS)[:, [ss.output_index(n) for n in names], :]
    scale = np.abs(want).max(axis=(0, 2), keepdims=True)
    assert np.abs(got - want).max(axis=(0, 2)).max() <= 1e-10 * scale.max()
    np.testing.assert_allclose(got / scale, want / scale, atol=1e-11)
    sensor = ss.frequency_response(FREQS)[:, ss.output_index("sensor_acceleration"), :]
    np.testing.assert_allclose(sensor, want[:, 0] + a * want[:, 1] + w / 2 * want[:, 2], rtol=1e-9)
    assert len(ss.states) == 17  # the seed's appendix: 7 momenta, 4 + 4 + 2 displacements
    eq = g.equilibrium()
    front = p["ms"] * G * b / (2 * (a + b))
    assert eq.efforts["Cs_fl"] == pytest.approx(-front, rel=1e-10)  # extension states: tension < 0
    assert eq.states["q_Ct_rr"] == pytest.approx(
        (p["ms"] * a / (2 * (a + b)) + p["mus"]) * G / p["kt"], rel=1e-10
    )


def test_tf_lever_against_newton():
    text = """
[parameters]
m1 = 20.0
kt = 50000.0
k2 = 8000.0
c2 = 300.0
n = 2.5
[elements]
SF = { type = "Sf", input = "road" }
t0 = { type = "0" }
Ct = { type = "C", stiffness = "kt" }
j1 = { type = "1" }
I1 = { type = "I", inertia = "m1" }
L = { type = "TF", modulus = "n" }
j2 = { type = "1" }
C2 = { type = "C", stiffness = "k2" }
R2 = { type = "R", resistance = "c2" }
[bonds]
list = [["SF", "t0"], ["t0", "Ct"], ["t0", "j1"], ["j1", "I1"], ["j1", "L"], ["L", "j2"],
        ["j2", "C2"], ["j2", "R2"]]
[outputs]
v1 = "flow:I1"
x2 = "displacement:C2"
"""
    ss = parse_bond_graph(text).state_space()
    # lever: v2 = n v1, force on the mass n (k2 x2 + c2 v2) with x2 = n x1:
    #   m1 ẍ1 = kt (r - x1) - n² k2 x1 - n² c2 ẋ1
    #   v1/ṙ = x1/r = kt/(m1 s² + n² c2 s + kt + n² k2)
    s = 2j * np.pi * FREQS
    x1_over_r = 50000.0 / (20.0 * s**2 + 2.5**2 * 300.0 * s + 50000.0 + 2.5**2 * 8000.0)
    got = ss.frequency_response(FREQS)
    np.testing.assert_allclose(got[:, 0, 0], x1_over_r, rtol=1e-12)
    np.testing.assert_allclose(got[:, 1, 0], 2.5 * x1_over_r / s, rtol=1e-12)  # x2 per ṙ


def test_gy_electromagnetic_damper_against_newton():
    text = """
[parameters]
m = 10.0
k = 4000.0
Kf = 20.0
L = 0.01
Re = 2.0
[elements]
SF = { type = "Sf", input = "road" }
t0 = { type = "0" }
rel = { type = "1" }
C = { type = "C", stiffness = "k" }
Y = { type = "GY", modulus = "Kf" }
coil = { type = "1" }
Lc = { type = "I", inertia = "L" }
Rc = { type = "R", resistance = "Re" }
j = { type = "1" }
M = { type = "I", inertia = "m" }
[bonds]
list = [["SF", "t0"], ["t0", "rel"], ["rel", "C"], ["rel", "Y"], ["Y", "coil"], ["coil", "Lc"],
        ["coil", "Rc"], ["t0", "j"], ["j", "M"]]
[outputs]
v = "flow:M"
current = "flow:Lc"
"""
    g = parse_bond_graph(text)
    ss = g.state_space()
    # m ẍ = k (r - x) + Kf i;  L di/dt = Kf (ṙ - ẋ) - Re i   (force Kf i, back-emf Kf v)
    s = 2j * np.pi * FREQS
    h = 4000.0 + 20.0**2 * s / (0.01 * s + 2.0)
    x_over_r = h / (10.0 * s**2 + h)
    got = ss.frequency_response(FREQS)
    np.testing.assert_allclose(got[:, 0, 0], x_over_r, rtol=1e-12)
    i_over_r = 20.0 * s * (1 - x_over_r) / (0.01 * s + 2.0)
    np.testing.assert_allclose(got[:, 1, 0], i_over_r / s, rtol=1e-12)
    assert "d(p_Lc) = Kf*(SF - p_M/m) - Re*p_Lc/L" in g.equations()


def test_mse_skyhook_against_newton():
    text = ISSUE_FILE.replace("K11 = 150000.0\n", "K11 = 150000.0\nc_sky = 2500.0\n")
    text = text.replace(
        't0   = { type = "0" }\n',
        't0   = { type = "0" }\nSKY = { type = "MSe", effort = "-c_sky * flow:s1" }\n',
    )
    text = text.replace('["SE2", "s1"],', '["SE2", "s1"], ["SKY", "s1"],')
    g = parse_bond_graph(text)
    ss = g.state_space()
    # M3 ẍs = -K6(xs-xus) - R7(ẋs-ẋus) - c_sky ẋs;  M9 ẍus = K6(xs-xus) + R7(ẋs-ẋus) - K11(xus-r)
    m = np.diag([M3, M9])
    k = np.array([[K6, -K6], [-K6, K6 + K11]])
    c = np.array([[R7 + 2500.0, -R7], [-R7, R7]])
    want = newton_velocity_response(m, c, k, np.array([[0.0], [K11]]), FREQS, [0, 1])
    got = ss.frequency_response(FREQS)[:, [0, 1], :]
    np.testing.assert_allclose(got, want, rtol=1e-10)
    assert "SKY = -c_sky * (p_I3/M3)" in g.equations()


def test_linear_algebraic_loop_is_solved_and_said_so():
    text = """
[parameters]
k = 1000.0
R1 = 30.0
R2 = 70.0
[elements]
SF = { type = "Sf", input = "road" }
t0 = { type = "0" }
C1 = { type = "C", stiffness = "k" }
j1 = { type = "1" }
Ra = { type = "R", resistance = "R1" }
Rb = { type = "R", resistance = "R2" }
[bonds]
list = [["SF", "t0"], ["t0", "C1"], ["t0", "j1"], ["j1", "Ra"], ["j1", "Rb"]]
[outputs]
force = "effort:C1"
"""
    g = parse_bond_graph(text)
    ss = g.state_space()
    # dampers in series carry one flow f with k q = (R1 + R2) f;  q̇ = ṙ - f
    np.testing.assert_allclose(ss.A, [[-1000.0 / 100.0]], rtol=1e-14)
    np.testing.assert_allclose(ss.B, [[1.0]])
    assert "algebraic loop" in g.notes[0] and "Ra" in g.notes[0]
    assert "f_Rb = (k*q_C1 - R1*f_Rb)/R2    (algebraic loop, solved as one linear equation)" in (
        g.equations()
    )


def test_power_and_feedthrough_outputs():
    text = ISSUE_FILE.replace(
        'tire_force = "effort:C11"\n',
        'tire_force = "effort:C11"\ndamper_power = "power:R7"\nspring_power = "power:C6"\n'
        'road_velocity = "flow:SF10"\nspring_force = "effort:C6"\n',
    )
    g = parse_bond_graph(text)
    assert "damper_power" not in g.state_space().outputs
    bump = HalfSineBump(0.05, 0.4)
    fs = 20000.0
    df = simulate(g, bump, 36.0, fs=fs, duration=1.0)
    t = df.index.to_numpy()
    np.testing.assert_allclose(df["road_velocity"], bump.velocity(t, speed=10.0), atol=1e-15)
    # a damper dissipates: P = R7 f², with f the compression rate
    rate = np.gradient(df["suspension_deflection"].to_numpy(), t)
    inner = slice(50, -50)
    np.testing.assert_allclose(
        df["damper_power"][inner], R7 * rate[inner] ** 2, rtol=2e-3, atol=1e-3
    )
    # the spring's power integrates to its energy change, ½ K6 (q² − q0²) with q0 = M3 g / K6
    q0 = M3 * G / K6
    q = q0 + df["suspension_deflection"].to_numpy()
    power = df["spring_power"].to_numpy()
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) / fs)])
    stored = 0.5 * K6 * (q**2 - q0**2)
    np.testing.assert_allclose(energy, stored, rtol=0, atol=1e-5 * np.abs(stored).max())


def test_sweep_rows_equal_single_runs_and_options_are_checked():
    g = load_bond_graph("builtin:quarter-car")
    bump = HalfSineBump(0.05, 0.4)
    speeds = [15.0, 33.0, 70.0]
    rows = simulate_sweep(g, bump, speeds, fs=2000.0, duration=1.0, output="tire_force")
    for v, row in zip(speeds, rows, strict=True):
        single = simulate(g, bump, v, fs=2000.0, duration=1.0)["tire_force"].to_numpy()
        np.testing.assert_allclose(row, single, rtol=0, atol=1e-12 * np.abs(single).max())
    with pytest.raises(ModelError, match="track='left' needs left/right road inputs"):
        simulate(g, bump, 30.0, fs=2000.0, duration=1.0, track="left")
    with pytest.raises(ModelError, match="sensor=\\(x, y\\) applies to FullCarParams"):
        simulate(g, bump, 30.0, fs=2000.0, duration=1.0, sensor=(1.0, 0.5))
    with pytest.raises(ModelError, match="declare the C unilateral"):
        simulate(g, bump, 30.0, fs=2000.0, duration=1.0, unilateral_tire=True)
    with pytest.raises(ModelError, match="unknown output 'seat'"):
        simulate_sweep(g, bump, speeds, fs=2000.0, duration=1.0, output="seat")
    with pytest.raises(ModelError, match="or a model with dynamics\\(\\)"):
        simulate("car", bump, 30.0, fs=2000.0, duration=1.0)  # type: ignore[arg-type]


def test_msf_modulated_flow_against_hand_equations():
    text = """
[parameters]
m = 10.0
k = 4000.0
c = 0.002
[elements]
SF = { type = "Sf", input = "road" }
Q = { type = "MSf", flow = "-c * effort:C" }
t0 = { type = "0" }
C = { type = "C", stiffness = "k" }
j = { type = "1" }
M = { type = "I", inertia = "m" }
[bonds]
list = [["SF", "t0"], ["Q", "t0"], ["t0", "C"], ["t0", "j"], ["j", "M"]]
[outputs]
force = "effort:C"
"""
    ss = parse_bond_graph(text).state_space()
    # q̇ = ṙ + Q − v with Q = −c k q (a leak proportional to the force);  ṗ = k q
    assert ss.states == ("q_C", "p_M")
    np.testing.assert_allclose(ss.A, [[-0.002 * 4000.0, -1 / 10.0], [4000.0, 0.0]], rtol=1e-14)
    np.testing.assert_allclose(ss.B, [[1.0], [0.0]])
