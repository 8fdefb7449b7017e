"""Breakaway-aware compensation of the active joints' dry friction (controllers/breakaway.py,
``FrictionCompensation(breakaway=True)``): the torque against the friction levels by hand, the breakaway of a joint
at rest against the constrained dynamics computed here (the torque its friction must hold) and on the event-exact
stick-slip plant, no command at rest without a request, the hysteresis, the fast path, and the closed-loop error on
arai2dof with 1.0 / 1.3 N m on the motor, which the smooth compensation does not reach.
"""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers.breakaway import BreakawayState
from underactuated_os.exceptions import InvalidArgument
from underactuated_os.studies.breakaway import arai_case

FC, FS = 0.5, 1.0
"""The motor's (joint1) Coulomb and static levels of the single-joint cases [N m]."""


@pytest.fixture(scope="module")
def sticky():
    """arai2dof with dry friction on its motor only (the passive elbow free)."""
    return uos.load_robot("arai2dof", friction={"joint1": FC, "joint2": 0.0}, static_friction={"joint1": FS})


def _joint_controller(robot, comp):
    """The motor's angle as the active component (one active joint, its own request)."""
    return uos.OperationalSpaceController(robot, uos.JointCoordinates(robot, ["joint1"]), ["joint1"],
                                          uos.PIDGains.triple_pole(10.0), friction_compensation=comp)


def _held_friction(robot, q, tau):
    r"""The torque joint1's friction must hold to keep it at rest under the motor torque ``tau`` at v = 0, the
    elbow free: :math:`M\,[0, a_2] + b = [\tau - \lambda, 0]`, solved by hand (b = g at rest)."""
    t = robot.terms(q, np.zeros(robot.nv))
    a2 = -t.b[1] / t.M[1, 1]
    return tau - t.b[0] - t.M[0, 1] * a2


Q0 = np.array([-0.84, 1.68])
STEP_RAD = 1e-3


def test_a_step_request_at_rest_breaks_the_joint_away_with_it_and_not_without(sticky):
    """A 1 mrad step of the motor's angle: the law's torque is far below the 1 N m breakaway (the request,
    Kp e = 0.3 rad/s^2, above the default a_on = 0.1).

    By hand: with breakaway the first command is the law's torque plus exactly F_s, and the friction would have
    to hold more than F_s (it cannot: the joint leaves rest); without, it holds less than F_s. On the stick-slip
    plant: with breakaway the joint moves within 1 period, towards the target; without it is still at rest after
    50 periods (0.1 s).
    """
    q0 = sticky.configuration(Q0)
    goal = np.array([Q0[0] + STEP_RAD])
    plain = _joint_controller(sticky, None)
    kick = _joint_controller(sticky, uos.FrictionCompensation(sticky, breakaway=True))
    tau0 = plain.command(q0, np.zeros(2), goal).tau[0]
    tau1 = kick.command(q0, np.zeros(2), goal).tau[0]
    assert 0.0 < tau0 < 0.2 * FS
    assert tau1 - tau0 == pytest.approx(FS, abs=1e-12)  # the static level, in the commanded direction
    assert abs(_held_friction(sticky, q0, tau0)) < FS < abs(_held_friction(sticky, q0, tau1))
    logs = {}
    for name, comp in (("none", None), ("breakaway", uos.FrictionCompensation(sticky, breakaway=True))):
        ctrl = _joint_controller(sticky, comp)
        logs[name] = uos.simulate(sticky, ctrl, q0, reference=lambda t: (goal, np.zeros(1), np.zeros(1)),
                                  duration=0.1)
    assert np.all(logs["none"].v[:, 0] == 0.0) and np.all(logs["none"].q[:, 0] == Q0[0])
    v = logs["breakaway"].v[:, 0]
    assert v[0] == 0.0 and v[1] > 0.0  # moving after the first period, towards the target


def test_no_command_at_rest_without_a_request(sticky):
    """Held at its start (the reference is the start): every command is exactly 0 with breakaway, no kick, and
    the joints never move (the horizontal arm has no gravity: b = 0 at rest)."""
    q0 = sticky.configuration(Q0)
    ctrl = _joint_controller(sticky, uos.FrictionCompensation(sticky, breakaway=True))
    log = uos.simulate(sticky, ctrl, q0, reference=lambda t: (np.array([Q0[0]]), np.zeros(1), np.zeros(1)),
                       duration=0.2)
    assert np.all(log.tau == 0.0) and np.all(log.v == 0.0)
    assert np.all(ctrl.friction_compensation.last_breakaway_N_m == 0.0)


