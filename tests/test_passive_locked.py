"""The "locked" stuck-passive policy: the law with stuck passive joints' columns removed
(``OperationalSpaceController.locked_joints``, ``StuckPassiveSupervisor(policy="locked")``).

(a) the locked law against an independent computation: Pinocchio's reduced model with the stuck joint locked
(``pin.buildReducedModel``), whose forward dynamics (``pin.aba``) under the locked law's torque gives the other
joints' accelerations; they must make the active components accelerate as commanded, to 1e-9;
(b) a closed loop on z1 (joint6 passive, stuck by its URDF friction) where the locked law tracks the move where
"wait" lags; (c) a passive joint that breaks free mid-run: the law takes it back.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import underactuated_os as uos
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.exceptions import InvalidArgument
from underactuated_os.simulation import MinimumJerk
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates
from underactuated_os.studies.tip_move import move_supervisor, stuck_policy

DT = 0.002


def _reduced_accelerations(robot, locked_names, q, v, tau):
    """Accelerations of the joints left when ``locked_names`` are locked at q (Pinocchio's reduced model), under
    the active torques ``tau`` and zero passive torque, with the robot's viscous friction; shape (nv,) with 0 at
    the locked joints.
    """
    model = robot.model
    ids = [model.getJointId(n) for n in locked_names]
    reduced = pin.buildReducedModel(model, ids, q)
    locked_v = [model.joints[i].idx_v for i in ids]
    ns = np.setdiff1d(np.arange(robot.nv), locked_v)
    u = np.zeros(robot.nv)
    u[robot.active_idx] = tau
    u -= robot.damping * v
    keep_q = np.setdiff1d(np.arange(model.nq), [model.joints[i].idx_q for i in ids])
    reduced.armature[:] = model.armature[ns]
    qdd_ns = pin.aba(reduced, reduced.createData(), q[keep_q], v[ns], u[ns])
    out = np.zeros(robot.nv)
    out[ns] = qdd_ns
    return out


def _ur5_two_passive():
    robot = uos.load_robot("ur5", passive=["elbow_joint", "wrist_3_joint"])
    coords = Stack(Cartesian(robot, axes="xyz"), JointCoordinates(robot, [robot.active_joints[-1]]))
    return robot, coords


@pytest.mark.parametrize("locked", [("wrist_3_joint",), ("elbow_joint",), ("elbow_joint", "wrist_3_joint")])
def test_locked_law_matches_the_reduced_models_dynamics(locked):
    """One passive joint locked, the other free (its row kept), or both locked (the fully actuated arm's law)."""
    robot, coords = _ur5_two_passive()
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names), dt=DT)
    ctrl.locked_joints = locked
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(6):
        q = robot.configuration(rng.uniform(-1.5, 1.5, robot.nv))
        v = rng.uniform(-1.0, 1.0, robot.nv)
        v[[robot.model.joints[robot.model.getJointId(n)].idx_v for n in locked]] = 0.0  # stuck: at rest
        x = coords.value(q)
        try:
            cmd = ctrl.command(q, v, x + 0.01, np.full(4, 0.05), np.full(4, 0.2))
        except (uos.DynamicSingularityError, uos.KinematicSingularityError):
            continue
        qdd = _reduced_accelerations(robot, locked, q, v, cmd.tau)
        np.testing.assert_allclose(cmd.qdd, qdd, rtol=0, atol=1e-9 * max(1.0, np.abs(qdd).max()))
        state = coords.evaluate(q, v)
        np.testing.assert_allclose(state.jacobian @ qdd + state.bias, cmd.xdd_cmd, rtol=0, atol=1e-9)
        checked += 1
    assert checked >= 4


