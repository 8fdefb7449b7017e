"""The hardware model (simulation/hardware.py, hardware_run.py, delay.py, profiles.py) against closed forms: the
first-order torque lag, encoder levels, the filtered velocity's transfer function, whole-period delays, noise
statistics; ideal defaults reproduce the run without hardware bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import cartesian_controller

import underactuated_os as uos
from underactuated_os.controllers.supervisor import StepOutput, Supervisor
from underactuated_os.simulation.hardware_run import HardwareRun, lag_hold
from underactuated_os.studies.robustness import DelayedSupervisor

C_N_M, T_S, DT_S = 1.0, 0.01, 0.002


class _Constant(Supervisor):
    """A constant torque on the active joint (``counting``: the k-th step's torque is k), braked mode."""

    def __init__(self, robot, c: float = C_N_M, counting: bool = False):
        self.robot, self.coords, self.active, self.c, self.counting = robot, uos.Cartesian(robot), ("y",), c, counting
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, t, q, v, engaged):
        self.k += 1
        z = np.zeros(1)
        return StepOutput(np.array([float(self.k) if self.counting else self.c]), "braked", np.zeros(2), z, z, z)


@pytest.fixture(scope="module")
def rigid(arai):
    """The paper's arm without friction, its passive joint braked: joint 1 turns a rigid body of constant inertia
    I (no gravity in its plane, no velocity-dependent torque), so I theta'' = tau(t) has a closed form.
    """
    r = arai.copy(damping=np.zeros(arai.nv))
    q0 = r.configuration(np.array([0.1, 0.5]))
    return r, q0, float(r.terms(q0, np.zeros(r.nv)).M[0, 0])


def _lag_run(rigid, holds=None, duration=0.1, **motor):
    r, q0, _ = rigid
    hw = uos.Hardware(motors=uos.Motor(time_constant_s=T_S, **motor), torque_substeps=holds)
    return uos.simulate(r, _Constant(r), q0, None, duration, DT_S, brakes=uos.Brakes(engaged=True), hardware=hw)


