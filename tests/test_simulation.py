"""Closed-loop simulation: convergence, payload, brakes, sensors, logs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

import underactuated_os as uos
from underactuated_os.controllers.supervisor import StepOutput, Supervisor
from underactuated_os.studies.paper.experiments import ELBOW_GUESS

START = (0.4, 0.0)


@pytest.fixture(scope="module")
def q_start(arai):
    return uos.inverse_kinematics(uos.Cartesian(arai), START, ELBOW_GUESS)


def _controller(robot, active, omega=10.0, **kw):
    return uos.OperationalSpaceController(robot, uos.Cartesian(robot), active, uos.PIDGains.triple_pole(omega), **kw)


@pytest.mark.parametrize("active,target", [("y", 0.05), ("x", 0.45)])
def test_step_converges(arai, q_start, active, target):
    log = uos.simulate(arai, _controller(arai, [active]), q_start, None, 3.0, reference=uos.Step([target]))
    assert abs(log.error[-1, 0]) < 1e-6
    assert abs(log.component(active)[-1] - target) < 1e-6
    assert np.all(log.mode == "operational")
    assert np.all(np.isfinite(log.measure)) and log.measure.min() > 0.1
    # the passive joint moves: the motion comes from dynamic coupling only
    assert np.ptp(log.q[:, 1]) > 0.01
    assert np.all(log.tau.shape == (len(log), 1))


def test_planar3_two_active_components_converge():
    r = get_robot("planar3")
    c = uos.Cartesian(r)
    q0 = r.configuration(np.array([-0.4, 1.8, 0.7]))
    x0 = c.value(q0)
    ctrl = uos.OperationalSpaceController(r, c, ["x", "y"], uos.PIDGains.triple_pole(10.0))
    log = uos.simulate(r, ctrl, q0, None, 3.0, reference=uos.Step(x0 + [0.02, -0.03], initial=x0))
    assert np.abs(log.error[-1]).max() < 1e-6


def test_payload_error_bounded_and_reported(arai, q_start):
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    log = uos.simulate(plant, _controller(arai, ["y"]), q_start, None, 3.0, reference=uos.Step([0.05]))
    nominal = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 3.0, reference=uos.Step([0.05]))
    steady = np.abs(log.error[log.t > 2.8, 0]).max()
    assert steady < 1e-5  # the integrator removes most of the model error of the active component
    assert np.abs(log.error[log.t > 1.0]).max() < 1e-3
    # ... while the passive component absorbs it
    assert np.abs(log.component("x") - nominal.component("x")).max() > 1e-3
    assert log.meta["plant_payloads_kg"] == [0.5]


def test_brakes_on_lock_passive_joint(arai, q_start):
    log = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                       brakes=uos.Brakes(engaged=True))
    np.testing.assert_array_equal(log.v[:, arai.passive_idx], 0.0)
    np.testing.assert_array_equal(log.q[:, 1], q_start[1])
    assert np.all(log.brake) and np.all(log.mode == "braked")
    # the active joint holds its position under computed-torque joint control
    np.testing.assert_allclose(log.q[:, 0], q_start[0], atol=1e-12)


def test_brake_release_delay_and_engage(arai, q_start):
    brakes = uos.Brakes(engaged=True, release_at=0.1, release_delay=0.03, engage_at=0.6, engage_delay=0.02)
    log = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 1.0, reference=uos.Step([0.05]), brakes=brakes)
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


def test_lock_impact_conserves_free_momentum():
    r = get_robot("planar3_two_passive")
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


def test_launch_reaches_release_velocity(arai, q_start):
    c = uos.Cartesian(arai)
    launch = uos.plan_launch(c, ["y"], q_start, [0.2], 0.3)
    ctrl = _controller(arai, ["y"])
    ref = uos.Ramp([-0.06], 0.2, 2.0, fall=False)
    log = uos.simulate(arai, ctrl, launch.q_start, None, 0.6, reference=ref, launch=launch)
    i = int(np.argmin(np.abs(log.t - 0.3)))
    assert log.brake[i - 1] and not log.brake[i]
    s = c.evaluate(log.q[i], log.v[i])
    # the joint loop tracks the launch with a zero-order-hold torque, so the viscous friction's change within a
    # period leaves a few micrometres
    np.testing.assert_allclose(s.value, START, atol=1e-5)
    np.testing.assert_allclose(s.velocity[1], 0.2, atol=1e-5)
    np.testing.assert_array_equal(log.v[:i, 1], 0.0)
    assert np.abs(log.error[log.t > 0.3]).max() < 1e-5


def test_unreachable_launch_refused(arai):
    c = uos.Cartesian(arai)
    q = np.array([0.0, 0.9])
    # at q1 = 0 with the elbow locked the tip moves along a circle about joint 1: x can still move...
    uos.plan_launch(c, ["x"], q, [0.1], 0.3)
    # ...but not where the tip velocity of joint 1 has no x part (tip on the x axis)
    q_on_axis = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    with pytest.raises(uos.KinematicSingularityError, match="locked"):
        uos.plan_launch(c, ["x"], q_on_axis, [0.1], 0.3)


def test_sensor_quantization_and_noise_reproducible(arai, q_start):
    sensor = uos.Sensor(counts_per_rev=2**16, position_noise_std=1e-5, seed=3)
    runs = [uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                         sensor=sensor) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    ideal = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]))
    assert np.abs(runs[0].tau - ideal.tau).max() > 1e-6


def test_torque_limit(arai, q_start):
    log = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 0.3, reference=uos.Step([0.05]),
                       torque_limit=5.0)
    assert np.abs(log.tau).max() <= 5.0
    assert np.isclose(np.abs(log.tau).max(), 5.0)


def test_singularity_error_carries_partial_log(arai, q_start):
    ctrl = _controller(arai, ["y"], singularity_threshold=0.9)
    with pytest.raises(uos.DynamicSingularityError) as e:
        uos.simulate(arai, ctrl, q_start, None, 0.5, reference=uos.Step([0.05]))
    assert isinstance(e.value.log, uos.SimulationLog)
    assert e.value.log.events_of("error")[0]["error"] == "DynamicSingularityError"


def test_plant_controller_mismatch(arai, q_start):
    with pytest.raises(uos.UnderactuatedError, match="same joints"):
        uos.simulate(get_robot("planar3"), _controller(arai, ["y"]), np.zeros(3), reference=uos.Step([0.0]))
    with pytest.raises(ValueError, match="reference"):
        uos.simulate(arai, _controller(arai, ["y"]), q_start)


def test_log_roundtrip_npz_and_csv(arai, q_start, tmp_path):
    log = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 0.2, reference=uos.Step([0.05]),
                       brakes=uos.Brakes(engaged=True, release_at=0.05))
    npz, csv = log.save(tmp_path / "run")
    back = uos.SimulationLog.load(npz)
    for name in ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure", "brake", "mode"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    assert back.events == log.events and back.component_names == ["x", "y"]
    assert back.meta["plant"] == "arai2dof"
    lines = csv.read_text().splitlines()
    assert lines[1].startswith("t_s,q_joint1,q_joint2,v_joint1,v_joint2,tau_joint1,p_x,p_y,xdes_y")
    assert len(lines) == 2 + len(log)
    assert not list(tmp_path.glob(".*tmp"))


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    from underactuated_os.io import atomic_path

    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_references():
    r = uos.Ramp([0.0], 0.1, 0.5)
    assert r(0.25)[0][0] == pytest.approx(0.025) and r(0.25)[1][0] == pytest.approx(0.1)
    assert r(0.75)[0][0] == pytest.approx(0.025) and r(0.75)[1][0] == pytest.approx(-0.1)
    assert r(2.0)[0][0] == 0.0
    mj = uos.MinimumJerk([0.0, 1.0], [1.0, 3.0], 2.0, t0=0.5)
    np.testing.assert_allclose(mj(0.5)[0], [0, 1])
    np.testing.assert_allclose(mj(2.5)[0], [1, 3])
    h = 1e-6
    for t in (0.7, 1.3, 2.2):
        np.testing.assert_allclose(mj(t)[1], (mj(t + h)[0] - mj(t - h)[0]) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(mj(t)[2], (mj(t + h)[1] - mj(t - h)[1]) / (2 * h), atol=1e-6)
    s = uos.Step([1.0], initial=[0.0], t_step=0.2)
    assert s(0.1)[0][0] == 0.0 and s(0.2)[0][0] == 1.0
    with pytest.raises(ValueError):
        uos.Step([np.nan])


def test_atomic_files_have_normal_permissions(tmp_path):
    import os

    from underactuated_os.io import atomic_write_text

    p = atomic_write_text(tmp_path / "a.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert (p.stat().st_mode & 0o777) == (0o666 & ~mask)


def test_brake_commands_supersede_each_other(arai, q_start):
    """Release (slow) then engage before the release took effect: the brake never comes free."""
    brakes = uos.Brakes(engaged=True, release_at=0.3, release_delay=0.3, engage_at=0.4)
    log = uos.simulate(arai, _controller(arai, ["y"]), q_start, None, 1.0, reference=uos.Step([0.05]), brakes=brakes)
    assert np.all(log.brake)
    assert not log.events_of("brake")


def test_encoder_velocity_of_continuous_joint_does_not_jump():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_6"])
    from underactuated_os.simulation.sensors import SensorState

    sensor = SensorState(uos.Sensor(counts_per_rev=2**16), r, 0.002)
    ang = np.zeros(r.nv)
    ang[0] = np.pi - 0.001
    sensor.measure(r.configuration(ang), np.zeros(r.nv))
    ang[0] += 0.004  # across +-pi at 2 rad/s
    _, v = sensor.measure(r.configuration(ang), np.zeros(r.nv))
    assert v[0] == pytest.approx(2.0, abs=0.05)


def test_integrator_untouched_by_a_refused_command(arai):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], singularity_threshold=0.999)
    with pytest.raises(uos.DynamicSingularityError):
        ctrl.command(np.array([-0.84, 1.68]), np.zeros(2), [0.1])
    np.testing.assert_array_equal(ctrl.integral, [0.0])


def test_unnormalized_continuous_configuration_refused():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_6"])
    with pytest.raises(ValueError, match="unit norm"):
        r.terms(np.zeros(r.nq), np.zeros(r.nv))
