"""On-line payload identification (controllers/adaptive.py): the regressor, the acceleration and momentum forms
of the estimator, and its model terms (its robot is never modified)."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers.adaptive import EstimatorError, PayloadEstimatingController, payload_regressor
from underactuated_os.studies.paper.experiments import ELBOW_GUESS
from underactuated_os.studies.robustness import copy_robot


def test_payload_regressor_is_the_model_difference_of_a_unit_point_mass(arai):
    rng = np.random.default_rng(3)
    heavy = uos.load_robot("arai2dof", payload=uos.Payload(1.0))
    for _ in range(5):
        q, v, a = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        np.testing.assert_allclose(payload_regressor(arai, q, v, a),
                                   heavy.inverse_dynamics(q, v, a) - arai.inverse_dynamics(q, v, a), atol=1e-12)


def test_payload_estimator_converges_in_a_noiseless_fig6a_step(arai):
    truth = 0.5
    plant = uos.load_robot("arai2dof", payload=uos.Payload(truth))
    model = copy_robot(arai)
    coords = uos.Cartesian(model)
    ctrl = PayloadEstimatingController(model, coords, ["y"], uos.PIDGains.triple_pole(10.0))
    nominal_mass = model.model.inertias[2].mass
    q0 = uos.inverse_kinematics(coords, (0.4, 0.0), ELBOW_GUESS)
    log = uos.simulate(plant, ctrl, q0, None, 1.0, reference=uos.Step([0.05], initial=[0.0]))
    assert abs(ctrl.mass - truth) / truth < 0.05
    t, m = np.array([h[0] for h in ctrl.history]), np.array([h[1] for h in ctrl.history])
    assert np.all(np.abs(m[t >= 0.05] - truth) / truth < 0.05)  # within 5 % after 50 ms of the step already
    # the controller's model now carries the estimate at the tip: its M matches the plant's; its robot is untouched
    assert model.model.inertias[2].mass == nominal_mass
    q = log.q[-1]
    np.testing.assert_allclose(ctrl.model_terms(q, np.zeros(2)).M, plant.terms(q, np.zeros(2)).M, rtol=0.02)
    ctrl.reset_estimate()
    assert ctrl.mass == 0.0 and model.model.inertias[2] == arai.model.inertias[2]
    with pytest.raises(EstimatorError):
        PayloadEstimatingController(model, coords, ["y"], forgetting=1.5)


def test_payload_estimator_terms_are_the_merged_model():
    """The estimator never modifies its robot: its law's terms, nominal + m * unit point mass, equal those of the
    model with the estimated mass merged into the tip body (Robot.with_payload) to 1e-12; it takes the general path."""
    from underactuated_os.controllers.adaptive import PayloadEstimatingController

    robot = uos.load_robot("arai2dof")
    coords = uos.Cartesian(robot)
    ctrl = PayloadEstimatingController(robot, coords, ["y"], uos.PIDGains.triple_pole(10.0))
    assert ctrl.fast is None
    fingerprint = robot.fingerprint()
    rng = np.random.default_rng(5)
    for mass in (0.0, 0.37, 2.5):
        ctrl.mass = mass
        merged = robot.with_payload(uos.Payload(mass)) if mass else robot
        for _ in range(5):
            q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
            a, b = ctrl.model_terms(q, v), merged.terms(q, v)
            np.testing.assert_allclose(a.M, b.M, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(a.b, b.b, rtol=1e-12, atol=1e-12)
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    q0 = uos.inverse_kinematics(coords, (0.4, 0.0), np.array([-0.84, 1.68]))
    ctrl.reset_estimate()
    uos.simulate(plant, ctrl, q0, None, 0.6, reference=uos.Step([0.05]))
    assert ctrl.mass > 0.1  # the estimate moved
    assert robot.fingerprint() == fingerprint  # and the robot did not


def test_momentum_terms_obey_the_passive_rows(arai):
    """d/dt (M v)_p = (C^T v - g - D v)_p on a free trajectory (u_p = 0), by central differences of the simulated
    momentum: the identity Mdot = C + C^T the momentum form rests on (and the unit point-mass model's terms equal
    the difference of a 1 kg payload's)."""
    from underactuated_os.simulation.integrators import FreeRK4

    model = copy_robot(arai)
    ctrl = PayloadEstimatingController(model, uos.Cartesian(model), ["y"], method="momentum")
    heavy = uos.load_robot("arai2dof", payload=uos.Payload(1.0))
    rng = np.random.default_rng(8)
    h = 1e-4
    for _ in range(5):
        q, v = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        tau = np.array([rng.uniform(-3, 3)])  # any motor torque, none on the passive joint
        qf, vf = FreeRK4(arai, h, 1).period(q, v, tau)
        qb, vb = FreeRK4(arai, -h, 1).period(q, v, tau)
        P_n, B_n, P_u, B_u = ctrl.momentum_terms(q, v)
        dP = (ctrl.momentum_terms(qf, vf)[0] - ctrl.momentum_terms(qb, vb)[0]) / (2 * h)
        np.testing.assert_allclose(dP, B_n, rtol=0, atol=1e-6)
        # the unit-mass terms are the payload model's minus the nominal's
        Mh = heavy.terms(q, np.zeros(2)).M
        np.testing.assert_allclose(P_u, ((Mh - arai.terms(q, np.zeros(2)).M) @ v)[arai.passive_idx], atol=1e-12)


@pytest.mark.parametrize("sensor,tol", [(None, 0.01), (uos.Sensor(counts_per_rev=2**16), 0.06),
                                        (uos.Sensor(position_noise_std=1e-4, velocity_noise_std=1e-3, seed=1), 0.03)],
                         ids=["exact", "encoders", "noise"])
def test_momentum_estimator_with_measured_signals(arai, sensor, tol):
    """The Fig. 6(a) step with 0.5 kg at the tip and measured (quantized or noisy) signals: the momentum form
    estimates the mass within tol after 1 s; the acceleration form, which differentiates the measured velocity,
    is biased towards 0 (the errors-in-variables bias of its noise-dominated regressor)."""
    truth = 0.5
    plant = uos.load_robot("arai2dof", payload=uos.Payload(truth))
    est = {}
    for method in ("momentum", "acceleration"):
        model = copy_robot(arai)
        coords = uos.Cartesian(model)
        ctrl = PayloadEstimatingController(model, coords, ["y"], uos.PIDGains.triple_pole(10.0), method=method,
                                           cutoff_hz=None if method == "momentum" else 5.0)
        q0 = uos.inverse_kinematics(coords, (0.4, 0.0), ELBOW_GUESS)
        uos.simulate(plant, ctrl, q0, None, 1.0, reference=uos.Step([0.05], initial=[0.0]), sensor=sensor)
        est[method] = ctrl.mass
    assert abs(est["momentum"] - truth) < tol * truth, est
    if sensor is not None:
        assert est["acceleration"] < 0.8 * truth, est
    with pytest.raises(EstimatorError, match="method"):
        other = copy_robot(arai)
        PayloadEstimatingController(other, uos.Cartesian(other), ["y"], method="kalman")


def test_a_refused_state_leaves_the_estimate_alone(arai):
    """A non-finite measured state is refused (typed, a ValueError) before the estimator sees it: the estimate, its
    covariance and its history stay as they were."""
    model = copy_robot(arai)
    ctrl = PayloadEstimatingController(model, uos.Cartesian(model), ["y"], uos.PIDGains.triple_pole(10.0))
    q, v = np.array([-0.84, 1.68]), np.array([0.1, -0.2])
    ctrl.command(q, v, np.array([0.05]), t=0.0)
    before = (ctrl.mass, ctrl.covariance, len(ctrl.history))
    with pytest.raises(ValueError, match="finite"):
        ctrl.command(np.array([np.nan, 1.68]), v, np.array([0.05]), t=0.002)
    assert (ctrl.mass, ctrl.covariance, len(ctrl.history)) == before
