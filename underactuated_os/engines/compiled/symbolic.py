r"""The robot's rigid-body dynamics rebuilt in CasADi SX (:func:`symbolic_terms`), an independent check of the C
kernel (:mod:`.kernel`) and of Pinocchio; the compiled law and plant no longer use it (an unrolled symbolic model
grows faster than linearly with the number of joints).

The dynamics come from the robot's Pinocchio model (joint placements, axes, inertias, armature, viscous friction,
gravity) by the recursive Newton-Euler algorithm in spatial vectors,

.. math::

    v_i = {}^iX_{\lambda} v_\lambda + S_i \dot q_i, \quad
    a_i = {}^iX_{\lambda} a_\lambda + S_i \ddot q_i + v_i \times S_i \dot q_i, \quad
    f_i = I_i a_i + v_i \times^* I_i v_i, \quad
    \tau_i = S_i^T f_i + J_{m,i} \ddot q_i, \quad f_\lambda \mathrel{+}= {}^\lambda X_i^* f_i,

with :math:`a_0 = -g`; then :math:`M = \partial\tau/\partial\ddot q` and :math:`b = \tau(q, \dot q, 0) + D\dot q`.
Every function here takes the ``casadi`` module as its first argument (see :func:`casadi_module`), so that CasADi
is imported only when the compiled backend is used.
"""

from __future__ import annotations

import numpy as np

from ...exceptions import CompiledBackendError
from ...model import Robot
from .model_data import check_no_continuous_joints

__all__ = ["casadi_module", "kinematics", "rnea", "symbolic_terms"]


def casadi_module():
    """The ``casadi`` module, or an ImportError that says how to install it."""
    try:
        import casadi
    except ImportError as e:  # pragma: no cover - exercised only without casadi
        raise ImportError("the compiled backend needs CasADi: pip install casadi") from e
    return casadi


_AXES = {"JointModelRX": (0, 1.0), "JointModelRY": (1, 1.0), "JointModelRZ": (2, 1.0),
         "JointModelPX": (0, 1.0), "JointModelPY": (1, 1.0), "JointModelPZ": (2, 1.0)}


def _joint_axis(jm) -> tuple[str, np.ndarray]:
    """("revolute" or "prismatic", the unit axis in the joint frame) of a Pinocchio joint model."""
    short = jm.shortname()
    if short in _AXES:
        a = np.zeros(3)
        a[_AXES[short][0]] = 1.0
        return ("revolute" if short.startswith("JointModelR") else "prismatic"), a
    if short == "JointModelRevoluteUnaligned":
        return "revolute", np.array(jm.extract().axis).reshape(3)
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", np.array(jm.extract().axis).reshape(3)
    raise CompiledBackendError(f"the compiled backend handles revolute and prismatic joints, not {short}")


def _rot(ca, axis: np.ndarray, angle):
    """Rodrigues rotation about a unit axis by a symbolic angle, as a 3x3 SX."""
    K = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.SX.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


def kinematics(ca, robot: Robot, q):
    """World placements (R, p) of every joint frame, and the local (R, p) of each joint in its parent's frame."""
    m = robot.model
    world = [(ca.SX.eye(3), ca.SX.zeros(3))]
    local = [None]
    for i in range(1, m.njoints):
        jm = m.joints[i]
        kind, axis = _joint_axis(jm)
        X = m.jointPlacements[i]
        R0, p0 = ca.SX(X.rotation), ca.SX(X.translation)
        qi = q[jm.idx_q]
        if kind == "revolute":
            R, p = R0 @ _rot(ca, axis, qi), p0
        else:
            R, p = R0, p0 + R0 @ ca.SX(axis) * qi
        local.append((R, p, kind, axis))
        Rp, pp = world[m.parents[i]]
        world.append((Rp @ R, pp + Rp @ p))
    return world, local


def _inertia_times(ca, inertia, lin, ang):
    """Spatial inertia times a motion: f = m (v - c x w), n = I_c w + c x f."""
    c = ca.SX(np.array(inertia.lever))
    f = inertia.mass * (lin - ca.cross(c, ang))
    return f, ca.SX(np.array(inertia.inertia)) @ ang + ca.cross(c, f)


def rnea(ca, robot: Robot, q, v, a, damping: bool = True):
    """Joint torques (nv,) that give the accelerations ``a`` at (q, v): M a + b, viscous friction included
    unless ``damping`` is False (recursive Newton-Euler on SX, see the module docstring).
    """
    m = robot.model
    _, local = kinematics(ca, robot, q)
    g = np.array(m.gravity.linear)
    vel = [(ca.SX.zeros(3), ca.SX.zeros(3))]
    acc = [(ca.SX(-g), ca.SX.zeros(3))]
    forces = [None] * m.njoints
    for i in range(1, m.njoints):
        R, p, kind, axis = local[i]
        lam = m.parents[i]
        iv = m.joints[i].idx_v
        s_lin = ca.SX(axis) if kind == "prismatic" else ca.SX.zeros(3)
        s_ang = ca.SX(axis) if kind == "revolute" else ca.SX.zeros(3)
        vl, wl = vel[lam]
        al, dwl = acc[lam]
        # motion transform parent -> child: (R^T (v - p x w), R^T w)
        w = R.T @ wl + s_ang * v[iv]
        vv = R.T @ (vl - ca.cross(p, wl)) + s_lin * v[iv]
        sv_lin, sv_ang = s_lin * v[iv], s_ang * v[iv]
        dw = R.T @ dwl + s_ang * a[iv] + ca.cross(w, sv_ang)
        av = R.T @ (al - ca.cross(p, dwl)) + s_lin * a[iv] + ca.cross(w, sv_lin) + ca.cross(vv, sv_ang)
        vel.append((vv, w))
        acc.append((av, dw))
        In = m.inertias[i]
        fa_lin, fa_ang = _inertia_times(ca, In, av, dw)
        fv_lin, fv_ang = _inertia_times(ca, In, vv, w)
        # v x* f = (w x f, w x n + v x f)
        forces[i] = [fa_lin + ca.cross(w, fv_lin), fa_ang + ca.cross(w, fv_ang) + ca.cross(vv, fv_lin)]
    tau = [None] * robot.nv
    for i in range(m.njoints - 1, 0, -1):
        R, p, kind, axis = local[i]
        iv = m.joints[i].idx_v
        f_lin, f_ang = forces[i]
        s = ca.SX(axis)
        tau[iv] = (ca.dot(s, f_lin) if kind == "prismatic" else ca.dot(s, f_ang)) + float(m.armature[iv]) * a[iv]
        lam = m.parents[i]
        if lam > 0:
            # force transform child -> parent: (R f, R n + p x R f)
            Rf = R @ f_lin
            forces[lam][0] = forces[lam][0] + Rf
            forces[lam][1] = forces[lam][1] + R @ f_ang + ca.cross(p, Rf)
    out = ca.vertcat(*tau)
    if damping:
        out = out + ca.SX(robot.damping) * v
    return out


def symbolic_terms(robot: Robot):
    """CasADi function ``(q, v) -> (M, b)`` of the robot (for tests against Pinocchio)."""
    ca = casadi_module()
    check_no_continuous_joints(robot)
    q, v, a = ca.SX.sym("q", robot.nv), ca.SX.sym("v", robot.nv), ca.SX.sym("a", robot.nv)
    tau = rnea(ca, robot, q, v, a)
    M = ca.jacobian(tau, a)
    b = ca.substitute(tau, a, ca.SX.zeros(robot.nv))
    return ca.Function("terms", [q, v], [M, b])
