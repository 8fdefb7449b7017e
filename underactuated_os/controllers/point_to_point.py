r"""Point-to-point positioning with fewer motors than joints, using the brakes (paper Sec. II-C).

The passive joints cannot be stopped by their brakes at an exact angle while they move (the brake acts with a
delay), so the supervisor goes through five modes for each target:

1. ``"setup"`` (brakes on): the active joints move by joint control to the configuration, found by inverse
   kinematics with the passive joints locked, where the active components start;
2. ``"operational"`` (brakes off): the active operational components move to the target's values by a
   minimum-jerk reference while the passive ones move as the dynamics dictate;
3. ``"joint"`` (brakes off): the active components become the passive joints' angles (plus, when there are more
   motors than passive joints, some active joints): they are driven to the target configuration's angles with zero
   velocity and acceleration (a quintic from the current state);
4. ``"stopping"``: the brakes are commanded on while the joint loop holds the passive joints still;
5. ``"positioning"`` (brakes on): the active joints move by joint control to the target configuration, then
   ``"hold"`` until the next target.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..coordinates import Cartesian, JointCoordinates, OperationalCoordinates
from ..exceptions import CoordinateError
from ..kinematics import inverse_kinematics
from ..model import Robot
from .gains import PIDGains
from .operational_space import OperationalSpaceController
from .supervisor import BrakedJointControl, StepOutput, Supervisor

__all__ = ["PointToPointSupervisor", "PointToPointTimes", "quintic"]


def quintic(p0, v0, a0, p1, T: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic from (p0, v0, a0) at 0 to (p1, 0, 0) at T, evaluated at t (clamped): position, velocity, accel."""
    p0, v0, a0, p1 = (np.asarray(x, dtype=float) for x in (p0, v0, a0, p1))
    t = min(max(t, 0.0), T)
    d = p1 - p0
    # p(t) = p0 + v0 t + a0 t^2/2 + c3 t^3 + c4 t^4 + c5 t^5 with p(T) = p1, p'(T) = p''(T) = 0
    c3 = (20 * d - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3)
    c4 = (-30 * d + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4)
    c5 = (12 * d - 6 * v0 * T - a0 * T**2) / (2 * T**5)
    p = p0 + v0 * t + a0 * t**2 / 2 + c3 * t**3 + c4 * t**4 + c5 * t**5
    v = v0 + a0 * t + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
    a = a0 + 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
    return p, v, a


@dataclass(frozen=True)
class PointToPointTimes:
    """Durations of the modes [s]."""

    setup: float = 0.5
    operational: float = 1.0
    joint: float = 1.0
    stopping: float = 0.1
    positioning: float = 0.8
    hold: float = 0.3


