r"""Orientation of a frame as operational components, angular-velocity based.

The components ``rx, ry, rz`` have the world angular velocity of the frame as their velocity,
:math:`\omega = J_\omega \dot q` (the angular rows of the world-aligned frame Jacobian), and the angular classical
acceleration at zero joint acceleration as their bias. Their value is the rotation vector
:math:`\log(R) \in \mathbb{R}^3` of the frame's world rotation, and the error between a desired value and the
current one is the rotation vector of :math:`R_d R^T` (world axes), whose rate is :math:`\omega_d - \omega` to first
order. So the control law drives :math:`R \to R_d` while its acceleration identity
(:math:`\dot\omega = J_\omega\ddot q + \dot J_\omega\dot q`) is exact; only the value is not an integral of the
velocity (rotations do not commute).

That holds for the three components together only. The rate of one rotation-vector component is not an
angular-velocity component, and a subset of the angular-velocity components is not the rate of any function of the
configuration, so a proper subset of ``rx, ry, rz`` has no valid Jdot v: a controller on it does not converge.
:meth:`Orientation.check_active` refuses such a subset; a partial orientation is given by
:class:`~.pointing.PointingDirection` (the direction of a frame axis, two components) or
:class:`~.euler.EulerAngles` (any of roll, pitch, yaw).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError
from ..model import Robot
from .base import OperationalCoordinates


class Orientation(OperationalCoordinates):
    """The frame's orientation as components ``rx, ry, rz`` (rotation vector; velocity = world angular velocity).

    Args:
        robot: the robot.
        frame: the frame (default: the tip).
        prefix: component names are ``prefix + "x"`` etc. (default ``"r"``).
    """

    def __init__(self, robot: Robot, frame: str | None = None, prefix: str = "r"):
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.names = (f"{prefix}x", f"{prefix}y", f"{prefix}z")

    def check_active(self, active):
        """Refuse a proper subset of ``rx, ry, rz`` among the active components (all three or none)."""
        chosen = [n for n in active if n in self.names]
        if 0 < len(chosen) < 3:
            missing = [n for n in self.names if n not in chosen]
            raise CoordinateError(
                f"active components {list(active)} hold {chosen} but not {missing} of Orientation "
                f"{list(self.names)}: a proper subset of the rotation-vector components is not a coordinate (its "
                "velocity, angular-velocity components, is not the rate of any function of q, so it has no valid "
                "Jdot v and the controller would not converge). Make all three active, or none, and for a partial "
                "orientation use PointingDirection(robot, axis='z', components='xy') (the direction of a frame axis, "
                "two components) or EulerAngles(robot, components=['roll', 'yaw']) (any of roll, pitch, yaw)")

    def read(self, data, q, v):
        m = self.robot.model
        R = data.oMf[self.frame_id].rotation
        J = pin.getFrameJacobian(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[3:]
        bias = pin.getFrameClassicalAcceleration(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED).angular
        return pin.log3(R), J, bias.copy()

    def error(self, desired, value):
        return pin.log3(pin.exp3(np.asarray(desired, dtype=float)) @ pin.exp3(np.asarray(value, dtype=float)).T)
