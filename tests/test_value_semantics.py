"""Value semantics of small settings objects, and their type checks at the boundary."""

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers import PIDGains
from underactuated_os.exceptions import InvalidArgument


def test_gains_with_arrays_compare_and_hash_by_value():
    a = PIDGains(kp=np.array([1.0, 2.0]), kv=np.array([3.0, 4.0]), ki=0.5)
    b = PIDGains(kp=np.array([1.0, 2.0]), kv=np.array([3.0, 4.0]), ki=0.5)
    c = PIDGains(kp=np.array([1.0, 2.5]), kv=np.array([3.0, 4.0]), ki=0.5)
    assert a == b and hash(a) == hash(b)
    assert a != c
    assert len({a, b, c}) == 2
    assert PIDGains.triple_pole(10.0) == PIDGains.triple_pole(10.0)
    assert PIDGains.triple_pole(10.0) != PIDGains.triple_pole(11.0)
    # a number and a length-1 array are different settings (the shapes differ)
    assert PIDGains(kp=1.0) != PIDGains(kp=np.array([1.0]))
    assert PIDGains() != "gains"


def test_simulate_refuses_brakes_that_are_not_a_brakes_object(arai):
    robot = arai
    ctrl = uos.OperationalSpaceController(robot, uos.Cartesian(robot, axes="x"), ["x"], PIDGains.triple_pole(10))
    with pytest.raises(InvalidArgument, match="brakes"):
        uos.simulate(robot, ctrl, np.array([0.4, 0.3]), reference=uos.Step(np.array([0.3])), duration=0.01,
                     brakes=5)
