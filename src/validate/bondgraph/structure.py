"""The junction structure as one linear system, solved once for every bond's effort and flow.

With ``B`` bonds the unknowns are ``z = [e_1 … e_B, f_1 … f_B]``. Every element contributes as
many equations as it has bonds (a junction of degree d: d − 1 equalities and one balance; a
one-port its constitutive law; a TF or GY two), so there are ``2B`` of them::

    M z = N x + P_r ṙ + P_c u_c + Q w

with ``x`` the states (p of each I, q of each C), ``ṙ`` the road velocities, ``u_c`` the
constant source values and ``w`` the efforts (or flows) of the nonlinear Cs and Rs. ``M`` is
invertible exactly when the causal assignment succeeds (and no modulus or resistance makes it
singular); an algebraic loop is part of this one solve. Then::

    ẋ = G z,   v = H z + H_x x       (G picks ṗ = e of each I and q̇ = f of each C;
                                      v is each nonlinear element's own variable)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.bondgraph.causality import Causality
from validate.bondgraph.expressions import LinearForm, Quantity
from validate.bondgraph.piecewise import Piecewise, from_curve, unilateral_spring
from validate.bondgraph.spec import Element, GraphSpec
from validate.errors import ModelError

__all__ = ["Affine", "Structure", "build_structure", "state_name"]

_CONDITION_LIMIT = 1e13


def state_name(element: Element) -> str:
    """``p_NAME`` for an I, ``q_NAME`` for a C."""
    return f"{'p' if element.kind == 'I' else 'q'}_{element.name}"


@dataclass(frozen=True, kw_only=True, eq=False)
class Affine:
    """A quantity (or a vector of them) as ``X x + R ṙ + C u_c + W w``."""

    x: np.ndarray
    r: np.ndarray
    c: np.ndarray
    w: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class Structure:
    """The solved junction structure of a graph.

    Attributes
    ----------
    storage : tuple of Element
        The I and C elements, in file order; their states are ``states``.
    states : tuple of str
        ``p_NAME`` / ``q_NAME``.
    road : tuple of Element
        The road-input Sf elements, in file order (the columns of ``ṙ``).
    constants : tuple of str
        Names of the constant inputs (sources with constant values, modulated sources'
        constant parts), with their values in ``u_c``.
    u_c : numpy.ndarray
        Their values.
    nonlinear : tuple of Element
        The nonlinear C and R elements (the entries of ``w`` and ``v``).
    laws : tuple of Piecewise
        Each one's law ``w = φ(v)`` (inverted for an R in conductance causality).
    z : Affine
        Every bond variable.
    dx : Affine
        The state derivatives.
    v : Affine
        The nonlinear elements' own variables.
    """

    storage: tuple[Element, ...]
    states: tuple[str, ...]
    road: tuple[Element, ...]
    constants: tuple[str, ...]
    u_c: np.ndarray
    nonlinear: tuple[Element, ...]
    laws: tuple[Piecewise, ...]
    z: Affine
    dx: Affine
    v: Affine
    spec: GraphSpec

    def quantity(self, q: Quantity) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(over z, over x)`` giving a linear quantity (not power)."""
        return _quantity_rows(self.spec, self.states, q)

    def form(self, form: LinearForm) -> Affine:
        """A linear form (no power) as an Affine of the inputs."""
        nb = 2 * len(self.spec.bonds)
        zrow = np.zeros(nb)
        xrow = np.zeros(len(self.states))
        for q, c in form.terms:
            a, b = self.quantity(q)
            zrow += c * a
            xrow += c * b
        return self.through(zrow, xrow)

    def through(self, zrow: np.ndarray, xrow: np.ndarray) -> Affine:
        """``zrow · z + xrow · x`` as an Affine."""
        return Affine(
            x=zrow @ self.z.x + xrow,
            r=zrow @ self.z.r,
            c=zrow @ self.z.c,
            w=zrow @ self.z.w,
        )


def _quantity_rows(
    spec: GraphSpec, states: tuple[str, ...], q: Quantity
) -> tuple[np.ndarray, np.ndarray]:
    nb = len(spec.bonds)
    zrow = np.zeros(2 * nb)
    xrow = np.zeros(len(states))
    element = spec.by_name[q.element]
    bond = spec.incident[q.element][0]
    if q.kind in ("displacement", "momentum"):
        xrow[states.index(state_name(element))] = 1.0
    elif q.kind == "effort":
        zrow[bond.index] = 1.0
    elif q.kind == "acceleration":
        zrow[bond.index] = 1.0 / element.value
    elif q.kind == "flow":
        sign = 1.0 if element.kind == "1" else spec.natural(q.element)
        zrow[nb + bond.index] = sign
    else:
        msg = f"{spec.source}: {q} is not linear; power is the product of effort and flow"
        raise ModelError(msg)
    return zrow, xrow


def _scaled_condition(m: np.ndarray) -> float:
    """Condition number of ``m`` after equilibrating its rows and columns (units differ)."""
    a = np.abs(m)
    r = np.ones(m.shape[0])
    c = np.ones(m.shape[1])
    for _ in range(3):
        rn = (a * c[None, :] * r[:, None]).max(axis=1)
        r /= np.where(rn > 0.0, rn, 1.0)
        cn = (a * c[None, :] * r[:, None]).max(axis=0)
        c /= np.where(cn > 0.0, cn, 1.0)
    return float(np.linalg.cond(m * r[:, None] * c[None, :]))


def _law(element: Element) -> Piecewise:
    if element.curve:
        return from_curve(element.curve, unilateral=element.unilateral)
    return unilateral_spring(element.value)


