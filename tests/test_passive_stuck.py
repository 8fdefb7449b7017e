"""A passive joint stuck by dry friction (controllers/passive_stuck.py): the detector from the measured state only,
checked against the stick-slip plant's own stuck state (it holds a stuck joint at v = 0 exactly, in ``log.v``),
its threshold's guarantee (a joint that moves as predicted is never reported), the events, and the policies wait,
dither (the passive joint breaks free; its amplitude against the constrained dynamics) and brake.

The case is the paper's Fig. 6(a) step on arai2dof with DFKI's Coulomb friction (0.16 / 0.12 N m): the passive
elbow sticks at about 0.29 s and stays stuck while the law keeps predicting its motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers import predicted_accelerations
from underactuated_os.exceptions import InvalidArgument, InvalidArgumentType
from underactuated_os.studies.paper.experiments import setup_experiment

DFKI = {"joint1": 0.16, "joint2": 0.12}
DT = 0.002


def _run(policy="wait", duration=0.4, friction=True, sensor=None, detector=None, **kw):
    robot = uos.load_robot("arai2dof", friction=DFKI) if friction else uos.load_robot("arai2dof")
    s = setup_experiment("fig6a", robot=robot)
    ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], s.controller.gains,
                                          friction_compensation=friction or None)
    det = detector(robot) if detector is not None else None
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, s.reference), policy=policy, detector=det, **kw)
    return uos.simulate(robot, sup, s.q0, duration=duration, control_dt=DT, sensor=sensor), sup


def _plant_stuck(log) -> np.ndarray:
    """The plant's own stick state of the passive joint at each sample (exact zero velocity; t = 0 excluded)."""
    stuck = log.v[:, 1] == 0.0
    stuck[0] = False
    return stuck


def _index(log, t) -> int:
    return int(np.argmin(np.abs(log.t - t)))


# ---------------------------------------------------------------------------------------------------- the detector
def test_detector_counts_k_periods_and_releases_on_motion(arai):
    det = uos.PassiveStuckDetector(arai, speed_rad_s=1e-3, periods=4)
    a_min = det.threshold(DT)
    assert a_min == pytest.approx(2e-3 / (3 * DT), rel=1e-15)
    at_rest, push = np.array([0.3, 0.0]), np.array([0.0, 1.01 * a_min])
    for i in range(3):
        assert det.update(i * DT, at_rest, push, DT) == []
    (event,) = det.update(3 * DT, at_rest, push, DT)
    assert event["kind"] == "passive_stuck" and event["joint"] == "joint2" and event["t"] == 3 * DT
    assert det.stuck_joints == ("joint2",)
    assert det.update(4 * DT, np.array([0.0, 9e-4]), push, DT) == []  # still within the band
    (event,) = det.update(5 * DT, np.array([0.0, -2e-3]), push, DT)
    assert event["kind"] == "passive_released" and det.stuck_joints == ()
    # a predicted acceleration at or below a_min, or a moving joint, does not count
    det.reset()
    for i in range(10):
        assert det.update(i * DT, at_rest, np.array([0.0, a_min]), DT) == []
        assert det.update(i * DT, np.array([0.0, 2e-3]), push, DT) == []


@settings(max_examples=200, deadline=None)
@given(ratio=st.floats(1.0 + 1e-9, 3.0), v0=st.floats(-3e-3, 3e-3), sign=st.sampled_from([-1.0, 1.0]),
       periods=st.integers(2, 8))
def test_a_joint_moving_as_predicted_is_never_reported(arai, ratio, v0, sign, periods):
    """Constant acceleration a > a_min through the band (sampled each period, model and sensor exact): the velocity
    changes by more than 2 v_tol over k samples, so it is never at rest for k in a row.
    """
    det = uos.PassiveStuckDetector(arai, speed_rad_s=1e-3, periods=periods)
    a = sign * ratio * det.threshold(DT)
    for i in range(60):
        v = v0 + a * i * DT
        assert det.update(i * DT, np.array([0.0, v]), np.array([0.0, a]), DT) == [], (i, v)


def test_bad_settings_are_refused(arai):
    with pytest.raises(InvalidArgument, match="periods"):
        uos.PassiveStuckDetector(arai, periods=1)
    with pytest.raises(InvalidArgument, match="speed_rad_s"):
        uos.PassiveStuckDetector(arai, speed_rad_s=0.0)
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai, axes="xy"), ["y"])
    inner = uos.TrackingSupervisor(ctrl, lambda t: (np.zeros(1), np.zeros(1), np.zeros(1)))
    with pytest.raises(InvalidArgument, match="policy"):
        uos.StuckPassiveSupervisor(inner, policy="kick")
    with pytest.raises(InvalidArgument, match="dither_N_m"):
        uos.StuckPassiveSupervisor(inner, policy="dither")  # no friction model to size the dither from
    assert uos.StuckPassiveSupervisor(inner, policy="dither", dither_N_m=0.5).dither_N_m.tolist() == [0.5]
    with pytest.raises(InvalidArgumentType, match="inner"):
        uos.StuckPassiveSupervisor(ctrl)


