"""The bond-graph file format: the issue's quarter car, values, equations, equilibrium, refusals.

References are written out here: the seed thesis' appendix state equations (quarter car), the
static deflections ``M g / k`` by hand, and the existing hand-written quarter car's histories.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from validate.bondgraph import BUILTIN_MODELS, load_bond_graph, parse_bond_graph
from validate.errors import ModelError, ValidateError
from validate.model import HalfSineBump, QuarterCarParams, simulate

G = 9.80665
M3, M9, K6, R7, K11 = 378.25, 38.42, 14900.0, 475.0, 150000.0

ISSUE_FILE = """\
[bond_graph]
name = "quarter-car"
title = "Quarter car of the thesis, Figure 4.6"

[parameters]            # SI; names usable in element values
M3 = 378.25
M9 = 38.42
K6 = 14900.0
R7 = 475.0
K11 = 150000.0

[elements]
SE2  = { type = "Se", effort = "-M3 * g" }
I3   = { type = "I", inertia = "M3" }
C6   = { type = "C", stiffness = "K6" }
R7   = { type = "R", resistance = "R7" }
I9   = { type = "I", inertia = "M9" }
C11  = { type = "C", stiffness = "K11" }
SF10 = { type = "Sf", input = "road" }     # flow = the road's vertical velocity under the wheel
s1   = { type = "1" }
u1   = { type = "1" }
d0   = { type = "0" }
r1   = { type = "1" }
t0   = { type = "0" }

[bonds]                 # each pair is one bond, half-arrow (positive power) from the first to the second
list = [
  ["SE2", "s1"], ["s1", "I3"], ["d0", "s1"],
  ["u1", "d0"], ["d0", "r1"], ["r1", "C6"], ["r1", "R7"],
  ["t0", "u1"], ["u1", "I9"],
  ["SF10", "t0"], ["t0", "C11"],
]