def test_locked_law_differs_from_the_free_law_and_releases():
    """The locked law is another torque (the free law's would accelerate the stuck joint); empty restores it."""
    robot, coords = _ur5_two_passive()
    q = robot.configuration(np.array([0.1, -1.0, 1.2, -0.6, 0.8, 0.3]))
    v = np.zeros(robot.nv)
    x = coords.value(q)
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names), dt=DT)
    free = ctrl.command(q, v, x + 0.01)
    ctrl.reset()
    ctrl.locked_joints = ["wrist_3_joint"]
    locked = ctrl.command(q, v, x + 0.01)
    ctrl.reset()
    assert abs(free.qdd[5]) > 1e-3 and locked.qdd[5] == 0.0
    assert np.abs(free.tau - locked.tau).max() > 1e-6
    ctrl.locked_joints = ()
    np.testing.assert_array_equal(ctrl.command(q, v, x + 0.01).tau, free.tau)
    with pytest.raises(InvalidArgument, match="locked_joints"):
        ctrl.locked_joints = ["shoulder_pan_joint"]  # active, not passive


def test_singular_locked_system_raises_the_typed_error():
    """planar3 stretched out with its passive joint2 locked: the motors' columns of J (joint1, joint3) are parallel,
    so the sliced system is singular and the controller raises its typed error (no LinAlgError).
    """
    robot = uos.load_robot("planar3", passive=["joint2"])
    coords = Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y"], dt=DT)
    ctrl.locked_joints = ["joint2"]
    q = robot.configuration(np.array([0.3, 0.0, 0.0]))
    with pytest.raises(uos.KinematicSingularityError):
        ctrl.command(q, np.zeros(3), coords.value(q))


# ----------------------------------------------------------------------------------------- (b) z1, joint6 stuck
def _z1(passive_only: bool):
    """z1 with joint6 passive and its URDF's dry friction (only the passive joint's when ``passive_only``)."""
    s = ARM_SCENARIOS["z1"]
    robot = uos.load_robot("z1", passive=list(s.passive))
    if passive_only:
        fr = robot.dry_friction
        mask = np.zeros(robot.nv)
        mask[robot.passive_idx] = 1.0
        robot = robot.copy(dry_friction=uos.DryFriction(fr.coulomb_N_m * mask, fr.static_N_m * mask,
                                                        fr.stribeck_rad_s, fr.smoothing_rad_s))
    return robot, robot.configuration(np.array(s.q0))


def _z1_run(robot, q0, policy, duration=1.0):
    coords = arm_coordinates(robot)
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names[: robot.n_active]),
                                          uos.PIDGains.triple_pole(10.0))
    x0 = coords.value(q0)[ctrl.active_rows]
    goal = x0.copy()
    goal[0] += 0.01
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, MinimumJerk(x0, goal, 0.5)), policy=policy)
    return uos.simulate(robot, sup, q0, duration=duration, control_dt=DT)


@pytest.fixture(scope="module")
def z1_runs():
    robot, q0 = _z1(passive_only=True)
    return {p: _z1_run(robot, q0, p, duration=1.5) for p in ("wait", "locked")}


def test_z1_locked_tracks_the_start_of_the_move():
    """The fast version of the next test: over the move's first 0.2 s "locked" stays within 7e-5, "wait" lags."""
    robot, q0 = _z1(passive_only=True)
    wait, locked = (_z1_run(robot, q0, p, duration=0.2) for p in ("wait", "locked"))
    move = locked.t >= 0.02
    err_locked, err_wait = np.abs(locked.error[move]).max(), np.abs(wait.error[move]).max()
    assert err_locked < 7e-5 and err_wait > 4 * err_locked, (err_locked, err_wait)