# ---------------------------------------------------------------------------------------------------- closed loop
@pytest.fixture(scope="module")
def waited():
    return _run("wait", 0.4)[0]


def test_detection_agrees_with_the_plants_stick(waited):
    """Reported once, within k periods of the plant's own stick, at a sample where the plant holds it at rest;
    never released (the plant keeps it stuck to the end); the run itself unchanged by the default policy.
    """
    log = waited
    stuck = _plant_stuck(log)
    onset = int(np.argmax(stuck))
    assert 0.2 < log.t[onset] < 0.35 and stuck[onset:].all()  # the plant: stuck from ~0.29 s to the end
    (event,) = log.events_of("passive_stuck")
    assert event["joint"] == "joint2" and log.events_of("passive_released") == []
    i = _index(log, event["t"])
    assert stuck[i] and abs(i - onset) <= 5, (log.t[onset], event["t"])
    assert abs(event["predicted_accel_rad_s2"]) > 2e-3 / (4 * DT)


def test_wait_policy_commands_exactly_the_law(waited):
    robot = uos.load_robot("arai2dof", friction=DFKI)
    s = setup_experiment("fig6a", robot=robot)
    ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], s.controller.gains,
                                          friction_compensation=True)
    bare = uos.simulate(robot, ctrl, s.q0, reference=s.reference, duration=0.4, control_dt=DT)
    np.testing.assert_array_equal(bare.tau, waited.tau)
    np.testing.assert_array_equal(bare.q, waited.q)


def test_no_report_on_a_frictionless_arm():
    """The ideal arm's passive joint moves as the law predicts: nothing is reported over the whole step."""
    log, _ = _run("wait", 1.0, friction=False)
    assert not _plant_stuck(log)[1:].any()
    assert log.events_of("passive_stuck") == []


def test_detection_with_encoders_and_velocity_noise():
    """2^20 counts/rev (velocity by differences) and 2e-4 rad/s noise: still reported at the plant's stick."""
    sensor = uos.Sensor(counts_per_rev=2 ** 20, velocity_noise_std=2e-4, seed=3)
    log, _ = _run("wait", 0.4, sensor=sensor,
                  detector=lambda r: uos.PassiveStuckDetector(r, speed_rad_s=1.5e-3, periods=5))
    stuck = _plant_stuck(log)
    events = log.events_of("passive_stuck")
    assert len(events) == 1 and log.events_of("passive_released") == []
    i = _index(log, events[0]["t"])
    assert stuck[i] and abs(i - int(np.argmax(stuck))) <= 8


def test_dither_breaks_the_passive_joint_free():
    """Under 'dither' the plant's passive joint leaves rest after the report (the plant's own state), each release
    is reported where the plant slides and each report where it is at rest; under 'wait' it stays stuck.
    """
    log, _ = _run("dither", 0.45)
    stuck = _plant_stuck(log)
    reports, releases = log.events_of("passive_stuck"), log.events_of("passive_released")
    assert reports and releases and log.events_of("dither")
    first = _index(log, reports[0]["t"])
    assert not stuck[first:].all()  # it moved again
    for e in reports:
        assert stuck[_index(log, e["t"])]
    for e in releases:
        assert not stuck[_index(log, e["t"])] and log.v[_index(log, e["t"]), 1] != 0.0
    amplitude = log.events_of("dither")[0]["amplitude_N_m"][0]
    k = _index(log, log.events_of("dither")[0]["t"])
    assert np.abs(np.diff(log.tau[k:k + 6, 0])).max() > 0.1 * amplitude  # the excitation is applied


def test_dither_amplitude_against_the_constrained_dynamics(arai):
    """The model-based amplitude makes the coupling torque on the held passive joint dither_margin times its
    breakaway level: from the KKT system [M S^T; S 0] (a; -phi) = (u; 0) and, for two joints, in closed form.
    """
    robot = arai.copy(dry_friction=uos.DryFriction.from_levels(2, coulomb=[0.16, 0.12], static=[0.2, 0.15]))
    ctrl = uos.OperationalSpaceController(robot, uos.Cartesian(robot, axes="xy"), ["y"], friction_compensation=True)
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, lambda t: (np.zeros(1),) * 3), policy="dither",
                                     dither_margin=1.7)
    q = robot.configuration(np.array([-0.84, 1.68]))
    tau = sup.dither_amplitude(q, np.array([True]))
    M = pin.crba(robot.model, robot.model.createData(), q)
    M = np.triu(M) + np.triu(M, 1).T
    np.testing.assert_allclose(tau, [1.7 * 0.15 * M[0, 0] / M[1, 0]], rtol=1e-12)
    S = np.array([[0.0, 1.0]])
    kkt = np.block([[M, S.T], [S, np.zeros((1, 1))]])
    phi = -np.linalg.solve(kkt, np.array([tau[0], 0.0, 0.0]))[2]
    assert abs(abs(phi) - 1.7 * 0.15) < 1e-12


