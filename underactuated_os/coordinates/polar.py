r"""Polar (cylindrical) coordinates of a frame about the first joint's axis, eq. (39).

With :math:`a` the unit axis of the first joint, :math:`o` a point on it and :math:`d_\perp` the part of
:math:`p - o` normal to :math:`a`:

.. math::

    r = \|d_\perp\|, \quad \phi = \operatorname{atan2}(e_2 \cdot d_\perp, e_1 \cdot d_\perp), \quad
    u = d_\perp / r, \quad t = a \times u,

    \dot r = u^T \dot p, \quad \dot\phi = t^T \dot p / r, \quad
    \ddot r = u^T \ddot p + (\|\dot p_\perp\|^2 - \dot r^2)/r, \quad
    \ddot\phi = t^T \ddot p / r - 2 \dot r \dot\phi / r.

For the paper's arm this gives :math:`r = 2L\cos(\theta_2/2)`, :math:`\phi = \theta_1 + \theta_2/2` and
:math:`J = [[0, -L\sin(\theta_2/2)], [1, 1/2]]` (the printed eq. (40) has a spurious leading L).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError, KinematicSingularityError
from ..model import Robot
from .base import OperationalCoordinates


class Polar(OperationalCoordinates):
    """Components ``r`` [m] (distance from the first joint's axis) and ``phi`` [rad] (angle about it).

    Args:
        robot: the robot; its first joint must be revolute.
        frame: the frame whose origin is tracked (default: the tip).
        with_axial: also give ``h`` [m], the position along the axis (cylindrical coordinates).
    """

    def __init__(self, robot: Robot, frame: str | None = None, with_axial: bool = False):
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        m = robot.model
        if not m.joints[1].shortname().startswith(("JointModelR", "JointModelRevolute")):
            raise CoordinateError(f"Polar coordinates need a revolute first joint, {m.names[1]!r} is not")
        # The first joint's axis and origin are fixed in the world (its parent is the base).
        self._axis, self._origin = robot.first_joint_axis()
        ref = np.array([1.0, 0.0, 0.0]) if abs(self._axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = ref - ref.dot(self._axis) * self._axis
        self._e1 = e1 / np.linalg.norm(e1)
        self._e2 = np.cross(self._axis, self._e1)
        self.with_axial = with_axial
        self.names = ("r", "phi", "h") if with_axial else ("r", "phi")

    @property
    def axis(self) -> np.ndarray:
        """Unit axis of the first joint in the world, shape (3,)."""
        return self._axis.copy()

    def error(self, desired, value):
        e = np.asarray(desired, dtype=float) - np.asarray(value, dtype=float)
        e[1] = (e[1] + np.pi) % (2 * np.pi) - np.pi  # phi is an angle
        return e

    def read(self, data, q, v):
        m = self.robot.model
        a = self._axis
        d = data.oMf[self.frame_id].translation - self._origin
        d_perp = d - d.dot(a) * a
        r = float(np.linalg.norm(d_perp))
        if r < 1e-12:
            raise KinematicSingularityError(
                f"frame {self.frame!r} is on the first joint's axis: polar coordinates are undefined there"
            )
        u = d_perp / r
        t = np.cross(a, u)
        Jp = pin.getFrameJacobian(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        acc = pin.getFrameClassicalAcceleration(m, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED).linear
        pdot = Jp @ v
        pdot_perp = pdot - pdot.dot(a) * a
        rdot = u.dot(pdot)
        phidot = t.dot(pdot) / r
        phi = float(np.arctan2(self._e2.dot(d_perp), self._e1.dot(d_perp)))
        rows = [u @ Jp, (t @ Jp) / r]
        values = [r, phi]
        bias = [u.dot(acc) + (pdot_perp.dot(pdot_perp) - rdot**2) / r, t.dot(acc) / r - 2.0 * rdot * phidot / r]
        if self.with_axial:
            rows.append(a @ Jp)
            values.append(float(d.dot(a)))
            bias.append(a.dot(acc))
        return np.array(values), np.vstack(rows), np.array(bias)
