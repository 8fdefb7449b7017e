"""The brake at the ends of the hardware-like runs (studies/paper/release_and_stop.py, the anticipated release of
hardware_like.py): the release commanded the nominal delay early frees the joint at the planned path start; the
braked launch's joint lag against joint 1's Coulomb friction is the closed form of a PD loop on a constant
disturbance; a step stopped with the brake freezes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from underactuated_os.controllers import PIDGains
from underactuated_os.exceptions import InvalidArgument
from underactuated_os.studies.paper.budget import run_hardware_like
from underactuated_os.studies.paper.common import LAUNCH_S
from underactuated_os.studies.paper.hardware_like import ASSUMPTIONS, HardwareAssumptions
from underactuated_os.studies.paper.release_and_stop import BrakeRule, braked_step, launch_split


def test_release_anticipated_only_with_the_brake_delay(arai):
    a = ASSUMPTIONS
    assert a.brake_release_anticipation_s == a.brake_release_delay_s  # the nominal delay is the assumed true one
    assert a.effects(arai, ("friction",)).brake_release_anticipation_s == 0.0  # an ideal brake is released on time
    assert a.effects(arai, ("brake_delay",)).brake_release_anticipation_s == a.brake_release_anticipation_s
    assert "brake_release_anticipation_s:" in HardwareAssumptions.__doc__


def test_anticipated_release_frees_the_joint_at_the_planned_start(arai):
    """The brake's delay alone, anticipated by exactly that delay: the joint comes free at the planned path start,
    and the run is the ideal one (no other effect, the same release instant).
    """
    numbers, log = run_hardware_like("fig10a", ("brake_delay",), model=arai)
    ideal, log0 = run_hardware_like("fig10a", (), model=arai)
    free = log.t[np.flatnonzero(~log.brake)[0]]
    assert free == pytest.approx(LAUNCH_S, abs=1e-9)
    assert log.t.shape == log0.t.shape
    np.testing.assert_allclose(log.q, log0.q, rtol=0, atol=1e-12)
    assert numbers["measured_m"] == pytest.approx(ideal["measured_m"], abs=1e-12)
    late = dataclasses.replace(ASSUMPTIONS, brake_release_anticipation_s=0.0)
    assert run_hardware_like("fig10a", ("brake_delay",), assumptions=late, model=arai)[0]["measured_m"] > (
        10 * numbers["measured_m"])  # released late, the locked arm leaves the line on a circle about joint 1


def test_braked_launch_lags_by_the_pd_loops_closed_form(arai):
    """With the passive joint locked, joint 1 (inertia M11 about its axis) under the launch servo's PD
    (kp = 40^2) against its Coulomb friction Fc lags the plan by Fc / (M11 kp) at release (the loop has settled on
    the constant disturbance; the plan's slowly varying acceleration adds a small ramp error).
    """
    r = launch_split("fig10a", ("friction",), model=arai)
    assert r["t_free_s"] == pytest.approx(LAUNCH_S, abs=1e-9)
    from underactuated_os.controllers.path_tracking import PathTrackingController
    from underactuated_os.studies.paper.common import ELBOW_GUESS
    from underactuated_os.studies.paper.paths import SPEED_M_S, path_paths

    tracker = PathTrackingController(arai, path_paths()["line"], gains=PIDGains.triple_pole(10.0))
    q_rel = tracker.plan_launch(SPEED_M_S, LAUNCH_S, q_guess=ELBOW_GUESS).q_release
    m11 = arai.terms(q_rel, np.zeros(2)).M[0, 0]
    assert r["joint1_lag_rad"] == pytest.approx(ASSUMPTIONS.active_coulomb_N_m / (m11 * 40.0**2), rel=0.05)
    # the lag is along the path (the tip behind the plan), not off it: the normal offset is far below the lag's
    # arc at the tip
    assert abs(r["normal_offset_m"]) < 0.01 * abs(r["s_m"])
    with pytest.raises(InvalidArgument, match="key"):
        launch_split("fig6a", model=arai)


def test_step_stopped_with_the_brake_freezes(arai):
    """Braked at 0.5 s (before the arm has come to rest): joint 2 never moves once the brake has locked, and the
    encoder-measured error over the last second is one constant.
    """
    r, (log,) = braked_step("fig6a", BrakeRule(at_s=0.5), seeds=1, model=arai, duration_s=1.6)
    assert r["t_command_s"] == [0.5]
    locked = np.flatnonzero(log.brake)
    assert locked.size and log.t[locked[0]] == pytest.approx(0.5 + ASSUMPTIONS.brake_engage_delay_s, abs=2.5e-3)
    assert np.all(log.brake[locked[0]:]) and np.all(log.v[locked[0] + 1:, 1] == 0.0)
    window = log.t >= log.t[-1] - 1.0 - 1e-12
    assert np.ptp(log.error[window, 0]) == 0.0 and r["measured_m"][0] == abs(log.error[-1, 0])
    assert r["measured_m"][0] > 0.1e-3  # frozen mid-convergence, far above the unbraked run's median 0.03 mm
    with pytest.raises(InvalidArgument, match="key"):
        braked_step("fig10a", BrakeRule(at_s=1.0), model=arai)


def test_brake_rule_labels():
    assert BrakeRule(at_s=1.5).label() == "at 1.5 s"
    assert "0.2 mm" in BrakeRule().label() and "100 ms" in BrakeRule().label()


class _Inner:
    """A stand-in for a TrackingSupervisor: returns a given error, never commands the brake."""

    def __init__(self, robot, error_m):
        self.robot, self.coords, self.active, self.error_m, self.resets = robot, None, ["y"], error_m, 0

    def controllers(self):
        return []

    def reset(self):
        self.resets += 1

    def step(self, t, q, v, brake_engaged):
        from underactuated_os.controllers.supervisor import StepOutput

        z = np.zeros(1)
        return StepOutput(z, "operational", np.zeros(2), z, z, np.array([self.error_m(t)]))


def test_settled_rule_commands_once_inside_the_band_and_still(arai):
    """The brake is commanded at the first period where the error is inside the band and joint 2's reading has not
    changed for ``still_s`` (joint 2 moves until 0.1 s, the error enters the band at 0.2 s), and only once.
    """
    from underactuated_os.studies.paper.release_and_stop import BrakeWhenSettled

    inner = _Inner(arai, lambda t: 1e-3 if t < 0.2 - 1e-12 else 0.1e-3)
    sup = BrakeWhenSettled(inner, BrakeRule(band_m=0.2e-3, still_s=0.15))
    sup.reset()
    commands = []
    for k in range(200):
        t = k * 0.002
        q = np.array([0.0, min(t, 0.1)])  # joint 2's reading changes until 0.1 s
        out = sup.step(t, q, np.zeros(2), False)
        commands.append(bool(out.brake_command))
    assert inner.resets == 1 and sum(commands) == 1
    assert sup.t_command == pytest.approx(0.25, abs=1e-9)  # still since 0.1 s: 0.15 s later; inside the band by then
    inner2 = _Inner(arai, lambda t: 0.1e-3)
    timed = BrakeWhenSettled(inner2, BrakeRule(at_s=0.1))
    timed.reset()
    fired = [bool(timed.step(k * 0.002, np.zeros(2), np.zeros(2), False).brake_command) for k in range(100)]
    assert fired.index(True) == 50 and sum(fired) == 1
