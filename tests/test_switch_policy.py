"""The 'switch' singularity policy's hysteresis and guard (controllers/supervisor.py, controllers/prediction.py) and
its consistency with the point-to-point supervisor (issue 15, item 4).

The case of the issue: the paper's arm tracks y up at 0.6 m/s with no torque limit, crossing the y-active singular
set. Without the guard the policy switched to x, switched back to y a few milliseconds later (y's measure was over
twice the threshold again), drove the arm back into y's singular set, diverged and logged |tau| ~ 1e14 N m before a
SimulationError; the 'brake' policy finishes the same run.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import START

import underactuated_os as uos
from underactuated_os.studies.paper.experiments import ELBOW_GUESS

THRESHOLD = 1e-2  # the controller's default singularity threshold


def _issue_run(arai, policy="switch", supervisor_kw=None, coords=None, switch_to=("x",)):
    c = coords if coords is not None else uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(uos.Cartesian(arai), START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, c, ["y"], uos.PIDGains.triple_pole(10.0))
    ref = uos.Ramp([0.0], 0.6, 0.8, fall=False)  # y up at 0.6 m/s: the y-active singular set near 0.21 s
    if supervisor_kw is None:
        return uos.simulate(arai, ctrl, q0, None, 2.5, reference=ref, policy=policy,
                            switch_to=list(switch_to) if policy == "switch" else None, torque_limit=np.inf)
    sup = uos.TrackingSupervisor(ctrl, ref, policy=policy, switch_to=list(switch_to), **supervisor_kw)
    return uos.simulate(arai, sup, q0, None, 2.5, torque_limit=np.inf)


def test_without_the_guard_the_issue_case_diverges(arai):
    """guard_s=0 is the policy as it was (hysteresis only): it switches back within 5 ms and diverges (the
    simulator's energy guard now stops it when the torque has reached ~1e6 N m, before the state is non-finite)."""
    with pytest.raises(uos.SimulationError, match="diverged") as e:
        _issue_run(arai, supervisor_kw={"guard_s": 0.0})
    log = e.value.log
    switch, back = log.events_of("switch")[0], log.events_of("switch_back")[0]
    assert back["t"] - switch["t"] < 0.006
    assert np.nanmax(np.abs(log.tau)) > 1e5


def test_the_guard_finishes_the_issue_case(arai):
    log = _issue_run(arai)
    assert log.t[-1] == pytest.approx(2.5)
    assert np.isfinite(log.q).all() and np.abs(log.tau).max() < 1e4  # it was 1.6e14 N m without the guard
    kinds = [e["kind"] for e in log.events if e["kind"] in ("singularity", "switch", "switch_back", "fallback")]
    assert kinds[:2] == ["singularity", "switch"]
    # the second crossing: x is singular too by then, no regular set: the fallback to the brakes, logged
    assert kinds[-1] == "fallback" and log.events_of("fallback")[0]["policy"] == "brake"
    assert log.mode[-1] == "braked" and log.brake[-1]


def test_the_brake_policy_finishes_the_same_run(arai):
    log = _issue_run(arai, policy="brake")
    assert log.t[-1] == pytest.approx(2.5) and np.abs(log.tau).max() < 1e4 and log.brake[-1]


@pytest.mark.parametrize("speed", [0.3, 0.6])
def test_never_switches_back_into_the_set_it_left(arai, speed):
    """After every switch back, the original components stay clear of their singular set (measure above the
    threshold) over the guard's horizon, on the plant; at the switch back their measure is above the hysteresis
    level."""
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, c, ["y"], uos.PIDGains.triple_pole(10.0))
    sup = uos.TrackingSupervisor(ctrl, uos.Ramp([0.0], speed, 0.8, fall=False), policy="switch", switch_to=["x"])
    log = uos.simulate(arai, sup, q0, None, 2.5, torque_limit=np.inf)
    backs = log.events_of("switch_back")
    if speed == 0.3:
        assert backs  # this crossing does switch back (and y reaches its target, tests/test_supervisor.py)
    for b in backs:
        assert b["measure"] > sup.hysteresis * THRESHOLD
        after = (log.t >= b["t"] - 1e-12) & (log.t <= b["t"] + sup.guard_s) & (log.mode == "operational")
        assert after.any() and log.measure[after].min() > THRESHOLD
    # and the log's measure where y is active never reached the singular set
    operational = log.mode == "operational"
    assert log.measure[operational].min() >= THRESHOLD


def test_no_regular_set_falls_back_to_the_brake(arai):
    """switch_to names a component singular exactly where y is (2 y: the same null space, the same coupling
    measure): the policy falls back to the brakes at once, logged, and the passive joint is held."""
    twice_y = uos.FunctionCoordinates(arai, ["y2"], lambda q: 2 * arai.frame_position(q)[1:2])
    coords = uos.Stack(uos.Cartesian(arai), twice_y)
    log = _issue_run(arai, coords=coords, switch_to=("y2",))
    fb = log.events_of("fallback")
    sing = log.events_of("singularity")[0]
    assert len(fb) == 1 and fb[0]["t"] == sing["t"] and "y2" in fb[0]["reason"]
    assert not log.events_of("switch_back")
    engaged = log.events_of("brake")[0]
    assert engaged["engaged"] is True
    held = log.t > engaged["t"] + 1e-9
    np.testing.assert_array_equal(log.v[held, 1], 0.0)
    assert set(log.mode[held]) == {"braked"} and np.isfinite(log.q).all()


def test_prediction_matches_the_simulator(arai):
    """The guard's prediction (RK4 at dt/2 on the model) agrees with the simulator (RK4 at dt/4) on a regular
    move: both integrate the same closed loop."""
    from underactuated_os.controllers.prediction import predict_loop

    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, c, ["x"], uos.PIDGains.triple_pole(10.0))
    ref = uos.MinimumJerk([0.4], [0.35], 0.5)
    pred = predict_loop(ctrl, ref, q0, np.zeros(2), 0.0, 0.5, dt=0.002, floor=THRESHOLD)
    log = uos.simulate(arai, ctrl, q0, None, 0.5, reference=ref)
    assert pred.done and not pred.failed and pred.t == pytest.approx(0.5)
    np.testing.assert_allclose(pred.q, log.q[-1], atol=1e-6)
    np.testing.assert_allclose(pred.v, log.v[-1], atol=1e-5)


# ---------------------------------------------------------------------------------------------------- point to point
TARGET = (0.2, 0.35)
BRAKES = uos.Brakes(engaged=True, release_delay=0.02, engage_delay=0.02)


def test_point_to_point_falls_back_to_the_brake_logged(arai):
    """The point-to-point supervisor's 'switch' policy, where no other set completes the move, brakes and logs
    the same 'fallback' event as the tracking supervisor."""
    q0 = uos.inverse_kinematics(uos.Cartesian(arai), START, ELBOW_GUESS)
    sup = uos.PointToPointSupervisor(arai, [TARGET], operational_coords=uos.Polar(arai), active=["phi"], plan=False,
                                     policy="switch")
    log = uos.simulate(arai, sup, q0, None, 3.0, brakes=BRAKES)
    fb = log.events_of("fallback")
    assert len(fb) == 1 and fb[0]["policy"] == "brake" and fb[0]["from"] == "switch"
    assert log.mode[-1] == "braked" and log.brake[-1]
