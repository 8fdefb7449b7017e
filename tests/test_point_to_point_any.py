"""Point-to-point positioning (Sec. II-C) whichever active components it starts with: the plan and the policies.

The paper's move from (0.4, 0) to (0.2, 0.35) m on arai2dof with one motor and the brake on joint 2. Without a
plan only polar r completes it (x stops at t = 1.52 s, y at 0.94 s, phi at 0.85 s with DynamicSingularityError).
"""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos

START = (0.4, 0.0)
TARGET = (0.2, 0.35)
ELBOW_GUESS = np.array([-0.84, 1.68])
BRAKES = uos.Brakes(engaged=True, release_delay=0.02, engage_delay=0.02)


def _setup(arai, active, **kw):
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    if active is None:
        sup = uos.PointToPointSupervisor(arai, [TARGET], **kw)
    else:
        coords = c if active in ("x", "y") else uos.Polar(arai)
        sup = uos.PointToPointSupervisor(arai, [TARGET], operational_coords=coords, active=[active], **kw)
    return c, q0, sup


@pytest.mark.parametrize("active", ["x", "y", "r", "phi", None])
def test_the_paper_move_succeeds_from_any_set(arai, active):
    c, q0, sup = _setup(arai, active)
    log = uos.simulate(arai, sup, q0, None, 4.0, brakes=BRAKES)
    # the tip where it should be, by forward kinematics, every joint at rest and braked
    assert np.linalg.norm(c.value(log.q[-1]) - np.asarray(TARGET)) < 1e-4
    assert np.abs(log.v[-1]).max() < 1e-6 and log.brake[-1]
    order = [e["mode"] for e in log.events_of("mode")]
    assert order == ["setup", "released_wait", "operational", "joint", "stopping", "positioning", "hold"]
    # the passive joint was still when the brake locked it
    lock = log.events_of("brake")[1]
    k = int(np.argmin(np.abs(log.t - lock["t"])))
    assert abs(log.v[k - 1, 1]) < 1e-3
    plan = log.events_of("plan")
    assert len(plan) == 1 and sup.plans and len(sup.plans[0]) == len(plan[0]["segments"])
    switches = log.events_of("switch")
    assert len(switches) == len(sup.plans[0]) - 1 and all(s["reason"] == "planned" for s in switches)
    if active in ("x", "y", "phi"):
        assert switches, "the set alone meets a singularity: the plan must switch"
    if active == "r":
        assert not switches  # the paper's choice: no switch, the run is the paper's
    # the move stayed regular: every logged coupling measure of the operational mode, recomputed independently
    # for the components active at that time, is above the controller's threshold
    active_at = [(log.t[0], sup.plans[0][0].components)]
    active_at += [(s["t"], tuple(s["to"])) for s in switches]
    sets = {s.components: s for s in uos.candidate_sets(arai)}
    for i in np.flatnonzero(log.mode == "operational")[::25]:
        comps = [cs for t, cs in active_at if t <= log.t[i] + 1e-12][-1]
        if comps in sets:
            coords = sets[comps].coordinates(arai)
        else:
            coords = c if comps[0] in ("x", "y") else uos.Polar(arai)
        m = uos.dynamic_singularity(arai, coords, list(comps), log.q[i])
        assert m > 1e-2
        assert m == pytest.approx(log.measure[i], abs=1e-9)


def test_without_a_plan_x_stops_at_the_singularity_and_names_the_regular_sets(arai):
    _, q0, sup = _setup(arai, "x", plan=False)
    with pytest.raises(uos.DynamicSingularityError) as info:
        uos.simulate(arai, sup, q0, None, 4.0, brakes=BRAKES)
    e = info.value
    assert e.t == pytest.approx(1.52, abs=0.02)
    assert e.measure < 1e-2 and e.regular and ("x",) not in e.regular
    for comps, m in zip(e.regular, e.regular_measures, strict=True):
        cs = next(s for s in uos.candidate_sets(arai) if s.components == comps)
        assert uos.dynamic_singularity(arai, cs.coordinates(arai), list(comps), e.q) == pytest.approx(m, abs=1e-9)


def test_brake_policy_engages_the_brakes_and_holds(arai):
    _, q0, sup = _setup(arai, "x", plan=False, policy="brake")
    log = uos.simulate(arai, sup, q0, None, 3.0, brakes=BRAKES)
    ev = log.events_of("singularity")
    assert len(ev) == 1 and ev[0]["policy"] == "brake" and ev[0]["t"] == pytest.approx(1.52, abs=0.02)
    assert log.mode[-1] == "braked" and log.brake[-1]
    # braked and held: the passive joint locked, the active joint at rest
    assert abs(log.v[-1, 1]) == 0.0 and abs(log.v[-1, 0]) < 1e-3
    braked = log.mode == "braked"
    assert np.isfinite(log.tau).all() and np.abs(log.tau[braked]).max() < 60.0  # a smooth stop, no spike


def test_switch_policy_at_the_threshold_falls_back_to_the_brake(arai):
    """At the threshold (no plan) the arm already moves too fast for any set to complete the move: the advisor's
    predictions say so, and the supervisor brakes rather than switching into a divergence."""
    _, q0, sup = _setup(arai, "phi", plan=False, policy="switch")
    log = uos.simulate(arai, sup, q0, None, 3.0, brakes=BRAKES)
    kinds = [e["kind"] for e in log.events if e["kind"] in ("singularity", "replan_failed", "switch")]
    assert kinds == ["singularity", "replan_failed"]
    assert log.mode[-1] == "braked" and log.brake[-1] and np.isfinite(log.q).all()
    assert np.abs(log.tau[log.mode == "braked"]).max() < 60.0


def test_policy_is_checked(arai):
    with pytest.raises(ValueError, match="policy"):
        _setup(arai, "x", policy="hope")
