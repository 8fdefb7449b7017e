"""A controller with an on-line estimate (the payload estimator) run twice: the second run starts from the
estimator's initial state, in ``simulate`` and in the real-time ``ControlLoop``, so the two logs are identical.
"""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers.adaptive import PayloadEstimatingController


@pytest.fixture(scope="module")
def setup():
    robot = uos.load_robot("arai2dof")
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    coords = uos.Cartesian(robot)
    q0 = uos.inverse_kinematics(coords, (0.4, 0.0), np.array([-0.84, 1.68]))
    return robot, plant, coords, q0


@pytest.mark.parametrize("method", ["acceleration", "momentum"])
def test_two_simulate_runs_are_the_same_run(setup, method):
    robot, plant, coords, q0 = setup
    ctrl = PayloadEstimatingController(robot, coords, ["y"], uos.PIDGains.triple_pole(10.0), method=method)
    logs, masses = [], []
    for _ in range(2):
        logs.append(uos.simulate(plant, ctrl, q0, None, 0.2, reference=uos.Step([0.05])))
        masses.append(ctrl.mass)
    assert masses[0] > 0.1  # the first run learnt the payload ...
    times = [h[0] for h in ctrl.history if h[0] is not None]
    assert times == sorted(times) and times[-1] <= 0.2 + 1e-12  # the history is the second run's alone
    np.testing.assert_array_equal(logs[1].q, logs[0].q)  # ... and the second started from initial_mass again
    np.testing.assert_array_equal(logs[1].tau, logs[0].tau)
    assert masses[1] == masses[0]


def test_a_warm_start_is_asked_for_with_initial_mass(setup):
    robot, plant, coords, q0 = setup
    ctrl = PayloadEstimatingController(robot, coords, ["y"], uos.PIDGains.triple_pole(10.0))
    cold = uos.simulate(plant, ctrl, q0, None, 0.2, reference=uos.Step([0.05]))
    ctrl.initial_mass = ctrl.mass
    warm = uos.simulate(plant, ctrl, q0, None, 0.2, reference=uos.Step([0.05]))
    assert np.abs(warm.tau - cold.tau).max() > 0.1  # it knew the payload from the start


def test_two_control_loops_are_the_same_run(setup, tmp_path):
    robot, plant, coords, q0 = setup
    ctrl = PayloadEstimatingController(robot, coords, ["y"], uos.PIDGains.triple_pole(10.0))
    ref = uos.Step(coords.value(q0)[1:2] + 0.05, initial=coords.value(q0)[1:2])
    logs = []
    for k in range(2):
        arm = uos.SimulatedArm(plant, q0, period_s=0.002, timing="ideal")
        loop = uos.ControlLoop(arm, ctrl, reference=ref, duration_s=0.1, period_s=0.002, log_path=tmp_path / f"r{k}")
        logs.append(loop.run().log)
    assert ctrl.mass > 0.05
    np.testing.assert_array_equal(logs[1].q, logs[0].q)
    np.testing.assert_array_equal(logs[1].tau, logs[0].tau)
