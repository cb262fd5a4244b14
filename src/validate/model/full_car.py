"""The 7-DOF full car: body bounce, pitch and roll plus four wheels.

Coordinates (all measured from the static equilibrium, SI units)::

    q = [z, θ, φ, z_fl, z_fr, z_rl, z_rr]

``z`` is the vertical displacement of the body CG (up positive), ``θ`` the pitch angle
(positive nose up) and ``φ`` the roll angle (positive left side up); the ``z_i`` are the wheel
(unsprung) displacements. Body points are given by ``(x, y)`` from the CG with ``x`` forward
positive and ``y`` left positive, so a body point moves ``z + x·θ + y·φ`` (small angles) —
the seed's convention (its transformer moduli m1 = a, m5 = −b, m2 = w/2, m4 = −w/2). Corners:
``fl = (a, w/2)``, ``fr = (a, −w/2)``, ``rl = (−b, w/2)``, ``rr = (−b, −w/2)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from validate.errors import ModelError
from validate.model.linear import StateSpace
from validate.model.params import FullCarParams

__all__ = [
    "CORNERS",
    "corner_positions",
    "full_car_matrices",
    "full_car_outputs",
    "full_car_state_space",
]

CORNERS = ("fl", "fr", "rl", "rr")


def corner_positions(params: FullCarParams) -> np.ndarray:
    """Return the (x, y) of the four suspension mounts from the CG, shape (4, 2), m."""
    a, b, hw = params.cg_to_front, params.cg_to_rear, params.track / 2.0
    return np.array([[a, hw], [a, -hw], [-b, hw], [-b, -hw]])


def full_car_matrices(params: FullCarParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the mass, damping and stiffness matrices M, C, K (7 × 7) of the full car.

    Notes
    -----
    With the corner geometry rows ``T_i = [1, x_i, y_i]`` the suspension compression is
    ``δ_i = z_i − T_i·[z, θ, φ]``, so ``δ = S q`` with ``S = [−T, I]`` (4 × 7). The energies are
    ``T = ½ q̇ᵀ M q̇``, ``V = ½ Σ k_s δ_i² + ½ Σ k_t (z_i − r_i)² + ½ Σ_axles k_a ((δ_L − δ_R)/w)²``
    and ``D = ½ Σ b_s δ̇_i²``, giving ``M q̈ + C q̇ + K q = B_r r`` with
    ``M = diag(m_s, J_p, J_r, m_us, m_us, m_us, m_us)``, ``K = k_s SᵀS + k_t EᵀE +
    Σ k_a/w² SᵀaaᵀS`` (``E`` selects the wheels, ``a = e_L − e_R`` per axle),
    ``C = b_s SᵀS``, ``B_r = k_t Eᵀ``.
    """
    pos = corner_positions(params)
    t = np.column_stack([np.ones(4), pos[:, 0], pos[:, 1]])
    s = np.hstack([-t, np.eye(4)])
    e = np.hstack([np.zeros((4, 3)), np.eye(4)])
    m = np.diag(
        [params.sprung_mass, params.pitch_inertia, params.roll_inertia] + [params.unsprung_mass] * 4
    )
    k = params.suspension_stiffness * s.T @ s + params.tire_stiffness * e.T @ e
    w2 = params.track**2
    for left, right, ka in ((0, 1, params.anti_roll_front), (2, 3, params.anti_roll_rear)):
        av = np.zeros(4)
        av[left], av[right] = 1.0, -1.0
        g = av @ s
        k = k + (ka / w2) * np.outer(g, g)
    c = params.suspension_damping * s.T @ s
    return m, c, k


def full_car_outputs(sensor: tuple[float, float]) -> tuple[str, ...]:
    """Return the output names of the full car, in state-space order."""
    del sensor
    names = ["body_acceleration_cg", "sensor_acceleration", "sprung_acceleration"]
    names += ["pitch_acceleration", "roll_acceleration"]
    for group in ("suspension_deflection", "wheel_acceleration", "tire_deflection", "tire_force"):
        names += [f"{group}_{c}" for c in CORNERS]
    return tuple(names)