# ------------------------------------------------------------------ the first-order lag
def test_lag_hold_is_the_closed_form():
    tau0, cmd, T = np.array([0.3, -1.0, 2.0]), np.array([1.0, 1.0, 2.0]), np.array([0.01, 0.002, 0.0])
    h = 0.0005
    mean, end = lag_hold(tau0, cmd, T, h)
    s = np.linspace(0.0, h, 20001)
    for k in range(2):  # lagged joints: the end value and the mean of tau(s) = c + (tau0 - c) exp(-s / T)
        curve = cmd[k] + (tau0[k] - cmd[k]) * np.exp(-s / T[k])
        assert end[k] == pytest.approx(curve[-1], rel=1e-14)
        trapezoid = (curve[:-1] + curve[1:]).sum() * (s[1] - s[0]) / 2 / h
        assert mean[k] == pytest.approx(trapezoid, rel=1e-9)
    assert mean[2] == end[2] == cmd[2]  # no lag: the command at once
    # holds chain: n holds of h equal one of n h
    m1, e1 = lag_hold(tau0, cmd, T, 4 * h)
    t, acc = tau0, np.zeros(3)
    for _ in range(4):
        m, t = lag_hold(t, cmd, T, h)
        acc += m / 4
    np.testing.assert_allclose(t, e1, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(acc, m1, rtol=1e-13)


def test_single_joint_through_the_lag_matches_the_closed_form(rigid):
    """I v' = c (1 - exp(-t/T)) from rest and zero torque: v = c/I (t - T (1 - e^(-t/T))), theta = theta0 +
    c/I (t^2/2 - T t + T^2 (1 - e^(-t/T))). Each hold holds the lag's exact mean, so the velocity at every period's
    end is exact (to round-off); the position's error is second order in the hold.
    """
    r, q0, inertia = rigid
    errors = []
    for holds in (4, 8, 16):
        log = _lag_run(rigid, holds)
        t = log.t
        v = C_N_M / inertia * (t - T_S * (1 - np.exp(-t / T_S)))
        theta = q0[0] + C_N_M / inertia * (t**2 / 2 - T_S * t + T_S**2 * (1 - np.exp(-t / T_S)))
        assert np.abs(log.v[:, 0] - v).max() <= 1e-13 * np.abs(v).max()
        assert np.abs(log.v[:, 1]).max() == 0.0  # braked
        errors.append(np.abs(log.q[:, 0] - theta).max())
        assert log.meta["hardware"]["holds_per_period"] == holds
        # what the plant got: the lag's mean over each period, c (1 - T/dt (1 - e^(-dt/T)) e^(-t_i/T))
        mean = C_N_M * (1 - T_S / DT_S * -np.expm1(-DT_S / T_S) * np.exp(-t[:-1] / T_S))
        np.testing.assert_allclose(log.tau_applied[:-1, 0], mean, rtol=1e-13)
        assert np.isnan(log.tau_applied[-1]).all() and (log.tau[:, 0] == C_N_M).all()
    assert errors[0] < 1e-7
    for coarse, fine in zip(errors, errors[1:], strict=False):
        assert 3.5 < coarse / fine < 4.5  # second order


def test_automatic_holds_and_explicit_substeps(rigid):
    log = _lag_run(rigid, duration=0.01)
    assert log.meta["hardware"]["holds_per_period"] == 4  # T = 5 control periods: the minimum of 4
    r, q0, _ = rigid
    hw = uos.Hardware(motors=uos.Motor(time_constant_s=1e-4))
    log = uos.simulate(r, _Constant(r), q0, None, 0.01, DT_S, substeps=8, brakes=uos.Brakes(engaged=True),
                       hardware=hw)
    assert log.meta["hardware"]["holds_per_period"] == 16 and log.meta["substeps"] == 1
    assert log.meta["hardware"]["hold_dt_s"] == pytest.approx(DT_S / 16)


def test_motor_limit_clips_what_the_plant_gets(rigid):
    log = _lag_run(rigid, 4, torque_limit_N_m=0.5)
    assert np.nanmax(log.tau_applied) == pytest.approx(0.5, rel=1e-12)
    assert (log.tau == C_N_M).all() and not log.saturated.any()  # the command is not the motor's output


# ------------------------------------------------------------------ noise and perturbation
def test_torque_noise_statistics_with_a_seed(rigid):
    r, q0, _ = rigid
    sigma = 0.2

    def run(seed):
        hw = uos.Hardware(motors=uos.Motor(noise_std_N_m=sigma), seed=seed)
        return uos.simulate(r, _Constant(r, 0.0), q0, None, 2.0, DT_S, hardware=hw)  # free: the fast path

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a.tau_applied, b.tau_applied)
    noise = a.tau_applied[:-1, 0]
    n = len(noise)
    assert abs(noise.mean()) < 4 * sigma / np.sqrt(n)
    assert abs(noise.std() / sigma - 1) < 4 / np.sqrt(2 * n)
    assert abs(np.corrcoef(noise[:-1], noise[1:])[0, 1]) < 4 / np.sqrt(n)  # a fresh draw every period
    assert not np.array_equal(a.tau_applied, c.tau_applied)
    expected = np.random.default_rng(1).normal(0.0, sigma, n)  # one draw per period and joint, from the seed
    np.testing.assert_allclose(noise, expected, rtol=0, atol=1e-15)


def test_band_limited_noise_std_and_band():
    p = uos.BandLimitedNoise(0.3, bandwidth_Hz=5.0, n_joints=2, seed=4, components=64)
    t = np.arange(0.0, 400.0, 0.01)
    x = np.array([p(s) for s in t])
    assert x.shape == (len(t), 2)
    np.testing.assert_allclose(x.std(axis=0), 0.3, rtol=0.05)
    spectrum = np.abs(np.fft.rfft(x[:, 0] * np.hanning(len(t)))) ** 2  # Hann: little leakage
    f = np.fft.rfftfreq(len(t), 0.01)
    assert spectrum[f > 5.1].sum() < 1e-8 * spectrum.sum()
    assert spectrum[(f > 2.5) & (f < 5.0)].sum() > 0.2 * spectrum.sum()  # and it fills the band
    np.testing.assert_array_equal(p(1.234), uos.BandLimitedNoise(0.3, 5.0, 2, seed=4, components=64)(1.234))


def test_random_steps_are_plus_minus_size_held_per_interval():
    p = uos.RandomSteps(0.05, interval_s=0.1, n_joints=3, seed=7, start_s=0.2)
    assert (p(0.0) == 0).all() and (p(0.1999) == 0).all()
    levels = np.array([p(0.2 + 0.1 * k + 0.05) for k in range(200)])
    assert set(np.unique(levels)) == {-0.05, 0.05}
    assert 0.4 < (levels > 0).mean() < 0.6
    for k in range(5):
        np.testing.assert_array_equal(p(0.2 + 0.1 * k), p(0.2 + 0.1 * k + 0.0999))
    np.testing.assert_array_equal(p(0.75), uos.RandomSteps(0.05, 0.1, 3, seed=7, start_s=0.2)(0.75))


