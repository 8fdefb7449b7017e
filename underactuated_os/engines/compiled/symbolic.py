r"""The robot rebuilt in CasADi SX: rigid-body dynamics, operational coordinates, the control law and the plant's
control period, as symbolic expressions and CasADi functions ready to be generated to C.

The dynamics come from the robot's Pinocchio model (joint placements, axes, inertias, armature, viscous friction,
gravity) by the recursive Newton-Euler algorithm in spatial vectors,

.. math::

    v_i = {}^iX_{\lambda} v_\lambda + S_i \dot q_i, \quad
    a_i = {}^iX_{\lambda} a_\lambda + S_i \ddot q_i + v_i \times S_i \dot q_i, \quad
    f_i = I_i a_i + v_i \times^* I_i v_i, \quad
    \tau_i = S_i^T f_i + J_{m,i} \ddot q_i, \quad f_\lambda \mathrel{+}= {}^\lambda X_i^* f_i,

with :math:`a_0 = -g`; then :math:`M = \partial\tau/\partial\ddot q` and :math:`b = \tau(q, \dot q, 0) + D\dot q`.
Operational coordinates (Cartesian components of a frame and joint angles) and their Jacobian and
:math:`\dot J\dot q` follow by automatic differentiation.

Every function here takes the ``casadi`` module as its first argument (see :func:`casadi_module`), so that CasADi
is imported only when the compiled backend is used.
"""

from __future__ import annotations

import numpy as np

from ...coordinates import Cartesian, JointCoordinates, Stack
from ...exceptions import CompiledBackendError
from ...model import Robot
from ...simulation.integrators import rk4_step

__all__ = ["casadi_module", "check_no_continuous_joints", "control_law", "coordinate_expressions", "kinematics",
           "plant_period", "rnea", "symbolic_terms"]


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
        return "revolute", np.array(jm.axis).reshape(3)
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", np.array(jm.axis).reshape(3)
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


def check_no_continuous_joints(*robots: Robot) -> None:
    """Raise :class:`CompiledBackendError` if a robot has continuous joints (nq > nv)."""
    if any(r.nq != r.nv for r in robots):
        raise CompiledBackendError("the compiled backend does not handle continuous joints (nq > nv)")


def symbolic_terms(robot: Robot):
    """CasADi function ``(q, v) -> (M, b)`` of the robot (for tests against Pinocchio)."""
    ca = casadi_module()
    check_no_continuous_joints(robot)
    q, v, a = ca.SX.sym("q", robot.nv), ca.SX.sym("v", robot.nv), ca.SX.sym("a", robot.nv)
    tau = rnea(ca, robot, q, v, a)
    M = ca.jacobian(tau, a)
    b = ca.substitute(tau, a, ca.SX.zeros(robot.nv))
    return ca.Function("terms", [q, v], [M, b])


def coordinate_expressions(ca, coords, q, v):
    """Symbolic (value, J, Jdot v) of Cartesian / joint coordinates (and stacks of them)."""
    robot = coords.robot
    if isinstance(coords, Stack):
        parts = [coordinate_expressions(ca, c, q, v) for c in coords.parts]
        return tuple(ca.vertcat(*[p[k] for p in parts]) for k in range(3))
    if isinstance(coords, JointCoordinates):
        value = ca.vertcat(*[q[i] for i in coords.v_indices])
    elif isinstance(coords, Cartesian):
        world, _ = kinematics(ca, robot, q)
        f = robot.model.frames[coords.frame_id]
        R, p = world[f.parentJoint]
        pos = p + R @ ca.SX(np.array(f.placement.translation))
        value = ca.vertcat(*[pos[int(k)] for k in coords.axis_indices])
    else:
        raise CompiledBackendError(
            f"the compiled backend handles Cartesian and joint coordinates (and stacks), not {type(coords).__name__}")
    J = ca.jacobian(value, q)
    bias = ca.jacobian(J @ v, q) @ v
    return value, J, bias


