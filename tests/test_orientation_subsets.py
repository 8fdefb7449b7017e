"""Partial orientation (issue 14, item 5): pointing directions and Euler angles are coordinates, subsets of the
rotation vector are refused, and the ur3 with its wrist_1 passive converges on both engines."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.robots import get_robot, random_state

import underactuated_os as uos
from underactuated_os.coordinates.euler import rpy_rate_matrix

ARMS = ["ur5", "panda", "vertical2"]


def _ur3():
    if "ur3" not in _UR3:
        _UR3["ur3"] = uos.load_robot("ur3", passive=["wrist_1_joint"])
    return _UR3["ur3"]


_UR3: dict[str, uos.Robot] = {}


def _wrap(d, coords):
    """Angle differences of the Euler components wrapped to (-pi, pi] (their values jump there)."""
    if isinstance(coords, uos.EulerAngles):
        return (d + np.pi) % (2 * np.pi) - np.pi
    return d


def _check_fd(coords, rng, n=10, h=1e-6):
    """Jacobian against central differences of the value; Jdot v against central differences of J v."""
    robot = coords.robot
    checked = 0
    for _ in range(n):
        q, v = random_state(robot, rng)
        s = coords.evaluate(q, v)
        J_fd = np.empty_like(s.jacobian)
        for i in range(robot.nv):
            dv = np.zeros(robot.nv)
            dv[i] = h
            d = coords.value(pin.integrate(robot.model, q, dv)) - coords.value(pin.integrate(robot.model, q, -dv))
            J_fd[:, i] = _wrap(d, coords) / (2 * h)
        scale = max(1.0, np.abs(s.jacobian).max())
        np.testing.assert_allclose(s.jacobian, J_fd, atol=1e-7 * scale)
        Jp = coords.jacobian(pin.integrate(robot.model, q, h * v))
        Jm = coords.jacobian(pin.integrate(robot.model, q, -h * v))
        np.testing.assert_allclose(s.bias, (Jp - Jm) @ v / (2 * h), atol=1e-6 * max(1.0, np.abs(s.bias).max()))
        np.testing.assert_allclose(s.velocity, s.jacobian @ v, atol=1e-14)
        checked += 1
    assert checked == n


def _check_trajectory(coords, rng, n=6, h=1e-4):
    """Along q(t) = q + v t + a t^2 / 2: the second difference of the value equals J a + Jdot v (eq. (5))."""
    robot = coords.robot
    assert robot.nq == robot.nv  # revolute joints: q(t) is the plain polynomial
    for _ in range(n):
        q, v = random_state(robot, rng)
        a = rng.uniform(-3.0, 3.0, robot.nv)
        s = coords.evaluate(q, v)
        p = [coords.value(q + v * t + 0.5 * a * t**2) for t in (-h, 0.0, h)]
        second = (_wrap(p[2] - p[1], coords) - _wrap(p[1] - p[0], coords)) / h**2
        first = _wrap(p[2] - p[0], coords) / (2 * h)
        np.testing.assert_allclose(second, s.jacobian @ a + s.bias, atol=2e-5 * max(1.0, np.abs(second).max()))
        np.testing.assert_allclose(first, s.velocity, atol=1e-6 * max(1.0, np.abs(first).max()))


# ----------------------------------------------------------------------------- pointing direction
@pytest.mark.parametrize("case", ARMS)
@pytest.mark.parametrize("axis", ["z", "-x", (0.3, -1.0, 2.0)])
def test_pointing_direction_finite_differences(case, axis):
    r = get_robot(case)
    c = uos.PointingDirection(r, axis=axis, components="xyz")
    _check_fd(c, np.random.default_rng(1))
    _check_trajectory(c, np.random.default_rng(2))


def test_pointing_direction_is_the_rotated_axis():
    """Its value is the frame's axis in the world (a column of R), a unit vector; its Jacobian is u x (w = J_w v)."""
    r = get_robot("panda")
    rng = np.random.default_rng(3)
    for k, letter in enumerate("xyz"):
        c = uos.PointingDirection(r, axis=letter, components="xyz")
        assert c.names == ("ux", "uy", "uz")
        for _ in range(5):
            q, v = random_state(r, rng)
            R = r.frame_placement(q).rotation
            np.testing.assert_allclose(c.value(q), R[:, k], atol=1e-15)
            np.testing.assert_allclose(c.direction(q), R[:, k], atol=1e-15)
            w = r.frame_jacobian(q)[3:] @ v
            np.testing.assert_allclose(c.evaluate(q, v).velocity, np.cross(w, R[:, k]), atol=1e-12)
    sub = uos.PointingDirection(r, axis="z", components="zx", prefix="t")
    q, _ = random_state(r, rng)
    assert sub.names == ("tz", "tx")
    np.testing.assert_allclose(sub.value(q), r.frame_placement(q).rotation[[2, 0], 2], atol=1e-15)


