r"""The operational-coordinates protocol, eq. (4)-(5).

A set of operational coordinates maps a configuration q to k named components p(q), with

.. math::

    \dot p = J(q)\,\dot q, \qquad \ddot p = J \ddot q + \dot J \dot q,

so each gives ``value(q)`` (k,), ``jacobian(q)`` (k, nv) and ``bias(q, v)`` :math:`= \dot J \dot q` (k,).
Subclasses implement :meth:`OperationalCoordinates.read`, which reads all three from ``robot.data`` (and q, v) after
:meth:`~underactuated_os.model.robot.Robot.update_kinematics`; the public methods are built on it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from typing import NamedTuple

import numpy as np

from ..exceptions import ComponentNotFound, CoordinateError
from ..model import Robot

__all__ = ["CoordinateState", "OperationalCoordinates", "Stack"]


class CoordinateState(NamedTuple):
    """Operational coordinates evaluated at a state (q, v)."""

    value: np.ndarray
    """p(q), shape (k,) [m or rad]."""
    velocity: np.ndarray
    """J v, shape (k,) [m/s or rad/s]."""
    jacobian: np.ndarray
    """J(q), shape (k, nv)."""
    bias: np.ndarray
    """Jdot v, shape (k,) [m/s^2 or rad/s^2]."""


class OperationalCoordinates(ABC):
    """Base class: k named components of a robot's configuration.

    Attributes:
        robot: the robot whose configuration is mapped.
        names: the component names, a tuple of k strings.
    """

    robot: Robot
    names: tuple[str, ...]

    @property
    def size(self) -> int:
        """Number of components k."""
        return len(self.names)

    def index(self, names: str | Iterable[str]) -> np.ndarray:
        """Row indices of the named components, in the order given; raises :class:`ComponentNotFound`."""
        if isinstance(names, str):
            names = [names]
        out = []
        for n in names:
            if n not in self.names:
                raise ComponentNotFound(n, self.names, " Choose the active components among these.")
            out.append(self.names.index(n))
        if len(set(out)) != len(out):
            raise CoordinateError(f"components listed twice in {list(names)}")
        return np.array(out, dtype=int)

    @abstractmethod
    def read(self, data, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(value (k,), jacobian (k, nv), bias (k,)) from ``robot.data`` after ``robot.update_kinematics(q, v)``."""

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> CoordinateState:
        """Value, velocity, Jacobian and Jdot v at (q, v) in one kinematics pass."""
        q = self.robot.check_q(q)
        v = self.robot.check_v(v)
        data = self.robot.update_kinematics(q, v)
        value, J, bias = self.read(data, q, v)
        return CoordinateState(value, J @ v, J, bias)

    def error(self, desired: np.ndarray, value: np.ndarray) -> np.ndarray:
        """Error "desired - value" of all k components, shape (k,).

        A plain difference here; components whose velocity is not the derivative of their value (orientation,
        angular-velocity based) override it.
        """
        return np.asarray(desired, dtype=float) - np.asarray(value, dtype=float)

    def check_active(self, active: Sequence[str]) -> None:  # noqa: B027 - a deliberate no-op default
        """Raise :class:`CoordinateError` when these components cannot be active together; a no-op here.

        ``active`` may name components of other stacked coordinates too (they are ignored). Coordinates whose
        components are valid only together (the rotation vector of
        :class:`~underactuated_os.coordinates.Orientation`) override it; the controller calls it at construction.
        """

    def reset_hint(self) -> None:  # noqa: B027 - a deliberate no-op default
        """Forget any state kept between evaluations (path coordinates keep the last arc length); a no-op here."""

    def value(self, q: np.ndarray) -> np.ndarray:
        """p(q), shape (k,)."""
        return self.evaluate(q, np.zeros(self.robot.nv)).value

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q) = dp/dq, shape (k, nv)."""
        return self.evaluate(q, np.zeros(self.robot.nv)).jacobian

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Jdot v: the acceleration of p at zero joint acceleration, shape (k,)."""
        return self.evaluate(q, v).bias

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.robot.name!r}, names={list(self.names)})"


class Stack(OperationalCoordinates):
    """Several operational coordinates of one robot side by side (component names must be unique)."""

    def __init__(self, *parts: OperationalCoordinates):
        if not parts:
            raise CoordinateError("Stack needs at least one set of coordinates")
        robot = parts[0].robot
        for p in parts:
            if p.robot is not robot:
                raise CoordinateError("all stacked coordinates must belong to the same Robot object")
        names: list[str] = [n for p in parts for n in p.names]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise CoordinateError(f"component names {dup} appear in more than one stacked part; rename them")
        self.robot = robot
        self.parts: Sequence[OperationalCoordinates] = tuple(parts)
        self.names = tuple(names)

    def reset_hint(self) -> None:
        for p in self.parts:
            p.reset_hint()

    def check_active(self, active: Sequence[str]) -> None:
        for p in self.parts:
            p.check_active(active)

    def error(self, desired, value):
        out, k = [], 0
        for p in self.parts:
            out.append(p.error(desired[k:k + p.size], value[k:k + p.size]))
            k += p.size
        return np.concatenate(out)

    def read(self, data, q, v):
        vals, Js, biases = zip(*(p.read(data, q, v) for p in self.parts), strict=True)
        return np.concatenate(vals), np.vstack(Js), np.concatenate(biases)
