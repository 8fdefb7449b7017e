"""PID gains (controllers/gains.py)."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos


def test_gains():
    g = uos.PIDGains.triple_pole(10.0)
    assert (g.kp, g.kv, g.ki) == (300.0, 30.0, 1000.0)
    # the characteristic polynomial s^3 + kv s^2 + kp s + ki has a triple root at -10
    np.testing.assert_allclose(np.roots([1, g.kv, g.kp, g.ki]), [-10, -10, -10], atol=1e-3)
    kp, kv, ki = uos.PIDGains(kp=[1.0, 2.0], kv=3.0).arrays(2)
    np.testing.assert_array_equal(kp, [1, 2])
    np.testing.assert_array_equal(kv, [3, 3])
    np.testing.assert_array_equal(ki, [0, 0])
    with pytest.raises(ValueError, match="shape"):
        uos.PIDGains(kp=[1.0, 2.0, 3.0]).arrays(2)
    with pytest.raises(ValueError):
        uos.PIDGains.triple_pole(-1.0)
