r"""The batched dynamics as tapes (:mod:`.tape`): the algorithms of :mod:`.dynamics` (world-frame RNEA and CRBA,
the frame's position, Jacobian and :math:`\dot J v`) written on scalars and recorded once per arm, the joint axes
and placements folded in as numbers.

:class:`TapedPlants` is the plants' forward dynamics :math:`\ddot q = M^{-1}(u - b - D v)` (M solved by an
:math:`LDL^T` factorization on the tape) with every plant's inertial parameters, armature and friction as inputs,
and the kinetic and potential energies; :class:`TapedModel` is the controller's model (its parameters folded in
as numbers): M, b, and the operational point's position, Jacobian and :math:`\dot J v`. Both equal
:class:`~.dynamics.BatchDynamics` (and Pinocchio) to round-off (tests/test_batch.py).
"""

from __future__ import annotations

import numpy as np

from ..model import Robot
from .dynamics import joint_axes
from .tape import Tape, cos, sin

__all__ = ["TapedModel", "TapedPlants"]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _mv(R, x):
    return [R[i][0] * x[0] + R[i][1] * x[1] + R[i][2] * x[2] for i in range(3)]


def _mm(A, B):
    return [[A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3)] for i in range(3)]


def _add(a, b):
    return [x + y for x, y in zip(a, b, strict=True)]


def _scale(a, s):
    return [x * s for x in a]


def _dot(a, b):
    return sum((x * y for x, y in zip(a, b, strict=True)), 0.0)


def _crm(V, m):
    w, vo = V[:3], V[3:]
    return _cross(w, m[:3]) + _add(_cross(w, m[3:]), _cross(vo, m[:3]))


def _crf(V, f):
    w, vo = V[:3], V[3:]
    return _add(_cross(w, f[:3]), _cross(vo, f[3:])) + _cross(w, f[3:])


def _inertia_times(m, h, J, V):
    w, vo = V[:3], V[3:]
    return _add(_mv(J, w), _cross(h, vo)) + [m * x - y for x, y in zip(vo, _cross(h, w), strict=True)]


def _recursion(robot: Robot, q, v, params):
    """World-frame kinematics and dynamics on scalars: (M rows, b without friction, potential, per-joint state)."""
    m0 = robot.model
    joints = joint_axes(robot)
    n = robot.nv
    g = [float(x) for x in m0.gravity.linear]
    R_p = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    o_p, V_p, A_p = [0.0] * 3, [0.0] * 6, [0.0, 0.0, 0.0, -g[0], -g[1], -g[2]]
    states = []
    for i, (revolute, axis) in enumerate(joints):
        pl = m0.jointPlacements[i + 1]
        Rj = [[float(x) for x in row] for row in np.asarray(pl.rotation)]
        pj = [float(x) for x in np.asarray(pl.translation)]
        Apl = _mm(R_p, Rj)
        o = _add(o_p, _mv(R_p, pj))
        a = [float(x) for x in axis]
        z = _mv(Apl, a)
        if revolute:
            K = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
            K2 = _mm(K, K)
            s, c = sin(q[i]), 1.0 - cos(q[i])
            AK, AK2 = _mm(Apl, K), _mm(Apl, K2)
            R = [[Apl[r][k] + s * AK[r][k] + c * AK2[r][k] for k in range(3)] for r in range(3)]
            S = z + _cross(o, z)
        else:
            R = Apl
            o = _add(o, _scale(z, q[i]))
            S = [0.0, 0.0, 0.0] + z
        Sv = _scale(S, v[i])
        V = _add(V_p, Sv)
        A = _add(A_p, _crm(V, Sv))
        states.append((R, o, S, V, A))
        R_p, o_p, V_p, A_p = R, o, V, A
    bodies = []
    potential = 0.0
    for i, (R, o, _, _, _) in enumerate(states):
        mass, com, I6 = params[i]
        Ixx, Ixy, Ixz, Iyy, Iyz, Izz = I6
        Ic = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]
        c = _add(o, _mv(R, com))
        RI = _mm(R, Ic)
        cc = _dot(c, c)
        J = [[0.0] * 3 for _ in range(3)]
        for r in range(3):  # symmetric: the upper triangle computed, the lower one mirrored (a sixth fewer operations)
            for k in range(r, 3):
                Iw = RI[r][0] * R[k][0] + RI[r][1] * R[k][1] + RI[r][2] * R[k][2]
                J[r][k] = J[k][r] = Iw + mass * ((cc if r == k else 0.0) - c[r] * c[k])
        h = _scale(c, mass)
        potential = potential - _dot(h, g)
        bodies.append((mass, h, J))
    M = [[0.0] * n for _ in range(n)]
    b = [0.0] * n
    Fc = [0.0] * 6
    mc, hc, Jc = 0.0, [0.0] * 3, [[0.0] * 3 for _ in range(3)]
    for i in range(n - 1, -1, -1):
        mass, h, J = bodies[i]
        _, _, S, V, A = states[i]
        Fc = _add(Fc, _add(_inertia_times(mass, h, J, A), _crf(V, _inertia_times(mass, h, J, V))))
        b[i] = _dot(S, Fc)
        mc, hc = mc + mass, _add(hc, h)
        Jc = [[Jc[r][k] + J[r][k] for k in range(3)] for r in range(3)]
        F = _inertia_times(mc, hc, Jc, S)
        for k in range(i + 1):
            M[k][i] = _dot(states[k][2], F)
            M[i][k] = M[k][i]
    return M, b, potential, states, [float(x) for x in -np.asarray(m0.gravity.linear)]


