"""The MuJoCo engine: an independent plant built from the same URDF agrees with ours, open and closed loop."""

from __future__ import annotations

import dataclasses
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from support.robots import get_robot, random_state

import underactuated_os as uos

mujoco = pytest.importorskip("mujoco")

from underactuated_os.engines import (  # noqa: E402 - after the skip
    build_mujoco_model,
    compare_dynamics,
    mujoco_urdf,
    simulate_mujoco,
)

CASES = ["arai2dof", "planar3_two_passive", "ur5"]
DYNAMICS_RTOL = 1e-9
LOOP_TOL = 1e-6
PLATE = np.array([[0.01, 0.002, 0.001], [0.002, 0.02, 0.003], [0.001, 0.003, 0.025]])  # a generic inertia [kg m^2]


def _max_relative_gap(robot, mj, rng, n=20, speed=2.0, force=5.0):
    worst = 0.0
    for _ in range(n):
        q, v = random_state(robot, rng, speed)
        u = rng.uniform(-force, force, robot.nv)
        ours, theirs = compare_dynamics(robot, q, v, u, mujoco_model=mj)
        worst = max(worst, np.abs(ours - theirs).max() / max(1.0, np.abs(ours).max()))
    return worst


# ---------------------------------------------------------------------------------------------------- the model
@pytest.mark.parametrize("case", CASES)
def test_model_settings(robot_case, case):
    r = robot_case(case)
    m, jm = build_mujoco_model(r, timestep=0.001)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == 0.001
    np.testing.assert_array_equal(m.opt.gravity, r.model.gravity.linear)
    assert (m.nq, m.nv, m.nu, m.ngeom, m.neq) == (r.nv, r.nv, r.n_active, 0, 0)
    np.testing.assert_array_equal(m.dof_armature[jm.dof_idx], r.armature)
    np.testing.assert_array_equal(np.asarray(m.dof_damping).reshape(m.nv, -1)[jm.dof_idx, 0], r.damping)
    assert not np.any(m.dof_frictionloss) and not np.any(m.jnt_limited) and not np.any(m.jnt_stiffness)
    # One unlimited gear-1 motor per active joint, none on the passive ones.
    driven = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]) for a in jm.actuator_idx]
    assert driven == list(r.active_joints)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], 1.0)
    assert not np.any(m.actuator_ctrllimited) and not np.any(m.actuator_forcelimited)
    # Joints matched by name; for these serial chains the orders coincide.
    np.testing.assert_array_equal(jm.dof_idx, np.arange(r.nv))
    assert jm.joint_names == r.joint_names


@pytest.mark.parametrize("case", CASES)
def test_kinematics_match(robot_case, case):
    """Joint anchors and axes and the tip, in the world, at random configurations: same geometry, same order."""
    r = robot_case(case)
    m, jm = build_mujoco_model(r)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    tip_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, r.tip)
    for _ in range(5):
        q, v = random_state(r, rng)
        d.qpos[:], d.qvel[:] = jm.to_mujoco(q, v)
        mujoco.mj_kinematics(m, d)
        pin.computeJointJacobians(r.model, r.data, q)
        for name in r.joint_names:
            jid = r.model.getJointId(name)
            mj_jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            np.testing.assert_allclose(d.xanchor[mj_jid], r.data.oMi[jid].translation, atol=1e-12)
            np.testing.assert_allclose(d.xaxis[mj_jid], r.data.J[3:, r.joint_index(name)], atol=1e-12)
        np.testing.assert_allclose(d.xpos[tip_body], r.frame_position(q), atol=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_forward_dynamics_match(robot_case, case):
    """MuJoCo's qacc equals Pinocchio's ABA + viscous friction: inertias, armature, damping and gravity match."""
    r = robot_case(case)
    mj = build_mujoco_model(r)
    rng = np.random.default_rng(7)
    assert _max_relative_gap(r, mj, rng) < DYNAMICS_RTOL
    # Gravity alone, and viscous friction alone (gravity is off in the horizontal arms).
    q, v = random_state(r, rng)
    zero = np.zeros(r.nv)
    ours, theirs = compare_dynamics(r, q, zero, zero, mujoco_model=mj)
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=DYNAMICS_RTOL * max(1.0, np.abs(ours).max()))
    ours, theirs = compare_dynamics(r, q, v, r.damping * v + r.inverse_dynamics(q, zero, zero), mujoco_model=mj)
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=DYNAMICS_RTOL * max(1.0, np.abs(ours).max()))


