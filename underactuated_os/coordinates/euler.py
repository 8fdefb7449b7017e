r"""Roll, pitch and yaw of a frame as operational components: any subset of them is a coordinate.

With the rotation written :math:`R_0^T R = R_z(\psi) R_y(\theta) R_x(\varphi)` (Pinocchio's ``rpy`` convention;
:math:`R_0` an optional fixed reference rotation, the identity by default) the angles
:math:`\eta = (\varphi, \theta, \psi)` (roll, pitch, yaw) are smooth functions of the configuration wherever
:math:`\cos\theta \ne 0`. The world angular velocity of the frame is :math:`\omega = R_0 E(\eta) \dot\eta` with

.. math::

    E(\eta) = \begin{bmatrix} c_\psi c_\theta & -s_\psi & 0 \\ s_\psi c_\theta & c_\psi & 0 \\
              -s_\theta & 0 & 1 \end{bmatrix}, \qquad \det E = \cos\theta,

so the Jacobian and Jdot v of the angles are exact:

.. math::

    \dot\eta = E^{-1} R_0^T J_\omega \dot q, \qquad
    \ddot\eta = E^{-1} R_0^T J_\omega \ddot q + E^{-1}\left(R_0^T \alpha_0 - \dot E \dot\eta\right),

where :math:`J_\omega` holds the angular rows of the world-aligned frame Jacobian and :math:`\alpha_0 = \dot
J_\omega \dot q` is the angular acceleration at zero joint acceleration. Each row is the exact derivative of its
angle, so any subset (roll and yaw, pitch alone, ...) is a valid set of operational components, unlike a subset of
the rotation-vector components of :class:`~.orientation.Orientation`.

Gimbal lock, :math:`\cos\theta = 0` (pitch at :math:`\pm 90°`), is where roll and yaw are undefined: reading the
coordinates there (:math:`|\cos\theta|` below ``gimbal_tolerance``) raises :class:`KinematicSingularityError`, and
:meth:`EulerAngles.gimbal_measure` gives :math:`|\cos\theta|` in [0, 1] as a distance to it. A reference rotation
:math:`R_0` equal to the start orientation puts the start at zero angles, as far from gimbal lock as can be.
Roll and yaw are angles in :math:`(-\pi, \pi]` and their errors are wrapped to that interval.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError, KinematicSingularityError
from ..model import Robot
from .base import OperationalCoordinates

__all__ = ["EulerAngles"]

_LWA = pin.LOCAL_WORLD_ALIGNED
_ANGLES = ("roll", "pitch", "yaw")
DEFAULT_GIMBAL_TOLERANCE = 1e-3
r"""Smallest :math:`|\cos(\mathrm{pitch})|` at which the angles are read (pitch within ~0.06 deg of +-90 deg)."""


def rpy_angles(R: np.ndarray) -> np.ndarray:
    r"""(roll, pitch, yaw) [rad] of a rotation matrix, :math:`R = R_z(\psi) R_y(\theta) R_x(\varphi)`, shape (3,).

    Pitch is in :math:`[-\pi/2, \pi/2]`, roll and yaw in :math:`(-\pi, \pi]`.
    """
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def rpy_rate_matrix(angles: np.ndarray) -> np.ndarray:
    r"""E(roll, pitch, yaw) with :math:`\omega = E \dot\eta` (world axes of the rotated frame), shape (3, 3)."""
    _, p, y = angles
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def _rpy_rate_matrix_dot_times(angles: np.ndarray, rates: np.ndarray) -> np.ndarray:
    r""":math:`\dot E \dot\eta` for the angle rates :math:`\dot\eta`, shape (3,)."""
    _, p, y = angles
    dr, dp, dy = rates
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    d_roll_col = np.array([-sy * cp * dy - cy * sp * dp, cy * cp * dy - sy * sp * dp, -cp * dp])
    d_pitch_col = np.array([-cy * dy, -sy * dy, 0.0])
    return dr * d_roll_col + dp * d_pitch_col


class EulerAngles(OperationalCoordinates):
    r"""Any subset of roll, pitch, yaw [rad] of a frame's world rotation (ZYX convention, Pinocchio's rpy).

    Args:
        robot: the robot.
        frame: the frame (default: the tip).
        components: the angles to give, a subset of ``("roll", "pitch", "yaw")`` in any order (default all).
        reference: a fixed rotation :math:`R_0` (3, 3); the angles are those of :math:`R_0^T R` (default: the
            identity). Pass the start orientation to start at zero angles, far from gimbal lock.
        prefix: component names are ``prefix + angle`` (default ``""``: ``"roll"``, ``"pitch"``, ``"yaw"``).
        gimbal_tolerance: reading the angles where :math:`|\cos(\mathrm{pitch})|` is below this raises
            :class:`KinematicSingularityError` (gimbal lock).

    Raises:
        CoordinateError: unknown or repeated angle names, a reference that is not a rotation, or a tolerance outside
            [0, 1).
    """

    def __init__(self, robot: Robot, frame: str | None = None, components: Sequence[str] = _ANGLES,
                 reference: np.ndarray | None = None, prefix: str = "",
                 gimbal_tolerance: float = DEFAULT_GIMBAL_TOLERANCE):
        if isinstance(components, str):
            components = [components]
        components = list(components)
        if not components or any(c not in _ANGLES for c in components) or len(set(components)) != len(components):
            raise CoordinateError(f"components must be distinct names among {list(_ANGLES)}, got {components!r}")
        R0 = np.eye(3) if reference is None else np.asarray(reference, dtype=float)
        if R0.shape != (3, 3) or not np.isfinite(R0).all() or not np.allclose(R0.T @ R0, np.eye(3), atol=1e-9) \
                or np.linalg.det(R0) < 0:
            raise CoordinateError(f"reference must be a 3x3 rotation matrix (orthonormal, det +1), got {reference!r}; "
                                  "for instance robot.frame_placement(q0).rotation")
        if not (0.0 <= gimbal_tolerance < 1.0):
            raise CoordinateError(f"gimbal_tolerance must lie in [0, 1) (a bound on |cos(pitch)|), got "
                                  f"{gimbal_tolerance}; the default is {DEFAULT_GIMBAL_TOLERANCE}")
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.reference = R0.copy()
        """The reference rotation R_0, shape (3, 3)."""
        self.gimbal_tolerance = float(gimbal_tolerance)
        self.angle_indices = np.array([_ANGLES.index(c) for c in components], dtype=int)
        self.names = tuple(f"{prefix}{c}" for c in components)
        self._wrapped = np.array([c != "pitch" for c in components])

    def angles(self, q: np.ndarray) -> np.ndarray:
        """All three angles (roll, pitch, yaw) [rad] at configuration q, shape (3,), without the gimbal check."""
        return rpy_angles(self.reference.T @ self.robot.frame_placement(q, self.frame).rotation)

    def gimbal_measure(self, q: np.ndarray) -> float:
        r"""Distance to gimbal lock, :math:`|\cos(\mathrm{pitch})|` in [0, 1] (0 at lock) at configuration q."""
        return float(abs(np.cos(self.angles(q)[1])))

    def error(self, desired, value):
        e = np.asarray(desired, dtype=float) - np.asarray(value, dtype=float)
        e[self._wrapped] = (e[self._wrapped] + np.pi) % (2 * np.pi) - np.pi  # roll and yaw are angles
        return e

    def read(self, data, q, v):
        m = self.robot.model
        R0t = self.reference.T
        eta = rpy_angles(R0t @ data.oMf[self.frame_id].rotation)
        cp = float(np.cos(eta[1]))
        if abs(cp) < self.gimbal_tolerance or abs(cp) == 0.0:
            raise KinematicSingularityError(
                f"frame {self.frame!r} is at gimbal lock (pitch {eta[1]:.6f} rad, |cos(pitch)| = {abs(cp):.2e} < "
                f"gimbal_tolerance {self.gimbal_tolerance:.1e}): roll and yaw are undefined there; pass a "
                "reference rotation (for instance the start orientation) or use PointingDirection", q=q,
                measure=abs(cp))
        E = rpy_rate_matrix(eta)
        J_w = R0t @ pin.getFrameJacobian(m, data, self.frame_id, _LWA)[3:]
        alpha0 = R0t @ pin.getFrameClassicalAcceleration(m, data, self.frame_id, _LWA).angular
        J = np.linalg.solve(E, J_w)
        rates = J @ v
        bias = np.linalg.solve(E, alpha0 - _rpy_rate_matrix_dot_times(eta, rates))
        idx = self.angle_indices
        return eta[idx], J[idx], bias[idx]
