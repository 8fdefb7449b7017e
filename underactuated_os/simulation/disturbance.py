"""External disturbance torques of a run: ``simulate(..., disturbance=f)`` with ``f(t, q, v) -> (nv,)``.

The disturbance is a generalized force on every joint [N m or N] (passive ones included), added to the plant's
``u = [tau; 0]``. It is evaluated once per control period, at the period's start on the plant's true state (not the
measured one), and held over the period like the controller's torque (zero-order hold): the period's integration,
its energy guard (the disturbance's work counts) and every engine see the same force. A force that must vary within
a period needs a shorter ``control_dt``. A wrench at a frame enters as ``J(q)^T w`` (:func:`wrench_at`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..exceptions import EngineError, InvalidArgument, InvalidArgumentType
from ..model import Robot

__all__ = ["Disturbance", "wrench_at"]


class Disturbance:
    """A run's disturbance: checks ``f`` and its values, hands them to the plant each period.

    Args:
        f: ``f(t [s], q (nq,), v (nv,)) -> generalized forces (nv,) [N m or N]``.
        robot: the simulated arm.
        plant: the run's plant; it must have ``set_disturbance(u_ext)`` (the package's engines do).

    Raises:
        InvalidArgumentType: ``f`` is not callable.
        EngineError: the plant cannot take a disturbance.
    """

    def __init__(self, f: Callable, robot: Robot, plant):
        if not callable(f):
            raise InvalidArgumentType("disturbance", f, "it must be a function f(t, q, v) -> joint torques (nv,)",
                                      "Pass e.g. disturbance=lambda t, q, v: np.zeros(robot.nv).")
        if not callable(getattr(plant, "set_disturbance", None)):
            raise EngineError(f"the {plant.engine} engine takes no disturbance (its plant has no set_disturbance); "
                              "use engine='pinocchio' or 'mujoco'")
        self.f, self.robot, self.plant = f, robot, plant

    def apply(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Evaluate the disturbance at (t, q, v), check it, hand it to the plant; returns it (nv,)."""
        value = self.f(t, q.copy(), v.copy())
        try:
            d = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentType("disturbance(t, q, v)", value, f"it must return {self.robot.nv} numbers "
                                      f"(one generalized force per joint, in {list(self.robot.joint_names)})",
                                      "Return an array of shape (nv,) [N m or N].") from None
        if d.shape != (self.robot.nv,):
            raise InvalidArgument("disturbance(t, q, v)", value, f"it must have shape ({self.robot.nv},) (one per "
                                  f"joint, in {list(self.robot.joint_names)}), got shape {d.shape} at t = {t:.6g} s",
                                  "Return one generalized force per joint [N m or N].")
        if not np.isfinite(d).all():
            raise InvalidArgument("disturbance(t, q, v)", value, f"it must be finite, got {d.tolist()} at t = "
                                  f"{t:.6g} s", "Return finite generalized forces [N m or N].")
        self.plant.set_disturbance(d)
        return d


def wrench_at(robot: Robot, frame: str, wrench: np.ndarray) -> Callable:
    """A disturbance ``f(t, q, v)`` of a constant wrench [force N; moment N m] (6,) at a frame's origin, in
    world-aligned axes: the generalized forces ``J(q)^T w`` (``J`` by :meth:`Robot.frame_jacobian`).
    """
    w = np.array(wrench, dtype=float)
    if w.shape != (6,) or not np.isfinite(w).all():
        raise InvalidArgument("wrench", wrench, "it must be 6 finite numbers [fx, fy, fz (N), mx, my, mz (N m)]",
                              "Pass a wrench in world-aligned axes.")
    robot.frame_id(frame)  # FrameNotFound now, not within the run

    def f(t, q, v):
        return robot.frame_jacobian(q, frame).T @ w
    return f
