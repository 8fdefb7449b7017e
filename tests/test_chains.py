"""Generated planar chains (model/chains.py)."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos


def test_generated_chain(tmp_path):
    r = uos.planar_chain(8, passive=["joint4"], directory=tmp_path, lengths=0.1, masses=0.3)
    assert r.nv == 8 and r.passive_joints == ("joint4",)
    q = np.zeros(8)
    np.testing.assert_allclose(r.frame_position(q), [0.8, 0, 0], atol=1e-14)
    t = r.terms(q, np.zeros(8))
    # a stretched chain of uniform rods about joint 1: sum over rods of m (L^2/12 + d^2)
    d = 0.1 * (np.arange(8) + 0.5)
    assert t.M[0, 0] == pytest.approx(np.sum(0.3 * (0.01 / 12 + d**2)), rel=1e-12)
