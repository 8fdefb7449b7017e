"""The robustness campaign's hardware axes (studies/robustness/hardware_axes.py): the runs get a Hardware; the
quantization and delay axes give the numbers of their former Sensor / DelayedSupervisor implementations bit for bit;
the torque axes are seeded per run, reproducible, and act linearly at small sizes (the closed loop is linear near
its target).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.studies.robustness import (
    AXES,
    DEFAULT_SIZES,
    HARDWARE_AXES,
    SCENARIOS,
    DelayedSupervisor,
    Perturbation,
    PerturbationError,
    SerialExecutor,
    default_perturbations,
    robustness_campaign,
    run_hardware,
    run_scenario,
)
from underactuated_os.studies.robustness.runner import nominal_run

SHORT_STEP = dataclasses.replace(SCENARIOS["step"], duration_s=1.6, settle_s=1.2)
NEW_AXES = ("measurement_delay", "torque_noise", "torque_lag", "torque_steps", "torque_band_noise")


@pytest.fixture(scope="module")
def nominal(arai):
    return nominal_run(arai, SHORT_STEP)


def test_new_axes_are_in_the_campaign_with_their_units_and_sizes():
    units = {"measurement_delay": "samples", "torque_noise": "N m", "torque_lag": "s", "torque_steps": "N m",
             "torque_band_noise": "N m"}
    for a, unit in units.items():
        assert AXES[a].unit == unit and AXES[a].worse_when == "larger" and a in HARDWARE_AXES
        assert len(DEFAULT_SIZES[a]) == 5 and list(DEFAULT_SIZES[a]) == sorted(DEFAULT_SIZES[a])
    assert [a for a in NEW_AXES if AXES[a].random] == ["torque_noise", "torque_steps", "torque_band_noise"]
    assert {p.axis for p in default_perturbations()} >= set(NEW_AXES)
    with pytest.raises(PerturbationError, match="whole number"):
        Perturbation("measurement_delay", 1.5)
    with pytest.raises(PerturbationError, match=">= 0"):
        Perturbation("torque_lag", -0.01)


def test_each_axis_builds_its_hardware(arai):
    assert run_hardware(Perturbation("mass", 0.2), arai, 1) is None
    assert run_hardware(Perturbation("position_noise", 1e-4), arai, 1) is None
    hw = run_hardware(Perturbation("quantization", 4096), arai, 1)
    assert all(e.counts_per_rev == 4096 and e.velocity_estimate == "difference" for e in hw.encoders_for(arai))
    assert run_hardware(Perturbation("delay", 4), arai, 1).command_delay_periods == 4
    assert run_hardware(Perturbation("measurement_delay", 4), arai, 1).measurement_delay_periods == 4
    hw = run_hardware(Perturbation("torque_noise", 0.3), arai, 9)
    assert hw.motors_for(arai)[0].noise_std_N_m == 0.3 and hw.seed == 9
    assert run_hardware(Perturbation("torque_lag", 0.02), arai, 1).motors_for(arai)[0].time_constant_s == 0.02
    steps = run_hardware(Perturbation("torque_steps", 0.1), arai, 9).torque_perturbation
    assert isinstance(steps, uos.RandomSteps) and steps.size_N_m == 0.1 and steps.seed == 9
    noise = run_hardware(Perturbation("torque_band_noise", 0.1), arai, 9).torque_perturbation
    assert isinstance(noise, uos.BandLimitedNoise) and noise.std_N_m == 0.1 and noise.n_joints == arai.n_active


def test_quantization_axis_is_the_former_sensor_bitwise(arai, nominal):
    old, log_old = run_scenario(SHORT_STEP, arai.copy(), arai, sensor=uos.Sensor(counts_per_rev=256, seed=3),
                                nominal=nominal)
    new, log_new = run_scenario(SHORT_STEP, arai.copy(), arai, nominal=nominal,
                                hardware=run_hardware(Perturbation("quantization", 256), arai, 3))
    np.testing.assert_array_equal(log_new.q, log_old.q)
    assert {k: v for k, v in new.items() if k != "peak_torque_Nm"} == {k: v for k, v in old.items()
                                                                       if k != "peak_torque_Nm"}


def test_delay_axis_is_the_former_delayed_supervisor_bitwise(arai, nominal):
    rec, log = run_scenario(SHORT_STEP, arai.copy(), arai, delay=8, nominal=nominal)
    sup, q0 = SHORT_STEP.setup(arai.copy(), "nominal")
    old = uos.simulate(arai.copy(), DelayedSupervisor(sup, 8), q0, None, SHORT_STEP.duration_s,
                       SHORT_STEP.control_dt_s)
    np.testing.assert_array_equal(log.q, old.q)
    np.testing.assert_array_equal(log.tau_applied[:-1], old.tau[:-1])  # the old log held the delayed torque
    assert rec["final_error_m"] == SHORT_STEP.evaluate(old, nominal)["final_error_m"]


def test_torque_axes_act_linearly_at_small_sizes(arai, nominal):
    """Near its target the closed loop is linear, and a run's perturbation is its size times the same seeded
    profile: the deviation from the nominal run scales with the size (to the loop's nonlinearity, < 1 %).
    """
    for axis in ("torque_noise", "torque_steps", "torque_band_noise"):
        dev = [run_scenario(SHORT_STEP, arai.copy(), arai, nominal=nominal,
                            hardware=run_hardware(Perturbation(axis, s), arai, 5))[0]["deviation_m"]
               for s in (0.01, 0.1)]
        assert dev[1] / dev[0] == pytest.approx(10.0, rel=0.01), axis


def test_torque_lag_slows_the_loop(arai, nominal):
    recs = [run_scenario(SHORT_STEP, arai.copy(), arai, nominal=nominal,
                         hardware=run_hardware(Perturbation("torque_lag", T), arai, 0))[0] for T in (0.005, 0.02)]
    assert 0 < recs[0]["deviation_m"] < recs[1]["deviation_m"]
    assert recs[1]["peak_torque_Nm"] < recs[0]["peak_torque_Nm"] < nominal.metrics["peak_torque_Nm"]


def test_campaign_of_hardware_axes_is_seeded_per_run(arai):
    perts = [Perturbation("torque_noise", 0.3), Perturbation("measurement_delay", 4)]
    a = robustness_campaign(arai, SHORT_STEP, perts, 2, 11, SerialExecutor())
    assert [r["axis"] for r in a.records] == ["torque_noise", "torque_noise", "measurement_delay"]
    noise = [r for r in a.records if r["axis"] == "torque_noise"]
    assert noise[0]["deviation_m"] != noise[1]["deviation_m"]  # replicates draw their own noise
    b = robustness_campaign(arai, SHORT_STEP, perts[:1], 2, 11, SerialExecutor())
    assert json.dumps(b.records[:2], sort_keys=True) == json.dumps(a.records[:2], sort_keys=True)
    assert all(r["success"] for r in a.records)
