"""Bad numbers through the Python API (checks.py and every constructor and entry point that calls it): each is
refused with a typed InvalidArgument that names the field, the value and what it must be, never applied
silently (issue 15, items 1 and 7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.controllers import cartesian_controller

import underactuated_os as uos
from underactuated_os.checks import check_int, check_number, check_vector

NOT_FINITE = [math.nan, math.inf, -math.inf]
NOT_NUMBERS = ["1", None, [1.0, 2.0], True]


def _run(robot, q0, **kw):
    ctrl = cartesian_controller(robot, ["y"])
    args = {"duration": 0.02, "reference": uos.Step([0.0])}
    args.update(kw)
    return uos.simulate(robot, ctrl, q0, **args)


# ---------------------------------------------------------------------------------------------------- checks.py
@settings(max_examples=80, deadline=None)
@given(x=st.one_of(st.sampled_from(NOT_FINITE + NOT_NUMBERS), st.floats(max_value=-1e-300)))
def test_check_number_refuses_what_is_not_a_positive_finite_number(x):
    with pytest.raises(uos.InvalidArgument) as e:
        check_number("control_dt", x, low=0.0, low_open=True, unit="s", fix="Pass seconds.")
    assert e.value.field == "control_dt" and "control_dt = " in str(e.value) and "Pass seconds." in str(e.value)
    assert isinstance(e.value, ValueError)
    assert isinstance(e.value, TypeError) == (not isinstance(x, float))


@settings(max_examples=60, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False, min_value=0.0))
def test_check_number_accepts_the_domain(x):
    assert check_number("duration", x, low=0.0) == x


def test_check_int_and_vector():
    assert check_int("substeps", 4.0, low=1) == 4
    for bad in (0, 1.5, math.nan, "4"):
        with pytest.raises(uos.InvalidArgument, match="substeps"):
            check_int("substeps", bad, low=1)
    np.testing.assert_array_equal(check_vector("torque_limit", 2.0, (3,), broadcast=True), [2.0, 2.0, 2.0])
    with pytest.raises(uos.InvalidArgument, match=r"shape \(3,\)"):
        check_vector("com", [0.0, 0.0], (3,))
    with pytest.raises(uos.InvalidArgument, match="entry 1"):
        check_vector("com", [0.0, math.nan, 0.0], (3,))


# ---------------------------------------------------------------------------------------------------- simulate
@pytest.mark.parametrize("kw,field", [
    ({"torque_limit": -1.0}, "torque_limit"),  # used to apply a constant -1 N m
    ({"torque_limit": math.nan}, "torque_limit"),
    ({"torque_limit": 0.0}, "torque_limit"),
    ({"torque_limit": [1.0, 2.0]}, "torque_limit"),
    ({"control_dt": 0.0}, "control_dt"),
    ({"control_dt": math.nan}, "control_dt"),
    ({"duration": -1.0}, "duration"),
    ({"duration": math.inf}, "duration"),
    ({"substeps": 0}, "substeps"),
    ({"substeps": 2.5}, "substeps"),
    ({"policy": "pray"}, "policy"),
    ({"switch_to": ["x"]}, "switch_to"),  # without the 'switch' policy it used to be ignored
])
def test_simulate_settings_refused(arai, q_start, kw, field):
    with pytest.raises(uos.InvalidArgument) as e:
        _run(arai, q_start, **kw)
    assert e.value.field == field


@pytest.mark.parametrize("dt,duration,suggested", [(0.3, 1.0, "duration=0.9 or 1.2"), (2.0, 1.0, "duration=0 or 2")])
def test_duration_must_be_whole_periods(arai, q_start, dt, duration, suggested):
    """control_dt=0.3 with duration=1.0 used to stop at 0.9 s with meta saying 1.0 (2.0: one sample)."""
    with pytest.raises(uos.InvalidArgument, match=suggested) as e:
        _run(arai, q_start, control_dt=dt, duration=duration)
    assert e.value.field == "duration" and e.value.value == duration


def test_whole_periods_still_run(arai, q_start):
    log = _run(arai, q_start, control_dt=0.25, duration=1.0)
    assert log.t[-1] == pytest.approx(1.0) and len(log.t) == 5 and log.meta["duration_s"] == 1.0


def test_state_arguments_refused(arai, q_start):
    with pytest.raises(uos.InvalidArgument, match="q0"):
        _run(arai, np.array([np.nan, 0.0]))
    with pytest.raises(uos.InvalidArgument, match="v0"):
        _run(arai, q_start, v0=[0.0, np.inf])


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(["release_at", "engage_at", "release_delay", "engage_delay"]),
       value=st.one_of(st.sampled_from(NOT_FINITE + ["0.1"]), st.floats(max_value=-1e-9, allow_infinity=False)))
def test_brakes_refused(name, value):
    """Brakes(release_at=nan) used to be accepted and never release."""
    with pytest.raises(uos.InvalidArgument) as e:
        uos.Brakes(**{name: value})
    assert e.value.field == f"Brakes.{name}"


@pytest.mark.parametrize("kw,field", [
    ({"counts_per_rev": 0}, "Sensor.counts_per_rev"),  # used to be a ZeroDivisionError
    ({"counts_per_rev": 100.5}, "Sensor.counts_per_rev"),
    ({"position_noise_std": -1.0}, "Sensor.position_noise_std"),  # used to be numpy's "scale < 0"
    ({"velocity_noise_std": math.nan}, "Sensor.velocity_noise_std"),
    ({"seed": -1}, "Sensor.seed"),
])
def test_sensor_refused(kw, field):
    with pytest.raises(uos.InvalidArgument) as e:
        uos.Sensor(**kw)
    assert e.value.field == field


# ---------------------------------------------------------------------------------------------------- constructors
@pytest.mark.parametrize("kw,field", [
    ({"kinematic_threshold": math.nan}, "kinematic_threshold"),
    ({"kinematic_threshold": -1e-3}, "kinematic_threshold"),
    ({"singularity_threshold": 1.0}, "singularity_threshold"),
    ({"singularity_threshold": math.nan}, "singularity_threshold"),
    ({"dt": 0.0}, "dt"),
    ({"gains": 10.0}, "gains"),
])
def test_controller_refused(arai, kw, field):
    with pytest.raises(uos.InvalidArgument) as e:
        uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], **kw)
    assert e.value.field == field


@pytest.mark.parametrize("make,field", [
    (lambda: uos.PIDGains(kp=-1.0), "PIDGains.kp"),
    (lambda: uos.PIDGains(kv=math.nan), "PIDGains.kv"),
    (lambda: uos.PIDGains.triple_pole(math.nan), "omega"),
    (lambda: uos.PIDGains.double_pole(-3.0), "omega"),
    (lambda: uos.Ramp([0.0], 0.1, math.nan), "rise_time"),
    (lambda: uos.Ramp([0.0], 0.1, 1.0, t0=math.inf), "t0"),
    (lambda: uos.MinimumJerk([0.0], [1.0], 0.0), "duration"),
    (lambda: uos.MinimumJerk([0.0], [1.0, 2.0], 1.0), "goal"),
    (lambda: uos.Step([math.nan]), "target"),
    (lambda: uos.Payload(math.nan), "Payload.mass"),
    (lambda: uos.Payload(-0.5), "Payload.mass"),
    (lambda: uos.Payload(1e308), "Payload.mass"),
    (lambda: uos.Payload(0.5, com=(0.0, math.nan, 0.0)), "Payload.com"),  # used to be accepted
    (lambda: uos.Payload(0.5, inertia=np.eye(2)), "Payload.inertia"),
    (lambda: uos.Payload(0.5, frame=3), "Payload.frame"),
])
def test_constructors_refused(make, field):
    with pytest.raises(uos.InvalidArgument) as e:
        make()
    assert e.value.field == field
    assert f"{field} = " in str(e.value)


def test_tracking_supervisor_refused(arai):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    for kw, field in (({"policy": "switch"}, "switch_to"), ({"policy": "switch", "switch_to": ["y"]}, "switch_to"),
                      ({"hysteresis": 1.0}, "hysteresis"), ({"guard_s": -1.0}, "guard_s")):
        with pytest.raises(uos.InvalidArgument) as e:
            uos.TrackingSupervisor(ctrl, uos.Step([0.0]), **kw)
        assert e.value.field == field


# ---------------------------------------------------------------------------------------------------- Robot
def test_dynamics_inputs_refused(arai, q_start):
    """terms(v=1e200) and forward_dynamics(u=NaN) used to be accepted (an overflowed bias, NaN accelerations)."""
    with pytest.raises(uos.InvalidArgument, match="overflows"):
        arai.terms(q_start, np.array([1e200, 0.0]))
    with pytest.raises(uos.InvalidArgument) as e:
        arai.forward_dynamics(q_start, np.zeros(2), np.array([np.nan, 0.0]))
    assert e.value.field == "u"
    with pytest.raises(uos.InvalidArgument, match="shape"):
        arai.forward_dynamics(q_start, np.zeros(3), np.zeros(2))
    with pytest.raises(uos.InvalidArgument) as e:
        arai.inverse_dynamics(q_start, np.zeros(2), np.array([0.0, np.inf]))
    assert e.value.field == "a"
    with pytest.raises(uos.InvalidArgument, match="angles"):
        arai.configuration([0.1, np.nan])


def test_dynamics_unchanged_on_good_input(arai, q_start):
    """The checked paths give what Pinocchio gives (RNEA inverts ABA)."""
    v, u = np.array([0.3, -0.2]), np.array([1.0, 0.5])
    a = arai.forward_dynamics(q_start, v, u)
    np.testing.assert_allclose(arai.inverse_dynamics(q_start, v, a), u, atol=1e-12)
    np.testing.assert_array_equal(a, arai.forward_dynamics(q_start, v, u, check=False))


@pytest.mark.parametrize("kw,field", [({"mass_scale": -1.0}, "mass_scale"), ({"inertia_scale": 0.0}, "inertia_scale"),
                                      ({"com_scale": math.nan}, "com_scale"), ({"armature_scale": -1.0},
                                                                               "armature_scale"),
                                      ({"damping": [-1.0, 0.0]}, "damping")])
def test_perturbed_refused(arai, kw, field):
    with pytest.raises(uos.InvalidArgument) as e:
        arai.perturbed(**kw)
    assert e.value.field == field


def test_payload_through_loaders(arai):
    with pytest.raises(uos.InvalidArgumentType, match="payload"):
        uos.load_robot("arai2dof", payload=5)
    with pytest.raises(uos.InvalidArgumentType, match="payload"):
        arai.with_payload(["not a payload"])
    with pytest.raises(uos.InvalidArgument, match="armature"):
        uos.load_robot("arai2dof", armature={"joint1": -1.0})


@pytest.mark.parametrize("kw,field", [({"n": 1}, "n"), ({"plane": "diagonal"}, "plane"),
                                      ({"lengths": -1.0}, "lengths"), ({"masses": math.nan}, "masses")])
def test_planar_chain_refused(tmp_path, kw, field):
    args = {"n": 3, **kw}
    with pytest.raises(uos.InvalidArgument) as e:
        uos.write_planar_chain(tmp_path / "c.urdf", **args)
    assert e.value.field == field
