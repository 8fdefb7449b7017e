"""RK4 and the brake lock (simulation/integrators.py): energy, momentum, and the matrix form of RK4."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import underactuated_os as uos
from underactuated_os.controllers.supervisor import StepOutput, Supervisor
from underactuated_os.simulation.integrators import FreeRK4, rk4


def test_lock_impact_conserves_free_momentum(planar3_two_passive):
    r = planar3_two_passive
    rng = np.random.default_rng(7)
    q = r.configuration(rng.uniform(-2, 2, 3))
    v = rng.normal(size=3)
    v_new = uos.lock_impact(r, q, v)
    M = r.terms(q, np.zeros(3)).M
    np.testing.assert_array_equal(v_new[r.passive_idx], 0.0)
    # the impulse acts only on the locked joints: the active rows of M dv vanish
    np.testing.assert_allclose((M @ (v_new - v))[r.active_idx], 0.0, atol=1e-12)
    assert v_new @ M @ v_new <= v @ M @ v  # inelastic


class _ZeroTorque(Supervisor):
    def __init__(self, robot):
        self.robot = robot
        self.coords = uos.Cartesian(robot)
        self.active = ("x",) * robot.n_active

    def reset(self):
        pass

    def step(self, t, q, v, brake_engaged):
        r = self.robot.n_active
        return StepOutput(np.zeros(r), "free", self.coords.value(q), np.zeros(r), np.zeros(r), np.zeros(r))


def test_rk4_conserves_energy_without_friction(tmp_path):
    r = uos.planar_chain(3, passive=["joint2"], directory=tmp_path)
    sup = _ZeroTorque(r)
    q0, v0 = np.array([0.1, 0.5, -0.3]), np.array([1.0, -2.0, 1.5])
    log = uos.simulate(r, sup, q0, v0, 1.0, 0.002)
    d = r.model.createData()
    energy = [pin.computeKineticEnergy(r.model, d, q, v) for q, v in zip(log.q, log.v, strict=True)]
    assert np.ptp(energy) / energy[0] < 1e-9


@pytest.mark.parametrize("case", ["arai2dof", "planar3", "planar3_two_passive", "ur5", "panda"])
def test_free_rk4_equals_stagewise_rk4(robot_case, case):
    """The matrix form of RK4 gives the stage-by-stage integrator's state to 1e-13 (friction included)."""
    robot = robot_case(case)
    rng = np.random.default_rng(7)
    f = FreeRK4(robot, 5e-4, 4)
    for _ in range(10):
        q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
        v, tau = rng.uniform(-2, 2, robot.nv), rng.uniform(-5, 5, robot.n_active)
        q1, v1 = f.period(q, v, tau)
        q2, v2 = q, v
        for _ in range(4):
            q2, v2 = rk4(robot, q2, v2, robot.actuate(tau), 5e-4, False)
        np.testing.assert_allclose(q1, q2, rtol=0, atol=1e-13)
        np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-13 * max(1.0, np.abs(v2).max()))
    assert f.period(np.full(robot.nq, np.nan), np.zeros(robot.nv), np.zeros(robot.n_active)) is None


def test_a_diverging_braked_period_is_a_simulation_error(arai):
    """With the brakes on, a state that blows up is the plant's failure (SimulationError, with the run's log), not
    a bad-input error from the dynamics' argument checks."""
    from underactuated_os.engines import PinocchioPlant

    plant = PinocchioPlant(arai, 0.002, 4)
    plant.reset(np.array([-0.84, 1.68]), np.zeros(2))
    with pytest.raises(uos.SimulationError):
        plant.advance(np.array([1e160]), engaged=True)
