"""Shared fixtures: robots by name, loaded once per session, and the costlier runs and servers several test
modules use. Plain helpers and data live in ``tests/support/`` (nothing is imported from this file).
"""

from __future__ import annotations

import pytest
from support.robots import ROBOT_CASES, get_robot

import underactuated_os as uos

LONGEST_FIRST = ("test_paper.py", "test_robustness.py", "test_batch_compiled.py", "test_batch_lanes.py",
                 "test_examples.py", "test_acceptance.py")
"""The test files that take longest (the paper's reproduction, the campaigns, the compiled batch's cold compile),
collected first so that `make test`'s workers (pytest-xdist, one file per worker) start them first and the suite
does not end waiting on one of them."""


def pytest_collection_modifyitems(config, items):
    """The files of :data:`LONGEST_FIRST` first, in that order; every other test in its collected order."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(LONGEST_FIRST)))


@pytest.fixture(scope="session")
def robot_case():
    """A factory: ``robot_case(name)`` is the robot of a case of ``support.robots.ROBOT_CASES`` (for tests
    parametrized by case name), the same object as the fixture of that name.
    """
    return get_robot


@pytest.fixture(scope="session")
def arai() -> uos.Robot:
    """The paper's 2-DOF arm (Table I), joint2 passive."""
    return get_robot("arai2dof")


@pytest.fixture(scope="session")
def planar3() -> uos.Robot:
    """The bundled 3-joint planar arm with its sidecar's passive joint."""
    return get_robot("planar3")


@pytest.fixture(scope="session")
def planar3_two_passive() -> uos.Robot:
    """planar3 with joint2 and joint3 passive (one motor)."""
    return get_robot("planar3_two_passive")


@pytest.fixture(scope="session")
def vertical2() -> uos.Robot:
    """The bundled 2-DOF arm in a vertical plane (under gravity)."""
    return get_robot("vertical2")


@pytest.fixture(scope="session")
def ur5() -> uos.Robot:
    """example-robot-data's UR5 with a passive elbow."""
    return get_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> uos.Robot:
    """example-robot-data's Panda (fingers locked) with panda_joint4 passive."""
    return get_robot("panda")


@pytest.fixture(scope="session", params=list(ROBOT_CASES), ids=list(ROBOT_CASES))
def any_robot(request) -> uos.Robot:
    """Each robot of ``ROBOT_CASES`` in turn."""
    return get_robot(request.param)


@pytest.fixture(scope="module")
def q_start(arai):
    """The paper's arm with its tip at ``support.controllers.START`` (0.4, 0) m, elbow up (the experiments' start)."""
    from support.controllers import START

    from underactuated_os.studies.paper.experiments import ELBOW_GUESS

    return uos.inverse_kinematics(uos.Cartesian(arai), START, ELBOW_GUESS)


@pytest.fixture(scope="session")
def fig6a():
    """(plant, log) of the paper's Fig. 6(a) step, run once for the viewers' tests."""
    from underactuated_os.studies.paper.experiments import run_experiment

    _, log, plant = run_experiment("fig6a")
    return plant, log


@pytest.fixture(scope="session")
def server():
    """A local meshcat server for the playback and server tests; it must be gone once closed."""
    from underactuated_os.viz import MeshcatServer

    with MeshcatServer() as s:
        yield s
    assert not s.alive
