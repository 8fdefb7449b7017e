"""Inverse kinematics and braked launches (kinematics.py)."""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import START, cartesian_controller
from support.robots import SLIDE, edited_robot

import underactuated_os as uos
from underactuated_os.studies.paper.experiments import ELBOW_GUESS


def test_inverse_kinematics_uses_the_coordinates_error(arai):
    """Angles wrap: a polar angle of 3.3 rad is the same as -2.98 rad."""
    p = uos.Polar(arai)
    q = uos.inverse_kinematics(p, [0.45, 3.3], np.array([0.5, 1.2]))
    assert p.value(q)[0] == pytest.approx(0.45, abs=1e-12)
    assert (p.value(q)[1] - 3.3 + np.pi) % (2 * np.pi) - np.pi == pytest.approx(0.0, abs=1e-12)


def test_inverse_kinematics_keeps_prismatic_joints_within_limits(tmp_path):
    """planar3 with joint3 a slide of +-0.2 m along link 3: reachable targets are met within the limits, a target
    that needs more slide is refused naming the joint at its limit, and a guess outside the limits is refused."""
    r = edited_robot(tmp_path, "planar3", SLIDE, passive=["joint2"])
    c = uos.Cartesian(r)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q_true = np.array([*rng.uniform(-1.5, 1.5, 2), rng.uniform(-0.19, 0.19)])
        guess = np.array([q_true[0] + 0.3, q_true[1], 0.0])  # joint2 (passive, braked) stays where it is
        q = uos.inverse_kinematics(c, c.value(q_true), guess, joints=["joint1", "joint3"])
        assert -0.2 <= q[2] <= 0.2
        np.testing.assert_allclose(c.value(q), c.value(q_true), atol=1e-10)
    far = c.value(np.array([0.0, 0.0, 0.2])) * 1.5  # along the stretched arm, beyond the slide
    with pytest.raises(uos.KinematicSingularityError, match="joint3"):
        uos.inverse_kinematics(c, far, np.zeros(3))
    with pytest.raises(uos.CoordinateError, match="outside their limits"):
        uos.inverse_kinematics(c, far, np.array([0.0, 0.0, 0.5]))


def test_launch_reaches_release_velocity(arai, q_start):
    c = uos.Cartesian(arai)
    launch = uos.plan_launch(c, ["y"], q_start, [0.2], 0.3)
    ctrl = cartesian_controller(arai, ["y"])
    ref = uos.Ramp([-0.06], 0.2, 2.0, fall=False)
    log = uos.simulate(arai, ctrl, launch.q_start, None, 0.6, reference=ref, launch=launch)
    i = int(np.argmin(np.abs(log.t - 0.3)))
    assert log.brake[i - 1] and not log.brake[i]
    s = c.evaluate(log.q[i], log.v[i])
    # the joint loop tracks the launch with a zero-order-hold torque, so the viscous friction's change within a
    # period leaves a few micrometres
    np.testing.assert_allclose(s.value, START, atol=1e-5)
    np.testing.assert_allclose(s.velocity[1], 0.2, atol=1e-5)
    np.testing.assert_array_equal(log.v[:i, 1], 0.0)
    assert np.abs(log.error[log.t > 0.3]).max() < 1e-5


def test_unreachable_launch_refused(arai):
    c = uos.Cartesian(arai)
    q = np.array([0.0, 0.9])
    # at q1 = 0 with the elbow locked the tip moves along a circle about joint 1: x can still move...
    uos.plan_launch(c, ["x"], q, [0.1], 0.3)
    # ...but not where the tip velocity of joint 1 has no x part (tip on the x axis)
    q_on_axis = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    with pytest.raises(uos.KinematicSingularityError, match="locked"):
        uos.plan_launch(c, ["x"], q_on_axis, [0.1], 0.3)
