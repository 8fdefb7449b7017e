"""simulate_batch: the batched dynamics against Pinocchio, every plant's log against its own simulate (arai2dof,
planar3, a 6-DOF UR5; perturbed plants, sensors, torque limits), the reruns and the refusals.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.batch import assert_same_log, perturbed

import underactuated_os as uos
from underactuated_os.batch import BatchDynamics, BatchUnsupported, simulate_batch
from underactuated_os.batch.symbolic import TapedModel, TapedPlants
from underactuated_os.batch.tape import Tape, sin
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.studies.robustness.scenarios import SCENARIOS, StepScenario


@pytest.mark.parametrize("name", ["arai2dof", "planar3", "ur5"])
def test_dynamics_equal_pinocchio(robot_case, name):
    robot = robot_case(name)
    rng = np.random.default_rng(3)
    plants = perturbed(robot, rng, 4)
    dyn = BatchDynamics(plants)
    q, v, u = (rng.uniform(-2, 2, (4, robot.nv)) for _ in range(3))
    M, b, potential = dyn.terms(q, v)
    qdd = dyn.forward(q, v, u)[0]
    fid = robot.frame_id(robot.tip)
    frame = robot.model.frames[fid]
    p, J, bias = dyn.frame(dyn.kinematics(q, v), q, v, frame.parentJoint - 1, np.array(frame.placement.translation))
    for k, plant in enumerate(plants):
        m, d = plant.model, plant.model.createData()
        Mr = pin.crba(m, d, q[k])
        np.testing.assert_allclose(M[k], np.triu(Mr) + np.triu(Mr, 1).T, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b[k], pin.nonLinearEffects(m, d, q[k], v[k]) + plant.damping * v[k], atol=1e-12)
        np.testing.assert_allclose(qdd[k], pin.aba(m, d, q[k], v[k], u[k] - plant.damping * v[k]), rtol=1e-11,
                                   atol=1e-11)
        assert potential[k] == pytest.approx(pin.computePotentialEnergy(m, d, q[k]), abs=1e-12)
        pin.forwardKinematics(m, d, q[k], v[k], np.zeros(robot.nv))
        pin.computeJointJacobians(m, d)
        pin.updateFramePlacements(m, d)
        np.testing.assert_allclose(p[k], d.oMf[fid].translation, atol=1e-13)
        np.testing.assert_allclose(J[k], pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3], atol=1e-13)
        np.testing.assert_allclose(
            bias[k], pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear, atol=1e-12)


def _pin_reference(plant, q, v, u, fid):
    m, d = plant.model, plant.model.createData()
    M = pin.crba(m, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nonLinearEffects(m, d, q, v) + plant.damping * v
    qdd = pin.aba(m, d, q, v, u - plant.damping * v)
    pin.forwardKinematics(m, d, q, v, np.zeros(plant.nv))
    pin.computeJointJacobians(m, d)
    pin.updateFramePlacements(m, d)
    return (M, b, qdd, pin.computeKineticEnergy(m, d, q, v), pin.computePotentialEnergy(m, d, q),
            d.oMf[fid].translation.copy(), pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3],
            pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear.copy())


@pytest.mark.parametrize("name", ["arai2dof", "planar3", "ur5", "slide"])
def test_tapes_equal_pinocchio(robot_case, tmp_path, name):
    """The taped plants (parameters as inputs) and the taped model (parameters folded in), a prismatic joint too."""
    if name == "slide":
        from support.robots import SLIDE, edited_robot

        robot = edited_robot(tmp_path, "planar3", SLIDE)
    else:
        robot = robot_case(name)
    rng = np.random.default_rng(5)
    plants = perturbed(robot, rng, 3)
    q, v, u = (rng.uniform(-1, 1, (3, robot.nv)) for _ in range(3))
    qdd, kinetic, potential = TapedPlants(plants).forward(q, v, u)
    fid = robot.frame_id(robot.tip)
    frame = robot.model.frames[fid]
    model = TapedModel(robot, frame.parentJoint - 1, np.array(frame.placement.translation))
    M, b, p, J, bias = model.terms(q, v)
    for k, plant in enumerate(plants):
        ref = _pin_reference(plant, q[k], v[k], u[k], fid)
        np.testing.assert_allclose(qdd[k], ref[2], rtol=1e-11, atol=1e-11)
        assert kinetic[k] == pytest.approx(ref[3], abs=1e-12) and potential[k] == pytest.approx(ref[4], abs=1e-12)
        nominal = _pin_reference(robot, q[k], v[k], u[k], fid)
        for got, want in zip((M[k], b[k], p[k], J[k], bias[k]), nominal[:2] + nominal[5:], strict=True):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_tape_folds_constants_and_shares_subexpressions():
    t = Tape()
    x, y = t.inputs(2)
    a = sin(x) * y
    out = [0.0 * y + 1.0 * a, sin(x) * y + 2.0, 3.0 * 2.0]
    f = t.function(out)
    assert f.n_ops == 3  # sin, mul, add: 0*y and 1*a vanish, sin(x)*y is recorded once
    xs, ys = np.array([0.1, 2.0]), np.array([3.0, -1.0])
    got = f([xs, ys])
    np.testing.assert_allclose(got[0], np.sin(xs) * ys, rtol=1e-15)
    np.testing.assert_allclose(got[1], np.sin(xs) * ys + 2.0, rtol=1e-15)
    np.testing.assert_array_equal(got[2], [6.0, 6.0])


def _short_step(duration=0.2):
    return StepScenario(duration_s=duration)


def test_arai_batch_equals_simulate_with_sensors_and_limits(arai):
    """Perturbed plants, noise on positions and velocities (own seeds), encoders, a torque limit that saturates."""
    sc = _short_step()
    rng = np.random.default_rng(0)
    plants = perturbed(arai, rng, 6)
    sensors = [None, uos.Sensor(position_noise_std=1e-4, seed=5), uos.Sensor(velocity_noise_std=1e-2, seed=6),
               uos.Sensor(position_noise_std=1e-4, velocity_noise_std=1e-3, seed=7), uos.Sensor(counts_per_rev=1024),
               None]
    limits = [None, None, 2.0, None, None, 0.5]
    sup, q0 = sc.setup(arai.copy(), "nominal")
    res = simulate_batch(plants, sup, q0, None, sc.duration_s, sc.control_dt_s, sensor=sensors, torque_limit=limits)
    assert res.rerun == {} and all(e is None for e in res.errors)
    assert res.logs[5].saturated.any()  # the limit bites: the comparison covers saturation
    for k, plant in enumerate(plants):
        sup_k, _ = sc.setup(arai.copy(), "nominal")
        log = uos.simulate(plant, sup_k, q0, None, sc.duration_s, sc.control_dt_s, sensor=sensors[k],
                           torque_limit=limits[k])
        assert_same_log(res.logs[k], log)


def test_per_plant_references_and_initial_states(arai):
    sc = _short_step(0.1)
    plants = perturbed(arai, np.random.default_rng(1), 3)
    sup, q0 = sc.setup(arai.copy(), "nominal")
    ctrl = sup.controller
    refs = [uos.Step([0.02 * k], initial=[0.0]) for k in range(3)]
    q0s = np.array([q0 + [0.01 * k, -0.01 * k] for k in range(3)])
    v0s = np.array([[0.1 * k, 0.0] for k in range(3)])
    res = simulate_batch(plants, ctrl, q0s, v0s, sc.duration_s, sc.control_dt_s, reference=refs)
    for k, plant in enumerate(plants):
        log = uos.simulate(plant, ctrl, q0s[k], v0s[k], sc.duration_s, sc.control_dt_s, reference=refs[k])
        assert_same_log(res.logs[k], log)


def test_ramp_on_planar3(planar3):
    """Three joints, one passive: two tip components active, a ramp."""
    coords = Cartesian(planar3, axes="xy")
    ctrl = uos.OperationalSpaceController(planar3, coords, ["x", "y"], uos.PIDGains.triple_pole(10.0), dt=0.002)
    q0 = np.array([0.3, 0.8, 0.6])
    x0 = planar3.frame_position(q0)[:2]
    ref = uos.Ramp(x0, [0.05, -0.05], 0.05)
    plants = perturbed(planar3, np.random.default_rng(2), 4)
    res = simulate_batch(plants, ctrl, q0, None, 0.12, 0.002, reference=ref)
    assert res.rerun == {}
    for k, plant in enumerate(plants):
        assert_same_log(res.logs[k], uos.simulate(plant, ctrl, q0, None, 0.12, 0.002, reference=ref))


def test_passive_slide(tmp_path):
    """planar3 with joint3 a passive slide: the tip's x and joint1's angle active (joint coordinates stacked)."""
    from support.robots import SLIDE, edited_robot

    robot = edited_robot(tmp_path, "planar3", SLIDE)
    coords = Stack(Cartesian(robot, axes="xy"), JointCoordinates(robot, ["joint1"]))
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "joint1"], uos.PIDGains.triple_pole(10.0))
    q0 = np.array([0.3, 0.8, 0.1])
    x0 = coords.evaluate(q0, np.zeros(3)).value[list(ctrl.active_rows)]
    ref = uos.Step(x0 + [0.01, 0.05], initial=x0)
    plants = perturbed(robot, np.random.default_rng(6), 3)
    res = simulate_batch(plants, ctrl, q0, None, 0.1, 0.002, reference=ref)
    assert res.rerun == {}
    for k, plant in enumerate(plants):
        assert_same_log(res.logs[k], uos.simulate(plant, ctrl, q0, None, 0.1, 0.002, reference=ref))


def test_six_dof_ur5(ur5):
    """A 6-DOF arm, a passive elbow: the tip's xyz and two wrist angles active."""
    coords = Stack(Cartesian(ur5, axes="xyz"), JointCoordinates(ur5, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(ur5, coords, ["x", "y", "z", "wrist_2_joint", "wrist_3_joint"],
                                          uos.PIDGains.triple_pole(10.0), dt=0.002)
    q0 = np.array([0.2, -1.0, 1.2, -0.8, 1.0, 0.3])
    x0 = coords.evaluate(q0, np.zeros(6)).value[list(ctrl.active_rows)]
    ref = uos.Step(x0 + [0.01, 0.0, -0.01, 0.02, 0.0], initial=x0)
    plants = perturbed(ur5, np.random.default_rng(4), 3, size=0.2)
    res = simulate_batch(plants, ctrl, q0, None, 0.06, 0.002, reference=ref)
    assert res.rerun == {}
    for k, plant in enumerate(plants):
        assert_same_log(res.logs[k], uos.simulate(plant, ctrl, q0, None, 0.06, 0.002, reference=ref))


def test_singular_plant_is_rerun_with_its_error(arai):
    """A reference through the dynamic singularity: the controller raises; the batch hands the plant to simulate and
    returns the same error and log so far, while the other plant stays in the batch.
    """
    coords = Cartesian(arai, axes="xy")
    ctrl = uos.OperationalSpaceController(arai, coords, ["y"], uos.PIDGains.triple_pole(10.0), dt=0.002,
                                          singularity_threshold=0.05)
    sc = SCENARIOS["step"]
    _, q0 = sc.setup(arai.copy(), "nominal")
    refs = [uos.Step([0.05], initial=[0.0]), uos.Step([0.4], initial=[0.0])]
    plants = [arai, arai.copy(name="other")]
    res = simulate_batch(plants, ctrl, q0, None, 0.4, 0.002, reference=refs)
    for k in range(2):
        try:
            log, err = uos.simulate(plants[k], ctrl, q0, None, 0.4, 0.002, reference=refs[k]), None
        except uos.UnderactuatedError as e:
            log, err = e.log, e
        assert type(res.errors[k]) is type(err)
        assert_same_log(res.logs[k], log)
    assert res.errors[0] is None and 0 not in res.rerun
    assert isinstance(res.errors[1], uos.UnderactuatedError) and 1 in res.rerun


def test_refusals(arai):
    sc = SCENARIOS["path"]
    sup, q0 = sc.setup(arai.copy(), "nominal")
    with pytest.raises(BatchUnsupported, match="simulate"):
        simulate_batch([arai], sup, q0, None, 0.1, 0.002)
    step_sup, q0 = SCENARIOS["step"].setup(arai.copy(), "nominal")
    braking = uos.TrackingSupervisor(step_sup.controller, step_sup.reference, policy="brake")
    with pytest.raises(BatchUnsupported, match="policy"):
        simulate_batch([arai], braking, q0, None, 0.1, 0.002)
    with pytest.raises(BatchUnsupported, match="per plant"):
        simulate_batch([arai, arai], step_sup, q0, None, 0.1, 0.002, sensor=[None])
    assert issubclass(BatchUnsupported, uos.UnderactuatedError) and issubclass(BatchUnsupported, ValueError)


@pytest.mark.slow
def test_jit_periods_equal_numpy(arai):
    """The numba-compiled periods (some seconds of compilation) give the numpy path's logs."""
    pytest.importorskip("numba")
    sc = _short_step(0.1)
    plants = perturbed(arai, np.random.default_rng(7), 3)
    sup, q0 = sc.setup(arai.copy(), "nominal")
    plain = simulate_batch(plants, sup, q0, None, sc.duration_s, sc.control_dt_s)
    compiled = simulate_batch(plants, sup, q0, None, sc.duration_s, sc.control_dt_s, jit=True)
    for a, b in zip(plain.logs, compiled.logs, strict=True):
        assert_same_log(a, b, tol=1e-12)


@pytest.mark.parametrize("what", ["friction_compensation", "locked_joints"])
def test_law_features_the_batch_lacks_are_refused(arai, what):
    """A dry-friction compensation or locked passive joints change simulate's torques (1.9 N m with a 0.2 N m
    compensation on arai2dof): the batch refuses them rather than ignoring them."""
    from underactuated_os.controllers import FrictionCompensation

    sc = _short_step()
    sup, q0 = sc.setup(arai.copy(), "nominal")
    if what == "friction_compensation":
        sup.controller.friction_compensation = FrictionCompensation(uos.load_robot("arai2dof", friction=0.2))
    else:
        sup.controller.locked_joints = ("joint2",)
    with pytest.raises(BatchUnsupported, match=what):
        uos.simulate_batch([arai.copy()], sup, q0, None, 0.1, sc.control_dt_s)
