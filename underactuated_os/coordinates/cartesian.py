"""Cartesian coordinates of a frame's origin in the world (eq. (37)-(38) for the 2-DOF arm)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError
from ..model import Robot
from .base import OperationalCoordinates

_LWA = pin.LOCAL_WORLD_ALIGNED
_AXES = {"x": 0, "y": 1, "z": 2}


class Cartesian(OperationalCoordinates):
    """Any subset of x, y, z of a frame's position in world axes [m].

    Args:
        robot: the robot.
        frame: the frame whose origin is tracked (default: the robot's tip).
        axes: the components, a string such as ``"xy"`` or ``"xyz"``; they are named after the axes.
    """

    def __init__(self, robot: Robot, frame: str | None = None, axes: str = "xy"):
        axes = "".join(axes)
        if not axes or any(a not in _AXES for a in axes) or len(set(axes)) != len(axes):
            raise CoordinateError(f"axes must be distinct letters among 'xyz', got {axes!r}")
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.axis_indices = np.array([_AXES[a] for a in axes], dtype=int)
        self.names = tuple(axes)

    def read(self, data, q, v):
        m = self.robot.model
        value = data.oMf[self.frame_id].translation[self.axis_indices]
        J = pin.getFrameJacobian(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[self.axis_indices]
        bias = pin.getFrameClassicalAcceleration(m, data, self.frame_id, _LWA).linear[self.axis_indices]
        return value, J, bias