@pytest.mark.slow
def test_z1_locked_tracks_where_wait_lags(z1_runs):
    """joint6 (1 N m breakaway) sticks for the whole run (the plant's v == 0 exactly); "locked" is in force two
    periods after the report, keeps the components within 1e-4 of the moving reference where "wait" lags more
    than 4 times as far (5e-4: the law's accelerations assume a joint that does not move), and ends within 1e-5.

    Only the passive joint has its friction here: with the URDF's 1-2 N m on the active joints too, their own
    sticking dominates and both policies end ~4e-4 off (the integral ramps the active torques past breakaway).
    """
    wait, locked = z1_runs["wait"], z1_runs["locked"]
    for log in (wait, locked):
        assert (log.v[1:, 5] == 0.0).all()
    (stuck,) = locked.events_of("passive_stuck")
    (ev,) = locked.events_of("stuck_policy")
    assert ev["joints"] == ["joint6"] and ev["t"] == pytest.approx(stuck["t"] + DT, abs=1e-12)
    assert locked.events_of("passive_released") == []
    move = locked.t >= 0.02
    err_locked, err_wait = np.abs(locked.error[move]).max(), np.abs(wait.error[move]).max()
    assert err_locked < 1e-4 and err_wait > 4 * err_locked, (err_locked, err_wait)
    assert np.abs(locked.error[-1]).max() < 1e-5


# ------------------------------------------------------------------------------------------ (c) breaking free
def test_joint_breaking_free_switches_back_to_the_free_law():
    """arai2dof's passive elbow with a breakaway level of 0.08 N m, a minimum-jerk move of y from 0.1 s: the elbow
    sticks as the move starts (the law is locked on it), the locked law's holding torque grows past breakaway
    (it peaks at ~0.12 N m near 0.2 s with a 10 N m breakaway), the elbow slides, is reported released, and the
    next period the law is the free one again. The plant's own stick state (v == 0 exactly) agrees at each step.
    """
    from underactuated_os.studies.paper.experiments import setup_experiment

    robot = uos.load_robot("arai2dof", friction={"joint1": 0.0, "joint2": 0.08})
    s = setup_experiment("fig6a", robot=robot)
    ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], s.controller.gains)
    y0 = s.controller.coords.value(s.q0)[ctrl.active_rows]
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, MinimumJerk(y0, y0 + 0.05, 0.4, t0=0.1)),
                                     policy="locked")
    log = uos.simulate(robot, sup, s.q0, duration=1.0, control_dt=DT)
    events = [e for e in log.events if e["kind"] in ("passive_stuck", "stuck_policy", "passive_released")]
    assert [(e["kind"], e.get("joints")) for e in events[:4]] == [
        ("passive_stuck", None), ("stuck_policy", ["joint2"]), ("passive_released", None), ("stuck_policy", [])]
    t_lock, t_release, t_free = events[1]["t"], events[2]["t"], events[3]["t"]
    assert 0.1 < t_lock < t_release and t_free == pytest.approx(t_release + DT, abs=1e-12)
    i_lock, i_release = (int(np.argmin(np.abs(log.t - t))) for t in (t_lock, t_release))
    slide = i_lock + int(np.argmax(log.v[i_lock:, 1] != 0.0))  # the plant's own slip after the lock
    assert i_lock + 5 < slide <= i_release <= slide + 10  # held for a while under the locked law, then it slides
    assert log.v[i_release, 1] != 0.0
    assert np.abs(log.error[-1]).max() < 1e-3


def test_tip_move_wraps_friction_arms_in_the_locked_policy(arai):
    robot, q0 = _z1(passive_only=False)
    assert stuck_policy(robot) == "locked" and stuck_policy(arai) is None
    coords = arm_coordinates(robot)
    names = list(coords.names[: robot.n_active])
    ref = MinimumJerk(coords.value(q0)[:5], coords.value(q0)[:5], 0.5)
    ctrl, run = move_supervisor(robot, coords, names, q0, ref, 10.0, settle=True, stuck="locked")
    assert isinstance(run, uos.StuckPassiveSupervisor) and run.policy == "locked"
    assert type(run.inner).__name__ == "SettlingSupervisor" and run.controllers() == [ctrl]
    assert move_supervisor(robot, coords, names, q0, ref, 10.0, settle=False)[1] is not None