def _ldl_solve(M, rhs):
    """The solution x of M x = rhs for a symmetric positive definite M, by LDL^T on scalars."""
    n = len(rhs)
    L = [[0.0] * n for _ in range(n)]
    D = [0.0] * n
    for j in range(n):
        D[j] = M[j][j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0.0)
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0.0)) / D[j]
    y = list(rhs)
    for i in range(n):
        y[i] = y[i] - sum((L[i][k] * y[k] for k in range(i)), 0.0)
    x = [y[i] / D[i] for i in range(n)]
    for i in range(n - 1, -1, -1):
        x[i] = x[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0.0)
    return x


def _inertia_params(robot: Robot) -> list:
    out = []
    for i in range(1, robot.model.njoints):
        Y = robot.model.inertias[i]
        Ic = np.asarray(Y.inertia)
        out.append((float(Y.mass), [float(x) for x in Y.lever],
                    [float(Ic[0, 0]), float(Ic[0, 1]), float(Ic[0, 2]), float(Ic[1, 1]), float(Ic[1, 2]),
                     float(Ic[2, 2])]))
    return out


_PLANT_TAPES: dict[tuple, tuple] = {}  # (evaluator, tape, outputs, input groups) by the arm's kinematics


def _kinematics_key(robot: Robot) -> tuple:
    """What the plants' tape depends on: the joints' kinds and axes, their placements and gravity."""
    m = robot.model
    parts = [tuple(float(x) for x in m.gravity.linear)]
    for revolute, axis in joint_axes(robot):
        parts.append((revolute, *axis.tolist()))
    for i in range(1, m.njoints):
        pl = m.jointPlacements[i]
        parts.append(tuple(np.asarray(pl.rotation).ravel().tolist()) + tuple(np.asarray(pl.translation).tolist()))
    return tuple(parts)


class TapedPlants:
    r"""The forward dynamics of N plants of one arm, their parameters inputs: ``forward(q, v, u) -> (qdd, kinetic,
    potential)`` with q, v, u (N, n) and results (N, n), (N,), (N,) [J]; :meth:`scalar_source` is the same tape as
    the source of one plant's scalar function (the compiled run of :mod:`.compiled`).
    """

    def __init__(self, plants: list[Robot]):
        robot = plants[0]
        n = robot.nv
        self.n = n
        key = _kinematics_key(robot)
        if key not in _PLANT_TAPES:  # the tape depends on the kinematics only: recorded once per arm and process
            t = Tape()
            q, v, u = t.inputs(n), t.inputs(n), t.inputs(n)
            params = [(t.input(), t.inputs(3), t.inputs(6)) for _ in range(n)]
            arm, damp = t.inputs(n), t.inputs(n)
            M, b, potential, _, _ = _recursion(robot, q, v, params)
            for i in range(n):
                M[i][i] = M[i][i] + arm[i]
            qdd = _ldl_solve(M, [u[i] - b[i] - damp[i] * v[i] for i in range(n)])
            kinetic = 0.5 * _dot(v, [_dot(M[i], v) for i in range(n)])
            outputs = qdd + [kinetic, potential]
            _PLANT_TAPES[key] = (t.function(outputs), t, outputs, [n, n, n, t.n_inputs - 3 * n])
        self.f, self.tape, self.outputs, self.groups = _PLANT_TAPES[key]
        rows = []
        for p in plants:
            vals = []
            for mass, com, I6 in _inertia_params(p):
                vals += [mass, *com, *I6]
            rows.append(vals + list(np.asarray(p.model.armature, dtype=float)) + list(np.asarray(p.damping, float)))
        self.params = [np.ascontiguousarray(col) for col in np.array(rows).T]
        self.param_rows = np.ascontiguousarray(np.array(rows, dtype=float))

    def subset(self, rows) -> TapedPlants:
        """The same tape for the plants ``rows`` only (their parameters)."""
        out = object.__new__(TapedPlants)
        out.n, out.f, out.tape, out.outputs, out.groups = self.n, self.f, self.tape, self.outputs, self.groups
        out.params = [p[rows] for p in self.params]
        out.param_rows = self.param_rows[rows]
        return out

    def scalar_source(self, name: str) -> str:
        """``name(z, out)``: one plant's accelerations (n), kinetic and potential energy [J] at z = (q, v, u, its
        parameters, sin q, cos q) into out (the joints' sines and cosines given, not computed).
        """
        width = sum(self.groups)
        return self.tape.scalar_source(name, self.outputs, [width + 2 * self.n], trig=(self.n, width))

    def vector_source(self, name: str, lanes: int) -> str:
        """LLVM IR of :meth:`scalar_source`'s function for ``lanes`` plants at once (:meth:`.Tape.vector_ir`: the
        inputs and outputs lane-interleaved, each lane the scalar function's results bit for bit).
        """
        width = sum(self.groups)
        return self.tape.vector_ir(name, self.outputs, width + 2 * self.n, lanes, (self.n, width))

    def forward(self, q: np.ndarray, v: np.ndarray, u: np.ndarray):
        n = self.n
        out = self.f([*np.concatenate((q, v, u), axis=1).T.copy(), *self.params])
        return np.stack(out[:n], axis=1), np.array(out[n], dtype=float), np.array(out[n + 1], dtype=float)


