r"""Path coordinates of a robot frame (paper Sec. IV-A): p = [x; s] of the frame's position about a path.

With :math:`q(\theta)` the frame's Cartesian position (:math:`J_2 = \partial q / \partial\theta`) and the path's map
:math:`q(p)` (:math:`J_1 = \partial q / \partial p`), :math:`J = J_1^{-1} J_2` (eq. (17)) and, from
:math:`\ddot q = J_1 \ddot p + \dot J_1 \dot p = J_2 \ddot\theta + \dot J_2 \dot\theta`,

.. math::

    \dot J \dot\theta = J_1^{-1}\left(\dot J_2 \dot\theta - \dot J_1 \dot p\right).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError
from ..model import Robot
from ..paths.base import Path
from .base import OperationalCoordinates

_LWA = pin.LOCAL_WORLD_ALIGNED
_AXES = {"x": 0, "y": 1, "z": 2}


class PathCoordinates(OperationalCoordinates):
    """The path coordinates (normal offsets, then ``s``) of a frame's origin.

    Args:
        robot: the robot.
        path: the desired path.
        frame: the tracked frame (default: the tip).
        axes: the world axes of the path's operational space (default ``"xy"`` for planar paths, ``"xyz"``).
    """

    def __init__(self, robot: Robot, path: Path, frame: str | None = None, axes: str | None = None):
        axes = axes or ("xy" if path.dim == 2 else "xyz")
        if len(axes) != path.dim or any(a not in _AXES for a in axes):
            raise CoordinateError(f"axes {axes!r} must name {path.dim} world axes for a {path.dim}-D path")
        self.robot = robot
        self.path = path
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.axis_indices = np.array([_AXES[a] for a in axes], dtype=int)
        self.names = path.names
        self.hint: float | None = None
        """The arc length [m] of the last evaluation, which picks the branch of the inverse map (None: none yet)."""

    def read(self, data, q, v):
        m = self.robot.model
        pos = data.oMf[self.frame_id].translation[self.axis_indices]
        J2 = pin.getFrameJacobian(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[self.axis_indices]
        b2 = pin.getFrameClassicalAcceleration(m, data, self.frame_id, _LWA).linear[self.axis_indices]
        p = self.path.from_operational(pos, self.hint)
        self.hint = float(p[-1])
        J1 = self.path.jacobian(p)
        J = np.linalg.solve(J1, J2)
        pdot = J @ v
        bias = np.linalg.solve(J1, b2 - self.path.second_order(p, pdot))
        return p, J, bias

    @contextlib.contextmanager
    def hinted(self, s: float | None) -> Iterator[PathCoordinates]:
        """Evaluate with the arc-length hint ``s`` [m] inside the block, then restore the hint it had."""
        saved, self.hint = self.hint, s
        try:
            yield self
        finally:
            self.hint = saved

    def reset_hint(self) -> None:
        """Forget the last arc length (used to pick the right branch of the inverse map)."""
        self.hint = None
