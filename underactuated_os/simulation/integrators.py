r"""The numerics of the Pinocchio plant: classical RK4 (stage-wise and in matrix form), the dynamics with the
passive joints locked by their brakes, and the lock's inelastic impact.

A passive joint whose brake is engaged is locked: its velocity is zero and the other joints obey the reduced
dynamics :math:`M_{ff}\ddot q_f + b_f = u_f`. Engaging a brake on a moving joint is an inelastic impact that
conserves the generalized momentum of the free joints, :math:`v^+ = v - M^{-1}S^T(S M^{-1} S^T)^{-1} S v` with S
selecting the passive joints.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..model import Robot

__all__ = ["FreeRK4", "lock_impact", "locked_accelerations", "rk4", "rk4_step"]


def locked_accelerations(robot: Robot, q, v, u):
    """Joint accelerations with the passive joints locked: the free (active) rows of eq. (1), zero elsewhere."""
    f = robot.active_idx
    terms = robot.terms(q, v, check=False)  # a non-finite stage is the plant's to report, not a bad input
    a = np.zeros(robot.nv)
    a[f] = np.linalg.solve(terms.M[np.ix_(f, f)], u[f] - terms.b[f])
    return a


def rk4(robot: Robot, q, v, u, h: float, locked: bool):
    """One RK4 step of length h [s] of the plant under the generalized forces u (nv), free or with the passive
    joints locked; returns (q, v).
    """
    m = robot.model
    if not locked:
        # the free plant: ABA with the viscous friction moved to the right-hand side
        data, D = robot.data, robot.damping

        def acc(qq, vv):
            return pin.aba(m, data, qq, vv, u - D * vv)
    else:
        def acc(qq, vv):
            return locked_accelerations(robot, qq, vv, u)
    if robot.nq == robot.nv:  # revolute/prismatic joints: q integrates like a vector
        def step(qq, dq):
            return qq + dq
    else:
        def step(qq, dq):
            return pin.integrate(m, qq, dq)
    return rk4_step(acc, step, q, v, h)


def rk4_step(acc, step, q, v, h: float):
    """One classical RK4 step of q' = v, v' = acc(q, v); ``step(q, dq)`` moves q by dq (a sum, or
    ``pin.integrate``). Only + and * on the values: numpy arrays and CasADi expressions alike.
    """
    k1v = acc(q, v)
    v2 = v + 0.5 * h * k1v
    k2v = acc(step(q, 0.5 * h * v), v2)
    v3 = v + 0.5 * h * k2v
    k3v = acc(step(q, 0.5 * h * v2), v3)
    v4 = v + h * k3v
    k4v = acc(step(q, h * v3), v4)
    return step(q, (h / 6.0) * (v + 2 * v2 + 2 * v3 + v4)), v + (h / 6.0) * (k1v + 2 * k2v + 2 * k3v + k4v)


class FreeRK4:
    r"""Classical RK4 of the free plant (every joint with nq = nv) over one control period in few calls: per RK4
    step, 4 ABA calls and 5 matrix-vector products.

    With :math:`S = [q; v; a_1; a_2; a_3; a_4; \tau]` (:math:`\tau` the r active torques), each stage's arguments
    (q_s, v_s, u - D v_s) are a fixed linear combination of S, as is the result. The stage values are those of
    :func:`rk4` (``q_3 = q + h/2 v_2`` with ``v_2 = v + h/2 a_1`` is ``q + h/2 v + h^2/4 a_1``), the final ones
    :math:`q^+ = q + h v + h^2/6 (a_1 + a_2 + a_3)` and :math:`v^+ = v + h/6 (a_1 + 2 a_2 + 2 a_3 + a_4)`. The
    plant (its model and friction) is taken as it is when this is built, for the run.
    """

    def __init__(self, robot: Robot, h: float, substeps: int):
        n, r = robot.nv, robot.n_active
        self.model, self.data, self.n, self.substeps = robot.model, robot.data, n, int(substeps)
        eye, minus_d = np.eye(n), -np.diag(np.array(robot.damping, dtype=float))
        select = np.zeros((n, r))
        select[robot.active_idx, np.arange(r)] = 1.0
        q_, v_, a1, a2, a3, a4 = range(6)
        width = 6 * n + r

        def block(W, rows, slot, c):
            W[rows, slot * n:(slot + 1) * n] += c

        def stage(cq: dict, cv: dict) -> np.ndarray:
            W = np.zeros((3 * n, width))
            for slot, c in cq.items():
                block(W, slice(0, n), slot, c * eye)
            for slot, c in cv.items():
                block(W, slice(n, 2 * n), slot, c * eye)
                block(W, slice(2 * n, 3 * n), slot, c * minus_d)
            W[2 * n:, 6 * n:] = select
            return W

        hh = 0.5 * h
        self.stages = [stage({q_: 1.0}, {v_: 1.0}),
                       stage({q_: 1.0, v_: hh}, {v_: 1.0, a1: hh}),
                       stage({q_: 1.0, v_: hh, a1: hh * hh}, {v_: 1.0, a2: hh}),
                       stage({q_: 1.0, v_: h, a2: h * hh}, {v_: 1.0, a3: h})]
        W = np.zeros((2 * n, width))
        block(W, slice(0, n), q_, eye)
        block(W, slice(0, n), v_, h * eye)
        for slot in (a1, a2, a3):
            block(W, slice(0, n), slot, h * h / 6.0 * eye)
        block(W, slice(n, 2 * n), v_, eye)
        for slot, c in ((a1, 1.0), (a2, 2.0), (a3, 2.0), (a4, 1.0)):
            block(W, slice(n, 2 * n), slot, h / 6.0 * c * eye)
        self.final = W
        self.S = np.zeros(width)
        self.q, self.v, self.tau = self.S[:n], self.S[n:2 * n], self.S[6 * n:]
        self.qv = self.S[:2 * n]
        self.acc = [self.S[(2 + k) * n:(3 + k) * n] for k in range(4)]
        self.Y = np.zeros(3 * n)
        self.args = (self.Y[:n], self.Y[n:2 * n], self.Y[2 * n:])
        self.out = np.zeros(2 * n)
        self.stage_dots = [W.dot for W in self.stages]
        self.final_dot = self.final.dot

    def period(self, q, v, tau) -> tuple[np.ndarray, np.ndarray] | None:
        """The state one control period later under the active torques tau (r,); None when it is not finite."""
        m, data, S, Y, qv = self.model, self.data, self.S, self.Y, self.qv
        self.q[:] = q
        self.v[:] = v
        self.tau[:] = tau
        aba = pin.aba
        yq, yv, yu = self.args
        # the bound ``W.dot(S, out)``: the same BLAS product as ``np.dot(W, S, out=out)``, with less dispatch
        (w1, w2, w3, w4), (a1, a2, a3, a4), final = self.stage_dots, self.acc, self.final_dot
        for _ in range(self.substeps):
            w1(S, Y)
            a1[:] = aba(m, data, yq, yv, yu)
            w2(S, Y)
            a2[:] = aba(m, data, yq, yv, yu)
            w3(S, Y)
            a3[:] = aba(m, data, yq, yv, yu)
            w4(S, Y)
            a4[:] = aba(m, data, yq, yv, yu)
            final(S, qv)  # into S itself: numpy buffers an output that overlaps an input (the same product)
        # a finite sum means every entry is finite; a non-finite one (or an overflowing sum) is decided per entry
        if not math.isfinite(sum(qv.tolist())) and not np.isfinite(qv).all():
            S[:] = 0.0  # the stale non-finite stages would poison the next period's products (0 * NaN)
            return None
        state = qv.copy()
        n = self.n
        return state[:n], state[n:]


def lock_impact(robot: Robot, q, v) -> np.ndarray:
    r"""Velocities just after the passive joints lock: :math:`v^+ = v - M^{-1}S^T(SM^{-1}S^T)^{-1}Sv`."""
    M = robot.terms(q, np.zeros(robot.nv)).M
    S = np.zeros((robot.n_passive, robot.nv))
    S[np.arange(robot.n_passive), robot.passive_idx] = 1.0
    Minv_St = np.linalg.solve(M, S.T)
    v_new = v - Minv_St @ np.linalg.solve(S @ Minv_St, S @ v)
    v_new[robot.passive_idx] = 0.0
    return v_new
