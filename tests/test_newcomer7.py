"""What a newcomer trying the hardware side hit (session 7): each test failed before its fix. A motor's own torque
limit clipped without a word; a Hardware judged ideal left no trace in the log; a log did not say its gravity or
friction levels; a robustness axis whose only size is 0 crashed the figure; a sidecar's zero friction smoothing
failed far from the file, and its error listed half the keys; the compiled engine's fix did not remove the
breakaway friction.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import underactuated_os as uos


@pytest.fixture(scope="module")
def step_case():
    r = uos.load_robot("arai2dof")
    c = uos.Cartesian(r, axes="xy")
    ctrl = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    q0 = uos.inverse_kinematics(c, [0.4, 0.0], np.array([-0.84, 1.68]))
    return r, ctrl, q0


def test_a_motor_limit_that_clips_is_counted(step_case):
    r, ctrl, q0 = step_case
    log = uos.simulate(r, ctrl, q0, duration=0.5, reference=uos.Step([0.05]),
                       hardware=uos.Hardware(motors=uos.Motor(torque_limit_N_m=1.0)))
    hw = log.meta["hardware"]
    assert hw["motors"]["joint1"]["torque_limit_N_m"] == 1.0 and not hw["ideal"]
    clipped = int(np.count_nonzero(np.abs(log.tau[:-1, 0]) > 1.0))  # the command beyond the motor's limit
    assert hw["motor_limit_saturated_holds"] == [clipped] and clipped > 200
    assert np.nanmax(np.abs(log.tau_applied)) == 1.0
    loose = uos.simulate(r, ctrl, q0, duration=0.5, reference=uos.Step([0.05]),
                         hardware=uos.Hardware(motors=uos.Motor(torque_limit_N_m=1e3)))
    assert loose.meta["hardware"]["motor_limit_saturated_holds"] == [0]


def test_an_ideal_hardware_is_recorded_as_such(step_case):
    r, ctrl, q0 = step_case
    hw = uos.Hardware(motors=uos.Motor(gear_ratio=100), encoders=uos.Encoder(gear_ratio=100))
    log = uos.simulate(r, ctrl, q0, duration=0.1, reference=uos.Step([0.05]), hardware=hw)
    bare = uos.simulate(r, ctrl, q0, duration=0.1, reference=uos.Step([0.05]))
    assert log.meta["hardware"]["ideal"] is True and log.meta["hardware"]["motors"]["joint1"]["gear_ratio"] == 100
    np.testing.assert_array_equal(log.q, bare.q)  # the run is the run without hardware, bit for bit
    assert "hardware" not in bare.meta


def test_the_log_says_its_gravity_and_friction_levels(step_case):
    _, _, q0 = step_case
    r = uos.load_robot("arai2dof", gravity=[0.0, -1.62, 0.0], friction={"joint1": 0.3},
                       static_friction={"joint1": 0.4}, stribeck_velocity={"joint1": 0.02})
    c = uos.Cartesian(r, axes="xy")
    ctrl = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    log = uos.simulate(r, ctrl, q0, duration=0.1, reference=uos.Step([0.05]))
    assert log.meta["gravity_m_s2"] == [0.0, -1.62, 0.0]
    assert log.meta["dry_friction"] == {"joint1": {"coulomb_N_m": 0.3, "static_N_m": 0.4, "stribeck_rad_s": 0.02}}


def test_a_robustness_axis_of_size_zero_only_writes_its_figure(tmp_path):
    out = tmp_path / "r"
    run = subprocess.run([sys.executable, "-m", "underactuated_os", "robustness", "arai2dof", "--axes", "torque_noise",
                          "--size", "torque_noise=0", "--n", "1", "--workers", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (out / "robustness.png").stat().st_size > 10_000 and "unexpected error" not in run.stderr


def test_a_sidecar_zero_smoothing_is_refused_at_the_file(tmp_path):
    src = uos.load_robot("arai2dof").urdf_path
    p = tmp_path / "arm.urdf"
    p.write_text(open(src).read())
    (tmp_path / "arm.toml").write_text('passive = ["joint2"]\n[friction]\njoint1 = 0.1\n[friction_smoothing]\n'
                                       'joint1 = 0\n')
    with pytest.raises(uos.SpecError, match=r"friction_smoothing.joint1 = 0 must be > 0") as e:
        uos.load_robot(p)
    for key in ("[friction]", "[static_friction]", "[stribeck_velocity]", "[friction_smoothing]", "gravity"):
        assert key in str(e.value)  # the fix lists every key the file may hold


def test_the_compiled_engines_fix_names_the_breakaway_too(step_case):
    _, _, q0 = step_case
    r = uos.load_robot("arai2dof", friction={"joint1": 0.1}, static_friction={"joint1": 0.2})
    c = uos.Cartesian(r, axes="xy")
    ctrl = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    with pytest.raises(uos.UnderactuatedError, match="friction=0, static_friction=0"):
        uos.simulate(r, ctrl, q0, duration=0.1, reference=uos.Step([0.05]), engine="compiled")
    bare = uos.load_robot("arai2dof", friction=0, static_friction=0)  # what it says removes the dry friction
    assert bare.dry_friction is None


def test_a_perturbation_that_turns_nan_midway_is_named_with_its_time(step_case):
    r, ctrl, q0 = step_case
    hw = uos.Hardware(torque_perturbation=lambda t: np.array([np.nan if t > 0.1 else 0.0]))
    with pytest.raises(uos.InvalidArgument, match=r"Hardware.torque_perturbation.*f\(0\.102\)"):
        uos.simulate(r, ctrl, q0, duration=0.3, reference=uos.Step([0.05]), hardware=hw)


def test_a_diverging_run_names_the_disturbance_before_the_gains(step_case):
    r, ctrl, q0 = step_case
    with pytest.raises(uos.SimulationError) as e:
        uos.simulate(r, ctrl, q0, duration=0.3, reference=uos.Step([0.05]),
                     disturbance=uos.Wrench("tip", force_N=[0.0, 1e12, 0.0]))
    text = str(e.value)
    assert "Fix: check the disturbance: they act on the plant beside the controller's torque" in text
    assert "(error.log)" not in text


def test_errors_name_the_field_at_fault():
    f = uos.DryFriction.from_levels(2, coulomb=0.1, static=0.2)
    with pytest.raises(uos.InvalidArgument, match=r"^stribeck_velocity = 0.05 is invalid"):
        uos.load_robot("arai2dof", friction=f, stribeck_velocity=0.05)
    with pytest.raises(uos.InvalidArgument, match=r"^gravity = .* is beyond 10000 m/s\^2"):
        uos.load_robot("arai2dof", gravity=[1e308, 0.0, 0.0])
    assert uos.load_robot("arai2dof", gravity=[0.0, 0.0, -1e3]).model.gravity.linear[2] == -1e3  # 100 g is taken
    with pytest.raises(uos.InvalidArgument, match=r"^Encoder.counts_per_rev = .*\(2\^53"):
        uos.Encoder(counts_per_rev=10**400)
    with pytest.raises(uos.InvalidArgument, match=r"^Encoder.gear_ratio = 1e\+308 is invalid"):
        uos.Encoder(counts_per_rev=10**10, gear_ratio=1e308)
    with pytest.raises(uos.InvalidArgument, match=r"^Motor.gear_ratio = 1e\+200 is invalid.*overflows"):
        uos.Motor(gear_ratio=1e200, rotor_inertia_kg_m2=1.0)
    assert uos.Encoder(counts_per_rev=4000, gear_ratio=100).counts_per_joint_rev() == 4e5


def test_simulates_advice_line_points_to_the_same_passive_joints(tmp_path):
    run = subprocess.run([sys.executable, "-m", "underactuated_os", "simulate", "arai2dof", "--duration", "0.2",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "see `uos advise arai2dof --passive joint2`" in run.stdout


@pytest.mark.parametrize(("size", "message"), [
    ("torque_noise=", "--size 'torque_noise=' gives no size"),
    ("mass=0.1", "--size gives sizes for ['mass'], which --axes ['torque_noise'] does not run"),
])
def test_robustness_refuses_a_size_it_would_not_use(tmp_path, capsys, size, message):
    from underactuated_os.cli.main import main

    code = main(["robustness", "arai2dof", "--axes", "torque_noise", "--size", size, "--n", "1", "--workers", "1",
                 "--out", str(tmp_path)])
    assert code == 2 and message in capsys.readouterr().err


def test_the_cli_takes_a_stribeck_velocity_and_refuses_a_joint_given_twice(capsys):
    from underactuated_os.cli.main import main

    assert main(["info", "arai2dof", "--friction", "joint1=0.1", "--static-friction", "joint1=0.2",
                 "--stribeck-velocity", "joint1=0.01"]) == 0
    out = capsys.readouterr().out.splitlines()
    table = out[next(i for i, line in enumerate(out) if "dry friction:" in line) + 1]
    assert table.split() == ["joint1", "0.1", "0.2", "0.01", "0.01"]  # Coulomb, static, Stribeck, smoothing
    assert main(["info", "arai2dof", "--friction", "joint1=0.1", "joint1=0.2"]) == 2
    assert "it gives joint1 twice" in capsys.readouterr().err


def test_an_encoder_time_constant_without_a_filter_is_refused():
    with pytest.raises(uos.InvalidArgument, match=r"^Encoder.filter_time_constant_s = 0.05 is invalid: the velocity "
                                                  r"estimate 'difference' has no filter"):
        uos.Encoder(counts_per_rev=4000, velocity="difference", filter_time_constant_s=0.05)
    assert uos.Encoder(counts_per_rev=4000, velocity="filtered", filter_time_constant_s=0.05).filter_time_constant_s