def test_payloads_and_locked_joints(robot_case):
    """Payloads (offset centre of mass, full inertia, on link and joint frames) and joints locked off zero."""
    rng = np.random.default_rng(11)
    arai = uos.load_robot("arai2dof", payload=[uos.Payload(0.5), uos.Payload(0.3, "joint2", (0.1, 0.02, 0.03),
                                                                              PLATE)])
    panda = uos.load_robot("panda", passive=["panda_joint4"],
                           lock={"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01, "panda_joint7": 0.7},
                           payload=[uos.Payload(1.2, "panda_hand_tcp", (0.01, 0.02, 0.05), PLATE),
                                    uos.Payload(0.3, "tip", (0.0, 0.0, 0.1))])
    for r in (arai, panda):
        m, jm = build_mujoco_model(r)
        links = len(list(ET.fromstring(mujoco_urdf(r)).iter("link")))
        assert m.nbody == 1 + links + len(r.payloads) and m.nq == r.nv  # every link kept, locked joints removed
        assert _max_relative_gap(r, (m, jm), rng, n=10) < DYNAMICS_RTOL
    bare = robot_case("arai2dof")
    q, v = random_state(bare, rng)
    u = rng.uniform(-1, 1, 2)
    with_payload = compare_dynamics(arai, q, v, u)[1]
    assert np.abs(with_payload - compare_dynamics(bare, q, v, u)[1]).max() > 0.1  # the payload is there


@pytest.fixture(scope="module")
def continuous_arai(tmp_path_factory):
    """arai2dof with its passive joint continuous (nq = 3: angle, cos, sin)."""
    src = uos.load_robot("arai2dof")
    root = ET.parse(src.urdf_path).getroot()
    for joint in root.iter("joint"):
        if joint.get("name") == "joint2":
            joint.set("type", "continuous")
    d = tmp_path_factory.mktemp("continuous")
    ET.ElementTree(root).write(d / "arai_continuous.urdf")
    (d / "arai_continuous.toml").write_text(src.urdf_path.with_suffix(".toml").read_text())
    r = uos.load_robot(d / "arai_continuous.urdf")
    assert r.nq == 3 and r.nv == 2
    return r


def test_continuous_joint(continuous_arai):
    r = continuous_arai
    mj = build_mujoco_model(r)
    rng = np.random.default_rng(5)
    q, v = random_state(r, rng)
    back = mj[1].from_mujoco(*mj[1].to_mujoco(q, v))
    np.testing.assert_allclose(back[0], q, atol=1e-15)
    np.testing.assert_array_equal(back[1], v)
    assert _max_relative_gap(r, mj, rng) < DYNAMICS_RTOL
    c = uos.Cartesian(r)
    ctrl = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    q0 = r.configuration(np.array([-0.84, 1.68]))
    ours = uos.simulate(r, ctrl, q0, duration=0.3, reference=uos.Step([0.02]))
    theirs = simulate_mujoco(r, ctrl, q0, duration=0.3, reference=uos.Step([0.02]))
    assert theirs.q.shape == ours.q.shape == (151, 3)
    assert np.abs(ours.q - theirs.q).max() < LOOP_TOL and np.abs(ours.v - theirs.v).max() < LOOP_TOL


# ---------------------------------------------------------------------------------------------------- closed loop
def _loop(case):
    """(plant, controller, q0, reference, duration) of each closed-loop comparison."""
    r = get_robot(case)
    if case == "arai2dof":
        c = uos.Cartesian(r)
        ctrl = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
        q0 = uos.inverse_kinematics(c, (0.4, 0.0), np.array([-0.84, 1.68]))
        return r, ctrl, q0, uos.Step([0.05]), 1.0
    if case == "planar3_two_passive":
        c = uos.Cartesian(r)
        ctrl = uos.OperationalSpaceController(r, c, ["x"], uos.PIDGains.triple_pole(10.0))
        q0 = np.array([-0.4, 1.8, 0.7])
        x0 = c.value(q0)[0]
        return r, ctrl, q0, uos.MinimumJerk([x0], [x0 + 0.01], 0.5), 1.0
    # ur5, passive elbow: 5 motors for x, y, z of tool0 and the last two wrist angles. At this posture the
    # coupling measure stays near 0.58 (threshold 0.01) and the passive elbow moves by only 0.01 rad in 0.5 s.
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names), uos.PIDGains.triple_pole(10.0))
    q0 = np.array([2.2, -2.2, -2.5, 2.2, 0.7, 3.0])
    x0 = coords.value(q0)
    return r, ctrl, q0, uos.MinimumJerk(x0, x0 + np.array([0.003, -0.002, 0.004, 0.0, 0.0]), 0.5), 0.5