[outputs]               # QUANTITY:ELEMENT
sprung_acceleration = "acceleration:I3"     # d(flow)/dt of an I element
unsprung_acceleration = "acceleration:I9"
suspension_deflection = "displacement:C6"   # the C element's state q
tire_force = "effort:C11"
"""  # noqa: E501  (the issue's file, verbatim)


def seed_appendix() -> tuple[np.ndarray, np.ndarray]:
    """The seed's appendix, states [P9, P3, Q11, Q6], input SF10 (= minus the road velocity)::

    d(P9)  = -K11*Q11 + K6*Q6 + R7*(-P9/M9 + P3/M3)
    d(P3)  = -K6*Q6 - R7*(-P9/M9 + P3/M3) + SE2
    d(Q11) = SF10 + P9/M9
    d(Q6)  = -P9/M9 + P3/M3
    """
    a = np.array(
        [
            [-R7 / M9, R7 / M3, -K11, K6],
            [R7 / M9, -R7 / M3, 0.0, -K6],
            [1 / M9, 0.0, 0.0, 0.0],
            [-1 / M9, 1 / M3, 0.0, 0.0],
        ]
    )
    return a, np.array([[0.0], [0.0], [1.0], [0.0]])


def test_issue_file_states_are_the_seeds_up_to_naming():
    g = parse_bond_graph(ISSUE_FILE)
    ss = g.state_space()
    assert ss.states == ("p_I3", "q_C6", "p_I9", "q_C11")
    assert ss.input_kind == "road_velocity"
    assert ss.inputs == ("SF10",)
    # graph states = T · seed states: p_I3 = P3, q_C6 = -Q6 (compression), p_I9 = P9,
    # q_C11 = -Q11; the graph's input is +road velocity, the seed's SF10 is minus it
    t = np.zeros((4, 4))
    t[0, 1], t[1, 3], t[2, 0], t[3, 2] = 1.0, -1.0, 1.0, -1.0
    a, b = seed_appendix()
    np.testing.assert_allclose(ss.A, t @ a @ np.linalg.inv(t), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(ss.B, -(t @ b), rtol=0, atol=1e-15)
    assert g.notes == ("every storage element is in integral causality; no algebraic loop",)


@pytest.mark.parametrize("speed", [20.0, 45.0])
def test_issue_file_simulates_to_the_existing_quarter_car(speed):
    bump = HalfSineBump(0.05, 0.4)
    graph = simulate(parse_bond_graph(ISSUE_FILE), bump, speed, fs=4000.0, duration=1.5)
    hand = simulate(QuarterCarParams.seed_table_5_1(), bump, speed, fs=4000.0, duration=1.5)
    assert list(graph.columns) == [
        "sprung_acceleration",
        "unsprung_acceleration",
        "suspension_deflection",
        "tire_force",
    ]
    assert graph.index.equals(hand.index)
    for column in graph.columns:
        scale = np.abs(hand[column]).max()
        assert np.abs(graph[column] - hand[column]).max() <= 1e-9 * scale
    assert graph.attrs["model"] == "quarter-car"
    assert graph.attrs["solver"].startswith("exact")


def test_equations_read_like_the_appendix():
    eq = parse_bond_graph(ISSUE_FILE).equations()
    assert eq[:4] == (
        "d(p_I3) = SE2 + K6*q_C6 + R7*(-p_I3/M3 + p_I9/M9)",
        "d(q_C6) = -p_I3/M3 + p_I9/M9",
        "d(p_I9) = -K6*q_C6 - R7*(-p_I3/M3 + p_I9/M9) + K11*q_C11",
        "d(q_C11) = -p_I9/M9 + SF10",
    )
    assert "SE2 = -M3 * g" in eq
    # the text is the seed's appendix: evaluate it at a random state against the seed's form
    rng = np.random.default_rng(3)
    x = rng.normal(size=4)  # P3, Q6c, P9, Q11c in graph naming
    names = {"M3": M3, "M9": M9, "K6": K6, "R7": R7, "K11": K11, "SE2": -M3 * G, "SF10": 0.7}
    names |= dict(zip(("p_I3", "q_C6", "p_I9", "q_C11"), x, strict=True))
    got = [eval(line.split(" = ", 1)[1], {}, names) for line in eq[:4]]
    p3, q6c, p9, q11c = x
    v_s, v_us = p3 / M3, p9 / M9
    want = [
        -K6 * -q6c - R7 * (-v_us + v_s) - M3 * G,  # d(P3) with Q6 = -q6c
        v_us - v_s,  # d(q_C6) = -d(Q6)
        -K11 * -q11c + K6 * -q6c + R7 * (-v_us + v_s),  # d(P9)
        -(-0.7 + v_us),  # d(q_C11) = -d(Q11) with SF10_seed = -0.7
    ]
    np.testing.assert_allclose(got, want, rtol=1e-13)


def test_equilibrium_is_the_static_deflection():
    eq = parse_bond_graph(ISSUE_FILE).equilibrium()
    assert eq.states["q_C6"] == pytest.approx(M3 * G / K6, rel=1e-12)
    assert eq.states["q_C11"] == pytest.approx(M3 * G / K11, rel=1e-12)  # SE2 only: no wheel weight
    assert eq.efforts["C6"] == pytest.approx(M3 * G, rel=1e-12)
    assert abs(eq.states["p_I3"]) < 1e-9
    uni = load_bond_graph("builtin:quarter-car-unilateral").equilibrium()
    assert uni.states["q_C11"] == pytest.approx((M3 + M9) * G / K11, rel=1e-12)


def test_values_are_arithmetic_over_parameters_and_overrides_apply():
    text = ISSUE_FILE.replace('stiffness = "K6"', 'stiffness = "(K6 + 100) * 2 / 2 - 10 ** 2"')
    text = text.replace("M9 = 38.42", 'M9 = "M3 / 10 + 0.595"')
    g = parse_bond_graph(text)
    assert g.parameters["M9"] == pytest.approx(38.42)
    np.testing.assert_allclose(g.state_space().A[0, 1], K6, rtol=1e-15)
    softer = parse_bond_graph(ISSUE_FILE, parameters={"K6": 20000.0, "M3": 400})
    assert softer.state_space().A[0, 1] == pytest.approx(20000.0)
    assert softer.state_space().A[1, 0] == pytest.approx(-1 / 400.0)
    again = softer.with_parameters({"K6": 14900.0})
    assert again.state_space().A[0, 1] == pytest.approx(K6)
    assert again.parameters["M3"] == 400.0  # the earlier override stays
    derived = g.with_parameters({"M3": 500.0})
    assert derived.parameters["M9"] == pytest.approx(50.595)  # "M3 / 10 + 0.595" follows M3


def test_builtin_files_load(tmp_path):
    for name in BUILTIN_MODELS:
        assert load_bond_graph(f"builtin:{name}").name == name
    path = tmp_path / "car.toml"
    path.write_text(ISSUE_FILE.replace('name = "quarter-car"\n', ""), encoding="utf-8")
    assert load_bond_graph(path).name == "car"  # the file's stem


# --- refusals ------------------------------------------------------------------------------

BASE = """\
[parameters]
m = 10.0
k = 1000.0
[elements]
{elements}
[bonds]
list = [{bonds}]
"""


def graph(elements: str, bonds: str, extra: str = "") -> str:
    return BASE.format(elements=elements, bonds=bonds) + extra


SPRING_MASS = (
    'SF = { type = "Sf", input = "road" }\nt = { type = "0" }\n'
    'C = { type = "C", stiffness = "k" }\nj = { type = "1" }\nM = { type = "I", inertia = "m" }',
    '["SF", "t"], ["t", "C"], ["t", "j"], ["j", "M"]',
)


def refusal(text: str) -> str:
    with pytest.raises(ModelError) as info:
        parse_bond_graph(text, source="car.toml")
    msg = str(info.value)
    assert isinstance(info.value, ValidateError)
    assert isinstance(info.value, ValueError)
    assert "\n" not in msg
    assert msg.startswith("car.toml: ")
    return msg


@pytest.mark.parametrize(
    ("elements", "bonds", "match"),
    [
        (  # two efforts on one 0-junction
            'E1 = { type = "Se", effort = "1" }\nE2 = { type = "Se", effort = "2" }\n'
            'j = { type = "0" }\nC = { type = "C", stiffness = "k" }',
            '["E1", "j"], ["E2", "j"], ["j", "C"]',
            "causal conflict at 0-junction 'j': E1 and E2 both impose its effort",
        ),
        (  # two flows on one 1-junction
            'F1 = { type = "Sf", flow = "1" }\nF2 = { type = "Sf", input = "road" }\n'
            'j = { type = "1" }\nR = { type = "R", resistance = "k" }',
            '["F1", "j"], ["F2", "j"], ["j", "R"]',
            "causal conflict at 1-junction 'j': F1 and F2 both impose its flow",
        ),
        (  # the seed's example: a flow source in series with an inertia
            'F = { type = "Sf", input = "road" }\nj = { type = "1" }\n'
            'M = { type = "I", inertia = "m" }',
            '["F", "j"], ["j", "M"]',
            "I 'M' is in derivative causality: F imposes its flow through 'j'",
        ),
        (  # two rigidly joined masses
            'E = { type = "Se", effort = "-m * g" }\nj = { type = "1" }\n'
            'A = { type = "I", inertia = "m" }\nB = { type = "I", inertia = "2 * m" }',
            '["E", "j"], ["j", "A"], ["j", "B"]',
            "I 'B' is in derivative causality: A imposes its flow through 'j'",
        ),
        (  # two springs in parallel on one 0-junction
            'F = { type = "Sf", input = "road" }\nj = { type = "0" }\n'
            'A = { type = "C", stiffness = "k" }\nB = { type = "C", compliance = "1 / k" }',
            '["F", "j"], ["j", "A"], ["j", "B"]',
            "C 'B' is in derivative causality: A imposes its effort through 'j'",
        ),
        (
            SPRING_MASS[0] + '\nX = { type = "R", resistance = "k" }',
            SPRING_MASS[1],
            "element 'X' is not connected: no bond reaches it",
        ),
        (
            SPRING_MASS[0] + '\nz = { type = "1" }',
            SPRING_MASS[1],
            "junction 'z' is not connected: no bond reaches it",
        ),
        (  # a mass on a spring joined to nothing else: no input moves it, yet its mode
            # was the "wheel hop" of the Nyquist check (the tester's 1.59 kHz I99-C99)
            SPRING_MASS[0]
            + '\nI9 = { type = "I", inertia = "m" }\nC9 = { type = "C", stiffness = "k" }'
            + '\nj9 = { type = "1" }',
            SPRING_MASS[1] + ', ["j9", "I9"], ["j9", "C9"]',
            "the graph falls apart into 2 parts joined by no bond: C9, I9, j9 is not joined to",
        ),
        (
            SPRING_MASS[0],
            SPRING_MASS[1] + ', ["j", "Q"]',
            "bond 5 ['j', 'Q'] names 'Q', which [elements] does not declare",
        ),
        (
            SPRING_MASS[0] + '\nX = { type = "L" }',
            SPRING_MASS[1],
            "element 'X': unknown type 'L'; expected one of Se, Sf, MSe, MSf, I, C, R, TF, GY, "
            "0, 1",
        ),
        (
            SPRING_MASS[0].replace('stiffness = "k"', 'stiffness = "k2 * 2"'),
            SPRING_MASS[1],
            "element 'C': stiffness: unknown parameter 'k2' (parameters: k, m; and g)",
        ),
        (
            SPRING_MASS[0] + '\nA = { type = "MSe", effort = "-2 * speed:M" }',
            SPRING_MASS[1] + ', ["A", "j"]',
            "element 'A': effort: unknown quantity 'speed:'",
        ),
        (
            SPRING_MASS[0] + '\nA = { type = "MSe", effort = "-2 * flow:N" }',
            SPRING_MASS[1] + ', ["A", "j"]',
            "element 'A': flow:N names 'N', which [elements] does not declare",
        ),
        (
            SPRING_MASS[0] + '\nA = { type = "MSe", effort = "flow:M * flow:M" }',
            SPRING_MASS[1] + ', ["A", "j"]',
            "multiplies two quantities",
        ),
        (
            SPRING_MASS[0] + '\nA = { type = "MSe", effort = "flow:t" }',
            SPRING_MASS[1] + ', ["A", "j"]',
            "a 0-junction has no common flow",
        ),
        (
            SPRING_MASS[0].replace('j = { type = "1" }', 'j = { type = "1" }\nh = { type = "1" }'),
            SPRING_MASS[1] + ', ["j", "h"]',
            "junction 'h' has 1 bond; a 1-junction joins two or more",
        ),
        (
            SPRING_MASS[0] + '\nR = { type = "R", resistance = "k" }',
            SPRING_MASS[1] + ', ["j", "R"], ["t", "R"]',
            "element 'R' has 2 bonds; a R has exactly one",
        ),
        (
            SPRING_MASS[0].replace('type = "C", stiffness', 'type = "C", mass = "m", stiffness'),
            SPRING_MASS[1],
            "element 'C': unknown key 'mass' for a C (it takes compliance, curve, stiffness, "
            "unilateral)",
        ),
        (
            SPRING_MASS[0].replace('stiffness = "k"', "stiffness = \"__import__('os')\""),
            SPRING_MASS[1],
            "only numbers, parameter names, g, + - * / ** and parentheses are allowed; "
            "found a function call",
        ),
        (
            SPRING_MASS[0].replace('stiffness = "k"', 'stiffness = "k.real"'),
            SPRING_MASS[1],
            "found an attribute",
        ),
        (
            SPRING_MASS[0].replace('inertia = "m"', 'inertia = "m - m"'),
            SPRING_MASS[1],
            "element 'M': inertia must be > 0, got 0",
        ),
        (
            SPRING_MASS[0].replace('stiffness = "k"', 'stiffness = "k / (m - 10)"'),
            SPRING_MASS[1],
            "divides by zero",
        ),
        (
            SPRING_MASS[0] + '\nT = { type = "TF", modulus = "2" }\nh = { type = "1" }\n'
            'N = { type = "I", inertia = "m" }',
            SPRING_MASS[1] + ', ["j", "T"], ["h", "T"], ["h", "N"]',
            "TF 'T' needs two bonds, one pointing in (port 1) and one out (port 2); it has 2 with "
            "2 pointing in",
        ),
        (
            SPRING_MASS[0].replace('input = "road" }', 'input = "road", track = "middle" }'),
            SPRING_MASS[1],
            "element 'SF': track must be \"left\" or \"right\", got 'middle'",
        ),
    ],
)
def test_refusals_name_the_culprit(elements, bonds, match):
    assert match in refusal(graph(elements, bonds))


def test_refusals_of_names_sections_and_outputs():
    base = graph(*SPRING_MASS)
    assert "duplicate name at line 10" in refusal(
        base.replace("[bonds]", 'M = { type = "R" }\n[bonds]')
    )
    assert "duplicate name: parameter 'g' is standard gravity" in refusal(
        base.replace("k = 1000.0", "k = 1000.0\ng = 9.81")
    )
    assert "output 'time' is a column every simulation has" in refusal(
        base + '[outputs]\ntime = "flow:M"\n'
    )
    assert "output 'x': displacement:M: displacement belongs to a C; M is a I" in refusal(
        base + '[outputs]\nx = "displacement:M"\n'
    )
    assert "unknown section [vehicle]" in refusal(base + "[vehicle]\nmass = 1\n")
    assert "missing section [bonds]" in refusal(base.split("[bonds]")[0])
    assert "parameters refer to each other in a cycle: a -> b -> a" in refusal(
        base.replace("k = 1000.0", 'k = 1000.0\na = "b + 1"\nb = "2 * a"')
    )
    assert "not valid TOML" in refusal(base + "[outputs\n")
    with pytest.raises(ModelError, match="unknown parameter 'q' to override"):
        parse_bond_graph(base, parameters={"q": 1.0})


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ModelError, match=r"nope\.toml: no such bond-graph file"):
        load_bond_graph(missing)
    # not read at all (was: a FIFO blocked for ever, /dev/zero filled the memory)
    os.mkfifo(tmp_path / "fifo.toml")
    with pytest.raises(ModelError, match=r"fifo\.toml: the bond-graph file is a FIFO, not a file"):
        load_bond_graph(tmp_path / "fifo.toml")
    with pytest.raises(ModelError, match=r"the bond-graph file is a device, not a file"):
        load_bond_graph("/dev/zero")
    (tmp_path / "big.toml").write_bytes(b"#" * (2 << 20))
    with pytest.raises(ModelError, match=r"above the limit of 1048576 for a bond-graph file"):
        load_bond_graph(tmp_path / "big.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[elements\n", encoding="utf-8")
    with pytest.raises(ModelError, match=r"bad\.toml: not valid TOML"):
        load_bond_graph(bad)
    with pytest.raises(ModelError, match="unknown built-in model 'bus'"):
        load_bond_graph("builtin:bus")


def test_nonlinear_graph_has_no_state_space_and_loops_are_refused():
    uni = load_bond_graph("builtin:quarter-car-unilateral")
    with pytest.raises(ModelError, match="is nonlinear \\(C11\\) and has no state space"):
        uni.state_space()
    # two curved dampers in series under a force: each one's flow depends on the other's law
    loop = graph(
        'E = { type = "Se", effort = "m * g" }\nj = { type = "1" }\n'
        'A = { type = "R", curve = [[0, 0], [1, 10], [2, 30]] }\n'
        'B = { type = "R", curve = [[0, 0], [1, 20], [2, 50]] }',
        '["E", "j"], ["j", "A"], ["j", "B"]',
    )
    with pytest.raises(ModelError, match="a nonlinear algebraic loop through A, B"):
        parse_bond_graph(loop).dynamics()


def test_curves_laws_and_their_refusals():
    from validate.bondgraph.piecewise import from_curve

    points = [(0.27, 0.0), (0.28, 1000.0), (0.30, 50000.0)]
    law = from_curve(points, unilateral=True)  # a bump stop: it only pushes
    q = np.array([0.0, 0.26, 0.27, 0.275, 0.29, 0.31])
    want = np.maximum(np.interp(q, *zip(*points, strict=True)), 0.0)
    want[-1] = 50000.0 + (50000.0 - 1000.0) / 0.02 * 0.01  # extrapolated with the last slope
    np.testing.assert_allclose(law(q), want, rtol=1e-12)
    # an R whose effort is imposed (conductance causality) needs an invertible curve
    text = graph(
        'F = { type = "Sf", input = "road" }\nz = { type = "0" }\n'
        'C = { type = "C", stiffness = "k" }\nj = { type = "1" }\n'
        'R = { type = "R", curve = [[-1, 100], [0, 0], [1, 300]] }',
        '["F", "z"], ["z", "C"], ["z", "j"], ["j", "R"]',
    )
    with pytest.raises(
        ModelError, match=r"R 'R' is in conductance causality .* not strictly increasing"
    ):
        parse_bond_graph(text)
    with pytest.raises(ModelError, match="curve x values must increase; point 2 has x = 0"):
        parse_bond_graph(text.replace("[[-1, 100], [0, 0]", "[[0, 100], [0, 0]"))


def test_a_graph_without_road_input_is_refused_by_simulate():
    text = graph(
        'E = { type = "Se", effort = "-m * g" }\nj = { type = "1" }\n'
        'M = { type = "I", inertia = "m" }\nz = { type = "0" }\n'
        'C = { type = "C", stiffness = "k" }',
        '["E", "j"], ["j", "M"], ["j", "z"], ["z", "C"]',
        '[outputs]\nx = "displacement:C"\n',
    )
    g = parse_bond_graph(text)
    assert g.equilibrium().states["q_C"] == pytest.approx(-10 * G / 1000.0)  # it hangs, stretched
    with pytest.raises(ModelError, match="has no road input"):
        simulate(g, HalfSineBump(0.05, 0.4), 30.0, fs=1000.0, duration=1.0)
