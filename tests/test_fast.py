"""The few-call evaluation of the control law (controllers/fast.py) against the general path it replaces: same
numbers to 1e-12, same typed errors, same fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from support.robots import SLIDE, edited_robot, get_robot

import underactuated_os as uos


def _probe(ctrl, q, v, x, xd, xdd):
    """The fast path's answer without issuing the command (a decided call advances the integral: undo it)."""
    saved = ctrl.integral
    out = ctrl.fast(ctrl, q, v, x, xd, xdd)
    ctrl.pid.integral[:] = saved
    return out


def _chain(n, passive):
    key = (n, tuple(passive))
    if key not in _CHAINS:
        _CHAINS[key] = uos.planar_chain(n, passive=list(passive))
    return _CHAINS[key]


_CHAINS: dict = {}


def _setup(case):
    """(robot, coordinates, active components) of the handled cases, from 1 to 3 passive joints."""
    if case == "arai2dof_y":
        r = get_robot("arai2dof")
        return r, uos.Cartesian(r), ["y"]
    if case == "arai2dof_x":
        r = get_robot("arai2dof")
        return r, uos.Cartesian(r), ["x"]
    if case == "planar3_xy":
        r = get_robot("planar3")
        return r, uos.Cartesian(r), ["x", "y"]
    if case == "planar3_two_passive":
        r = get_robot("planar3_two_passive")
        return r, uos.Stack(uos.Cartesian(r), uos.JointCoordinates(r, ["joint3"])), ["y"]
    if case == "planar3_joint":  # joint components only: no frame queries
        r = get_robot("planar3")
        return r, uos.JointCoordinates(r, ["joint1", "joint2", "joint3"]), ["joint1", "joint2"]
    if case == "ur5":
        r = get_robot("ur5")
        coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_2_joint", "wrist_3_joint"]))
        return r, coords, ["x", "y", "z", "wrist_2_joint", "wrist_3_joint"]
    if case == "ur5_zx":  # axes out of order: fancy indices instead of slices
        r = get_robot("ur5")
        coords = uos.Stack(uos.Cartesian(r, axes="zxy"),
                           uos.JointCoordinates(r, ["shoulder_lift_joint", "wrist_2_joint", "wrist_3_joint"]))
        return r, coords, ["z", "x", "wrist_3_joint", "wrist_2_joint", "shoulder_lift_joint"]
    if case == "chain5_three_passive":
        r = _chain(5, ["joint2", "joint4", "joint5"])
        return r, uos.Cartesian(r), ["x", "y"]
    raise KeyError(case)


CASES = ["arai2dof_y", "arai2dof_x", "planar3_xy", "planar3_two_passive", "planar3_joint", "ur5", "ur5_zx",
         "chain5_three_passive"]


angles = st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6)


speeds = st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6)


refs = st.lists(st.floats(-1.0, 1.0), min_size=15, max_size=15)


def _pair(case, **kw):
    robot, coords, active = _setup(case)
    mk = lambda: uos.OperationalSpaceController(robot, coords, active, uos.PIDGains(kp=[100.0 + i for i in  # noqa: E731
                                                range(len(active))], kv=20.0, ki=50.0), dt=0.004, **kw)
    return robot, mk(), mk()


