"""Settling a move with the passive brakes (controllers/settle.py) and its use by uos simulate's advisor choice."""

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers import PIDGains
from underactuated_os.controllers.references import MinimumJerk
from underactuated_os.controllers.settle import SettlingSupervisor
from underactuated_os.controllers.supervisor import TrackingSupervisor
from underactuated_os.exceptions import InvalidArgument

Q0 = np.array([-0.6191, 2.2059])  # vertical2, phi active: a regular posture (the advisor's)


def _run(robot, settle: bool, duration=2.0):
    coords = uos.Polar(robot)
    ctrl = uos.OperationalSpaceController(robot, coords, ["phi"], PIDGains.triple_pole(10))
    x0 = coords.value(Q0)[ctrl.active_rows]
    sup = TrackingSupervisor(ctrl, MinimumJerk(x0, x0 + 0.01, 0.5))
    if settle:
        sup = SettlingSupervisor(sup, 0.5)
    return uos.simulate(robot, sup, Q0, duration=duration), ctrl


def test_the_brakes_engage_at_a_turning_point_after_the_move_and_the_locked_arm_holds_the_target(vertical2):
    log, ctrl = _run(vertical2, settle=True, duration=3.0)
    p = vertical2.passive_idx
    settle = log.events_of("settle")
    assert len(settle) == 1
    t_s = settle[0]["t"]
    assert t_s >= 0.5
    k = int(round(t_s / 0.002))
    vp = log.v[:, p[0]]
    # a turning point: the passive speed changed sign over the last period (or is tiny)
    assert np.sign(vp[k]) != np.sign(vp[k - 1]) or abs(vp[k]) < 1e-3
    brake = [e for e in log.events_of("brake") if e["engaged"]]
    assert brake and brake[0]["t"] == pytest.approx(t_s + 0.002, abs=1e-12)
    kb = int(round(brake[0]["t"] / 0.002))
    # locked: the passive joint stands still, exactly
    assert np.all(log.v[kb:, p[0]] == 0.0)
    assert np.all(log.q[kb:, p[0]] == log.q[kb, p[0]])
    # the locked arm's computed torque drives the component to its target: the target, recomputed from the joints
    goal = log.x_des[-1]
    phi = uos.Polar(vertical2).value(log.q[-1])[ctrl.active_rows]
    assert np.abs(phi - goal).max() < 1e-9
    assert np.all(log.mode[kb:] == "braked")


def test_without_settling_the_same_move_keeps_the_passive_joint_moving(vertical2):
    log, _ = _run(vertical2, settle=False)
    assert not log.events_of("settle")
    assert np.abs(log.v[-200:, vertical2.passive_idx]).max() > 1e-3


def test_settling_wraps_only_a_tracking_supervisor(vertical2):
    with pytest.raises(InvalidArgument, match="inner"):
        SettlingSupervisor(object(), 0.5)


@pytest.mark.slow
def test_so100_with_a_passive_shoulder_converges_on_its_defaults_by_settling():
    from underactuated_os.studies.tip_move import simulate_tip_move

    move = simulate_tip_move(uos.load_robot("so100", passive=["shoulder_lift"]), duration_s=3.0)
    assert move.advised.settle
    assert move.final_error < 1e-4
    assert move.log.events_of("settle")
