"""The advisor's orientation option: roll, pitch and yaw offered as active components (advisor/search.py)."""

import numpy as np
import pinocchio as pin

import underactuated_os as uos
from underactuated_os.advisor import advise
from underactuated_os.controllers import PIDGains

ANGLES = {"roll", "pitch", "yaw"}


def test_orientation_sets_are_offered_and_their_choices_are_exact_coordinates(ur5):
    plain = advise(ur5, n_starts=24, improve=2, iterations=6)
    assert not any(ANGLES & set(c.components) for c in plain.choices)
    advice = advise(ur5, n_starts=24, improve=2, iterations=6, orientation=True)
    with_angles = [c for c in advice.choices if ANGLES & set(c.components)]
    assert with_angles
    c = with_angles[0]
    ctrl = uos.OperationalSpaceController(ur5, c.coords, list(c.components), PIDGains.triple_pole(10))
    # the pooled measure is the controller's own at the posture
    assert abs(ctrl.measure(c.q) - c.measure) < 1e-9
    # the Jacobian rows are the exact derivative of the values (central differences along a random direction)
    rng = np.random.default_rng(0)
    dq = rng.normal(size=ur5.nv)
    h = 1e-6
    def at(s):
        return c.coords.value(pin.integrate(ur5.model, c.q, s * dq))

    fd = (at(h) - at(-h)) / (2 * h)
    assert np.allclose(c.coords.jacobian(c.q) @ dq, fd, atol=1e-7)