def build_structure(spec: GraphSpec, causality: Causality) -> Structure:
    """Write the ``2B`` equations of ``spec`` and solve them once.

    Raises
    ------
    ModelError
        If the equations are singular (a zero resistance imposed as a conductance, moduli that
        cancel), or a nonlinear R in conductance causality has a curve without an inverse.
    """
    nb = len(spec.bonds)
    storage = tuple(e for e in spec.elements if e.kind in ("I", "C"))
    states = tuple(state_name(e) for e in storage)
    road = tuple(e for e in spec.elements if e.road is not None)
    nonlinear = tuple(e for e in spec.elements if e.nonlinear)
    constants: list[str] = []
    u_c: list[float] = []
    m = np.zeros((2 * nb, 2 * nb))
    n_x = np.zeros((2 * nb, len(states)))
    p_r = np.zeros((2 * nb, len(road)))
    p_c = np.zeros((2 * nb, 0))
    q_w = np.zeros((2 * nb, len(nonlinear)))
    g = np.zeros((len(states), 2 * nb))
    h = np.zeros((len(nonlinear), 2 * nb))
    h_x = np.zeros((len(nonlinear), len(states)))
    laws: list[Piecewise] = []
    row = 0

    def constant(name: str, value: float) -> None:
        nonlocal p_c
        constants.append(name)
        u_c.append(value)
        p_c = np.hstack([p_c, np.zeros((2 * nb, 1))])
        p_c[row, -1] = 1.0

    for e in spec.elements:
        bonds = spec.incident[e.name]
        if e.kind in ("0", "1"):
            equal, summed = (0, nb) if e.kind == "0" else (nb, 0)
            for b in bonds[1:]:
                m[row, equal + bonds[0].index] = 1.0
                m[row, equal + b.index] = -1.0
                row += 1
            for b in bonds:
                m[row, summed + b.index] = spec.sign(e.name, b)
            row += 1
            continue
        if e.kind in ("TF", "GY"):
            b1, b2 = (bonds[0], bonds[1]) if bonds[0].head == e.name else (bonds[1], bonds[0])
            if e.kind == "TF":  # e1 = n e2, f2 = n f1
                m[row, b1.index], m[row, b2.index] = 1.0, -e.value
                m[row + 1, nb + b2.index], m[row + 1, nb + b1.index] = 1.0, -e.value
            else:  # e1 = r f2, e2 = r f1
                m[row, b1.index], m[row, nb + b2.index] = 1.0, -e.value
                m[row + 1, b2.index], m[row + 1, nb + b1.index] = 1.0, -e.value
            row += 2
            continue
        bi = bonds[0].index
        sigma = spec.natural(e.name)
        if e.kind in ("Se", "MSe"):
            m[row, bi] = 1.0
        elif e.kind in ("Sf", "MSf"):
            m[row, nb + bi] = sigma
        if e.kind in ("Se", "Sf") and e.road is None:
            constant(e.name, e.value)
        elif e.road is not None:
            p_r[row, road.index(e)] = 1.0
        elif e.kind in ("MSe", "MSf") and e.form is not None:
            for quantity, coefficient in e.form.terms:
                zrow, xrow = _quantity_rows(spec, states, quantity)
                m[row] -= coefficient * zrow
                n_x[row] += coefficient * xrow
            if e.form.constant != 0.0:
                constant(e.name, e.form.constant)
        elif e.kind == "I":
            k = states.index(state_name(e))
            m[row, nb + bi] = sigma
            n_x[row, k] = 1.0 / e.value
            g[k, bi] = 1.0
        elif e.kind == "C":
            k = states.index(state_name(e))
            m[row, bi] = 1.0
            g[k, nb + bi] = sigma
            if e.nonlinear:
                j = nonlinear.index(e)
                q_w[row, j] = 1.0
                h_x[j, k] = 1.0
                laws.append(_law(e))
            else:
                n_x[row, k] = e.value
        elif e.kind == "R":
            if not e.nonlinear:
                m[row, bi], m[row, nb + bi] = 1.0, -e.value * sigma
            elif e.name in causality.resistance:  # e = φ(f)
                j = nonlinear.index(e)
                m[row, bi] = 1.0
                q_w[row, j] = 1.0
                h[j, nb + bi] = sigma
                laws.append(_law(e))
            else:  # f = φ⁻¹(e)
                j = nonlinear.index(e)
                m[row, nb + bi] = sigma
                q_w[row, j] = 1.0
                h[j, bi] = 1.0
                laws.append(_law(e).inverse(e.name))
        row += 1
    if _scaled_condition(m) > _CONDITION_LIMIT:
        msg = (
            f"{spec.source}: the junction structure of {spec.name!r} is singular: the causality "
            "is complete but a zero resistance, a zero modulus product or cancelling moduli "
            "leave some effort or flow undetermined"
        )
        raise ModelError(msg)
    rhs = np.hstack([n_x, p_r, p_c, q_w])
    sol = np.linalg.solve(m, rhs)
    cuts = np.cumsum([len(states), len(road), p_c.shape[1]])
    zx, zr, zc, zw = np.split(sol, cuts, axis=1)
    z = Affine(x=zx, r=zr, c=zc, w=zw)
    dx = Affine(x=g @ zx, r=g @ zr, c=g @ zc, w=g @ zw)
    v = Affine(x=h @ zx + h_x, r=h @ zr, c=h @ zc, w=h @ zw)
    return Structure(
        storage=storage,
        states=states,
        road=road,
        constants=tuple(constants),
        u_c=np.array(u_c, dtype=float),
        nonlinear=nonlinear,
        laws=tuple(laws),
        z=z,
        dx=dx,
        v=v,
        spec=spec,
    )
