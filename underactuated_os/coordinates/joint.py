"""Joint angles as operational coordinates (the joint-space control of the authors' earlier work)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import CoordinateError
from ..model import Robot
from .base import CoordinateState, OperationalCoordinates


class JointCoordinates(OperationalCoordinates):
    """Selected joint positions [rad or m] as components named after the joints.

    Continuous joints give their angle in (-pi, pi]. Used, for instance, to stop a passive joint at an angle
    before its brake engages (Sec. II-C).
    """

    def __init__(self, robot: Robot, joints: Sequence[str]):
        if isinstance(joints, str):
            joints = [joints]
        if not joints:
            raise CoordinateError("JointCoordinates needs at least one joint name")
        self.robot = robot
        self.names = tuple(joints)
        self.v_indices = np.array([robot.joint_index(j) for j in joints], dtype=int)
        m = robot.model
        self.q_slices = []
        for j in joints:
            jm = m.joints[m.getJointId(j)]
            self.q_slices.append((jm.idx_q, jm.nq))
        self._J = np.zeros((len(joints), robot.nv))
        self._J[np.arange(len(joints)), self.v_indices] = 1.0
        self._J.setflags(write=False)
        self._zero = np.zeros(len(joints))
        self._zero.setflags(write=False)

    def evaluate(self, q, v):
        """Joint positions need no kinematics pass."""
        q = self.robot.check_q(q)
        v = self.robot.check_v(v)
        value, J, bias = self.read(None, q, v)
        return CoordinateState(value, v[self.v_indices].copy(), J, bias)

    def error(self, desired, value):
        e = np.asarray(desired, dtype=float) - np.asarray(value, dtype=float)
        for k, (_, nq) in enumerate(self.q_slices):
            if nq == 2:  # continuous joint: the angle wraps
                e[k] = (e[k] + np.pi) % (2 * np.pi) - np.pi
        return e

    def read(self, data, q, v):
        out = np.empty(len(self.q_slices))
        for k, (iq, nq) in enumerate(self.q_slices):
            out[k] = q[iq] if nq == 1 else np.arctan2(q[iq + 1], q[iq])
        return out, self._J.copy(), self._zero.copy()