def _same(a, b, tol=1e-12):
    for name in ("tau", "qdd", "xdd_cmd", "p", "error"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        np.testing.assert_allclose(x, y, rtol=tol, atol=tol * max(1.0, np.abs(y).max()), err_msg=name)
    assert abs(a.measure - b.measure) <= 1e-10, (a.measure, b.measure)


@pytest.mark.parametrize("case", ["arai2dof", "ur5", "panda"])
def test_pinocchio_facts_the_lean_path_reads(robot_case, case):
    """After the Python computeAllTerms, data.M is symmetric (the binding fills the lower triangle) and data.a
    holds the zero-acceleration accelerations (forwardKinematics(q, v, 0)); data.M and data.nle are views."""
    import pinocchio as pin

    robot = robot_case(case)
    m = robot.model
    d, ref = m.createData(), m.createData()
    M_view, nle_view = d.M, d.nle
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
        v = rng.uniform(-2, 2, robot.nv)
        pin.computeAllTerms(m, d, q, v)
        np.testing.assert_array_equal(M_view, M_view.T)
        np.testing.assert_allclose(M_view, pin.crba(m, ref, q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(nle_view, pin.nonLinearEffects(m, ref, q, v), rtol=0, atol=1e-10)
        pin.forwardKinematics(m, ref, q, v, np.zeros(robot.nv))
        fid = robot.frame_id(robot.tip)
        a = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
        b = pin.getFrameClassicalAcceleration(m, ref, fid, pin.LOCAL_WORLD_ALIGNED).vector
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)


@pytest.mark.parametrize("case", CASES)
@settings(max_examples=40, deadline=None)
@given(qs=angles, vs=speeds, xs=refs)
def test_lean_equals_general_path(case, qs, vs, xs):
    """Three steps of the lean law and of the general one give the same command, measure and integral."""
    robot, lean, general = _pair(case, singularity_threshold=1e-3)
    assert lean.fast is not None
    q = robot.configuration(np.array(qs[: robot.nv]))
    v = np.array(vs[: robot.nv])
    assume(min(general.measures(q)) > 3e-3)  # the lean kinematic bound is >= exact / sqrt(r) > 1e-3 for r <= 8
    r = robot.n_active
    x0 = general.coords.value(q)[general.active_rows]
    for k in range(3):
        x_des = x0 + np.array(xs[k * r:(k + 1) * r]) * 0.05
        xd, xdd = np.array(xs[5:5 + r]), np.array(xs[10:10 + r])
        out = _probe(lean, q, v, x_des, xd, xdd)
        assert out is not None  # the lean path decided
        a = lean.command(q, v, x_des, xd, xdd)
        b = general._command(q, v, x_des, xd, xdd, None)
        _same(a, b)
        np.testing.assert_allclose(lean.integral, general.integral, rtol=1e-12, atol=1e-15)
        lean.pid.integral[:] = general.integral  # equal to round-off: realign so no drift accumulates


@pytest.mark.parametrize("case", CASES)
def test_lean_measures_against_singularity_measures(case):
    """On random configurations: the lean coupling measure equals singularity_measures' SVD one (to 1e-10); its
    kinematic value is exact for one motor, and for more a lower bound that reaches a threshold exactly when the
    SVD measure does (thresholds 1e-6 below and above it)."""
    robot, lean, _ = _pair(case, singularity_threshold=0.0, kinematic_threshold=0.0)
    law = lean.fast
    rng = np.random.default_rng(3)
    r = robot.n_active
    checked = 0
    for _ in range(50):
        q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
        kin, dyn = lean.measures(q)
        if kin < 1e-5 or dyn < 1e-5:
            continue
        x = lean.coords.value(q)[lean.active_rows]
        out = law(lean, q, np.zeros(robot.nv), x, None, None)
        assert out is not None
        assert abs(out[5] - dyn) <= 1e-10 * max(1.0, dyn)
        bound, measure = law.measures(0.0)  # the system of that call is still assembled (QR, also for n = 2)
        assert abs(measure - out[5]) <= 1e-12 * max(1.0, measure)
        if r == 1:
            assert abs(bound - kin) <= 1e-10 * kin
        else:
            assert bound <= kin * (1 + 1e-9)
            below, above = kin * (1 - 1e-6), kin * (1 + 1e-6)
            assert law.measures(below)[0] >= below and law.measures(above)[0] < above
        checked += 1
    assert checked > 30


def test_lean_decides_the_kinematic_threshold_like_the_general_path():
    """With a kinematic threshold of 0.2 on planar3 (x, y active): below it the lean path leaves the decision to
    the general path, which raises; above it the lean path decides, with the general path's numbers."""
    robot, coords, active = _setup("planar3_xy")
    ctrl = uos.OperationalSpaceController(robot, coords, active, kinematic_threshold=0.2, singularity_threshold=0.0)
    rng = np.random.default_rng(1)
    decided = raised = 0
    for _ in range(300):
        q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
        kin, dyn = ctrl.measures(q)
        if dyn < 1e-5 or abs(kin - 0.2) < 1e-9:
            continue
        x = coords.value(q)[ctrl.active_rows]
        probe = _probe(ctrl, q, np.zeros(3), x, None, None)
        ctrl.reset()
        if kin < 0.2:
            assert probe is None
            with pytest.raises(uos.KinematicSingularityError):
                ctrl.command(q, np.zeros(3), x)
            raised += 1
        else:
            assert probe is not None
            a = ctrl.command(q, np.zeros(3), x)
            ctrl.reset()
            _same(a, ctrl._command(q, np.zeros(3), x, None, None, None))
            decided += 1
        ctrl.reset()
    assert raised > 20 and decided > 20


def test_lean_inputs_are_checked_like_the_general_path(arai):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    assert ctrl.fast is not None
    q, v = np.array([-0.84, 1.68]), np.zeros(2)
    with pytest.raises(ValueError, match="x_des must be finite"):
        ctrl.command(q, v, np.array([np.nan]))
    with pytest.raises(ValueError, match="xdd_des must be finite"):
        ctrl.command(q, v, np.array([0.1]), None, np.array([np.inf]))
    with pytest.raises(ValueError, match="v must be finite"):
        ctrl.command(q, np.array([0.0, np.nan]), np.array([0.1]))
    with pytest.raises(ValueError, match="q must be finite"):
        ctrl.command(np.array([np.nan, 0.0]), v, np.array([0.1]))
    with pytest.raises(ValueError, match="shape"):
        ctrl.command(q, v, np.array([0.1, 0.2]))
    with pytest.raises(ValueError, match="shape"):
        ctrl.command(np.zeros(3), np.zeros(3), np.array([0.1]))
    with pytest.raises(ValueError, match="xd_des must be finite"):
        ctrl.command(q, v, np.array([0.1]), np.array([np.nan]))
    np.testing.assert_array_equal(ctrl.integral, [0.0])  # refused commands do not integrate
    assert _probe(ctrl, q, v, np.array([0.1]), None, None) is not None
    # lists and arrays give the same command (the list through the general path)
    a = ctrl.command(q, v, np.array([0.1]))
    ctrl.reset()
    b = ctrl.command(list(q), list(v), [0.1])
    _same(a, b, 1e-13)


def test_lean_other_dtypes_and_kept_commands(arai):
    """Big-endian, float32 and integer arrays take the general path (same numbers); a kept command does not
    change when later commands are computed; a control period changed after construction is used."""
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains(ki=50.0))
    ref = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains(ki=50.0))
    q, v = np.array([-0.84, 1.68]), np.array([0.3, -0.2])
    for qq, vv in ((q.astype(">f8"), v), (q, v.astype(">f8")), (q.astype(np.float32), v), (q, np.array([0, 1]))):
        assert _probe(ctrl, qq, vv, np.array([0.1]), None, None) is None
        a = ctrl.command(qq, vv, np.array([0.1]))
        b = ref._command(np.asarray(qq, float), np.asarray(vv, float), np.array([0.1]), None, None, None)
        _same(a, b, 1e-13)
        ctrl.reset()
        ref.reset()
    first = ctrl.command(q, v, np.array([0.1]))
    kept = [np.array(f, copy=True) for f in first[:5]]
    for k in range(5):
        ctrl.command(q + 0.01 * k, v, np.array([0.2]), np.array([0.1]), np.array([1.0]))
    for f, k in zip(first[:5], kept, strict=True):
        np.testing.assert_array_equal(f, k)
    ctrl.reset()
    ref.reset()
    ctrl.dt = ref.dt = 0.01
    for _ in range(3):
        _same(ctrl.command(q, v, np.array([0.1])), ref._command(q, v, np.array([0.1]), None, None, None))
    np.testing.assert_allclose(ctrl.integral, ref.integral, rtol=1e-14)


