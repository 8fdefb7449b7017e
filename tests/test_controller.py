"""The operational-space controller (controllers/operational_space.py), eq. (9)-(11): the torque produces the
commanded accelerations on the model, on the bundled arms and on random passive subsets of every arm."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from support.closed_forms import arai_b, arai_J, arai_M
from support.robots import get_robot, load_cached

import underactuated_os as uos
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates


def _setup(case):
    r = get_robot(case.removesuffix("_x"))
    if case == "arai2dof":
        coords, active = uos.Cartesian(r), ["y"]
    elif case == "arai2dof_x":
        coords, active = uos.Cartesian(r), ["x"]
    elif case == "planar3":
        coords, active = uos.Stack(uos.Cartesian(r), uos.JointCoordinates(r, ["joint1"])), ["x", "y"]
    elif case == "planar3_two_passive":
        coords, active = uos.Stack(uos.Cartesian(r), uos.JointCoordinates(r, ["joint3"])), ["x"]
    elif case == "ur5":
        coords = uos.Stack(uos.Cartesian(r, axes="xyz"),
                           uos.JointCoordinates(r, ["wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]))
        active = ["x", "y", "z", "wrist_2_joint", "wrist_3_joint"]
    else:
        raise KeyError(case)
    return r, coords, active


CASES = ["arai2dof", "arai2dof_x", "planar3", "planar3_two_passive", "ur5"]


_SETUPS = {c: _setup(c) for c in CASES}


state = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6)


speeds = st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6)


accels = st.lists(st.floats(-10.0, 10.0), min_size=5, max_size=5)


@pytest.mark.parametrize("case", CASES)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(qs=state, vs=speeds, xs=accels)
def test_torque_gives_commanded_acceleration(case, qs, vs, xs):
    """Through pin.aba, with zero passive torque, the active components accelerate as commanded (to 1e-9)."""
    robot, coords, active = _SETUPS[case]
    ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains(kp=100.0, kv=20.0, ki=0.0),
                                          singularity_threshold=0.0)
    q = robot.configuration(np.array(qs[: robot.nv]))
    v = np.array(vs[: robot.nv])
    assume(min(ctrl.measures(q)) > 1e-2)
    x = coords.value(q)[ctrl.active_rows]
    cmd = ctrl.command(q, v, x + 0.01, np.zeros(len(active)), np.array(xs[: len(active)]))
    u = robot.actuate(cmd.tau)
    assert np.all(u[robot.passive_idx] == 0.0)
    qdd = pin.aba(robot.model, robot.model.createData(), q, v, u - robot.damping * v)
    s = coords.evaluate(q, v)
    achieved = s.jacobian[ctrl.active_rows] @ qdd + s.bias[ctrl.active_rows]
    np.testing.assert_allclose(achieved, cmd.xdd_cmd, rtol=0, atol=1e-9 * max(1.0, np.abs(cmd.xdd_cmd).max()))
    np.testing.assert_allclose(qdd, cmd.qdd, atol=1e-9 * max(1.0, np.abs(qdd).max()))


@pytest.mark.parametrize("case", CASES)
@settings(max_examples=40, deadline=None)
@given(qs=state, vs=speeds, xs=accels)
def test_equals_literal_eq11(case, qs, vs, xs):
    robot, coords, active = _SETUPS[case]
    ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains(), singularity_threshold=0.0)
    q = robot.configuration(np.array(qs[: robot.nv]))
    v = np.array(vs[: robot.nv])
    J = coords.jacobian(q)
    rows = np.linalg.norm(J, axis=1)
    assume(rows.min() > 1e-6)
    assume(np.linalg.svd(J / rows[:, None], compute_uv=False)[-1] > 1e-2)  # eq. (11) needs H = J^-1
    assume(min(ctrl.measures(q)) > 1e-2)
    xdd = np.array(xs[: len(active)])
    x = coords.value(q)[ctrl.active_rows]
    tau = ctrl.command(q, v, x, coords.evaluate(q, v).velocity[ctrl.active_rows], xdd).tau  # zero error
    tau11 = ctrl.eq11(q, v, xdd)
    np.testing.assert_allclose(tau, tau11, rtol=0, atol=1e-9 * max(1.0, np.abs(tau11).max()))


def test_arai_closed_form_eq11(arai):
    """For the 2-DOF arm with y active, the torque from eq. (36)-(38) by hand."""
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains())
    q, v = np.array([-0.7, 1.5]), np.array([0.4, -0.9])
    xdd = np.array([0.3])
    M, b, J = arai_M(q), arai_b(q, v), arai_J(q)
    # Jdot v by hand: d/dt of eq. (38)
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
    w1, w12 = v[0], v.sum()
    Jdv = 0.3 * np.array([-c1 * w1**2 - c12 * w12**2, -s1 * w1**2 - s12 * w12**2])
    H = np.linalg.inv(J)
    Ha, Hp = H[:, [1]], H[:, [0]]  # active y is row 1 of (x, y)
    Ma, Mp = M[[0]], M[[1]]
    K = Ma @ Hp / (Mp @ Hp)
    tau = (Ma - K @ Mp) @ (Ha @ xdd - H @ Jdv) + b[0] - K @ b[[1]]
    x = ctrl.coords.value(q)
    out = ctrl.command(q, v, x[[1]], (J @ v)[[1]], xdd).tau
    np.testing.assert_allclose(out, tau, atol=1e-12)


def test_integrator_and_reset(arai):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains(ki=5.0), dt=0.01)
    q, v = np.array([-0.84, 1.68]), np.zeros(2)
    y = ctrl.coords.value(q)[1]
    ctrl.command(q, v, [y + 0.1])
    ctrl.command(q, v, [y + 0.1])
    np.testing.assert_allclose(ctrl.integral, [0.002], atol=1e-15)
    c3 = ctrl.command(q, v, [y + 0.1])
    np.testing.assert_allclose(c3.xdd_cmd, [5.0 * 0.003], atol=1e-13)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.integral, [0.0])


def test_integrator_untouched_by_a_refused_command(arai):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], singularity_threshold=0.999)
    with pytest.raises(uos.DynamicSingularityError):
        ctrl.command(np.array([-0.84, 1.68]), np.zeros(2), [0.1])
    np.testing.assert_array_equal(ctrl.integral, [0.0])


def test_dynamic_singularity_raises_with_state(arai):
    """Where the passive row of M is orthogonal to the null motion of y, the controller refuses."""
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    # find a singular configuration on a line of q1 at fixed q2 by bisection of the signed coupling
    from underactuated_os.singularity import coupling_measure

    q2 = 1.2

    def signed(q1):
        q = np.array([q1, q2])
        J = ctrl.coords.jacobian(q)[[1]]
        n = np.array([J[0, 1], -J[0, 0]])
        return float((arai.terms(q, np.zeros(2)).M_p @ n)[0])

    grid = np.linspace(-np.pi, np.pi, 721)
    vals = [signed(a) for a in grid]
    k = next(i for i in range(720) if np.sign(vals[i]) != np.sign(vals[i + 1]))
    a, b = grid[k], grid[k + 1]
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if np.sign(signed(m)) == np.sign(signed(a)) else (a, m)
    q = np.array([a, q2])
    J = ctrl.coords.jacobian(q)[[1]]
    assert coupling_measure(J, arai.terms(q, np.zeros(2)).M_p) < 1e-12
    with pytest.raises(uos.DynamicSingularityError) as e:
        ctrl.command(q, np.zeros(2), [0.0])
    np.testing.assert_array_equal(e.value.q, q)
    assert e.value.measure < 1e-3 and "singularity" in str(e.value)


def test_bad_controller_inputs(arai):
    c = uos.Cartesian(arai)
    with pytest.raises(uos.ComponentNotFound, match="Valid components"):
        uos.OperationalSpaceController(arai, c, ["z"])
    with pytest.raises(uos.CoordinateError, match="exactly 1"):
        uos.OperationalSpaceController(arai, c, ["x", "y"])
    ctrl = uos.OperationalSpaceController(arai, c, ["y"])
    q = np.array([-0.84, 1.68])
    with pytest.raises(ValueError, match="finite"):
        ctrl.command(q, np.zeros(2), [np.nan])
    with pytest.raises(ValueError, match="shape"):
        ctrl.command(q, np.zeros(2), [0.0, 1.0])
    with pytest.raises(ValueError, match="must"):
        ctrl.command(np.array([np.inf, 0.0]), np.zeros(2), [0.0])
    other = uos.load_robot("arai2dof")
    with pytest.raises(uos.CoordinateError, match="same Robot"):
        uos.OperationalSpaceController(other, c, ["y"])


# ----------------------------------------------------------------------------- every arm, random passive subsets
ARMS = list(ARM_SCENARIOS)
_full = {}


def _joints(name):
    if name not in _full:
        # every joint name of the arm (after locking its gripper), from a load with an arbitrary passive joint
        scenario = ARM_SCENARIOS[name]
        _full[name] = uos.load_robot(name, passive=list(scenario.passive)).joint_names
    return _full[name]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much,
                                                                 HealthCheck.too_slow])
@given(data=st.data())
def test_torque_consistency_random_passive_subsets(data):
    """On every arm and random passive subsets, the torque through pin.aba gives the commanded accelerations."""
    name = data.draw(st.sampled_from(ARMS))
    joints = _joints(name)
    k = data.draw(st.integers(1, 2))
    passive = data.draw(st.lists(st.sampled_from(joints), min_size=k, max_size=k, unique=True))
    robot = load_cached(name, sorted(passive, key=joints.index))
    coords = arm_coordinates(robot)
    active = list(coords.names[: robot.n_active])
    ctrl = uos.OperationalSpaceController(robot, coords, active, uos.PIDGains(kp=50.0, kv=10.0),
                                          singularity_threshold=0.0)
    angles = np.array(data.draw(st.lists(st.floats(-np.pi, np.pi), min_size=robot.nv, max_size=robot.nv)))
    q = robot.configuration(angles)
    v = np.array(data.draw(st.lists(st.floats(-2.0, 2.0), min_size=robot.nv, max_size=robot.nv)))
    assume(min(ctrl.measures(q)) > 1e-2)
    x = coords.value(q)[ctrl.active_rows]
    cmd = ctrl.command(q, v, x + 0.01, None, np.ones(len(active)))
    u = robot.actuate(cmd.tau)
    qdd = pin.aba(robot.model, robot.model.createData(), q, v, u - robot.damping * v)
    s = coords.evaluate(q, v)
    achieved = s.jacobian[ctrl.active_rows] @ qdd + s.bias[ctrl.active_rows]
    np.testing.assert_allclose(achieved, cmd.xdd_cmd, rtol=0, atol=1e-9 * max(1.0, np.abs(cmd.xdd_cmd).max()))
    assert np.all(u[robot.passive_idx] == 0.0)
