"""load_robot(gravity=...) and simulate(disturbance=f(t, q, v)): the gravity vector in the model, the fingerprint,
uos info and MuJoCo; the disturbance held over each period against an independent RK4 on pin.aba, its work in the
energy guard, MuJoCo's qfrc_applied, and the typed errors of bad disturbances.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.controllers import cartesian_controller
from support.reference_rk4 import aba_rk4_period

import underactuated_os as uos
from underactuated_os.engines.pinocchio import PinocchioPlant
from underactuated_os.exceptions import InvalidArgument, InvalidArgumentType


def test_gravity_goes_into_the_model_and_the_fingerprint():
    default = uos.load_robot("vertical2")
    tilted = uos.load_robot("vertical2", gravity=[0.0, 0.0, -1.62])
    assert np.array_equal(tilted.model.gravity.linear, [0.0, 0.0, -1.62])
    assert tilted.fingerprint() != default.fingerprint()
    assert uos.load_robot("vertical2", gravity=[0, 0, -9.81]).fingerprint() == default.fingerprint()
    q = default.configuration(np.array([0.4, -0.3]))
    g_default = pin.computeGeneralizedGravity(default.model, default.data, q)
    np.testing.assert_allclose(tilted.terms(q, np.zeros(2)).b, g_default * (1.62 / 9.81), rtol=1e-12, atol=1e-14)
    assert "gravity: [0.000, 0.000, -1.620]" in tilted.summary()
    # arai2dof moves in the horizontal plane; gravity along -y puts it in a vertical one
    vertical = uos.load_robot("arai2dof", gravity=[0.0, -9.81, 0.0])
    assert np.abs(vertical.terms(vertical.neutral(), np.zeros(2)).b).max() > 1.0
    assert vertical.with_payload(uos.Payload(mass=0.1, frame="tip")).model.gravity == vertical.model.gravity


@pytest.mark.parametrize("bad", [[0.0, -9.81], [0.0, np.nan, 0.0], "down"])
def test_bad_gravity_is_refused(bad):
    with pytest.raises(InvalidArgument, match="gravity"):
        uos.load_robot("vertical2", gravity=bad)


def test_mujoco_uses_the_gravity():
    pytest.importorskip("mujoco")
    from underactuated_os.engines.mujoco import build_mujoco_model

    robot = uos.load_robot("arai2dof", gravity=[1.0, -9.0, 0.5])
    model, _ = build_mujoco_model(robot)
    assert np.array_equal(model.opt.gravity, [1.0, -9.0, 0.5])


def test_disturbance_is_held_over_the_period_on_every_joint(vertical2):
    """A state-dependent disturbance on both joints (the passive one included): each period equals RK4 on ABA
    with u = [tau; 0] + f(t_k, q_k, v_k), f evaluated at the period's start.
    """
    def f(t, q, v):
        return np.array([0.3 * np.sin(5 * t), -0.2 * v[1] + 0.1 * q[0]])

    dt, m = 0.002, 4
    log = uos.simulate(vertical2, cartesian_controller(vertical2, ["x"]), vertical2.configuration(np.array([0.3, 0.8])),
                       None, 0.1, dt, reference=uos.Step([0.32]), substeps=m, disturbance=f)
    assert log.meta["disturbance"] == "held over each control period"
    for k in range(len(log.t) - 1):
        u = vertical2.actuate(log.tau[k]) + f(log.t[k], log.q[k], log.v[k])
        q1, v1 = aba_rk4_period(vertical2, log.q[k], log.v[k], u, dt / m, m)
        np.testing.assert_allclose(log.q[k + 1], q1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(log.v[k + 1], v1, rtol=0, atol=1e-11)


def test_zero_disturbance_gives_the_run_without_one_and_a_push_moves_it(arai, q_start):
    ctrl = cartesian_controller(arai, ["y"])
    base = uos.simulate(arai, ctrl, q_start, None, 0.2, reference=uos.Step([0.05]))
    zero = uos.simulate(arai, ctrl, q_start, None, 0.2, reference=uos.Step([0.05]),
                        disturbance=lambda t, q, v: np.zeros(2))
    np.testing.assert_allclose(zero.q, base.q, rtol=0, atol=1e-13)
    pushed = uos.simulate(arai, ctrl, q_start, None, 0.2, reference=uos.Step([0.05]),
                          disturbance=uos.wrench_at(arai, "tip", [0.0, 0.0, 0.0, 0.0, 0.0, 0.5]))
    assert np.abs(pushed.q - base.q).max() > 1e-4


def test_the_energy_guard_counts_the_disturbance_work(vertical2):
    """A large disturbance would look like a blow-up to the guard if its work were not counted."""
    plant = PinocchioPlant(vertical2, 0.002, 4)
    q0 = vertical2.configuration(np.array([0.3, 0.8]))
    plant.reset(q0, np.zeros(2))
    plant.set_disturbance(np.array([0.0, 50.0]))
    for _ in range(20):
        plant.advance(np.zeros(1), False)
    q, v = plant.state()
    assert v[1] > 10.0  # pushed hard, accepted every period


def test_mujoco_takes_the_same_disturbance(vertical2):
    pytest.importorskip("mujoco")
    ctrl = cartesian_controller(vertical2, ["x"])
    q0 = vertical2.configuration(np.array([0.3, 0.8]))

    def f(t, q, v):
        return np.array([0.2, -0.1])
    runs = [uos.simulate(vertical2, ctrl, q0, None, 0.2, reference=uos.Step([0.32]), engine=e, disturbance=f)
            for e in ("pinocchio", "mujoco")]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-6)


@pytest.mark.parametrize("f, error", [(lambda t, q, v: np.zeros(3), InvalidArgument),
                                      (lambda t, q, v: np.array([np.nan, 0.0]), InvalidArgument),
                                      (lambda t, q, v: "push", InvalidArgumentType),
                                      ("not callable", InvalidArgumentType)])
def test_bad_disturbances_are_typed_errors(arai, q_start, f, error):
    with pytest.raises(error, match="disturbance"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.02, reference=uos.Step([0.05]),
                     disturbance=f)