def test_dither_amplitude_with_two_passive_joints(planar3_two_passive):
    """One motor, two passive joints, one of them held: the other moves freely (KKT with one constraint)."""
    robot = planar3_two_passive.copy(dry_friction=uos.DryFriction.from_levels(3, coulomb=0.1, static=0.12))
    coords = uos.Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, ["y"], friction_compensation=True)
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, lambda t: (np.zeros(1),) * 3), policy="dither")
    q = robot.configuration(np.array([0.3, 0.9, -0.6]))
    for held in ([True, False], [False, True]):
        tau = sup.dither_amplitude(q, np.array(held))
        M = robot.terms(q, np.zeros(3)).M
        j = int(np.asarray(robot.passive_idx)[np.array(held)][0])
        S = np.eye(3)[[j]]
        u = np.zeros(3)
        u[robot.active_idx] = tau
        sol = np.linalg.solve(np.block([[M, S.T], [S, np.zeros((1, 1))]]), np.concatenate([u, [0.0]]))
        assert abs(abs(sol[3]) - 2.0 * 0.12) < 1e-12


def test_brake_policy_engages_the_brakes_and_holds():
    log, _ = _run("brake", 0.4)
    (report,) = log.events_of("passive_stuck")
    (policy,) = log.events_of("stuck_policy")
    assert policy["policy"] == "brake" and policy["joints"] == ["joint2"] and policy["t"] == report["t"]
    cmd = [e for e in log.events_of("brake_command") if e["source"] == "controller"]
    assert cmd and cmd[0]["engage"] and cmd[0]["t"] == report["t"]
    i = _index(log, report["t"])
    assert (log.mode[i:] == "braked").all() and log.brake[i + 1:].all()
    assert (log.v[i:, 1] == 0.0).all()  # stuck, then braked: the passive joint never moves again
    assert abs(log.v[-1, 0]) < 1e-2  # the active joint is held


def test_the_wrapper_passes_a_launch_and_rests_while_braked():
    """A braked launch (Fig. 8's) passes through the wrapper: the brakes hold until the release, and nothing is
    reported while they do.
    """
    robot = uos.load_robot("arai2dof", friction=DFKI)
    s = setup_experiment("fig8", robot=robot)
    ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], s.controller.gains,
                                          friction_compensation=True)
    sup = uos.StuckPassiveSupervisor(uos.TrackingSupervisor(ctrl, s.reference, launch=s.launch))
    assert sup.launch is s.launch
    log = uos.simulate(robot, sup, s.q0, duration=0.4, control_dt=DT)
    released = s.launch.t_release
    assert log.brake[log.t < released - 1e-9].all() and not log.brake[-1]
    assert all(e["t"] >= released - 1e-9 for e in log.events_of("passive_stuck"))


def test_predicted_accelerations_for_a_controller_with_its_own_model_terms():
    """A controller that overrides model_terms (as the payload estimator does) gets the solve on its terms: the same
    accelerations as the one-ABA path, and its own model's where that differs (a tip mass the robot lacks).
    """
    robot = uos.load_robot("arai2dof", friction=DFKI)
    heavy = robot.with_payload(uos.Payload(0.5, frame="tip"))

    class OwnModel(uos.OperationalSpaceController):
        def model_terms(self, q, v):
            return heavy.terms(q, v, check=False)

    coords = uos.Cartesian(robot, axes="xy")
    plain = uos.OperationalSpaceController(robot, coords, ["y"], friction_compensation=True)
    own = OwnModel(robot, coords, ["y"], friction_compensation=True)
    q, v, tau = robot.configuration(np.array([-0.84, 1.68])), np.array([0.3, -0.2]), np.array([0.7])
    a_plain = predicted_accelerations(plain, q, v, tau)
    t = heavy.terms(q, v, dry_friction=True)
    np.testing.assert_allclose(predicted_accelerations(own, q, v, tau),
                               np.linalg.solve(t.M, np.array([0.7, 0.0]) - t.b), rtol=1e-12, atol=1e-12)
    t0 = robot.terms(q, v, dry_friction=True)
    np.testing.assert_allclose(a_plain, np.linalg.solve(t0.M, np.array([0.7, 0.0]) - t0.b), rtol=1e-10, atol=1e-10)
    assert np.abs(a_plain - predicted_accelerations(own, q, v, tau)).max() > 1e-2