# ----------------------------------------------------------------------------- Euler angles
@pytest.mark.parametrize("case", ARMS)
@pytest.mark.parametrize("reference", [None, (0.3, -1.0, 2.0)])
def test_euler_angles_finite_differences(case, reference):
    r = get_robot(case)
    R0 = None if reference is None else pin.exp3(np.array(reference))
    c = uos.EulerAngles(r, reference=R0)
    _check_fd(c, np.random.default_rng(4))
    _check_trajectory(c, np.random.default_rng(5))


def test_euler_angles_against_pinocchio_rpy():
    """The angles rebuild R (pin.rpy.rpyToMatrix), and E is Pinocchio's own world rpy Jacobian."""
    r = get_robot("ur5")
    rng = np.random.default_rng(6)
    R0 = pin.exp3(np.array([0.5, 0.1, -0.7]))
    c = uos.EulerAngles(r, reference=R0)
    for _ in range(20):
        q, _ = random_state(r, rng)
        eta = c.value(q)
        np.testing.assert_allclose(R0 @ pin.rpy.rpyToMatrix(eta), r.frame_placement(q).rotation, atol=1e-13)
        np.testing.assert_allclose(pin.rpy.matrixToRpy(R0.T @ r.frame_placement(q).rotation), eta, atol=1e-12)
        np.testing.assert_allclose(rpy_rate_matrix(eta), pin.rpy.computeRpyJacobian(eta, pin.WORLD), atol=1e-14)
        assert abs(eta[1]) <= np.pi / 2 and abs(eta[0]) <= np.pi and abs(eta[2]) <= np.pi


def test_euler_subsets_are_rows_of_the_full_set():
    r = get_robot("panda")
    full = uos.EulerAngles(r)
    sub = uos.EulerAngles(r, components=["yaw", "roll"], prefix="tool_")
    assert sub.names == ("tool_yaw", "tool_roll")
    q, v = random_state(r, np.random.default_rng(7))
    a, b = full.evaluate(q, v), sub.evaluate(q, v)
    for field in ("value", "jacobian", "bias"):
        np.testing.assert_array_equal(getattr(b, field), getattr(a, field)[[2, 0]])


def test_euler_error_wraps_roll_and_yaw():
    c = uos.EulerAngles(get_robot("ur5"))
    e = c.error(np.array([np.pi - 0.1, 0.2, -np.pi + 0.05]), np.array([-np.pi + 0.1, 0.1, np.pi - 0.05]))
    np.testing.assert_allclose(e, [-0.2, 0.1, 0.1], atol=1e-14)


