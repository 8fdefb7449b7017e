"""The paper's closed-form 2-DOF arm, eq. (36)-(40), with Table I's parameters: the references the tests check
the dynamics, the coordinates, the singularity measures and the law against.
"""

from __future__ import annotations

import numpy as np

# Table I: link length [m], link masses [kg], rotor inertia of joint 1 [kg m^2], viscous friction of joint 1
# [N m s/rad].
L, M1, M2, JM, D1 = 0.3, 2.0, 1.0, 0.24, 2.2


def arai_M(q, payload_kg: float = 0.0):
    """The inertia matrix of eq. (36), with an optional point mass [kg] at the tip."""
    c = np.cos(q[1])
    M = np.array([
        [M1 * L**2 / 3 + 4 / 3 * M2 * L**2 + M2 * L**2 * c + JM, M2 * L**2 / 3 + M2 * L**2 * c / 2],
        [M2 * L**2 / 3 + M2 * L**2 * c / 2, M2 * L**2 / 3],
    ])
    if payload_kg:
        M = M + payload_kg * L**2 * np.array([[2 + 2 * c, 1 + c], [1 + c, 1]])
    return M


def arai_b(q, v):
    """Coriolis, centrifugal and friction torques of eq. (36) [N m] (no gravity: the arm is horizontal)."""
    s = np.sin(q[1])
    return np.array([
        -M2 * L**2 * s * v[0] * v[1] - 0.5 * M2 * L**2 * s * v[1] ** 2 + D1 * v[0],
        0.5 * M2 * L**2 * s * v[0] ** 2,
    ])


def arai_xy(q):
    """The tip position of eq. (37) [m]."""
    return L * np.array([np.cos(q[0]) + np.cos(q[0] + q[1]), np.sin(q[0]) + np.sin(q[0] + q[1])])


def arai_J(q):
    """The tip Jacobian of eq. (38) [m/rad]."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return L * np.array([[-s1 - s12, -s12], [c1 + c12, c12]])