def test_perturbation_is_added_to_the_motor_torque(rigid):
    r, q0, _ = rigid
    steps = uos.RandomSteps(0.3, interval_s=0.01, n_joints=1, seed=3)
    log = uos.simulate(r, _Constant(r), q0, None, 0.1, DT_S, brakes=uos.Brakes(engaged=True),
                       hardware=uos.Hardware(torque_perturbation=steps))
    expected = np.array([C_N_M + steps(t)[0] for t in log.t[:-1]])
    np.testing.assert_allclose(log.tau_applied[:-1, 0], expected, rtol=0, atol=1e-15)
    assert log.meta["hardware"]["torque_perturbation"]["kind"] == "random_steps"


# ------------------------------------------------------------------ encoders
def test_encoder_levels_behind_a_gear(arai):
    counts, gear = 1024, 50.0
    hw = uos.Hardware(encoders={"joint1": uos.Encoder(counts, gear_ratio=gear), "joint2": uos.Encoder(4096)})
    run = HardwareRun(hw, arai, DT_S, None, None)
    rng = np.random.default_rng(0)
    for _ in range(50):
        ang = rng.uniform(-3, 3, 2)
        q_m, v_m = run.measure(arai.configuration(ang), np.zeros(2))
        for k, step in enumerate((2 * np.pi / (counts * gear), 2 * np.pi / 4096)):
            level = q_m[k] / step
            assert level == pytest.approx(round(level), abs=1e-6)
            assert abs(q_m[k] - ang[k]) <= step / 2 * (1 + 1e-12)


def test_filtered_velocity_is_the_discrete_first_order_filter(arai):
    """q = A sin(w t) sampled every dt: the backward difference through y_k = y_{k-1} + a (d_k - y_{k-1}),
    a = 1 - exp(-dt/Tf), has the transfer function H(z) = a / (1 - (1 - a) z^-1) (1 - z^-1) / dt; after the
    transient the estimate is A |H| sin(w t + arg H), an attenuation and a delay of about atan(w Tf) / w.
    """
    Tf, A, w = 0.01, 0.2, 2 * np.pi * 3.0
    hw = uos.Hardware(encoders=uos.Encoder(velocity="filtered", filter_time_constant_s=Tf))
    run = HardwareRun(hw, arai, DT_S, None, None)
    t = np.arange(2000) * DT_S
    est = np.array([run.measure(arai.configuration(np.array([A * np.sin(w * s), 0.0])),
                                np.array([A * w * np.cos(w * s), 0.0]))[1][0] for s in t])
    a = -np.expm1(-DT_S / Tf)
    z = np.exp(1j * w * DT_S)
    H = a / (1 - (1 - a) / z) * (1 - 1 / z) / DT_S
    expected = A * np.abs(H) * np.sin(w * t + np.angle(H))
    np.testing.assert_allclose(est[1000:], expected[1000:], rtol=0, atol=1e-9 * A * w)
    # the delay: the difference's dt/2 plus the filter's atan(w Tf)/w less dt/2 (it takes the current difference)
    delay = (np.pi / 2 - np.angle(H)) / w
    assert np.abs(H) / w < 1 and delay == pytest.approx(np.arctan(w * Tf) / w, rel=0.01)
    assert est[0] == A * w  # the first sample: the exact velocity


def test_difference_velocity_of_a_ramp(arai):
    hw = uos.Hardware(encoders=uos.Encoder(velocity="difference"))
    run = HardwareRun(hw, arai, DT_S, None, None)
    out = [run.measure(arai.configuration(np.array([0.3 * k * DT_S, -0.1 * k * DT_S])), np.zeros(2))[1]
           for k in range(5)]
    np.testing.assert_allclose(out[1:], [[0.3, -0.1]] * 4, rtol=1e-12)


# ------------------------------------------------------------------ delays
def test_measurement_delay_in_whole_periods(arai):
    run = HardwareRun(uos.Hardware(measurement_delay_periods=3), arai, DT_S, None, None)
    seen = [run.measure(np.array([k, 0.0]), np.array([0.0, k]))[0][0] for k in range(8)]
    assert seen == [0, 0, 0, 0, 1, 2, 3, 4]


