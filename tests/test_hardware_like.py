"""The hardware-like runs and their error budget (studies/paper/hardware_like.py, budget.py): the assumptions turn
into the stated plant friction, encoders, motors and brake delays; the measured error is the one the quantized
readings give (recomputed here from the true angles through the encoder's rounding), the true one is the forward
kinematics' of the true angles. (The main job's budget in summary.json, beside the paper's numbers, is checked on
tests/test_paper.py's reproduction.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from underactuated_os.coordinates import Cartesian
from underactuated_os.exceptions import InvalidArgument
from underactuated_os.studies.paper.budget import run_hardware_like
from underactuated_os.studies.paper.hardware_like import ASSUMPTIONS, EFFECTS, HardwareAssumptions


def test_no_effect_is_the_ideal_run(arai):
    run = ASSUMPTIONS.effects(arai, ())
    assert run.friction is None and run.hardware.is_ideal(arai)
    assert run.brake_release_delay_s == 0.0 == run.brake_engage_delay_s
    assert run.plant(arai) is arai


def test_effects_give_the_stated_hardware(arai):
    a = HardwareAssumptions()
    run = a.effects(arai, EFFECTS)
    enc = run.hardware.encoders_for(arai)
    assert enc[0].counts_per_joint_rev() == a.motor_encoder_counts_per_rev * a.harmonic_drive_ratio == 400_000
    assert enc[1].counts_per_joint_rev() == a.joint2_encoder_counts_per_rev == 16384
    assert a.resolution_rad() == pytest.approx((2 * math.pi / 4e5, 2 * math.pi / 16384), rel=1e-15)
    np.testing.assert_array_equal(run.friction.coulomb_N_m, [a.active_coulomb_N_m, a.passive_coulomb_N_m])
    np.testing.assert_array_equal(run.friction.static_N_m, [a.active_static_N_m, a.passive_static_N_m])
    np.testing.assert_array_equal(run.friction.stribeck_rad_s, [a.active_stribeck_rad_s, 0.0])  # joint 1's only
    (motor,) = run.hardware.motors_for(arai)
    assert motor.noise_std_N_m == a.torque_noise_std_N_m and motor.time_constant_s == a.torque_time_constant_s
    assert run.brake_release_delay_s == a.brake_release_delay_s and run.plant(arai).dry_friction == run.friction
    only = a.effects(arai, ("torque_noise",))
    assert only.friction is None and only.hardware.motors_for(arai)[0].time_constant_s == 0.0
    assert all(e.ideal for e in only.hardware.encoders_for(arai))
    with pytest.raises(InvalidArgument, match="effects"):
        a.effects(arai, ("backlash",))


def test_assumptions_are_plausible_and_documented():
    a = ASSUMPTIONS
    assert a.active_static_N_m >= a.active_coulomb_N_m > 0 and a.passive_static_N_m >= a.passive_coulomb_N_m > 0
    assert 0.01 <= a.brake_release_delay_s <= 0.03 and 0.01 <= a.brake_engage_delay_s <= 0.03
    doc = HardwareAssumptions.__doc__
    for name in a.to_json():
        assert f"{name}:" in doc, name  # every assumption has its reason


def test_measured_error_is_the_encoders_reading(arai):
    """Encoders alone on Fig. 6(b): every logged error is x_d - x(round(q / step) * step) of the true angles, and
    the true steady error is x_d - x(q) over the last second.
    """
    numbers, log = run_hardware_like("fig6b", ("encoders",), model=arai)
    steps = np.array(ASSUMPTIONS.resolution_rad())
    coords = Cartesian(arai, axes="xy")
    x_meas = np.array([coords.value(np.round(q / steps) * steps)[0] for q in log.q])
    np.testing.assert_allclose(log.error[:, 0], log.x_des[:, 0] - x_meas, rtol=0, atol=1e-12)
    window = log.t >= log.t[-1] - 1.0 - 1e-12
    true = np.abs(log.x_des[window, 0] - np.array([coords.value(q)[0] for q in log.q[window]])).max()
    assert numbers["true_m"] == pytest.approx(true, rel=1e-12)
    assert numbers["measured_m"] == pytest.approx(np.abs(log.error[window, 0]).max(), rel=1e-12)
    # quantization: the measured steady error is of the order of joint 2's cell at the tip, far above the ideal
    cell_m = steps[1] * 0.3
    assert 0.05 * cell_m < numbers["measured_m"] < 3 * cell_m