def control_law(ca, controller, dt: float):
    r"""CasADi function ``ctrl(q, v, x_d, xd_d, xdd_d, integral) -> (tau, integral+, p, measure, e)``: one command
    of an :class:`~underactuated_os.controllers.OperationalSpaceController` on its own model.

    It mirrors :mod:`underactuated_os.controllers.law` term for term, in the same order of operations: the
    integral is advanced by :math:`e\,\Delta t` first, then
    :func:`~underactuated_os.controllers.law.pid_acceleration` gives
    :math:`\ddot x_c = \ddot x_d + K_v(\dot x_d - \dot x) + K_p e + K_i \int e\,dt`, and
    :func:`~underactuated_os.controllers.law.square_system` solves
    :math:`[J_x; M_p]\ddot q = [\ddot x_c - (\dot J v)_x; -b_p]` for :math:`\tau = M_a\ddot q + b_a`. The gains
    are read from ``controller.pid`` (constants of the generated code). The singularity measure is the Hadamard
    ratio :math:`|\det A| / \prod_i \|A_i\|` of :math:`A = [J_x; M_p]` (0 exactly where the law is singular);
    p holds all the controller's components, e the error of the active ones.

    Args:
        ca: the casadi module.
        controller: the controller (Cartesian and/or joint coordinates, no continuous joints).
        dt: control period [s], the step of the integral.
    """
    if getattr(controller, "friction_compensation", None) is not None:
        raise CompiledBackendError("the compiled law has no dry-friction compensation, and the controller has "
                                   "one (friction_compensation=...): run it with simulate(..., engine='pinocchio')")
    model_robot = controller.robot
    nv, r = model_robot.nv, model_robot.n_active
    kp, kv, ki = (ca.SX(g) for g in (controller.pid.kp, controller.pid.kv, controller.pid.ki))
    q, v = ca.SX.sym("q", nv), ca.SX.sym("v", nv)
    x_d, xd_d, xdd_d, integ = (ca.SX.sym(n, r) for n in ("x", "xd", "xdd", "integral"))
    value, J, bias = coordinate_expressions(ca, controller.coords, q, v)
    rows = [int(i) for i in controller.active_rows]
    a = ca.SX.sym("a", nv)
    tau_full = rnea(ca, model_robot, q, v, a)
    M = ca.jacobian(tau_full, a)
    b = ca.substitute(tau_full, a, ca.SX.zeros(nv))
    ia, ip = [int(i) for i in model_robot.active_idx], [int(i) for i in model_robot.passive_idx]
    x = ca.vertcat(*[value[i] for i in rows])
    xdot = ca.vertcat(*[(J @ v)[i] for i in rows])
    e = x_d - x
    integ_new = integ + e * dt
    xdd_cmd = xdd_d + kv * (xd_d - xdot) + kp * e + ki * integ_new
    J_x = ca.vertcat(*[J[i, :] for i in rows])
    A = ca.vertcat(J_x, ca.vertcat(*[M[i, :] for i in ip]))
    rhs = ca.vertcat(xdd_cmd - ca.vertcat(*[bias[i] for i in rows]), -ca.vertcat(*[b[i] for i in ip]))
    qdd = ca.solve(A, rhs)
    tau = ca.vertcat(*[M[i, :] @ qdd + b[i] for i in ia])
    # singularity guard: the Hadamard ratio |det A| / prod ||rows|| (0 exactly where the law is singular)
    measure = ca.fabs(ca.det(A))
    for i in range(nv):
        measure = measure / ca.norm_2(A[i, :])
    return ca.Function("ctrl", [q, v, x_d, xd_d, xdd_d, integ], [tau, integ_new, value, measure, e])


def plant_period(ca, plant: Robot, dt: float, substeps: int):
    """CasADi function ``period(q, v, tau) -> (q+, v+)``: one control period of the plant under the zero-order-
    hold torque tau of its active joints, ``substeps`` classical RK4 steps (as :func:`simulate`).
    """
    nv, r = plant.nv, plant.n_active
    u = ca.SX.sym("u", r)
    qp, vp = ca.SX.sym("qp", nv), ca.SX.sym("vp", nv)
    ap = ca.SX.sym("ap", nv)
    tau_p = rnea(ca, plant, qp, vp, ap)
    Mp = ca.jacobian(tau_p, ap)
    bp = ca.substitute(tau_p, ap, ca.SX.zeros(nv))
    u_full = ca.SX.zeros(nv)
    for j, i in enumerate([int(i) for i in plant.active_idx]):
        u_full[i] = u[j]
    fd = ca.Function("fd", [qp, vp, u], [ca.solve(Mp, u_full - bp)])
    h = dt / substeps
    qs, vs = qp, vp
    for _ in range(substeps):  # the simulator's RK4 step, on CasADi expressions
        qs, vs = rk4_step(lambda qq, vv: fd(qq, vv, u), lambda qq, dq: qq + dq, qs, vs, h)
    return ca.Function("period", [qp, vp, u], [qs, vs])
