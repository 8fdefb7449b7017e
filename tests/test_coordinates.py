"""Operational coordinates (coordinates/) against finite differences and the paper's closed forms (eq. (37)-(39))."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.closed_forms import L, arai_J, arai_xy
from support.robots import load_cached, random_state

import underactuated_os as uos


def _check_fd(coords, rng, n=8, h=1e-6):
    robot = coords.robot
    for _ in range(n):
        q, v = random_state(robot, rng)
        s = coords.evaluate(q, v)
        # Jacobian: central differences of the value along each joint
        J_fd = np.empty_like(s.jacobian)
        for i in range(robot.nv):
            dv = np.zeros(robot.nv)
            dv[i] = h
            diff = coords.value(pin.integrate(robot.model, q, dv)) - coords.value(pin.integrate(robot.model, q, -dv))
            if "phi" in coords.names:  # wrap angle differences
                k = coords.names.index("phi")
                diff[k] = (diff[k] + np.pi) % (2 * np.pi) - np.pi
            J_fd[:, i] = diff / (2 * h)
        np.testing.assert_allclose(s.jacobian, J_fd, atol=1e-7)
        # bias: d/dt (J v) at constant v
        Jp = coords.jacobian(pin.integrate(robot.model, q, h * v))
        Jm = coords.jacobian(pin.integrate(robot.model, q, -h * v))
        np.testing.assert_allclose(s.bias, (Jp - Jm) @ v / (2 * h), atol=1e-6)
        np.testing.assert_allclose(s.velocity, s.jacobian @ v, atol=1e-14)


@pytest.mark.parametrize("case", ["arai2dof", "planar3", "vertical2", "ur5", "panda"])
def test_cartesian_finite_differences(robot_case, case):
    r = robot_case(case)
    _check_fd(uos.Cartesian(r, axes="xyz"), np.random.default_rng(10))


@pytest.mark.parametrize("case", ["arai2dof", "planar3", "ur5"])
def test_polar_finite_differences(robot_case, case):
    r = robot_case(case)
    _check_fd(uos.Polar(r, with_axial=True), np.random.default_rng(11))


def test_cartesian_matches_eq37_38(arai):
    c = uos.Cartesian(arai)
    rng = np.random.default_rng(12)
    for _ in range(50):
        q, _ = random_state(arai, rng)
        np.testing.assert_allclose(c.value(q), arai_xy(q), atol=1e-15)
        np.testing.assert_allclose(c.jacobian(q), arai_J(q), atol=1e-15)


def test_polar_matches_eq39_and_corrected_eq40(arai):
    p = uos.Polar(arai)
    rng = np.random.default_rng(13)
    for _ in range(50):
        q, _ = random_state(arai, rng)
        q[1] = rng.uniform(-3.0, 3.0)  # avoid the folded arm r = 0
        r = 2 * L * np.cos(q[1] / 2)
        phi = q[0] + q[1] / 2
        val = p.value(q)
        # r >= 0 by definition: for cos(q2/2) < 0 the same point has phi shifted by pi
        assert val[0] == pytest.approx(abs(r), abs=1e-14)
        dphi = (val[1] - (phi if r > 0 else phi + np.pi) + np.pi) % (2 * np.pi) - np.pi
        assert abs(dphi) < 1e-12
        if r > 0:
            # eq. (40) without its spurious leading L: J = [[0, -L sin(q2/2)], [1, 1/2]]
            np.testing.assert_allclose(p.jacobian(q), [[0.0, -L * np.sin(q[1] / 2)], [1.0, 0.5]], atol=1e-14)


def test_polar_on_axis_raises(arai):
    with pytest.raises(uos.KinematicSingularityError):
        uos.Polar(arai).value(np.array([0.0, np.pi]))


def test_joint_coordinates(any_robot):
    j = uos.JointCoordinates(any_robot, [any_robot.passive_joints[0]])
    _check_fd(j, np.random.default_rng(14), n=3)
    assert j.names == (any_robot.passive_joints[0],)


def test_joint_coordinates_continuous():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_3"])
    j = uos.JointCoordinates(r, ["j2s6s200_joint_1"])
    q = r.configuration(np.array([0.7, 0, 0, 0, 0, 0]))
    assert j.value(q)[0] == pytest.approx(0.7, abs=1e-14)


def test_function_coordinates_fd_defaults_match_cartesian(arai):
    f = uos.FunctionCoordinates(arai, ["x", "y"], arai_xy)
    c = uos.Cartesian(arai)
    rng = np.random.default_rng(15)
    for _ in range(5):
        q, v = random_state(arai, rng)
        a, b = f.evaluate(q, v), c.evaluate(q, v)
        np.testing.assert_allclose(a.value, b.value, atol=1e-15)
        np.testing.assert_allclose(a.jacobian, b.jacobian, atol=1e-8)
        np.testing.assert_allclose(a.bias, b.bias, atol=1e-4)  # a difference of differences: ~eps^2 accuracy


def test_function_coordinates_exact_callables(arai):
    f = uos.FunctionCoordinates(arai, ["x", "y"], arai_xy, jacobian_fn=arai_J)
    q = np.array([0.3, 1.1])
    np.testing.assert_array_equal(f.jacobian(q), arai_J(q))
    with pytest.raises(uos.CoordinateError, match="shape"):
        uos.FunctionCoordinates(arai, ["x"], arai_xy).value(q)


def test_stack_and_index(arai):
    s = uos.Stack(uos.Cartesian(arai, axes="x"), uos.JointCoordinates(arai, ["joint2"]))
    assert s.names == ("x", "joint2")
    q, v = np.array([0.2, 0.8]), np.array([0.1, 0.3])
    st = s.evaluate(q, v)
    np.testing.assert_allclose(st.jacobian, np.vstack([arai_J(q)[:1], [[0.0, 1.0]]]), atol=1e-15)
    np.testing.assert_array_equal(s.index(["joint2", "x"]), [1, 0])
    with pytest.raises(uos.ComponentNotFound, match="Valid components"):
        s.index("z")
    with pytest.raises(uos.CoordinateError, match="more than one"):
        uos.Stack(uos.Cartesian(arai), uos.Cartesian(arai, axes="x"))


def test_bad_axes(arai):
    with pytest.raises(uos.CoordinateError):
        uos.Cartesian(arai, axes="xw")
    with pytest.raises(uos.FrameNotFound):
        uos.Cartesian(arai, frame="nope")


def test_continuous_joint_error_wraps():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_6"])
    j = uos.JointCoordinates(r, ["j2s6s200_joint_1"])
    np.testing.assert_allclose(j.error(np.array([-3.13]), np.array([3.13])), [2 * np.pi - 6.26], atol=1e-12)


def test_orientation_is_angular_velocity_based():
    r = load_cached("panda", ("panda_joint1",))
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
