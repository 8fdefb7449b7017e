"""Stick-slip in the Pinocchio engine (simulation/stick_slip.py) against closed forms (a pendulum with Coulomb
friction: its turning points and rest angle from the energy balance; a block on a slope), energy never created, no
chattering at rest, braked passive joints, several frictional joints, MuJoCo's frictionloss, the compiled engine.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq
from support.controllers import cartesian_controller
from support.robots import BLOCK_URDF, SLIDING_MASS

import underactuated_os as uos
from underactuated_os.engines.pinocchio import PinocchioPlant
from underactuated_os.exceptions import EngineError
from underactuated_os.model import DryFriction
from underactuated_os.simulation import simulate

G = 9.81


def _energy(robot, q, v) -> float:
    return float(pin.computeMechanicalEnergy(robot.model, robot.model.createData(), q, v))


def _run(plant, n, tau=None, engaged=False):
    tau = np.zeros(plant.robot.n_active) if tau is None else tau
    states = []
    for _ in range(n):
        plant.advance(tau, engaged)
        q, v = plant.state()
        states.append((q.copy(), v.copy()))
    return states


@pytest.fixture(scope="module")
def elbow_pendulum():
    """vertical2 with its shoulder stuck by a large breakaway level: the elbow is a pendulum about a fixed pivot
    with Coulomb 0.05 N m and breakaway 0.08 N m, no viscous friction.
    """
    return uos.load_robot("vertical2", damping={"joint1": 0.0, "joint2": 0.0}, friction={"joint1": 0.0, "joint2": 0.05},
                          static_friction={"joint1": 1e3, "joint2": 0.08})


def _turning_points(robot, q1, start, fc, fs):
    """The pendulum's successive turning points from rest at ``start`` and where it sticks: each next one from
    U(a) - U(b) = F_c |a - b| (kinetic energy zero at both), until the gravity torque there is within F_s.
    """
    data = robot.model.createData()

    def U(x):
        return pin.computePotentialEnergy(robot.model, data, robot.configuration(np.array([q1, x])))

    def g(x):
        return pin.computeGeneralizedGravity(robot.model, data, robot.configuration(np.array([q1, x])))[1]

    points = [start]
    while abs(g(points[-1])) > fs:
        a = points[-1]
        direction = -np.sign(g(a))
        xs = a + direction * np.linspace(0.0, 3.0, 3001)[1:]
        def balance(x, a=a):
            return U(a) - U(x) - fc * abs(x - a)
        k = next(i for i, x in enumerate(xs) if balance(x) < 0)
        points.append(brentq(balance, xs[k - 1], xs[k], xtol=1e-15))
    return points


def test_pendulum_sticks_at_the_closed_form_angle_and_stays_there_exactly(elbow_pendulum):
    robot = elbow_pendulum
    points = _turning_points(robot, 0.3, 1.0, 0.05, 0.08)
    assert len(points) >= 3  # it reverses at least once before sticking
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(robot.configuration(np.array([0.3, 1.0])), np.zeros(2))
    states = _run(plant, 900)
    q_end, v_end = states[-1]
    assert np.array_equal(v_end, np.zeros(2))  # stuck: exactly zero, no chattering
    assert q_end[0] == 0.3  # the shoulder never moved
    assert abs(q_end[1] - points[-1]) < 1e-9, (q_end[1], points[-1])
    rest = [k for k, (_, v) in enumerate(states) if not v.any()][0]
    assert all(np.array_equal(q, q_end) and not v.any() for q, v in states[rest:])
    assert plant.meta["stop_events"] == len(points) - 1
    energies = [_energy(robot, q, v) for q, v in states]
    assert max(np.diff(energies)) <= 1e-12  # friction never creates energy


def test_block_on_a_slope_sticks_below_breakaway_and_slides_by_the_closed_form(tmp_path):
    path = tmp_path / "block.urdf"
    path.write_text(BLOCK_URDF)
    alpha = np.deg2rad(20.0)
    gravity = [-G * np.sin(alpha), 0.0, -G * np.cos(alpha)]
    pull = SLIDING_MASS * G * np.sin(alpha)  # the slope's pull [N], 8.39 N
    # breakaway above the pull: the block stays, exactly
    robot = uos.load_robot(path, passive=["slide"], gravity=gravity, friction={"slide": 5.0},
                           static_friction={"slide": pull + 0.01}, tip="tip")
    plant = PinocchioPlant(robot, 0.002, 4)
    q0 = robot.configuration(np.array([0.0, 0.0]))
    plant.reset(q0, np.zeros(2))
    q, v = _run(plant, 200)[-1]
    assert np.array_equal(q, q0) and not v.any()
    # breakaway below the pull: it slides down at (pull - F_c) / m from rest; x(t) = -a t^2 / 2 (RK4 exact)
    robot = uos.load_robot(path, passive=["slide"], gravity=gravity, friction={"slide": 5.0},
                           static_friction={"slide": pull - 0.01}, tip="tip")
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(q0, np.zeros(2))
    states = _run(plant, 250)
    a = (pull - 5.0) / SLIDING_MASS
    t = 0.002 * np.arange(1, 251)
    x = np.array([s[0][0] for s in states])
    np.testing.assert_allclose(x, -0.5 * a * t ** 2, rtol=0, atol=1e-12)
    # pushed up the slope at 1 m/s (breakaway above the pull): it stops at v0^2 / (2 a_up) and stays
    robot = uos.load_robot(path, passive=["slide"], gravity=gravity, friction={"slide": 5.0},
                           static_friction={"slide": pull + 0.01}, tip="tip")
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(q0, np.array([1.0, 0.0]))
    states = _run(plant, 400)
    a_up = (pull + 5.0) / SLIDING_MASS
    q, v = states[-1]
    assert not v.any()
    assert abs(q[0] - 1.0 / (2 * a_up)) < 1e-12
    assert plant.meta["stop_events"] == 1 and plant.meta["breakaway_events"] == 0


def test_several_frictional_joints_come_to_rest_without_gaining_energy(planar3):
    f = DryFriction.from_levels(3, coulomb=[0.05, 0.03, 0.02], static=[0.08, 0.04, 0.02], stribeck=[0.1, 0.0, 0.0])
    robot = planar3.copy(dry_friction=f)
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(robot.configuration(np.array([0.1, 0.5, -0.4])), np.array([1.0, -2.0, 3.0]))
    states = _run(plant, 850)  # every joint is at rest after 792 periods
    energies = [_energy(robot, q, v) for q, v in states]
    assert max(np.diff(energies)) <= 1e-12 * max(1.0, abs(energies[0]))
    q_end, v_end = states[-1]
    assert not v_end.any()  # every joint stuck, exactly
    assert np.array_equal(states[-50][0], q_end)


def test_braked_passive_joint_and_a_stuck_active_joint(vertical2):
    """Brakes engaged: the passive joint is held by its brake; the active joint with friction sticks while its
    torque (minus gravity's) is within its breakaway level and slides beyond, the passive velocity staying zero.
    """
    f = DryFriction.from_levels(2, coulomb=[0.5, 0.05], static=[2.0, 0.08])
    robot = vertical2.copy(dry_friction=f)
    q0 = robot.configuration(np.array([np.pi / 2, 0.0]))  # hanging: no gravity torque on the shoulder
    data = robot.model.createData()
    assert abs(pin.computeGeneralizedGravity(robot.model, data, q0)[0]) < 1e-12
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(q0, np.zeros(2))
    q, v = _run(plant, 50, np.array([1.9]), engaged=True)[-1]
    assert np.array_equal(q, q0) and not v.any()
    states = _run(plant, 50, np.array([2.5]), engaged=True)
    q, v = states[-1]
    assert v[0] > 0 and v[1] == 0.0 and q[1] == 0.0
    # the free run of the same arm without brakes moves the elbow too
    plant.reset(q0, np.zeros(2))
    q, v = _run(plant, 50, np.array([2.5]), engaged=False)[-1]
    assert v[1] != 0.0


def test_closed_loop_runs_with_friction_on_both_joints(arai, q_start):
    """The paper's y step with DFKI-like Coulomb levels on both joints: the run sticks and breaks away, the
    friction-free controller still brings y near its target (the residual friction leaves is item 4's to remove).
    """
    f = DryFriction.from_levels(2, coulomb=[0.16, 0.12], static=[0.2, 0.15])
    log = simulate(arai.copy(dry_friction=f), cartesian_controller(arai, ["y"]), q_start, None, 2.0,
                   reference=uos.Step([0.05]))
    assert log.meta["dry_friction_joints"] == ["joint1", "joint2"] and log.meta["breakaway_events"] >= 1
    assert abs(log.p[-1, 1] - 0.05) < 5e-3, log.p[-1]


def test_against_mujoco_frictionloss_on_the_same_arm():
    """MuJoCo's frictionloss is a soft constraint (time constant 2 steps here): where a joint reverses or sticks
    it creeps (~1e-5 rad/s) instead of stopping, so the two engines part by up to ~2e-3 rad over a 2 s swing with
    two reversals; they agree to 5e-3 rad (1e-2 rad/s in velocity away from the reversals' instants).
    """
    pytest.importorskip("mujoco")
    from underactuated_os.engines.mujoco import MujocoPlant

    robot = uos.load_robot("vertical2", damping={"joint1": 0.0, "joint2": 0.0},
                           friction={"joint1": 0.3, "joint2": 0.05})
    q0 = robot.configuration(np.array([0.3, 1.0]))
    runs = []
    for cls in (PinocchioPlant, MujocoPlant):
        plant = cls(robot, 0.002, 4)
        plant.reset(q0, np.zeros(2))
        runs.append(np.array([s[0] for s in _run(plant, 1000)]))
    gap = np.abs(runs[0] - runs[1]).max()
    assert gap < 5e-3, gap
    assert np.abs(runs[0] - runs[0][0]).max() > 0.5  # a real swing, not two arms at rest


def test_engines_that_cannot_model_the_friction_refuse_it(arai):
    plant = arai.copy(dry_friction=DryFriction.from_levels(2, coulomb=0.1, static=0.2))
    with pytest.raises(EngineError, match="compiled engine has no dry friction"):
        uos.simulation.plant.make_plant("compiled", plant, 0.002, 4)
    pytest.importorskip("mujoco")
    with pytest.raises(EngineError, match="frictionloss"):
        uos.simulation.plant.make_plant("mujoco", plant, 0.002, 4)
