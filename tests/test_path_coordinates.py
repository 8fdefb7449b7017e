"""Path coordinates of an arm (coordinates/path.py): J = J1^-1 J2 and Jdot v of eq. (17) against finite
differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.paths import PATHS

import underactuated_os as uos
from underactuated_os.coordinates.path import PathCoordinates
from underactuated_os.studies.paper.paths import ELBOW


@pytest.mark.parametrize("name", ["line2d", "arc_ccw", "composite", "curve"])
def test_path_coordinates_of_the_arm(arai, name):
    """J = J1^-1 J2 and Jdot v of eq. (17) against finite differences, at arm states near the path."""
    P = PATHS[name]
    pc = PathCoordinates(arai, P)
    cart = uos.Cartesian(arai)
    rng = np.random.default_rng(31)
    h = 1e-6
    for _ in range(10):
        p = np.array([rng.uniform(-0.01, 0.01), rng.uniform(0.1, 0.9) * P.length])
        q = uos.inverse_kinematics(cart, P.to_operational(p), ELBOW)
        v = rng.uniform(-2, 2, 2)
        pc.reset_hint()
        st = pc.evaluate(q, v)
        np.testing.assert_allclose(st.value, p, atol=1e-10)
        fdJ = np.column_stack([(pc.value(pin.integrate(arai.model, q, h * e)) -
                                pc.value(pin.integrate(arai.model, q, -h * e))) / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(st.jacobian, fdJ, atol=1e-6)
        fdb = (pc.jacobian(pin.integrate(arai.model, q, h * v)) - pc.jacobian(pin.integrate(arai.model, q, -h * v))
               ) @ v / (2 * h)
        np.testing.assert_allclose(st.bias, fdb, atol=1e-5)
