r"""The control law of the package, in one place: PID on the active components and the square system.

Every controller computes its torque here, and the fast paths mirror these functions exactly (they are tested
against them on random states): :class:`~.fast.LeanLaw` evaluates the same arithmetic with fewer calls,
:mod:`underactuated_os.engines.compiled` generates it to C, and :mod:`underactuated_os.studies.opcount` counts its
multiplications.

**PID, eq. (9).** With the error :math:`e = x_d - x` of the r active components and its integral (advanced by
:math:`e\,\Delta t` before it is used),

.. math::

    \ddot x_c = \ddot x_d + K_v(\dot x_d - \dot x) + K_p e + K_i \int e\,dt.

**Square system, eq. (11).** The torque of the r motors that, with zero torque on the passive joints, gives the
active components the acceleration :math:`\ddot x_c`. The paper writes it with :math:`H = J^{-1}`:

.. math::

    \tau = \{M_a - M_a H_p (M_p H_p)^{-1} M_p\}(H_a \ddot x_c - H \dot J \dot q) + b_a
           - M_a H_p (M_p H_p)^{-1} b_p.

The joint accelerations it produces are the unique solution of the n x n system

.. math::

    \begin{bmatrix} J_x \\ M_p \end{bmatrix} \ddot q =
    \begin{bmatrix} \ddot x_c - (\dot J \dot q)_x \\ -b_p \end{bmatrix}, \qquad
    \tau = M_a \ddot q + b_a,

whose first block says "the active components accelerate as commanded" (eq. (5) restricted to x) and whose
second says "the passive joints feel zero torque" (the passive rows of eq. (1)). It needs no :math:`J^{-1}`, no
passive components y at all (so it is the same for every choice of y, including the extended Jacobian's auxiliary
coordinates of eq. (30)-(35)), one LU factorization of an n x n matrix instead of an n x n inverse plus an
(n-r) x (n-r) inverse, and it stays defined where J is singular in its y rows. Since

.. math::

    \begin{bmatrix} J_x \\ M_p \end{bmatrix} H = \begin{bmatrix} I & 0 \\ M_p H_a & M_p H_p \end{bmatrix}
    \;\Rightarrow\; \det\begin{bmatrix} J_x \\ M_p \end{bmatrix} = \det(M_p H_p)\,\det J,

the system is singular exactly at the dynamic singularities :math:`\det(M_p H_p) = 0` of Sec. II-D (where J
itself is regular). :func:`eq11_torque` keeps the literal eq. (11) as the reference the tests compare against.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import CoordinateError
from ..model import Terms
from ..singularity import coupling_measure

__all__ = ["eq11_torque", "pid_acceleration", "square_system", "square_system_torque"]


def pid_acceleration(xdd_des: np.ndarray, e: np.ndarray, ed: np.ndarray, integral: np.ndarray, kp: np.ndarray,
                     kv: np.ndarray, ki: np.ndarray) -> np.ndarray:
    r"""Eq. (9): :math:`\ddot x_c = \ddot x_d + K_v \dot e + K_p e + K_i \int e\,dt`, shape (r,).

    Args:
        xdd_des: reference acceleration of the active components, shape (r,).
        e: position error x_d - x, shape (r,); ed: velocity error, shape (r,).
        integral: the integrated error, already advanced by this period's :math:`e\,\Delta t`, shape (r,).
        kp, kv, ki: diagonal gains [1/s^2, 1/s, 1/s^3], shape (r,).
    """
    return xdd_des + kv * ed + kp * e + ki * integral


def square_system(J_x: np.ndarray, bias_x: np.ndarray, M_a: np.ndarray, b_a: np.ndarray, M_p: np.ndarray,
                  b_p: np.ndarray, xdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""The law: solve :math:`[J_x; M_p]\ddot q = [\ddot x - (\dot J\dot q)_x; -b_p]`, then
    :math:`\tau = M_a\ddot q + b_a`.

    Args:
        J_x: Jacobian rows of the active components, shape (r, nv); bias_x: their Jdot v, shape (r,).
        M_a, b_a: active rows of M (r, nv) and of b (r,); M_p, b_p: passive rows (nv - r, nv) and (nv - r,).
        xdd: commanded accelerations of the active components, shape (r,).

    Returns:
        (tau (r,) [N m or N], qdd (nv,)).

    Raises:
        numpy.linalg.LinAlgError: the system is singular (callers check the singularity measure first).
    """
    A = np.vstack((J_x, M_p))
    rhs = np.concatenate((xdd - bias_x, -b_p))
    qdd = np.linalg.solve(A, rhs)
    return M_a @ qdd + b_a, qdd


def square_system_torque(
    terms: Terms, J_x: np.ndarray, bias_x: np.ndarray, xdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    r"""Torque that gives the active components the acceleration ``xdd`` with zero passive torque, and the
    coupling measure of :func:`~underactuated_os.singularity.coupling_measure` (0 at a dynamic singularity).

    Args:
        terms: dynamics terms at the state.
        J_x: Jacobian rows of the active components, shape (r, nv).
        bias_x: their Jdot v, shape (r,).
        xdd: commanded accelerations, shape (r,).

    Returns:
        (tau (r,), qdd (nv,), singularity measure).
    """
    measure = coupling_measure(J_x, terms.M_p)
    if measure == 0.0:
        raise np.linalg.LinAlgError("singular system")
    tau, qdd = square_system(J_x, bias_x, terms.M_a, terms.b_a, terms.M_p, terms.b_p, xdd)
    return tau, qdd, measure


def eq11_torque(
    terms: Terms, J: np.ndarray, Jdot_v: np.ndarray, active_rows: Sequence[int], xdd: np.ndarray
) -> np.ndarray:
    r"""The literal eq. (11), with :math:`H = J^{-1}` (kept as the reference the implemented form is tested against).

    Args:
        terms: dynamics terms at the state.
        J: square Jacobian of all n operational components, shape (nv, nv).
        Jdot_v: their Jdot v, shape (nv,).
        active_rows: indices of the active components x among the n.
        xdd: commanded accelerations of the active components, shape (r,).

    Returns:
        tau, shape (r,).
    """
    n = J.shape[0]
    if J.shape != (n, n):
        raise CoordinateError(f"eq. (11) needs a square Jacobian (n components for n joints), got {J.shape}")
    active_rows = np.asarray(active_rows, dtype=int)
    passive_rows = np.setdiff1d(np.arange(n), active_rows)
    H = np.linalg.inv(J)
    H_a, H_p = H[:, active_rows], H[:, passive_rows]
    M_a, M_p, b_a, b_p = terms.M_a, terms.M_p, terms.b_a, terms.b_p
    K = M_a @ H_p @ np.linalg.inv(M_p @ H_p)
    return (M_a - K @ M_p) @ (H_a @ xdd - H @ Jdot_v) + b_a - K @ b_p
