"""The look-ahead (simulation/lookahead.py): a dry run names the time and place of a predicted singularity."""

from __future__ import annotations

import warnings

import pytest
from support.controllers import START

import underactuated_os as uos
from underactuated_os.studies.paper.experiments import ELBOW_GUESS


def test_look_ahead_names_time_and_place(arai):
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    ctrl = uos.OperationalSpaceController(arai, c, ["y"], uos.PIDGains.triple_pole(10.0))
    ref = uos.Ramp([0.0], 0.3, 0.8, fall=False)
    with pytest.warns(uos.SingularityWarning, match=r"t = 0\.41\d s, at x = "):
        res = uos.look_ahead(ctrl, q0, None, 2.5, reference=ref)
    assert not res.ok and res.kind == "dynamic" and res.t == pytest.approx(0.412, abs=1e-9)
    with pytest.raises(uos.DynamicSingularityError, match="predicted"):
        uos.look_ahead(ctrl, q0, None, 2.5, reference=ref, on_crossing="error")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ok = uos.look_ahead(ctrl, q0, None, 2.0, reference=uos.Step([0.05]))
    assert ok.ok and ok.min_measure > 0.2