def test_command_delay_is_the_delayed_supervisor(arai, q_start):
    counted = uos.simulate(arai, _Constant(arai, counting=True), q_start, None, 0.02, DT_S,
                           brakes=uos.Brakes(engaged=True), hardware=uos.Hardware(command_delay_periods=3))
    np.testing.assert_array_equal(counted.tau_applied[:-1, 0], [0, 0, 0] + list(range(1, len(counted) - 3)))
    ref = uos.Step([0.05])
    a = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.3, reference=ref,
                     hardware=uos.Hardware(command_delay_periods=2))
    sup = uos.TrackingSupervisor(cartesian_controller(arai, ["y"]), ref)
    b = uos.simulate(arai, DelayedSupervisor(sup, 2), q_start, None, 0.3)
    np.testing.assert_array_equal(a.q, b.q)


# ------------------------------------------------------------------ defaults off, plant, checks
def test_ideal_hardware_reproduces_the_run_without_hardware_bitwise(arai, q_start):
    def run(hw):
        return uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                            sensor=uos.Sensor(counts_per_rev=2**14), hardware=hw)

    base = run(None)
    for hw in (uos.Hardware(), uos.Hardware(motors={"joint1": uos.Motor()}, encoders=[uos.Encoder()] * 2)):
        log = run(hw)
        for name in ("q", "v", "tau", "error"):
            np.testing.assert_array_equal(getattr(log, name), getattr(base, name))
        assert log.meta["hardware"]["ideal"] is True and log.tau_applied.shape == (0, 1)  # recorded, not run
    # through the hardware's path with nothing that acts: the same numbers
    log = run(uos.Hardware(motors=uos.Motor(torque_limit_N_m=1e9)))
    np.testing.assert_array_equal(log.q, base.q)
    np.testing.assert_array_equal(log.tau_applied[:-1], base.tau[:-1])


def test_reflected_inertia_enters_the_plant_mass_matrix(arai):
    hw = uos.Hardware(motors=uos.Motor(gear_ratio=100.0, rotor_inertia_kg_m2=3e-6))
    plant = hw.plant_robot(arai)
    q = arai.configuration(np.array([0.3, -0.7]))
    dM = plant.terms(q, np.zeros(2)).M - arai.terms(q, np.zeros(2)).M
    np.testing.assert_allclose(dM, np.diag([100.0**2 * 3e-6, 0.0]), rtol=0, atol=1e-12)
    assert hw.plant_robot(plant) is not plant and uos.Hardware().plant_robot(arai) is arai
    np.testing.assert_allclose(hw.reflected_inertia(arai), [0.03, 0.0], rtol=1e-12)


def test_log_keeps_tau_applied_through_save_and_load(rigid, tmp_path):
    log = _lag_run(rigid, 4, duration=0.02)
    back = uos.SimulationLog.load(log.save_npz(tmp_path / "hw.npz"))
    np.testing.assert_array_equal(back.tau_applied, log.tau_applied)
    assert back.meta["hardware"]["motors"]["joint1"]["time_constant_s"] == T_S
    assert "tau_applied_joint1" in log.save_csv(tmp_path / "hw.csv").read_text().splitlines()[1]


@pytest.mark.parametrize("make,field", [
    (lambda: uos.Motor(time_constant_s=-1.0), "Motor.time_constant_s"),
    (lambda: uos.Motor(gear_ratio=0.0), "Motor.gear_ratio"),
    (lambda: uos.Encoder(counts_per_rev=0), "Encoder.counts_per_rev"),
    (lambda: uos.Encoder(velocity="filtered"), "Encoder.filter_time_constant_s"),
    (lambda: uos.Encoder(velocity="observer"), "Encoder.filter_time_constant_s"),
    (lambda: uos.Encoder(velocity="kalman"), "Encoder.velocity"),
    (lambda: uos.Hardware(command_delay_periods=1.5), "Hardware.command_delay_periods"),
    (lambda: uos.Hardware(motors="fast"), "Hardware.motors"),
    (lambda: uos.Hardware(coupling=[[1.0, 2.0]]), "Hardware.coupling"),
    (lambda: uos.Hardware(coupling=[[1.0, np.nan], [0.0, 1.0]]), "Hardware.coupling"),
    (lambda: uos.RandomSteps(-1.0, 0.1, 1), "RandomSteps.size_N_m"),
    (lambda: uos.BandLimitedNoise(0.1, 0.0, 1), "BandLimitedNoise.bandwidth_Hz"),
    (lambda: uos.simulation.DelayLine(2, fill="last"), "fill"),
])
def test_bad_settings_name_the_field(make, field):
    with pytest.raises(uos.InvalidArgument) as e:
        make()
    assert e.value.field == field