class PointToPointSupervisor(Supervisor):
    """Move the tip through a list of targets and stop there with every joint at rest (Sec. II-C).

    Args:
        robot: the controller's model.
        targets: tip positions, each with one value per component of ``coords`` [m].
        start: where the first leg's operational mode starts (one value per component; only its active components
            are used: they are reached by inverse kinematics on the active joints with the brakes on). Default:
            where the arm is.
        q_guess: configuration that picks the inverse-kinematics branch of the first target (default: the start).
        coords: operational coordinates of the targets (default: Cartesian x, y of the tip).
        operational_coords: coordinates of the operational mode (default: ``coords``); for instance
            :class:`~underactuated_os.coordinates.Polar` with ``phi`` active swings the arm about its base.
        active: the components of ``operational_coords`` active in the operational mode (default: its first r).
        gains: PID gains of the operational and joint modes (default: triple pole at 10 rad/s).
        times: durations of the modes.
        joint_gains: PD gains of the braked joint control.

    Raises:
        CoordinateError: fewer motors than passive joints (the joint mode needs one active component per passive
            joint).
    """

    def __init__(
        self,
        robot: Robot,
        targets: Sequence[Sequence[float]],
        *,
        start: Sequence[float] | None = None,
        q_guess: np.ndarray | None = None,
        coords: OperationalCoordinates | None = None,
        operational_coords: OperationalCoordinates | None = None,
        active: Sequence[str] | None = None,
        gains: PIDGains | None = None,
        times: PointToPointTimes | None = None,
        joint_gains: PIDGains | None = None,
    ):
        if robot.nq != robot.nv:
            raise CoordinateError("point-to-point positioning needs revolute/prismatic joints (nq == nv)")
        if robot.n_active < robot.n_passive:
            raise CoordinateError(
                f"{robot.n_active} motors cannot stop {robot.n_passive} passive joints at once: the joint mode "
                "needs at least as many motors as passive joints")
        self.robot = robot
        self.target_coords = coords if coords is not None else Cartesian(robot, axes="xy")
        # the logged components are those of the operational mode
        self.coords = self.op_coords = operational_coords if operational_coords is not None else self.target_coords
        self.active = tuple(active) if active is not None else tuple(self.op_coords.names[: robot.n_active])
        self.gains = gains if gains is not None else PIDGains.triple_pole(10.0)
        self.times = times if times is not None else PointToPointTimes()
        self.targets = [np.asarray(t, dtype=float).reshape(self.target_coords.size) for t in targets]
        self.q_guess = q_guess
        self.start = start
        self.op = OperationalSpaceController(robot, self.op_coords, self.active, self.gains)
        extra = list(robot.active_joints[: robot.n_active - robot.n_passive])
        self.joint_coords = JointCoordinates(robot, list(robot.passive_joints) + extra)
        self.jc = OperationalSpaceController(robot, self.joint_coords, list(self.joint_coords.names), self.gains)
        self.braked = BrakedJointControl(robot, joint_gains)
        self.goals: list[np.ndarray] = []
        self.reset()

    # ------------------------------------------------------------------ planning
    def _plan(self, q_start: np.ndarray) -> None:
        guess = q_start if self.q_guess is None else np.asarray(self.q_guess, dtype=float)
        self.goals = []
        for target in self.targets:
            guess = inverse_kinematics(self.target_coords, target, guess)
            self.goals.append(guess.copy())

    def _setup_goal(self, q) -> np.ndarray:
        """Active joints' goal of the setup mode: where the active components reach the leg's start values."""
        if "qa_setup" not in self._start:
            start = self.start if self._k == 0 else None
            if start is None:
                self._start["qa_setup"] = self._start["q"][self.robot.active_idx]
            else:
                x_start = self.op_coords.value(inverse_kinematics(self.target_coords, start, self._start["q"]))
                rows = self.op.active_rows
                qs = inverse_kinematics(self.op_coords, x_start[rows], self._start["q"],
                                        components=list(self.active), joints=list(self.robot.active_joints))
                self._start["qa_setup"] = qs[self.robot.active_idx]
        return self._start["qa_setup"]

    def controllers(self) -> list:
        return [self.op, self.jc]

    def reset(self) -> None:
        self.op.reset()
        self.jc.reset()
        self._k = 0  # target index
        self._mode = None
        self._t0 = 0.0
        self._start: dict = {}

    def _enter(self, mode: str, t: float, q, v, events: list, **info) -> None:
        self._mode = mode
        self._t0 = t
        self._start = {"q": np.array(q), "v": np.array(v), **info}
        events.append({"kind": "mode", "mode": mode, "target": self._k})

    # ------------------------------------------------------------------ control
    def step(self, t, q, v, brake_engaged):
        events: list[dict] = []
        r = self.robot
        ia = r.active_idx
        if self._mode is None:
            self._plan(np.asarray(q, dtype=float))
            if brake_engaged:
                self._enter("setup", t, q, v, events)
            else:  # released from the start: the operational move starts here
                self._enter("operational", t, q, v, events, x0=self.op_coords.value(q)[self.op.active_rows])
        goal = self.goals[min(self._k, len(self.goals) - 1)]
        tau_elapsed = t - self._t0
        T = self.times
        rows = self.op.active_rows
        p = self.op_coords.evaluate(q, v).value
        x_goal = self.op_coords.value(goal)[rows]
        nan = np.full(len(rows), np.nan)
        brake_cmd = None
        measure = float("nan")
        x_des, xd_des = nan, nan  # set by the operational mode

        mode = self._mode
        zero_a = np.zeros(len(ia))
        if mode == "released_wait" and not brake_engaged:
            self.op.reset()
            self._enter("operational", t, q, v, events, x0=p[rows].copy())
            mode, tau_elapsed = "operational", 0.0
        if mode in ("setup", "released_wait", "positioning", "hold"):
            # brakes on: the active joints follow a quintic to their mode's goal
            if mode in ("setup", "positioning"):
                qa_to, dur = (self._setup_goal(q), T.setup) if mode == "setup" else (goal[ia], T.positioning)
                qa, qda, qdda = quintic(self._start["q"][ia], zero_a, zero_a, qa_to, dur, tau_elapsed)
            else:  # hold still: where the brakes were released from, or at the goal
                qa, qda, qdda = (self._start["q"][ia] if mode == "released_wait" else goal[ia]), zero_a, zero_a
            tau = self.braked.torque(q, v, qa, qda, qdda)
            if mode == "setup" and tau_elapsed >= T.setup:
                brake_cmd = False
                self._enter("released_wait", t, q, v, events)
            elif mode == "positioning" and tau_elapsed >= T.positioning:
                self._enter("hold", t, q, v, events)
            elif mode == "hold" and tau_elapsed >= T.hold and self._k + 1 < len(self.goals):
                self._k += 1
                self._enter("setup", t, q, v, events)
        elif mode == "operational":
            x0 = self._start.get("x0", p[rows])
            s = min(tau_elapsed / T.operational, 1.0)
            d = x_goal - x0
            x_des = x0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
            xd_des = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T.operational
            xdd = d * (60 * s - 180 * s**2 + 120 * s**3) / T.operational**2
            cmd = self.op.command(q, v, x_des, xd_des, xdd, t=t)
            tau, measure = cmd.tau, cmd.measure
            if tau_elapsed >= T.operational:
                self.jc.reset()
                js = self.joint_coords.evaluate(q, v)
                self._enter("joint", t, q, v, events, j0=js.value.copy(), jd0=js.velocity.copy())
        elif mode in ("joint", "stopping"):
            j_goal = self.joint_coords.value(goal)
            if mode == "joint":
                jr, jdr, jddr = quintic(self._start["j0"], self._start["jd0"], np.zeros_like(j_goal), j_goal,
                                        T.joint, tau_elapsed)
            else:
                jr, jdr, jddr = j_goal, np.zeros_like(j_goal), np.zeros_like(j_goal)
            cmd = self.jc.command(q, v, jr, jdr, jddr, t=t)
            tau, measure = cmd.tau, cmd.measure
            if mode == "joint" and tau_elapsed >= T.joint:
                brake_cmd = True
                self._enter("stopping", t, q, v, events)
            elif mode == "stopping" and brake_engaged:
                self._enter("positioning", t, q, v, events)
        else:  # pragma: no cover - exhaustive
            raise RuntimeError(mode)
        if mode != "operational":
            x_des, xd_des = x_goal, np.zeros(len(rows))
        return StepOutput(np.asarray(tau, dtype=float), mode, p, x_des, xd_des, x_des - p[rows], measure,
                          brake_command=brake_cmd, events=events)