def test_gimbal_lock_is_reported():
    """At pitch = +-90 deg reading raises KinematicSingularityError; gimbal_measure is |cos(pitch)| elsewhere."""
    r = get_robot("ur5")
    q, _ = random_state(r, np.random.default_rng(8))
    R = r.frame_placement(q).rotation
    for pitch in (np.pi / 2, -np.pi / 2):
        R0 = R @ pin.rpy.rpyToMatrix(0.3, pitch, -0.2).T  # R0^T R = the rotation with this pitch
        c = uos.EulerAngles(r, reference=R0)
        assert c.gimbal_measure(q) < 1e-12
        with pytest.raises(uos.KinematicSingularityError, match="gimbal lock") as info:
            c.value(q)
        assert info.value.measure < 1e-3
    near = uos.EulerAngles(r, reference=R @ pin.rpy.rpyToMatrix(0.3, 1.2, -0.2).T)
    assert near.gimbal_measure(q) == pytest.approx(np.cos(1.2), abs=1e-12)
    np.testing.assert_allclose(near.value(q), [0.3, 1.2, -0.2], atol=1e-12)
    # with a larger tolerance the same posture is refused
    strict = uos.EulerAngles(r, reference=near.reference, gimbal_tolerance=0.5)
    with pytest.raises(uos.KinematicSingularityError):
        strict.value(q)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("kwargs", "field"), [
    ({"components": "xq"}, "components"), ({"components": "xx"}, "components"), ({"components": ""}, "components"),
    ({"axis": "w"}, "axis"), ({"axis": (0.0, 0.0, 0.0)}, "axis"), ({"axis": (1.0, np.nan, 0.0)}, "axis"),
])
def test_pointing_direction_bad_input(kwargs, field):
    with pytest.raises(uos.CoordinateError, match=field) as info:
        uos.PointingDirection(get_robot("ur5"), **kwargs)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"components": ["roll", "roll"]}, "components"), ({"components": ["heading"]}, "components"),
    ({"reference": np.diag([1.0, 1.0, -1.0])}, "reference"), ({"reference": np.ones((3, 3))}, "reference"),
    ({"gimbal_tolerance": 1.0}, "gimbal_tolerance"), ({"gimbal_tolerance": -0.1}, "gimbal_tolerance"),
])
def test_euler_angles_bad_input(kwargs, field):
    with pytest.raises(uos.CoordinateError, match=field) as info:
        uos.EulerAngles(get_robot("ur5"), **kwargs)
    assert isinstance(info.value, ValueError)


def test_unknown_frame_is_refused():
    with pytest.raises(uos.FrameNotFound):
        uos.PointingDirection(get_robot("ur5"), frame="no_such_frame")
    with pytest.raises(uos.FrameNotFound):
        uos.EulerAngles(get_robot("ur5"), frame="no_such_frame")


# ----------------------------------------------------------------------------- the refused case
def test_rotation_vector_subsets_are_not_coordinates():
    """Why they are refused: the rate of a rotation-vector component is not its angular-velocity row."""
    r = get_robot("ur5")
    o = uos.Orientation(r)
    rng = np.random.default_rng(9)
    h = 1e-6
    worst = 0.0
    for _ in range(5):
        q, v = random_state(r, rng)
        rate = (o.value(pin.integrate(r.model, q, h * v)) - o.value(pin.integrate(r.model, q, -h * v))) / (2 * h)
        worst = max(worst, float(np.abs(rate - o.evaluate(q, v).velocity).max()))
    assert worst > 0.1


@pytest.mark.parametrize("subset", [["rx"], ["ry"], ["rx", "rz"], ["ry", "rz"], ["rx", "ry"]])
def test_controller_refuses_a_proper_subset_of_orientation(subset):
    r = get_robot("ur5")  # elbow passive: 5 motors
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_3_joint"]), uos.Orientation(r))
    active = (["x", "y", "z", "wrist_3_joint"] + subset)[-5:] if len(subset) == 1 else ["x", "y", "z"] + subset
    with pytest.raises(uos.CoordinateError, match="PointingDirection") as info:
        uos.OperationalSpaceController(r, coords, active)
    msg = str(info.value)
    assert "EulerAngles" in msg and str(subset) in msg and isinstance(info.value, ValueError)


def test_controller_accepts_all_or_none_of_orientation():
    r6 = get_robot("panda")  # joint 4 passive, six motors: all three components active
    uos.OperationalSpaceController(r6, uos.Stack(uos.Cartesian(r6, axes="xyz"), uos.Orientation(r6)),
                                   ["x", "y", "z", "rx", "ry", "rz"])
    r = get_robot("ur5")
    logged = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.EulerAngles(r, components=["pitch", "yaw"]),
                       uos.Stack(uos.Orientation(r, prefix="w")))  # logged only, nested in a Stack
    ctrl = uos.OperationalSpaceController(r, logged, ["x", "y", "z", "pitch", "yaw"])
    assert ctrl.coords.size == 8