def test_settings_that_do_not_fit_the_robot(arai, q_start):
    with pytest.raises(uos.InvalidArgument, match="joint9"):
        uos.Hardware(encoders={"joint9": uos.Encoder(16)}).encoders_for(arai)
    with pytest.raises(uos.InvalidArgument, match="one Motor per active joint"):
        uos.Hardware(motors=[uos.Motor(), uos.Motor()]).motors_for(arai)
    kw = dict(reference=uos.Step([0.05]))
    with pytest.raises(uos.InvalidArgument, match="quantize the angles twice"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.1, sensor=uos.Sensor(counts_per_rev=64),
                     hardware=uos.Hardware(encoders=uos.Encoder(64)), **kw)
    with pytest.raises(uos.InvalidArgument, match="n_joints = 1"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.1, **kw,
                     hardware=uos.Hardware(torque_perturbation=uos.RandomSteps(0.1, 0.1, n_joints=2)))
    plant = uos.PinocchioPlant(arai, 0.002)
    with pytest.raises(uos.InvalidArgument, match="engine's name"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.1, engine=plant,
                     hardware=uos.Hardware(motors=uos.Motor(time_constant_s=0.01)), **kw)


# ------------------------------------------------------------------ coupled rotors
class _Zero(Supervisor):
    def __init__(self, robot):
        self.robot, self.coords, self.active = robot, uos.Cartesian(robot), ("x", "y")

    def reset(self):
        pass

    def step(self, t, q, v, engaged):
        z = np.zeros(2)
        return StepOutput(np.zeros(self.robot.n_active), "operational", np.zeros(2), z, z, z)


def _coupled(planar3, coupling):
    return uos.Hardware(motors=[uos.Motor(rotor_inertia_kg_m2=j) for j in (2e-5, 3e-5)], coupling=coupling)


def test_coupled_rotors_conserve_the_cyclic_momentum(planar3):
    """A planar arm without friction or gravity in its plane, free and unforced: q1 is cyclic, so
    p1 = [(M(q) + A) v]_1 and the energy 1/2 v^T (M + A) v are conserved; A = T^T diag(J) T is the coupled rotors'
    inertia. Without A's off-diagonal part p1 would drift by 0.035 here.
    """
    r = planar3.copy(damping=np.zeros(planar3.nv))
    q0, v0 = r.configuration(np.array([0.2, -0.5, 0.7])), np.array([1.0, -2.0, 1.5])
    hw = _coupled(r, [[50.0, 0.0], [50.0, 80.0]])  # motor 2 at the base: it turns with joint 1 and joint 2
    A = hw.reflected_inertia_matrix(r)
    np.testing.assert_allclose(A[:2, :2], [[50**2 * 2e-5 + 50**2 * 3e-5, 50 * 80 * 3e-5], [50 * 80 * 3e-5,
                                                                                           80**2 * 3e-5]], rtol=1e-14)
    log = uos.simulate(r, _Zero(r), q0, v0, 1.0, DT_S, hardware=hw)
    assert log.meta["engine"] == "pinocchio, coupled rotors"
    M = [r.terms(q, np.zeros(3)).M + A for q in log.q]
    p1 = np.array([m[0] @ v for m, v in zip(M, log.v, strict=True)])
    energy = np.array([0.5 * v @ m @ v for m, v in zip(M, log.v, strict=True)])
    assert np.abs(log.v[-1] - v0).max() > 0.5  # it moved
    assert np.abs(p1 - p1[0]).max() < 1e-10 and np.abs(energy / energy[0] - 1).max() < 1e-10


