"""Operational coordinates defined by user functions, with finite-difference defaults."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import CoordinateError
from ..model import Robot
from .base import OperationalCoordinates


class FunctionCoordinates(OperationalCoordinates):
    r"""Components given by ``value_fn(q) -> (k,)``; the Jacobian and Jdot v default to finite differences.

    Args:
        robot: the robot.
        names: the k component names.
        value_fn: p(q).
        jacobian_fn: J(q), shape (k, nv); default: central differences of ``value_fn`` along each joint
            (step ``eps``), through ``pin.integrate`` so continuous joints work.
        bias_fn: Jdot v as a function of (q, v); default: the central difference
            :math:`(J(q \oplus h v) - J(q \ominus h v)) v / 2h`.
        eps: finite-difference step [rad or m].
    """

    def __init__(
        self,
        robot: Robot,
        names: Sequence[str],
        value_fn: Callable[[np.ndarray], np.ndarray],
        jacobian_fn: Callable[[np.ndarray], np.ndarray] | None = None,
        bias_fn: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        eps: float = 1e-6,
    ):
        if isinstance(names, str):
            names = [names]
        self.robot = robot
        self.names = tuple(names)
        if not self.names:
            raise CoordinateError("FunctionCoordinates needs at least one component name")
        self._value_fn = value_fn
        self._jacobian_fn = jacobian_fn
        self._bias_fn = bias_fn
        self.eps = float(eps)

    def _value(self, q):
        out = np.atleast_1d(np.asarray(self._value_fn(q), dtype=float))
        if out.shape != (self.size,):
            raise CoordinateError(f"value_fn returned shape {out.shape}, expected ({self.size},) for {self.names}")
        return out

    def _jac(self, q):
        if self._jacobian_fn is not None:
            J = np.asarray(self._jacobian_fn(q), dtype=float).reshape(self.size, self.robot.nv)
            return J
        m = self.robot.model
        J = np.empty((self.size, self.robot.nv))
        dv = np.zeros(self.robot.nv)
        for i in range(self.robot.nv):
            dv[i] = self.eps
            J[:, i] = (self._value(pin.integrate(m, q, dv)) - self._value(pin.integrate(m, q, -dv))) / (2 * self.eps)
            dv[i] = 0.0
        return J

    def read(self, data, q, v):
        J = self._jac(q)
        if self._bias_fn is not None:
            bias = np.asarray(self._bias_fn(q, v), dtype=float).reshape(self.size)
        else:
            m = self.robot.model
            h = self.eps
            bias = (self._jac(pin.integrate(m, q, h * v)) - self._jac(pin.integrate(m, q, -h * v))) @ v / (2 * h)
        return self._value(q), J, bias