def test_lean_on_a_robot_with_continuous_joints(tmp_path):
    """Continuous joints: the lean path handles tip components, checks that (cos, sin) pairs have unit norm
    (else the general path raises) and leaves a continuous joint's wrapped angle to the general path."""
    r = edited_robot(tmp_path, "arai2dof", {"joint1": {"type": "continuous"}, "joint2": {"type": "continuous"}})
    assert r.nq == 4 and r.nv == 2
    ctrl = uos.OperationalSpaceController(r, uos.Cartesian(r), ["y"])
    q, v = r.configuration(np.array([-0.84, 1.68])), np.array([0.3, -0.2])
    assert _probe(ctrl, q, v, np.array([0.1]), None, None) is not None
    a = ctrl.command(q, v, np.array([0.1]))
    ctrl.reset()
    _same(a, ctrl._command(q, v, np.array([0.1]), None, None, None))
    ctrl.reset()
    with pytest.raises(ValueError, match="unit norm"):
        ctrl.command(2.0 * q, v, np.array([0.1]))
    joint = uos.Stack(uos.Cartesian(r), uos.JointCoordinates(r, ["joint2"]))
    assert uos.OperationalSpaceController(r, joint, ["y"]).fast is None


def test_lean_with_prismatic_joints_and_zero_thresholds(tmp_path, planar3):
    """A prismatic joint, and thresholds of 0: where the measures are tiny the general path decides."""
    r = edited_robot(tmp_path, "planar3", SLIDE, passive=["joint2"])  # the slide is active
    coords = uos.Cartesian(r)
    lean = uos.OperationalSpaceController(r, coords, ["x", "y"], singularity_threshold=0.0, kinematic_threshold=0.0)
    rng = np.random.default_rng(2)
    decided = 0
    for _ in range(100):
        q = np.array([*rng.uniform(-np.pi, np.pi, 2), rng.uniform(-0.2, 0.2)])
        v = rng.uniform(-1, 1, 3)
        x = coords.value(q)[lean.active_rows] + 0.01
        out = _probe(lean, q, v, x, None, None)
        if out is None:
            continue
        decided += 1
        lean.reset()
        a = lean.command(q, v, x)
        lean.reset()
        _same(a, lean._command(q, v, x, None, None, None))
        lean.reset()
    assert decided > 50
    # planar3 with x and joint1 active at q3 = 1e-9: the kinematic measure is 4e-10, below what the general path
    # resolves (it reports 0 and raises even at a threshold of 0); the lean path leaves the decision to it
    p3 = planar3
    c3 = uos.Stack(uos.Cartesian(p3, axes="x"), uos.JointCoordinates(p3, ["joint1"]))
    ctrl = uos.OperationalSpaceController(p3, c3, ["x", "joint1"], singularity_threshold=0.0, kinematic_threshold=0.0)
    q = np.array([0.7, -0.7, 1e-9])
    x = c3.value(q)
    assert _probe(ctrl, q, np.zeros(3), x, None, None) is None
    with pytest.raises(uos.KinematicSingularityError):
        ctrl.command(q, np.zeros(3), x)