def test_hysteresis_the_growth_and_the_sliding_level():
    """Engage at |a| >= a_on, hold down to a_off = a_on / 2 in the same direction (the kick growing by 10 % of F_s
    per period held at rest, to at most 2 F_s), release below a_off or on a sign change, re-engage only at a_on;
    moving: F_c sign(v) while the request drives the motion on, F_c tanh(v / v_eps) while it brakes it; a slow creep
    against the request is not kicked."""
    fr = uos.DryFriction.from_levels(2, coulomb=[FC, 0.0], static=[FS, 0.0])
    st = BreakawayState(fr, [0], rest_speed_rad_s=1e-3, request_rad_s2=1.0)
    rest = np.zeros(2)
    seq = [(0.9, 0.0), (1.0, FS), (0.6, 1.1 * FS), (0.7, 1.2 * FS), (0.4, 0.0), (0.6, 0.0), (-1.2, -FS),
           (0.6, 0.0)]
    for a, expected in seq:
        assert st.step(rest, np.array([a, 5.0]))[0] == pytest.approx(expected, rel=1e-15, abs=0.0), (a, expected)
    for _ in range(30):  # held at rest: the growth stops at twice the level
        out = st.step(rest, np.array([2.0, 0.0]))[0]
    assert out == 2.0 * FS and st.last_N_m[1] == 0.0
    assert st.step(np.array([0.01, 0.0]), np.array([3.0, 0.0]))[0] == FC  # driven on: the whole Coulomb level
    assert st.step(np.array([-0.01, 0.0]), np.array([-3.0, 0.0]))[0] == -FC
    assert st.step(np.array([0.01, 0.0]), np.array([-3.0, 0.0]))[0] == pytest.approx(FC * np.tanh(1.0), rel=1e-15)
    assert st.step(np.array([-5e-4, 0.0]), np.array([3.0, 0.0]))[0] == 0.0  # creeping against the request
    assert st.step(np.array([5e-4, 0.0]), np.array([3.0, 0.0]))[0] == FS  # creeping along it: the static level
    assert st.joints.tolist() == [0]  # joint 2 has no breakaway level
    st.reset()
    assert st.step(rest, np.array([0.6, 0.0]))[0] == 0.0  # after a reset: not engaged, below a_on


def test_off_by_default_and_bad_settings(sticky):
    comp = uos.FrictionCompensation(sticky)
    assert comp.breakaway is None and np.all(comp.breakaway_torque(np.zeros(2), np.ones(2)) == 0.0)
    with pytest.raises(InvalidArgument, match="breakaway"):
        uos.FrictionCompensation(sticky, active=False, breakaway=True)
    with pytest.raises(InvalidArgument, match="rest_speed_rad_s"):
        uos.FrictionCompensation(sticky, breakaway=True, rest_speed_rad_s=0.0)
    with pytest.raises(InvalidArgument, match="request_rad_s2"):
        uos.FrictionCompensation(sticky, breakaway=True, request_rad_s2=-1.0)


def test_fast_path_and_general_path_give_the_same_breakaway_command(sticky):
    """The tip's y controller (the fast tip path) against its general path, from rest and while moving."""
    rng = np.random.default_rng(5)
    for v in (np.zeros(2), np.array([0.3, -0.2]), np.array([5e-4, 0.1])):
        cmds = []
        q = sticky.configuration(Q0 + rng.uniform(-0.01, 0.01, 2))
        for general in (False, True):
            ctrl = uos.OperationalSpaceController(sticky, uos.Cartesian(sticky, axes="xy"), ["y"],
                                                  uos.PIDGains.triple_pole(10.0),
                                                  friction_compensation=uos.FrictionCompensation(sticky,
                                                                                                 breakaway=True))
            if general:
                ctrl.fast = None
            else:
                assert ctrl.fast is not None
            cmds.append(ctrl.command(q, v, np.array([ctrl.coords.value(q)[1] + 1e-3])))
        np.testing.assert_allclose(cmds[0].tau, cmds[1].tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(cmds[0].qdd, cmds[1].qdd, rtol=1e-12, atol=1e-12)


def test_closed_loop_error_below_what_the_smooth_compensation_reaches():
    """Fig. 6(a)'s step on arai2dof with 1.0 / 1.3 N m on the motor (0.01 / 0.012 N m on the passive elbow), 2 s:
    the smooth compensation hunts by about 1 mm (the motor sticks, the integral winds up past 1.3 N m, it
    overshoots: 1.2 mm over the last 0.5 s); the breakaway-aware one ends within 1 um, within 10 um over the last
    0.5 s."""
    smooth, kick = (arai_case(m, duration_s=2.0) for m in ("smooth", "breakaway"))
    assert smooth.tail_error > 5e-4, smooth
    assert kick.final_error < 1e-6 and kick.tail_error < 1e-5, kick


@pytest.mark.slow
def test_closed_loop_steady_and_with_model_error():
    """The same step over 4 s: no compensation sticks some 10 um short; the breakaway-aware compensation ends
    within 1 um, with no kick and no torque step over the last 0.5 s; on plants whose friction is 20 % above and
    below the model's it ends within 2 um too (the smooth one hunts by about 1 mm on both)."""
    assert arai_case("none").final_error > 5e-6
    for scale in (1.0, 1.2, 0.8):
        kick = arai_case("breakaway", scale=scale)
        assert kick.tail_error < 2e-6 and kick.tail_kicks == 0 and kick.torque_steps == 0, kick
        if scale != 1.0:
            smooth = arai_case("smooth", scale=scale)
            assert smooth.tail_error > 5e-4, smooth


def test_the_moves_compensation_by_name(sticky, arai):
    """``uos simulate``'s choice: none (no object), smooth (no breakaway), breakaway (a new state per call); nothing
    on an arm without dry friction; an unknown name refused with the valid ones."""
    from underactuated_os.studies.tip_move import DEFAULT_COMPENSATION, move_compensation
    assert DEFAULT_COMPENSATION == "none" and move_compensation(sticky, "none") is None
    smooth = move_compensation(sticky, "smooth")
    assert isinstance(smooth, uos.FrictionCompensation) and smooth.breakaway is None
    a, b = move_compensation(sticky, "breakaway"), move_compensation(sticky, "breakaway")
    assert a.breakaway is not None and a.breakaway is not b.breakaway
    assert a.breakaway.joints.tolist() == [0]  # the motor; the passive elbow is not kicked
    assert move_compensation(arai, "breakaway") is None
    with pytest.raises(InvalidArgument, match="compensation"):
        move_compensation(sticky, "tanh")
