"""Closed-loop scenarios on example-robot-data arms with passive joints (one per arm, in Cartesian space).

Each arm has one passive joint and as many active components as motors: the tip position x, y, z, then (with six
motors) the tip orientation, else the angles of the last active joints. The scenario moves the tip 1 cm along x by
a minimum-jerk reference in 0.5 s and holds it, from a posture where both singularity measures are well above
their thresholds. The passive joint moves as the dynamics dictate (under gravity for these arms).
:func:`with_orientation_components` adds, by name, partial-orientation components that are coordinates (Euler
angles, the directions of the tip's axes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controllers import OperationalSpaceController, PIDGains
from ..coordinates import Cartesian, EulerAngles, JointCoordinates, Orientation, PointingDirection, Stack
from ..model import Robot, load_robot
from ..simulation import MinimumJerk, SimulationLog, simulate

__all__ = ["ARM_SCENARIOS", "ArmScenario", "arm_coordinates", "run_arm_scenario", "with_orientation_components"]


@dataclass(frozen=True)
class ArmScenario:
    """An arm, its passive joint and a well-conditioned start posture."""

    robot: str
    passive: tuple[str, ...]
    q0: tuple[float, ...]
    """Start posture, one angle per joint [rad]."""
    step_m: float = 0.01
    move_s: float = 0.5
    duration_s: float = 1.5
    friction: float | None = None
    """Coulomb friction loaded in place of the URDF's [N m] (None: the URDF's; 0: none)."""


ARM_SCENARIOS = {
    "ur5": ArmScenario("ur5", ("wrist_3_joint",), (0.04, 1.35, -1.07, 1.35, -0.56, -0.23)),
    "panda": ArmScenario("panda", ("panda_joint1",), (0.01, -1.45, -0.02, 1.41, -0.64, 0.74, -0.17)),
    "kinova": ArmScenario("kinova", ("j2s6s200_joint_6",), (0.04, 1.35, -1.07, 1.35, -0.56, -0.23)),
    # z1's URDF declares 1-2 N m of Coulomb friction on every joint: its light passive wrist then sticks (the
    # coupling torque stays below breakaway, and the move ends 0.4 mm off with or without compensation). The
    # scenario shows the coupling on the ideal arm; `uos simulate z1` runs it on its URDF friction (docs/arms.md).
    "z1": ArmScenario("z1", ("joint6",), (0.04, 1.35, -1.07, 1.35, -0.56, -0.23), friction=0.0),
    "so101": ArmScenario("so101", ("wrist_roll",), (0.04, 1.35, -1.07, 1.35, -0.56)),
}


def arm_coordinates(robot: Robot):
    """Tip position, then orientation (six motors) or the last active joints' angles, r components in all."""
    c = Cartesian(robot, axes="xyz")
    extra = robot.n_active - 3
    if extra <= 0:
        return Cartesian(robot, axes="xyz"[: robot.n_active])
    if extra == 3:
        return Stack(c, Orientation(robot))
    if extra > 3:
        return Stack(c, Orientation(robot), JointCoordinates(robot, list(robot.active_joints[-(extra - 3):])))
    return Stack(c, JointCoordinates(robot, list(robot.active_joints[-extra:])))


def _orientation_parts(robot: Robot) -> list:
    """The tip's orientation coordinates offered by name: roll, pitch, yaw, ``<a>axis_<c>`` and rx, ry, rz."""
    parts = [EulerAngles(robot), Orientation(robot)]
    parts += [PointingDirection(robot, axis=a, components="xyz", prefix=f"{a}axis_") for a in "xyz"]
    return parts


def with_orientation_components(robot: Robot, coords, names):
    """``coords`` stacked with the partial-orientation coordinates that give those of ``names`` it lacks.

    Offered: ``roll``, ``pitch``, ``yaw`` of the tip (:class:`~underactuated_os.coordinates.EulerAngles`) and
    ``<a>axis_<c>``, the world component c of the tip's axis a (:class:`~underactuated_os.coordinates.
    PointingDirection`, e.g. ``xaxis_x``, ``xaxis_y`` for the direction of its x axis); ``rx``, ``ry``, ``rz``
    (:class:`~underactuated_os.coordinates.Orientation`, valid only all three together: the controller refuses a
    subset and says what to use). Only the parts that give a missing name are added (with their other components,
    logged); names offered by none are left for the controller to report. Returns ``coords`` itself when nothing is
    missing.
    """
    missing = [n for n in names if n not in coords.names]
    if not missing:
        return coords
    extra = [p for p in _orientation_parts(robot) if any(n in p.names for n in missing)]
    extra = [p for p in extra if not set(p.names) & set(coords.names)]
    return Stack(coords, *extra) if extra else coords


def run_arm_scenario(name: str, *, pole_rad_s: float = 10.0) -> tuple[SimulationLog, Robot, OperationalSpaceController]:
    """Run the scenario of :data:`ARM_SCENARIOS` and return (log, robot, controller)."""
    sc = ARM_SCENARIOS[name]
    robot = load_robot(sc.robot, passive=list(sc.passive),
                       **({} if sc.friction is None else {"friction": sc.friction}))
    coords = arm_coordinates(robot)
    ctrl = OperationalSpaceController(robot, coords, list(coords.names[: robot.n_active]),
                                      PIDGains.triple_pole(pole_rad_s))
    q0 = robot.configuration(np.array(sc.q0))
    x0 = coords.value(q0)[ctrl.active_rows]
    goal = x0.copy()
    goal[0] += sc.step_m
    log = simulate(robot, ctrl, q0, None, sc.duration_s, reference=MinimumJerk(x0, goal, sc.move_s))
    log.meta["scenario"] = name
    return log, robot, ctrl