def test_diagonal_coupling_is_the_gear_ratios_and_the_lock_keeps_free_momentum(planar3):
    r = planar3.copy(damping=np.zeros(planar3.nv))
    q0, v0 = r.configuration(np.array([0.2, -0.5, 0.7])), np.array([1.0, -2.0, 1.5])
    a = uos.simulate(r, _Zero(r), q0, v0, 0.1, DT_S, hardware=_coupled(r, [[50.0, 0.0], [0.0, 80.0]]))
    gears = uos.Hardware(motors=[uos.Motor(rotor_inertia_kg_m2=j, gear_ratio=g) for j, g in ((2e-5, 50.0),
                                                                                             (3e-5, 80.0))])
    b = uos.simulate(r, _Zero(r), q0, v0, 0.1, DT_S, hardware=gears)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.meta["engine"] == "pinocchio"  # a diagonal: Pinocchio's armature
    from underactuated_os.simulation.coupled_plant import CoupledRotorPlant

    hw = _coupled(r, [[50.0, 0.0], [50.0, 80.0]])
    plant = CoupledRotorPlant(hw.plant_robot(r), hw.coupled_inertia(r), DT_S, 4, r)
    plant.reset(q0, v0)
    plant.lock()
    M = r.terms(q0, np.zeros(3)).M + hw.reflected_inertia_matrix(r)
    _, v1 = plant.state()
    assert v1[2] == 0.0
    np.testing.assert_allclose((M @ v1)[:2], (M @ v0)[:2], rtol=1e-13)  # the free joints' momentum is kept
    with pytest.raises(uos.InvalidArgument, match="gear ratios must stay 1"):
        uos.Hardware(motors=uos.Motor(gear_ratio=2.0, rotor_inertia_kg_m2=1e-5), coupling=np.eye(2)
                     ).reflected_inertia_matrix(r)
    with pytest.raises(uos.InvalidArgument, match="'pinocchio' engine only"):
        uos.simulate(r, _Zero(r), q0, v0, 0.01, DT_S, hardware=hw, engine="mujoco")


def test_mujoco_engine_runs_the_same_hardware(arai, q_start):
    """The hardware sits outside the engines: MuJoCo (its rotor armature from the plant copy, the same holds) gives
    the Pinocchio engine's run to round-off.
    """
    pytest.importorskip("mujoco")
    hw = uos.Hardware(motors=uos.Motor(time_constant_s=0.005, gear_ratio=50, rotor_inertia_kg_m2=2e-5,
                                       noise_std_N_m=0.05), encoders=uos.Encoder(2**12, gear_ratio=50),
                      measurement_delay_periods=1)
    logs = [uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                         engine=e, hardware=hw) for e in ("pinocchio", "mujoco")]
    assert logs[1].meta["engine"] == "mujoco" and logs[1].meta["hardware"]["holds_per_period"] == 4
    np.testing.assert_allclose(logs[1].q, logs[0].q, rtol=0, atol=1e-12)


def test_observer_velocity_is_its_closed_form_and_follows_a_ramp(arai):
    """The tracking observer x_k = F x_{k-1} + G m_k (x = [theta, omega], m the reading): F = [[1 - a, (1 - a) dt],
    [-b/dt, 1 - b]], G = [a, b/dt] with a = 1 - p^2, b = (1 - p)^2 has a double pole at p = exp(-dt/T); on a
    sinusoid its estimate is e2^T (I - F/z)^-1 G times the reading, and it follows a ramp without steady error.
    """
    T, A, w = 0.01, 0.2, 2 * np.pi * 3.0
    hw = uos.Hardware(encoders=uos.Encoder(velocity="observer", filter_time_constant_s=T))
    p = np.exp(-DT_S / T)
    a, b = 1 - p**2, (1 - p) ** 2
    F = np.array([[1 - a, (1 - a) * DT_S], [-b / DT_S, 1 - b]])
    np.testing.assert_allclose(np.linalg.eigvals(F), [p, p], rtol=0, atol=1e-6)  # a double pole (sqrt of eps)
    run = HardwareRun(hw, arai, DT_S, None, None)
    t = np.arange(2000) * DT_S
    est = np.array([run.measure(arai.configuration(np.array([A * np.sin(w * s), 0.0])),
                                np.array([A * w * np.cos(w * s), 0.0]))[1][0] for s in t])
    z = np.exp(1j * w * DT_S)
    H = (np.linalg.solve(np.eye(2) - F / z, np.array([a, b / DT_S])))[1]
    np.testing.assert_allclose(est[1000:], A * np.abs(H) * np.sin(w * t[1000:] + np.angle(H)), rtol=0,
                               atol=1e-9 * A * w)
    ramp = HardwareRun(hw, arai, DT_S, None, None)
    out = [ramp.measure(arai.configuration(np.array([0.3 * s, 0.0])), np.zeros(2))[1][0] for s in t[:400]]
    assert out[0] == 0.0 and abs(out[-1] - 0.3) < 1e-12  # started at 0 rad/s (the exact velocity), then converged
