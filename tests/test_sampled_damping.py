"""The law's model for fast viscous friction under a zero-order hold (controllers/sampled.py)."""

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers import PIDGains, SampledDampingController, effective_mass, needs_sampled_damping
from underactuated_os.controllers.sampled import fastest_damping_rate


def _random_system(seed, n):
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n, n))
    M = B @ B.T + n * np.eye(n) * rng.uniform(0.01, 1.0)
    d = rng.uniform(0.0, 50.0, size=n) * (rng.random(n) < 0.8)
    return rng, M, d


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 7), h=st.sampled_from([1e-4, 2e-3, 1e-2]))
def test_effective_mass_gives_the_exact_mean_acceleration_of_a_held_torque(seed, n, h):
    # v' = M^-1 (u - h0) - M^-1 D v with u, h0, M frozen: the exact solution by the matrix exponential of the
    # augmented system, independent of the module's eigen-decomposition
    rng, M, d = _random_system(seed, n)
    u_minus_h0 = rng.normal(size=n) * 10
    v0 = rng.normal(size=n)
    A = np.linalg.solve(M, np.diag(d))
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = -A
    aug[:n, n] = np.linalg.solve(M, u_minus_h0)
    vh = (scipy.linalg.expm(aug * h) @ np.append(v0, 1.0))[:n]
    mean_acc = (vh - v0) / h
    M_eff = effective_mass(M, d, h)
    predicted = np.linalg.solve(M_eff, u_minus_h0 - d * v0)
    assert np.allclose(predicted, mean_acc, rtol=1e-9, atol=1e-9 * (1 + np.abs(mean_acc).max()))
    assert np.allclose(M_eff, M_eff.T, atol=0)
    assert np.linalg.eigvalsh(M_eff).min() > 0


def test_effective_mass_without_friction_is_the_mass_matrix_and_its_first_order_term_is_half_hD():
    _, M, d = _random_system(3, 5)
    assert np.allclose(effective_mass(M, np.zeros(5), 2e-3), M, rtol=1e-12, atol=1e-12)
    for h in (1e-5, 1e-6):
        # M_eff = M + hD/2 + O(h^2)
        assert np.abs(effective_mass(M, d, h) - (M + h * np.diag(d) / 2)).max() < 50 * (h * d.max()) ** 2


def test_without_friction_the_sampled_controller_gives_the_plain_torque(arai):
    robot = arai.copy(damping=np.zeros(arai.nv))
    coords = uos.Cartesian(robot, axes="xy")
    sampled = SampledDampingController(robot, coords, ["y"], PIDGains.triple_pole(10))
    plain = uos.OperationalSpaceController(robot, coords, ["y"], PIDGains.triple_pole(10))
    q = np.array([-0.8, 1.7])
    v = np.array([0.3, -0.2])
    a = sampled.command(q, v, np.array([0.01]), np.zeros(1), np.zeros(1))
    b = plain.command(q, v, np.array([0.01]), np.zeros(1), np.zeros(1))
    assert np.allclose(a.tau, b.tau, rtol=1e-12, atol=1e-12)


def test_a_fast_damped_plant_converges_far_closer_with_the_sampled_model(arai):
    # arai2dof with 500 N m s/rad on each joint: its fastest damped mode is ~35 times the 2 ms period
    robot = arai.copy(damping=np.full(arai.nv, 500.0))
    q0 = uos.inverse_kinematics(uos.Cartesian(robot), np.array([0.4, 0.0]), np.array([-0.84, 1.68]))
    assert needs_sampled_damping(robot, q0, 0.002) and not needs_sampled_damping(arai, q0, 0.002)
    assert 0.002 * fastest_damping_rate(robot, q0) > 20
    final = {}
    for cls in (uos.OperationalSpaceController, SampledDampingController):
        ctrl = cls(robot, uos.Cartesian(robot, axes="xy"), ["y"], PIDGains.triple_pole(10))
        log = uos.simulate(robot, ctrl, q0, duration=2.0, reference=uos.Step(np.array([0.01])))
        final[cls] = float(np.abs(log.error[-1]).max())
    assert final[SampledDampingController] < 2e-8
    assert final[SampledDampingController] < final[uos.OperationalSpaceController] / 10


@pytest.mark.slow
def test_xarm7_with_a_passive_elbow_converges_on_its_defaults():
    from underactuated_os.studies.tip_move import simulate_tip_move

    move = simulate_tip_move(uos.load_robot("xarm7", passive=["joint2"]), duration_s=3.0)
    assert move.meta["controller"] == "SampledDampingController"
    assert move.final_error < 1e-4
