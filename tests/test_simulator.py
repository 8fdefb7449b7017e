"""The closed loop (simulation/simulator.py): convergence, payload, brakes, torque limit, errors and refusals."""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import cartesian_controller

import underactuated_os as uos


@pytest.mark.parametrize("active,target", [("y", 0.05), ("x", 0.45)])
def test_step_converges(arai, q_start, active, target):
    log = uos.simulate(arai, cartesian_controller(arai, [active]), q_start, None, 3.0, reference=uos.Step([target]))
    assert abs(log.error[-1, 0]) < 1e-6
    assert abs(log.component(active)[-1] - target) < 1e-6
    assert np.all(log.mode == "operational")
    assert np.all(np.isfinite(log.measure)) and log.measure.min() > 0.1
    # the passive joint moves: the motion comes from dynamic coupling only
    assert np.ptp(log.q[:, 1]) > 0.01
    assert np.all(log.tau.shape == (len(log), 1))


def test_planar3_two_active_components_converge(planar3):
    r = planar3
    c = uos.Cartesian(r)
    q0 = r.configuration(np.array([-0.4, 1.8, 0.7]))
    x0 = c.value(q0)
    ctrl = uos.OperationalSpaceController(r, c, ["x", "y"], uos.PIDGains.triple_pole(10.0))
    log = uos.simulate(r, ctrl, q0, None, 3.0, reference=uos.Step(x0 + [0.02, -0.03], initial=x0))
    assert np.abs(log.error[-1]).max() < 1e-6


def test_payload_error_bounded_and_reported(arai, q_start):
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    log = uos.simulate(plant, cartesian_controller(arai, ["y"]), q_start, None, 3.0, reference=uos.Step([0.05]))
    nominal = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 3.0, reference=uos.Step([0.05]))
    steady = np.abs(log.error[log.t > 2.8, 0]).max()
    assert steady < 1e-5  # the integrator removes most of the model error of the active component
    assert np.abs(log.error[log.t > 1.0]).max() < 1e-3
    # ... while the passive component absorbs it
    assert np.abs(log.component("x") - nominal.component("x")).max() > 1e-3
    assert log.meta["plant_payloads_kg"] == [0.5]


def test_brakes_on_lock_passive_joint(arai, q_start):
    log = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                       brakes=uos.Brakes(engaged=True))
    np.testing.assert_array_equal(log.v[:, arai.passive_idx], 0.0)
    np.testing.assert_array_equal(log.q[:, 1], q_start[1])
    assert np.all(log.brake) and np.all(log.mode == "braked")
    # the active joint holds its position under computed-torque joint control
    np.testing.assert_allclose(log.q[:, 0], q_start[0], atol=1e-12)


def test_brake_release_delay_and_engage(arai, q_start):
    brakes = uos.Brakes(engaged=True, release_at=0.1, release_delay=0.03, engage_at=0.6, engage_delay=0.02)
    log = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 1.0, reference=uos.Step([0.05]),
                       brakes=brakes)
    changes = log.events_of("brake")
    assert [e["engaged"] for e in changes] == [False, True]
    assert changes[0]["t"] == pytest.approx(0.13, abs=1e-9)
    assert changes[1]["t"] == pytest.approx(0.62, abs=1e-9)
    assert [e["engage"] for e in log.events_of("brake_command")] == [False, True]
    released = (log.t > 0.13 + 1e-9) & (log.t < 0.62 - 1e-9)
    assert np.all(~log.brake[released]) and np.all(log.brake[log.t >= 0.62 - 1e-9])
    assert np.abs(log.v[released, 1]).max() > 1e-3
    np.testing.assert_array_equal(log.v[log.t >= 0.62 - 1e-9, 1], 0.0)
    assert set(log.mode[released]) == {"operational"}


def test_brake_commands_supersede_each_other(arai, q_start):
    """Release (slow) then engage before the release took effect: the brake never comes free."""
    brakes = uos.Brakes(engaged=True, release_at=0.3, release_delay=0.3, engage_at=0.4)
    log = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 1.0, reference=uos.Step([0.05]),
                       brakes=brakes)
    assert np.all(log.brake)
    assert not log.events_of("brake")


def test_torque_limit(arai, q_start):
    log = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.3, reference=uos.Step([0.05]),
                       torque_limit=5.0)
    assert np.abs(log.tau).max() <= 5.0
    assert np.isclose(np.abs(log.tau).max(), 5.0)


def test_singularity_error_carries_partial_log(arai, q_start):
    ctrl = cartesian_controller(arai, ["y"], singularity_threshold=0.9)
    with pytest.raises(uos.DynamicSingularityError) as e:
        uos.simulate(arai, ctrl, q_start, None, 0.5, reference=uos.Step([0.05]))
    assert isinstance(e.value.log, uos.SimulationLog)
    assert e.value.log.events_of("error")[0]["error"] == "DynamicSingularityError"


def test_plant_controller_mismatch(arai, q_start, planar3):
    with pytest.raises(uos.UnderactuatedError, match="same joints"):
        uos.simulate(planar3, cartesian_controller(arai, ["y"]), np.zeros(3), reference=uos.Step([0.0]))
    with pytest.raises(ValueError, match="reference"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start)
