r"""Orientation of a frame as operational components, angular-velocity based.

The components ``rx, ry, rz`` have the world angular velocity of the frame as their velocity,
:math:`\omega = J_\omega \dot q` (the angular rows of the world-aligned frame Jacobian), and the angular classical
acceleration at zero joint acceleration as their bias. Their value is the rotation vector
:math:`\log(R) \in \mathbb{R}^3` of the frame's world rotation, and the error between a desired value and the
current one is the rotation vector of :math:`R_d R^T` (world axes), whose rate is :math:`\omega_d - \omega` to first
order. So the control law drives :math:`R \to R_d` while its acceleration identity
(:math:`\dot\omega = J_\omega\ddot q + \dot J_\omega\dot q`) is exact; only the value is not an integral of the
velocity (rotations do not commute).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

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

    def read(self, data, q, v):
        m = self.robot.model
        R = data.oMf[self.frame_id].rotation
        J = pin.getFrameJacobian(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[3:]
        bias = pin.getFrameClassicalAcceleration(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED).angular
        return pin.log3(R), J, bias.copy()

    def error(self, desired, value):
        return pin.log3(pin.exp3(np.asarray(desired, dtype=float)) @ pin.exp3(np.asarray(value, dtype=float)).T)