_MODEL_TAPES: dict[tuple, tuple] = {}  # (evaluator, tape, outputs) by the model's fingerprint and point


class TapedModel:
    """The controller's model (its parameters folded in): ``terms(q, v) -> (M (N, n, n), b (N, n) with friction,
    p (N, 3), J (N, 3, n), Jdot v (N, 3))`` of the point at ``offset`` on joint ``joint``'s body (or None).
    """

    def __init__(self, robot: Robot, joint: int | None, offset: np.ndarray | None):
        self.n = robot.nv
        self.has_point = joint is not None
        key = (robot.fingerprint(), joint, None if offset is None else tuple(np.asarray(offset, float).tolist()))
        if key not in _MODEL_TAPES:  # recorded once per model, point and process
            _MODEL_TAPES[key] = self._record(robot, joint, offset)
        self.f, self.tape, self.outputs = _MODEL_TAPES[key]
        self.n_outputs = len(self.outputs)

    @staticmethod
    def _record(robot: Robot, joint: int | None, offset: np.ndarray | None) -> tuple:
        n = robot.nv
        t = Tape()
        q, v = t.inputs(n), t.inputs(n)
        M, b, _, states, minus_g = _recursion(robot, q, v, _inertia_params(robot))
        arm, damp = np.asarray(robot.model.armature, float), np.asarray(robot.damping, float)
        outs = [M[i][k] + (float(arm[i]) if i == k else 0.0) for i in range(n) for k in range(n)]
        outs += [b[i] + float(damp[i]) * v[i] for i in range(n)]
        if joint is not None:
            R, o, _, V, A = states[joint]
            p = _add(o, _mv(R, [float(x) for x in offset]))
            outs += p
            for r in range(3):
                for k in range(n):
                    S = states[k][2]
                    outs.append(S[3 + r] + _cross(S[:3], p)[r] if k <= joint else 0.0)
            A0 = [0.0, 0.0, 0.0] + minus_g
            Ang = [a - a0 for a, a0 in zip(A, A0, strict=True)]
            w = V[:3]
            vp = _add(V[3:], _cross(w, p))
            outs += _add(_add(Ang[3:], _cross(Ang[:3], p)), _cross(w, vp))
        return t.function(outs), t, outs

    def scalar_source(self, name: str) -> str:
        """``name(z, out)``: the flattened outputs of :meth:`terms` at z = (q, v, sin q, cos q) (M row-major, b, then
        p, J row-major and Jdot v when there is a point) into out (the joints' sines and cosines given).
        """
        return self.tape.scalar_source(name, self.outputs, [4 * self.n], trig=(self.n, 2 * self.n))

    def terms(self, q: np.ndarray, v: np.ndarray):
        n, N = self.n, q.shape[0]
        out = self.f([*np.concatenate((q, v), axis=1).T.copy()])
        M = np.stack(out[:n * n], axis=1).reshape(N, n, n)
        b = np.stack(out[n * n:n * n + n], axis=1)
        if not self.has_point:
            return M, b, None, None, None
        k = n * n + n
        p = np.stack(out[k:k + 3], axis=1)
        J = np.stack(out[k + 3:k + 3 + 3 * n], axis=1).reshape(N, 3, n)
        bias = np.stack(out[k + 3 + 3 * n:k + 6 + 3 * n], axis=1)
        return M, b, p, J, bias
