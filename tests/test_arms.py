"""Several passive joints and arbitrary URDF arms (Sec. IV-D): extended Jacobian, orientation, closed loops."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers.extended_jacobian import ExtendedJacobianController
from underactuated_os.paths import LinePath
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates, run_arm_scenario

ARMS = list(ARM_SCENARIOS)
_full = {}


def _joints(name):
    if name not in _full:
        # every joint name of the arm (after locking its gripper), from a load with an arbitrary passive joint
        scenario = ARM_SCENARIOS[name]
        _full[name] = uos.load_robot(name, passive=list(scenario.passive)).joint_names
    return _full[name]


_robots: dict[tuple, uos.Robot] = {}


def _robot(name, passive):
    key = (name, tuple(passive))
    if key not in _robots:
        _robots[key] = uos.load_robot(name, passive=list(passive))
    return _robots[key]


@pytest.mark.parametrize("name", ARMS)
def test_arm_closed_loop(name):
    log, robot, ctrl = run_arm_scenario(name)
    assert np.abs(log.error[-1]).max() < 1e-5
    assert log.measure.min() > 0.05
    assert np.ptp(log.q[:, robot.passive_idx]) > 0  # the passive joint moved by coupling only
    assert np.all(np.isfinite(log.tau))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much,
                                                                 HealthCheck.too_slow])
@given(data=st.data())
def test_torque_consistency_random_passive_subsets(data):
    """On every arm and random passive subsets, the torque through pin.aba gives the commanded accelerations."""
    name = data.draw(st.sampled_from(ARMS))
    joints = _joints(name)
    k = data.draw(st.integers(1, 2))
    passive = data.draw(st.lists(st.sampled_from(joints), min_size=k, max_size=k, unique=True))
    robot = _robot(name, sorted(passive, key=joints.index))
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


# ----------------------------------------------------------------------------- extended Jacobian, eq. (30)-(35)
_P3 = uos.load_robot("planar3", passive=["joint2", "joint3"])
_LINE = LinePath((0.5, 0.0), (0.5, 0.3))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(angles=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       speeds=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
       c=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       task=st.sampled_from(["path", "cartesian"]), xdd=st.floats(-5.0, 5.0))
def test_eq35_independent_of_z(angles, speeds, c, task, xdd):
    """Eq. (35) with any valid auxiliary z equals the z-free square-system law (to 1e-9)."""
    r = _P3
    q, v = np.array(angles), np.array(speeds)
    c = np.array(c)
    assume(np.linalg.norm(c) > 0.1)
    # z = c . theta (a random linear combination of the joint angles), with its exact Jacobian
    z = uos.FunctionCoordinates(r, ["z"], lambda qq: [c @ qq], jacobian_fn=lambda qq: c[None, :],
                                bias_fn=lambda qq, vv: [0.0])
    if task == "path":
        coords = uos.PathCoordinates(r, _LINE)
        try:
            coords.value(q)
        except uos.PathError:
            assume(False)
        aux = z
    else:
        coords = uos.Cartesian(r, axes="x")
        aux = uos.Stack(uos.Cartesian(r, axes="y"), z)
    active = [coords.names[0]]
    free = uos.OperationalSpaceController(r, coords, active, uos.PIDGains(), singularity_threshold=0.0)
    assume(min(free.measures(q)) > 1e-2)
    ext = ExtendedJacobianController(r, coords, active, aux, gains=uos.PIDGains(), singularity_threshold=0.0)
    J = ext.coords.jacobian(q)
    rows = np.linalg.norm(J, axis=1)
    assume(rows.min() > 1e-6 and np.linalg.svd(J / rows[:, None], compute_uv=False)[-1] > 1e-2)
    x = coords.value(q)[free.active_rows]
    tau_free = free.command(q, v, x, coords.evaluate(q, v).velocity[free.active_rows], [xdd]).tau
    tau_35 = ext.command(q, v, x, coords.evaluate(q, v).velocity[free.active_rows], [xdd]).tau
    np.testing.assert_allclose(tau_35, tau_free, rtol=0, atol=1e-9 * max(1.0, np.abs(tau_free).max()))


def test_extended_default_auxiliary_is_passive_joint_angle():
    ext = ExtendedJacobianController(_P3, uos.PathCoordinates(_P3, _LINE), ["d"])
    assert ext.coords.names == ("d", "s", "joint3")
    with pytest.raises(uos.CoordinateError, match="equal"):
        ExtendedJacobianController(_P3, uos.PathCoordinates(_P3, _LINE), ["d"],
                                   uos.JointCoordinates(_P3, ["joint2", "joint3"]))


def test_planar3_two_passive_tracks_line_and_arc():
    from underactuated_os.studies.paper.paths import PLANAR3_GUESS, path_paths, run_path_experiment

    for key in ("planar3_line", "planar3_arc"):
        entry, log, _ = run_path_experiment(_P3, path_paths()[key], speed=0.5, q_guess=PLANAR3_GUESS,
                                            predict=False, duration=4.0)
        assert entry["max_deviation_m"] < 0.05e-3, key
        assert entry["stop"].startswith("lambda > 1"), key
        assert np.ptp(log.q[:, 1]) > 0.05 and np.ptp(log.q[:, 2]) > 0.05  # both passive joints move


# ----------------------------------------------------------------------------- orientation components
def test_orientation_is_angular_velocity_based():
    r = _robot("panda", ("panda_joint1",))
    o = uos.Orientation(r)
    rng = np.random.default_rng(40)
    h = 1e-6
    for _ in range(5):
        q = r.configuration(rng.uniform(-2, 2, r.nv))
        v = rng.normal(size=r.nv)
        s = o.evaluate(q, v)
        R = pin.exp3(s.value)
        R_next = r.frame_placement(pin.integrate(r.model, q, h * v)).rotation
        np.testing.assert_allclose(pin.log3(R_next @ R.T) / h, s.jacobian @ v, atol=1e-5)
        fd = (o.jacobian(pin.integrate(r.model, q, h * v)) - o.jacobian(pin.integrate(r.model, q, -h * v))) @ v
        np.testing.assert_allclose(s.bias, fd / (2 * h), atol=1e-6)
        # the error is the rotation vector from the current to the desired orientation
        target = pin.log3(pin.exp3(np.array([0.1, -0.2, 0.05])) @ R)
        np.testing.assert_allclose(o.error(target, s.value), [0.1, -0.2, 0.05], atol=1e-12)
