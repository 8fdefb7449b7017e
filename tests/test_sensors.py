"""The sensor model (simulation/sensors.py): quantized, noisy encoders, reproducible by seed."""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import cartesian_controller

import underactuated_os as uos


def test_sensor_quantization_and_noise_reproducible(arai, q_start):
    sensor = uos.Sensor(counts_per_rev=2**16, position_noise_std=1e-5, seed=3)
    runs = [uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]),
                         sensor=sensor) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    ideal = uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.5, reference=uos.Step([0.05]))
    assert np.abs(runs[0].tau - ideal.tau).max() > 1e-6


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
