"""Point-to-point positioning with brakes (controllers/point_to_point.py) and its quintic."""

from __future__ import annotations

import numpy as np
import pytest
from support.closed_forms import L
from support.controllers import START

import underactuated_os as uos
from underactuated_os.studies.paper.experiments import ELBOW_GUESS


def test_point_to_point_out_and_back(arai):
    c = uos.Cartesian(arai)
    q0 = uos.inverse_kinematics(c, START, ELBOW_GUESS)
    sup = uos.PointToPointSupervisor(arai, [(0.2, 0.35), (0.4, 0.0)], operational_coords=uos.Polar(arai),
                                     active=["r"])
    log = uos.simulate(arai, sup, q0, None, 8.0, brakes=uos.Brakes(engaged=True, release_delay=0.02,
                                                                   engage_delay=0.02))
    mid = int(np.argmin(np.abs(log.t - 3.5)))
    assert np.linalg.norm(c.value(log.q[mid]) - [0.2, 0.35]) < 1e-4
    assert np.linalg.norm(c.value(log.q[-1]) - [0.4, 0.0]) < 1e-4
    assert np.abs(log.v[-1]).max() < 1e-6
    assert log.brake[-1]
    order = [e["mode"] for e in log.events_of("mode")][:7]
    assert order == ["setup", "released_wait", "operational", "joint", "stopping", "positioning", "hold"]
    # the passive joint was still when the brake locked it
    lock = log.events_of("brake")[1]
    k = int(np.argmin(np.abs(log.t - lock["t"])))
    assert abs(log.v[k - 1, 1]) < 1e-4


def test_point_to_point_needs_enough_motors(planar3_two_passive):
    r = planar3_two_passive
    with pytest.raises(uos.CoordinateError, match="motors"):
        uos.PointToPointSupervisor(r, [(0.3, 0.3)])


def test_quintic_boundary_conditions():
    from underactuated_os.controllers.point_to_point import quintic

    p0, v0, a0, p1, T = np.array([0.1]), np.array([0.5]), np.array([-1.0]), np.array([0.7]), 1.3
    np.testing.assert_allclose(quintic(p0, v0, a0, p1, T, 0.0), [p0, v0, a0], atol=1e-14)
    np.testing.assert_allclose(quintic(p0, v0, a0, p1, T, T), [p1, [0.0], [0.0]], atol=1e-12)
    h = 1e-6
    for t in (0.3, 0.9):
        p, v, a = quintic(p0, v0, a0, p1, T, t)
        np.testing.assert_allclose(v, (quintic(p0, v0, a0, p1, T, t + h)[0] - quintic(p0, v0, a0, p1, T, t - h)[0])
                                   / (2 * h), atol=1e-7)
    assert L == 0.3
