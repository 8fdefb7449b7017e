r"""Pointing direction of a frame axis as operational components: a partial orientation that is a coordinate.

The world direction of a unit axis :math:`a` fixed in a frame (for instance the tool's z axis) is
:math:`u = R a`, a point on the unit sphere; its world components :math:`u_x, u_y, u_z` are smooth functions of
the configuration, so any of them are operational coordinates in the sense of eq. (4)-(5), with the exact

.. math::

    \dot u = \omega \times u = -[u]_\times J_\omega \dot q, \qquad
    \ddot u = -[u]_\times J_\omega \ddot q + \underbrace{\alpha_0 \times u + \omega \times (\omega \times u)}_{
    \dot J \dot q},

where :math:`J_\omega` holds the angular rows of the world-aligned frame Jacobian, :math:`\omega = J_\omega \dot q`
and :math:`\alpha_0 = \dot J_\omega \dot q` is the angular acceleration at zero joint acceleration. Their rates
*are* the derivatives of their values (unlike the rotation-vector components of :class:`~.orientation.Orientation`),
so the plain difference is their error.

A direction has two degrees of freedom: two components are a regular chart of the sphere away from the great
circle where the third one vanishes (for ``"xy"``: away from :math:`u_z = 0`; there the two rows become dependent
and the controller's kinematic measure reports it), and all three components together are always dependent, so
they may be logged but are refused as active components (:meth:`PointingDirection.check_active`). Choose the two
components across the nominal direction: for a tool pointing down (:math:`u \approx -e_z`) the pair ``"xy"``.
Rotation about the axis itself does not change :math:`u`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError
from ..model import Robot
from .base import OperationalCoordinates

__all__ = ["PointingDirection"]

_LWA = pin.LOCAL_WORLD_ALIGNED
_AXES = {"x": 0, "y": 1, "z": 2}


def _frame_axis(axis) -> tuple[np.ndarray, str]:
    """The unit axis in the frame and a short label for it, from ``"x"``, ``"-z"`` or a 3-vector."""
    if isinstance(axis, str):
        sign, letter = (-1.0, axis[1:]) if axis.startswith("-") else (1.0, axis.lstrip("+"))
        if letter not in _AXES:
            raise CoordinateError(f"axis must be 'x', 'y', 'z' (optionally with a sign) or a 3-vector in the frame, "
                                  f"got {axis!r}")
        a = np.zeros(3)
        a[_AXES[letter]] = sign
        return a, axis
    a = np.asarray(axis, dtype=float).reshape(-1)
    n = float(np.linalg.norm(a)) if a.shape == (3,) and np.isfinite(a).all() else 0.0
    if n < 1e-12:
        raise CoordinateError(f"axis must be a finite non-zero 3-vector in the frame (or 'x', 'y', 'z'), got {axis!r}")
    return a / n, "axis"


class PointingDirection(OperationalCoordinates):
    """World components of the direction of one axis of a frame (a unit vector, dimensionless).

    Args:
        robot: the robot.
        frame: the frame (default: the tip).
        axis: the axis in the frame: ``"x"``, ``"y"``, ``"z"`` (optionally ``"-z"`` etc.) or a 3-vector
            (normalized here). Default ``"z"``, the usual tool (approach) axis.
        components: which world components of the direction to give, distinct letters among ``"xyz"``; default
            ``"xy"``. At most two of them can be active together.
        prefix: component names are ``prefix + letter``; default ``"u"`` (``"ux"``, ``"uy"``).

    Raises:
        CoordinateError: a bad axis or component string (the message names the valid ones).
    """

    def __init__(self, robot: Robot, frame: str | None = None, axis: str | Sequence[float] = "z",
                 components: str = "xy", prefix: str = "u"):
        components = "".join(components)
        if not components or any(c not in _AXES for c in components) or len(set(components)) != len(components):
            raise CoordinateError(f"components must be distinct letters among 'xyz' (the world components of the "
                                  f"direction), got {components!r}; for instance 'xy' for a tool pointing down")
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.axis_in_frame, self.axis_label = _frame_axis(axis)
        """The unit axis in the frame, shape (3,), and its label (``"z"``, ``"-x"``, ``"axis"``)."""
        self.component_indices = np.array([_AXES[c] for c in components], dtype=int)
        self.names = tuple(f"{prefix}{c}" for c in components)

    def direction(self, q: np.ndarray) -> np.ndarray:
        """The axis' unit direction in the world at configuration q, shape (3,) (all three components)."""
        return self.robot.frame_placement(q, self.frame).rotation @ self.axis_in_frame

    def check_active(self, active: Sequence[str]) -> None:
        """Refuse all three components active together: a unit vector has two degrees of freedom."""
        if len([n for n in active if n in self.names]) == 3:
            raise CoordinateError(
                f"active components {list(active)} hold all three components {list(self.names)} of a unit "
                "direction, which are dependent (u.u = 1): make at most two of them active, the two across the "
                f"nominal direction (for instance {list(self.names[:2])} for a direction near world "
                f"{'xyz'[int(self.component_indices[2])]})")

    def read(self, data, q, v):
        m = self.robot.model
        u = data.oMf[self.frame_id].rotation @ self.axis_in_frame
        J_w = pin.getFrameJacobian(m, data, self.frame_id, _LWA)[3:]
        alpha0 = pin.getFrameClassicalAcceleration(m, data, self.frame_id, _LWA).angular
        w = J_w @ v
        # d/dt u = w x u = -[u]x J_w v;  its bias: alpha0 x u + w x (w x u)
        J = -pin.skew(u) @ J_w
        bias = np.cross(alpha0, u) + np.cross(w, np.cross(w, u))
        idx = self.component_indices
        return u[idx], J[idx], bias[idx]
