"""The tracking supervisor's singularity policies (controllers/supervisor.py) through a crossing of the singular
set: raise, brake, switch the active components."""

from __future__ import annotations

import numpy as np
import pytest
from support.controllers import START

import underactuated_os as uos
from underactuated_os.studies.paper.experiments import ELBOW_GUESS


def _crossing_run(arai, policy, **kw):
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, c, ["y"], uos.PIDGains.triple_pole(10.0))
    ref = uos.Ramp([0.0], 0.3, 0.8, fall=False)  # y up at 0.3 m/s: crosses the y-active singular set near 0.41 s
    return uos.simulate(arai, ctrl, q0, None, 2.5, reference=ref, policy=policy,
                        brakes=uos.Brakes(engage_delay=0.02), **kw)


def test_policy_raise(arai):
    with pytest.raises(uos.DynamicSingularityError) as e:
        _crossing_run(arai, "raise")
    assert e.value.t == pytest.approx(0.412, abs=0.01)
    assert e.value.log.events_of("error")


def test_policy_brake(arai):
    log = _crossing_run(arai, "brake")
    ev = log.events_of("singularity")
    assert len(ev) == 1 and ev[0]["policy"] == "brake" and ev[0]["measure"] < 0.01
    assert ev[0]["t"] == pytest.approx(0.412, abs=0.01)
    assert log.events_of("brake")[0]["engaged"] is True
    after = log.t > ev[0]["t"] + 0.02 + 1e-9
    np.testing.assert_array_equal(log.v[after, 1], 0.0)
    assert np.abs(log.v[log.t > 2.0]).max() < 1e-9  # active joint held too
    assert set(log.mode[after]) == {"braked"}


def test_policy_switch_passes_through(arai):
    log = _crossing_run(arai, "switch", switch_to=["x"])
    kinds = [e["kind"] for e in log.events if e["kind"] in ("singularity", "switch", "switch_back")]
    assert kinds[:3] == ["singularity", "switch", "switch_back"]
    assert "switched" in set(log.mode)
    assert abs(log.error[-1, 0]) < 1e-5  # y reaches its target after passing the singular set
    for e in log.events_of("singularity"):
        assert e["measure"] < 0.01 and "t" in e


def test_policy_arguments(arai):
    c = uos.Cartesian(arai)
    ctrl = uos.OperationalSpaceController(arai, c, ["y"])
    with pytest.raises(ValueError, match="switch_to"):
        uos.TrackingSupervisor(ctrl, uos.Step([0.0]), policy="switch")
    with pytest.raises(ValueError, match="policy"):
        uos.TrackingSupervisor(ctrl, uos.Step([0.0]), policy="pray")