def test_lean_raises_at_a_dynamic_singularity(arai):
    """At a configuration where the coupling measure vanishes (found by bisection on q1 at q2 = 1.2, y active),
    the lean path refuses to decide and the command raises DynamicSingularityError with the state."""
    from scipy.optimize import brentq

    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])

    def signed(q1):  # the passive row of M against the null motion of y
        q = np.array([q1, 1.2])
        J = ctrl.coords.jacobian(q)[1]
        return float(arai.terms(q, np.zeros(2)).M_p[0] @ np.array([J[1], -J[0]]))

    grid = np.linspace(-np.pi, np.pi, 721)
    vals = np.array([signed(a) for a in grid])
    k = int(np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0])
    q = np.array([brentq(signed, grid[k], grid[k + 1], xtol=1e-15), 1.2])
    y = ctrl.coords.value(q)[[1]]
    assert _probe(ctrl, q, np.zeros(2), y, None, None) is None
    with pytest.raises(uos.DynamicSingularityError) as e:
        ctrl.command(q, np.zeros(2), y)
    assert e.value.measure < 1e-9
    np.testing.assert_array_equal(e.value.q, q)


def test_lean_applies_where_expected(arai, planar3, ur5):
    """Handled: tip position and revolute/prismatic joint components, tip components first among the active
    ones. Not handled (general path): polar, orientation, a joint active before a tip component."""
    p3 = planar3
    assert uos.OperationalSpaceController(arai, uos.Polar(arai), ["r"]).fast is None
    joint_first = uos.Stack(uos.JointCoordinates(p3, ["joint1"]), uos.Cartesian(p3))
    assert uos.OperationalSpaceController(p3, joint_first, ["joint1", "x"]).fast is None
    assert uos.OperationalSpaceController(p3, joint_first, ["x", "joint1"]).fast is not None
    pose = uos.Stack(uos.Cartesian(ur5, axes="xyz"), uos.EulerAngles(ur5, components=["pitch", "yaw"]))
    assert uos.OperationalSpaceController(ur5, pose, ["x", "y", "z", "pitch", "yaw"]).fast is None


def test_a_controller_that_overrides_model_terms_gets_no_fast_path(arai):
    """The fast path reads the robot's own dynamics: a controller with its own model terms takes the general path,
    so its torque is that of its model (here M and b doubled: the torque doubles too)."""
    from underactuated_os.model import Terms

    class Doubled(uos.OperationalSpaceController):
        def model_terms(self, q, v):
            t = super().model_terms(q, v)
            return Terms(M=2 * t.M, b=2 * t.b, active_idx=t.active_idx, passive_idx=t.passive_idx)

    coords = uos.Cartesian(arai)
    plain, doubled = (cls(arai, coords, ["y"]) for cls in (uos.OperationalSpaceController, Doubled))
    assert plain.fast is not None and doubled.fast is None
    q, v, x = np.array([-0.84, 1.68]), np.array([0.2, -0.1]), np.array([0.05])
    np.testing.assert_allclose(doubled.command(q, v, x).tau, 2 * plain.command(q, v, x).tau, rtol=1e-12)
