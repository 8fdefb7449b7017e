"""One control law (controllers/law.py): every evaluation of it agrees with it on random states.

The controller's general path calls it; the fast path (controllers/fast.py), the literal eq. (11), and the
operation-count algorithms (studies/opcount) evaluate the same equations their own way; the compiled generator is
checked against it in test_compiled.py (test_compiled_step_is_the_law_module).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers.law import eq11_torque, pid_acceleration, square_system
from underactuated_os.studies import opcount

CASES = {
    "arai2dof": ("arai2dof", None, "xy", 1),
    "planar3": ("planar3", None, "xy", 2),
    "planar3_two_passive": ("planar3", ["joint2", "joint3"], "xy", 1),
    "ur5": ("ur5", ["elbow_joint"], "xyz", 3),
}
_robots: dict[str, uos.Robot] = {}


def _setup(case):
    source, passive, axes, n_cart = CASES[case]
    if case not in _robots:
        _robots[case] = uos.load_robot(source, passive=passive)
    robot = _robots[case]
    coords = uos.Cartesian(robot, axes=axes)
    extra = robot.n_active - n_cart
    if extra > 0:
        coords = uos.Stack(coords, uos.JointCoordinates(robot, list(robot.active_joints[-extra:])))
    active = list(coords.names[:n_cart]) + list(coords.names[len(axes):len(axes) + extra])
    ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains.triple_pole(7.0),
                                          singularity_threshold=0.0, kinematic_threshold=0.0)
    return robot, coords, ctrl


angles = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6)
numbers = st.lists(st.floats(-1.0, 1.0), min_size=18, max_size=18)


@pytest.mark.parametrize("case", list(CASES))
@settings(max_examples=25, deadline=None)
@given(qs=angles, vs=numbers, xs=numbers)
def test_every_evaluation_is_the_law(case, qs, vs, xs):
    robot, coords, ctrl = _setup(case)
    n, r = robot.nv, robot.n_active
    q, v = robot.configuration(np.array(qs[:n])), np.array(vs[:n])
    assume(min(ctrl.measures(q)) > 1e-3)
    state, terms = coords.evaluate(q, v), robot.terms(q, v)
    rows = ctrl.active_rows
    x_des = state.value[rows] + 0.05 * np.array(xs[:r])
    xd_des, xdd_des = np.array(xs[6:6 + r]), np.array(xs[12:12 + r])

    # the law, from its two functions
    e = x_des - state.value[rows]
    integral = e * ctrl.dt
    xdd = pid_acceleration(xdd_des, e, xd_des - state.velocity[rows], integral, ctrl.pid.kp, ctrl.pid.kv, ctrl.pid.ki)
    J_x, bias_x = state.jacobian[rows], state.bias[rows]
    tau, qdd = square_system(J_x, bias_x, terms.M_a, terms.b_a, terms.M_p, terms.b_p, xdd)
    tol = dict(rtol=0, atol=1e-9 * max(1.0, np.abs(tau).max()))

    # its defining properties: the active components get xdd, the passive joints feel no torque
    np.testing.assert_allclose(J_x @ qdd + bias_x, xdd, rtol=0, atol=1e-9 * max(1.0, np.abs(xdd).max()))
    np.testing.assert_allclose(terms.M_p @ qdd + terms.b_p, 0.0, rtol=0, atol=1e-9 * max(1.0, np.abs(terms.b).max()))

    # the controller, general and fast paths (each from a cleared integrator)
    ctrl.reset()
    general = ctrl._command(q, v, x_des, xd_des, xdd_des, None)
    np.testing.assert_allclose(general.tau, tau, **tol)
    ctrl.reset()
    fast = ctrl.fast(ctrl, q, v, x_des, xd_des, xdd_des)
    assert fast is not None
    np.testing.assert_allclose(fast[0], tau, **tol)
    np.testing.assert_allclose(ctrl.integral, integral, rtol=0, atol=1e-15)

    # the operation-count algorithms (the dense LU as counted, and the passive-first elimination)
    args = (np.array(terms.M), np.array(terms.b), J_x, bias_x, xdd, robot.active_idx, robot.passive_idx)
    np.testing.assert_allclose(opcount.instrumented_square_system_torque(*args)[0], tau, **tol)
    np.testing.assert_allclose(opcount.fast_torque(*args), tau, **tol)

    # the literal eq. (11), where the coordinates are square (n components for n joints)
    if coords.size == n and np.linalg.cond(state.jacobian) < 1e6:  # eq. (11) needs H = J^-1
        np.testing.assert_allclose(eq11_torque(terms, state.jacobian, state.bias, rows, xdd), tau, **tol)
