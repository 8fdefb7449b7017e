"""References (controllers/references.py): step, ramp, minimum jerk."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos


def test_references():
    r = uos.Ramp([0.0], 0.1, 0.5)
    assert r(0.25)[0][0] == pytest.approx(0.025) and r(0.25)[1][0] == pytest.approx(0.1)
    assert r(0.75)[0][0] == pytest.approx(0.025) and r(0.75)[1][0] == pytest.approx(-0.1)
    assert r(2.0)[0][0] == 0.0
    mj = uos.MinimumJerk([0.0, 1.0], [1.0, 3.0], 2.0, t0=0.5)
    np.testing.assert_allclose(mj(0.5)[0], [0, 1])
    np.testing.assert_allclose(mj(2.5)[0], [1, 3])
    h = 1e-6
    for t in (0.7, 1.3, 2.2):
        np.testing.assert_allclose(mj(t)[1], (mj(t + h)[0] - mj(t - h)[0]) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(mj(t)[2], (mj(t + h)[1] - mj(t - h)[1]) / (2 * h), atol=1e-6)
    s = uos.Step([1.0], initial=[0.0], t_step=0.2)
    assert s(0.1)[0][0] == 0.0 and s(0.2)[0][0] == 1.0
    with pytest.raises(ValueError):
        uos.Step([np.nan])