@pytest.fixture(scope="module", params=CASES)
def both_runs(request):
    r, ctrl, q0, ref, duration = _loop(request.param)
    kinematic, dynamic = ctrl.measures(q0)
    assert kinematic > 100 * ctrl.kinematic_threshold and dynamic > 10 * ctrl.singularity_threshold
    ours = uos.simulate(r, ctrl, q0, duration=duration, reference=ref)
    theirs = simulate_mujoco(r, ctrl, q0, duration=duration, reference=ref)
    return request.param, ours, theirs


def test_closed_loop_agrees(both_runs):
    case, ours, theirs = both_runs
    assert len(ours) == len(theirs) and np.array_equal(ours.t, theirs.t)
    assert np.abs(ours.q - theirs.q).max() < LOOP_TOL
    assert np.abs(ours.v - theirs.v).max() < LOOP_TOL
    assert np.abs(ours.error - theirs.error).max() < LOOP_TOL
    assert np.abs(ours.p - theirs.p).max() < LOOP_TOL
    # The runs do something: the active components travel (>= 3 mm) and follow the reference.
    assert np.ptp(theirs.p, axis=0).max() > 2e-3 and np.abs(theirs.error[-1]).max() < 1e-3
    assert np.all(theirs.mode == "operational") and not theirs.brake.any()


def test_log_is_like_ours(both_runs):
    _, ours, theirs = both_runs
    for f in dataclasses.fields(uos.SimulationLog):
        a, b = getattr(ours, f.name), getattr(theirs, f.name)
        if isinstance(a, np.ndarray):
            assert a.shape == b.shape and a.dtype == b.dtype, f.name
        elif f.name != "meta":
            assert a == b, f.name
    assert set(ours.meta) <= set(theirs.meta)
    assert theirs.meta["engine"] == "mujoco" and theirs.meta["timestep_s"] == theirs.meta["control_dt_s"] / 4


def test_torque_limit_payload_and_supervisor(arai):
    """A plant with a payload the controller ignores, saturated torques, and a supervisor passed directly."""
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, (0.4, 0.0), np.array([-0.84, 1.68]))
    ctrl = uos.OperationalSpaceController(arai, c, ["y"], uos.PIDGains.triple_pole(10.0))
    ours = uos.simulate(plant, ctrl, q0, duration=0.5, reference=uos.Step([0.05]), torque_limit=2.0)
    sup = uos.TrackingSupervisor(ctrl, uos.Step([0.05]))
    theirs = simulate_mujoco(plant, sup, q0, duration=0.5, torque_limit=2.0)
    assert np.abs(ours.tau).max() == 2.0
    assert np.abs(ours.q - theirs.q).max() < LOOP_TOL and np.abs(ours.v - theirs.v).max() < LOOP_TOL


def test_singularity_error_carries_the_log(ur5):
    r = ur5
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names), uos.PIDGains.triple_pole(10.0))
    q0 = np.array([0.0, -1.0, 1.0, -1.0, 1.0, 0.0])  # the passive elbow falls into a dynamic singularity
    x0 = coords.value(q0)
    ref = uos.MinimumJerk(x0, x0 + np.array([0.003, -0.002, 0.004, 0.0, 0.0]), 0.5)
    errors = []
    for engine in (uos.simulate, simulate_mujoco):
        with pytest.raises(uos.DynamicSingularityError) as info:
            engine(r, ctrl, q0, duration=0.5, reference=ref)
        errors.append(info.value)
    ours, theirs = (e.log for e in errors)
    assert len(ours) == len(theirs) > 10 and theirs.events_of("error")
    assert np.abs(ours.q - theirs.q).max() < LOOP_TOL