def test_controller_refuses_three_pointing_components():
    r = get_robot("panda")  # six motors
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.PointingDirection(r, components="xyz"))
    with pytest.raises(uos.CoordinateError, match="dependent"):
        uos.OperationalSpaceController(r, coords, ["x", "y", "z", "ux", "uy", "uz"])


# ----------------------------------------------------------------------------- the ur3 case of the issue
UR3_CHOICES = {
    "euler": (lambda r: uos.EulerAngles(r, components=["pitch", "yaw"]), ["pitch", "yaw"]),
    "pointing": (lambda r: uos.PointingDirection(r, axis="x", components="xy"), ["ux", "uy"]),
}


def _ur3_run(choice: str, engine: str):
    r = _ur3()
    make, names = UR3_CHOICES[choice]
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), make(r))
    ctrl = uos.OperationalSpaceController(r, coords, ["x", "y", "z", *names], uos.PIDGains.triple_pole(20.0))
    q0 = r.configuration(np.full(r.nv, 0.4))
    x0 = coords.value(q0)[ctrl.active_rows]
    goal = x0.copy()
    goal[0] += 0.01
    return uos.simulate(r, ctrl, q0, None, 3.0, reference=uos.MinimumJerk(x0, goal, 0.5), engine=engine)


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("choice", list(UR3_CHOICES))
def test_ur3_wrist1_passive_converges(choice, engine):
    """Tip x, y, z plus two orientation components that are coordinates: the issue's 1 cm x step converges.

    Tool x axis direction (its pitch and yaw, or two of its world components): the null-space motion of the active
    components then couples well with wrist_1 (measure >= 0.15 all along). The tool z axis direction is regular
    too but weakly coupled (measure ~0.04; wrist_3 spins at ~30 rad/s).
    """
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    log = _ur3_run(choice, engine)
    assert log.t[-1] == pytest.approx(3.0)
    assert np.isfinite(log.q).all() and np.isfinite(log.tau).all()
    err = np.abs(log.error[-1])
    assert err[:3].max() < 1e-5  # [m]
    assert err[3:].max() < 1e-5  # [rad] (pitch, yaw) or unit-vector components
    assert np.abs(log.v).max() < 5.0  # no wild joint speeds (the rotation-vector subset reached 60 rad/s)
    assert log.measure.min() > 0.1
    # the passive joint did move: the orientation is held through the dynamic coupling
    assert np.ptp(log.q[:, 3]) > 0.05


# ----------------------------------------------------------------------------- the command line
def test_with_orientation_components_adds_only_what_is_named():
    from underactuated_os.studies.arms import with_orientation_components

    r = _ur3()
    base = uos.Cartesian(r, axes="xyz")
    assert with_orientation_components(r, base, ["x", "y"]) is base
    c = with_orientation_components(r, base, ["x", "pitch", "xaxis_y"])
    assert c.names == ("x", "y", "z", "roll", "pitch", "yaw", "xaxis_x", "xaxis_y", "xaxis_z")
    q = r.configuration(np.full(r.nv, 0.4))
    R = r.frame_placement(q).rotation
    np.testing.assert_allclose(c.value(q)[6:], R[:, 0], atol=1e-15)
    assert with_orientation_components(r, base, ["x", "heading"]) is base  # left for the controller to report


def test_cli_simulate_partial_orientation(tmp_path, capsys):
    from underactuated_os.cli.main import main

    args = ["simulate", "ur3", "--passive", "wrist_1_joint", "--duration", "3", "--pole", "20", "--out", str(tmp_path)]
    assert main([*args, "--active", "x", "y", "z", "pitch", "yaw"]) == 0
    log = uos.SimulationLog.load(tmp_path / "simulate.npz")
    assert np.abs(log.error[-1]).max() < 1e-5
    assert "pitch" in capsys.readouterr().out
    assert main([*args, "--active", "x", "y", "z", "rx", "rz"]) == 2  # refused with the typed error (a usage error)
    err = capsys.readouterr().err
    assert "PointingDirection" in err and "EulerAngles" in err