def full_car_state_space(
    params: FullCarParams, *, sensor: tuple[float, float] | None = None
) -> StateSpace:
    """Return A, B, C, D of the full car, driven by the road displacement under each wheel.

    Parameters
    ----------
    params : FullCarParams
        The car.
    sensor : (float, float), optional
        Body point ``(x, y)`` from the CG in m (x forward, y left) whose vertical acceleration
        is ``sensor_acceleration`` (and ``sprung_acceleration``). Default: the front-left
        strut top ``(a, w/2)``, the corner a quarter-car model stands for.

    Returns
    -------
    StateSpace
        States ``[q, q̇]`` (14), inputs ``r_fl, r_fr, r_rl, r_rr`` (m). Outputs: body
        acceleration at the CG ``z̈``; at the sensor ``z̈ + x θ̈ + y φ̈`` (twice, as
        ``sensor_acceleration`` and ``sprung_acceleration``); ``θ̈`` and ``φ̈`` (rad/s²); per
        corner the suspension compression ``δ_i`` (m), wheel acceleration ``z̈_i``, tire
        compression ``r_i − z_i`` (m) and dynamic tire force ``k_t (r_i − z_i)`` (N).

    Notes
    -----
    ``A = [[0, I], [−M⁻¹K, −M⁻¹C]]``, ``B = [[0], [M⁻¹B_r]]`` with M, C, K and B_r from
    :func:`full_car_matrices`; accelerations have a direct feedthrough from r through the
    tires.
    """
    if not isinstance(params, FullCarParams):
        msg = f"expected FullCarParams, got {type(params).__name__}"
        raise ModelError(msg)
    if sensor is None:
        sensor = (params.cg_to_front, params.track / 2.0)
    sx, sy = _check_sensor(sensor)
    m, c, k = full_car_matrices(params)
    minv = np.diag(1.0 / np.diag(m))
    br = np.vstack([np.zeros((3, 4)), params.tire_stiffness * np.eye(4)])
    n = 7
    a_mat = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])
    b_mat = np.vstack([np.zeros((n, 4)), minv @ br])
    acc_c, acc_d = a_mat[n:], b_mat[n:]  # q̈ = acc_c x + acc_d r
    zero = np.zeros(2 * n)
    rows_c: list[np.ndarray] = []
    rows_d: list[np.ndarray] = []

    def add(cr: np.ndarray, dr: np.ndarray | None = None) -> None:
        rows_c.append(cr)
        rows_d.append(np.zeros(4) if dr is None else dr)

    sensor_row = np.array([1.0, sx, sy])
    add(acc_c[0], acc_d[0])
    add(sensor_row @ acc_c[:3], sensor_row @ acc_d[:3])
    add(sensor_row @ acc_c[:3], sensor_row @ acc_d[:3])
    add(acc_c[1], acc_d[1])
    add(acc_c[2], acc_d[2])
    pos = corner_positions(params)
    for i in range(4):
        row = zero.copy()
        row[:3] = -np.array([1.0, pos[i, 0], pos[i, 1]])
        row[3 + i] = 1.0
        add(row)
    for i in range(4):
        add(acc_c[3 + i], acc_d[3 + i])
    for scale in (1.0, params.tire_stiffness):
        for i in range(4):
            row = zero.copy()
            row[3 + i] = -scale
            dr = np.zeros(4)
            dr[i] = scale
            add(row, dr)
    names = [f"{q}" for q in ("z", "theta", "phi", *(f"z_{c}" for c in CORNERS))]
    return StateSpace(
        A=a_mat,
        B=b_mat,
        C=np.array(rows_c),
        D=np.array(rows_d),
        states=tuple(names + [f"d{q}" for q in names]),
        inputs=tuple(f"road_displacement_{c}" for c in CORNERS),
        outputs=full_car_outputs((sx, sy)),
        input_kind="road_displacement",
    )


def _check_sensor(sensor: Any) -> tuple[float, float]:
    try:
        sx, sy = (float(v) for v in sensor)
    except (TypeError, ValueError):
        msg = f"sensor must be a body point (x, y) in m from the CG, got {sensor!r}"
        raise ModelError(msg) from None
    if not (math.isfinite(sx) and math.isfinite(sy)):
        msg = f"sensor position must be finite, got {sensor!r}"
        raise ModelError(msg)
    return sx, sy
