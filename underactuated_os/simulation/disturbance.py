"""External disturbances of a run: ``simulate(..., disturbance=d)``, joint torques or a wrench at a frame.

``d`` is one of:

- ``f(t, q, v) -> (nv,)``: generalized forces;
- a :class:`Wrench` (or a list of them): a force [N] and a moment [N m] at a frame's origin, in world-aligned axes,
  on during ``t_start_s <= t < t_end_s``; it enters as ``J(q)^T w``;
- ``f(t, q, v) -> Wrench`` (or a list of them, or None for no push): a wrench chosen by the run's time and state.

The disturbance is a generalized force on every joint [N m or N] (passive ones included), added to the plant's
``u = [tau; 0]``. It is evaluated once per control period, at the period's start on the plant's true state (not the
measured one), and held over the period like the controller's torque (zero-order hold): the period's integration,
its energy guard (the disturbance's work counts) and every engine see the same force. A force that must vary within
a period needs a shorter ``control_dt``. A wrench at a frame enters as ``J(q)^T w`` (:func:`wrench_at`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..checks import check_number, check_vector
from ..exceptions import EngineError, InvalidArgument, InvalidArgumentType
from ..model import Robot

__all__ = ["Disturbance", "Wrench", "wrench_at"]


@dataclass(frozen=True)
class Wrench:
    """A force and a moment applied at a frame's origin, in world-aligned axes, over a time window.

    Args:
        frame: the frame (a link's or the tip's) whose origin the force acts at.
        force_N: ``[fx, fy, fz]`` [N] in world axes (default zero).
        torque_N_m: ``[mx, my, mz]`` [N m] in world axes (default zero).
        t_start_s: first time it acts [s] (default 0).
        t_end_s: time it stops [s] (default +inf: never); it acts on the periods that start in
            ``[t_start_s, t_end_s)``, held over each period like every disturbance.

    Raises:
        InvalidArgument: a value that is not finite, of the wrong length, or ``t_end_s <= t_start_s``.
    """

    frame: str
    force_N: Sequence[float] = (0.0, 0.0, 0.0)
    torque_N_m: Sequence[float] = (0.0, 0.0, 0.0)
    t_start_s: float = 0.0
    t_end_s: float = math.inf

    def __post_init__(self):
        if not isinstance(self.frame, str) or not self.frame:
            raise InvalidArgumentType("Wrench.frame", self.frame, "it must be a frame name",
                                      "Pass Wrench('tip', force_N=[fx, fy, fz]).")
        fix = "Pass Wrench(frame, force_N=[fx, fy, fz], torque_N_m=[mx, my, mz]) in world axes."
        object.__setattr__(self, "force_N", tuple(check_vector("Wrench.force_N", self.force_N, (3,), unit="N",
                                                               fix=fix)))
        object.__setattr__(self, "torque_N_m", tuple(check_vector("Wrench.torque_N_m", self.torque_N_m, (3,),
                                                                  unit="N m", fix=fix)))
        start = check_number("Wrench.t_start_s", self.t_start_s, unit="s", fix="Pass a finite start time [s].")
        end = check_number("Wrench.t_end_s", self.t_end_s, unit="s", allow_inf=True,
                           fix="Pass an end time [s] after t_start_s, or math.inf.")
        if not end > start:
            raise InvalidArgument("Wrench.t_end_s", self.t_end_s, f"it must be > t_start_s = {start:g} s",
                                  "Pass an end time after the start time.")
        object.__setattr__(self, "t_start_s", start)
        object.__setattr__(self, "t_end_s", end)

    @property
    def vector(self) -> np.ndarray:
        """[force (N); moment (N m)], shape (6,), the order of :meth:`Robot.frame_jacobian`'s rows."""
        return np.array([*self.force_N, *self.torque_N_m])

    def active(self, t: float) -> bool:
        """Whether it acts on the period that starts at ``t`` [s]."""
        return self.t_start_s <= t < self.t_end_s

    def generalized(self, robot: Robot, q: np.ndarray, t: float) -> np.ndarray:
        """The generalized forces ``J(q)^T w`` (nv,) [N m or N] at time ``t`` (zero outside its window)."""
        if not self.active(t):
            return np.zeros(robot.nv)
        return robot.frame_jacobian(q, self.frame).T @ self.vector


def _wrenches(value) -> list[Wrench] | None:
    """``value`` as a list of wrenches when it is a Wrench or a non-empty sequence of them, else None."""
    if isinstance(value, Wrench):
        return [value]
    if isinstance(value, list | tuple) and value and all(isinstance(w, Wrench) for w in value):
        return list(value)
    return None


class Disturbance:
    """A run's disturbance: checks ``f`` and its values, hands them to the plant each period.

    Args:
        f: ``f(t [s], q (nq,), v (nv,)) -> generalized forces (nv,) [N m or N]``, or a :class:`Wrench` or a list
            of them, or ``f(t, q, v) -> Wrench`` (a list of them, or None).
        robot: the simulated arm.
        plant: the run's plant; it must have ``set_disturbance(u_ext)`` (the package's engines do).

    Raises:
        InvalidArgumentType: ``f`` is neither callable nor wrenches.
        FrameNotFound: a wrench's frame is not in the arm.
        EngineError: the plant cannot take a disturbance.
    """

    def __init__(self, f: Callable | Wrench | Sequence[Wrench], robot: Robot, plant):
        fixed = _wrenches(f)
        if fixed is None and not callable(f):
            raise InvalidArgumentType("disturbance", f, "it must be a function f(t, q, v) -> joint torques (nv,) "
                                      "or a Wrench, a list of Wrench, or f(t, q, v) -> Wrench",
                                      "Pass e.g. disturbance=Wrench('tip', force_N=[0, 1, 0], t_start_s=0.5, "
                                      "t_end_s=0.6) or disturbance=lambda t, q, v: np.zeros(robot.nv).")
        for w in fixed or []:
            robot.frame_id(w.frame)  # FrameNotFound now, not within the run
        self.wrenches = fixed
        if not callable(getattr(plant, "set_disturbance", None)):
            raise EngineError(f"the {plant.engine} engine takes no disturbance (its plant has no set_disturbance); "
                              "use engine='pinocchio' or 'mujoco'")
        self.f, self.robot, self.plant = f, robot, plant

    def apply(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Evaluate the disturbance at (t, q, v), check it, hand it to the plant; returns it (nv,)."""
        value = self.wrenches if self.wrenches is not None else self.f(t, q.copy(), v.copy())
        if value is None:  # f(t, q, v) -> Wrench | None: no push now
            value = np.zeros(self.robot.nv)
        pushes = _wrenches(value)
        if pushes is not None:
            value = sum((w.generalized(self.robot, q, t) for w in pushes), np.zeros(self.robot.nv))
        try:
            d = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentType("disturbance(t, q, v)", value, f"it must return {self.robot.nv} numbers "
                                      f"(one generalized force per joint, in {list(self.robot.joint_names)}) or a "
                                      "Wrench", "Return an array of shape (nv,) [N m or N] or a Wrench.") from None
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