def test_divergence_raises_simulation_error(tmp_path, monkeypatch, ur5):
    """A run that blows up (the elbow falls, torques reach 1e7 N m) fails in both engines at the same sample (with
    the URDF's effort limits lifted: they would clip the torque and end the run at a singularity instead)."""
    monkeypatch.chdir(tmp_path)  # where MuJoCo would write MUJOCO_LOG.TXT if its own check fired
    r = ur5
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names), uos.PIDGains.triple_pole(10.0))
    q0 = np.array([0.2, -0.9, 1.3, -1.9, 1.2, 0.3])
    x0 = coords.value(q0)
    ref = uos.MinimumJerk(x0, x0 + np.array([0.003, -0.002, 0.004, 0.0, 0.0]), 0.5)
    lengths = []
    for engine in (uos.simulate, simulate_mujoco):
        with pytest.raises(uos.SimulationError) as info:
            engine(r, ctrl, q0, duration=0.5, reference=ref, torque_limit=np.inf)
        lengths.append(len(info.value.log))
    assert abs(lengths[0] - lengths[1]) <= 1 and lengths[1] > 50
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()  # the engine stopped before MuJoCo's own reset


# ---------------------------------------------------------------------------------------------------- refusals
@pytest.mark.parametrize("kwargs", [{"brakes": uos.Brakes(engaged=True, release_at=0.1)},
                                    {"launch": object()}, {"policy": "brake"}])
def test_refuses_brakes(arai, kwargs):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    with pytest.raises(ValueError, match="brakes"):
        simulate_mujoco(arai, ctrl, np.array([-0.84, 1.68]), duration=0.01, reference=uos.Step([0.0]), **kwargs)


def test_sensors_apply_and_missing_reference_is_refused(arai):
    """The sensors belong to the loop, so they work with every engine: encoders change what the controller sees."""
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    q0 = np.array([-0.84, 1.68])
    exact = simulate_mujoco(arai, ctrl, q0, duration=0.1, reference=uos.Step([0.01]))
    coarse = simulate_mujoco(arai, ctrl, q0, duration=0.1, reference=uos.Step([0.01]),
                             sensor=uos.Sensor(counts_per_rev=2**10))
    assert coarse.meta["engine"] == "mujoco" and not np.array_equal(exact.tau, coarse.tau)
    with pytest.raises(ValueError, match="reference"):
        simulate_mujoco(arai, ctrl, np.array([-0.84, 1.68]))


def test_urdf_has_no_geometry(ur5):
    root = ET.fromstring(mujoco_urdf(ur5))
    assert not list(root.iter("visual")) and not list(root.iter("collision")) and not list(root.iter("mesh"))
    assert root.find("mujoco/compiler").get("fusestatic") == "false"


def test_missing_mujoco_names_pip(monkeypatch, arai):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ImportError, match="pip install mujoco"):
        build_mujoco_model(arai)


def test_a_changed_model_is_refused_not_simulated_unchanged(arai):
    """MuJoCo builds its model from the URDF: a robot perturbed after loading would be simulated as the original,
    so the engine refuses it (EngineError, a ValueError) and says to use the Pinocchio engine."""
    with pytest.raises(uos.EngineError, match="engine='pinocchio'"):
        build_mujoco_model(arai.perturbed(mass_scale=2.0))
    build_mujoco_model(uos.load_robot("arai2dof", payload=uos.Payload(0.5)))  # payloads are rebuilt: fine


def test_a_plant_object_is_reused_cleanly(arai):
    """The same MujocoPlant passed to two runs gives the same log twice (its data is reset at the start)."""
    from underactuated_os.engines import MujocoPlant

    plant = MujocoPlant(arai, 0.002, 4)
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    runs = [uos.simulate(arai, ctrl, np.array([-0.84, 1.68]), duration=0.1, reference=uos.Step([0.01]), engine=plant)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
