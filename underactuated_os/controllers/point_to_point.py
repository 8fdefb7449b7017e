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

The operational mode is planned with the advisor (:mod:`.p2p_planning`): the motion is predicted on the model and,
where the active components would come near a dynamic singularity, another candidate set takes over, so the move
stays regular whichever set it starts with. A singularity that is met anyway (a plant that differs from the model)
is handled by the policy, as in :class:`~.supervisor.TrackingSupervisor`: ``"raise"``, ``"brake"`` (the brakes are
engaged and the active joints hold still for the rest of the run) or ``"switch"`` (another set takes over now:
``switch_to``, or the advisor's choice). As in the tracking supervisor, a leg never switches back to a set it
left, and where no other set completes the move the policy falls back to the brakes (an event ``kind:
"fallback"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..checks import check_choice
from ..coordinates import Cartesian, JointCoordinates, OperationalCoordinates
from ..exceptions import CoordinateError, DynamicSingularityError
from ..kinematics import inverse_kinematics
from ..model import Robot
from .gains import PIDGains
from .operational_space import OperationalSpaceController
from .p2p_planning import OperationalPlanner, PlannedSegment, Segment, describe, quintic
from .supervisor import POLICIES, BrakedJointControl, StepOutput, Supervisor

__all__ = ["PointToPointSupervisor", "PointToPointTimes", "quintic"]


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
        active: the components of ``operational_coords`` that start each operational mode. Default: the first r
            of ``operational_coords`` when they are given, else the advisor's choice at each leg's start.
        gains: PID gains of the operational and joint modes (default: triple pole at 10 rad/s).
        times: durations of the modes.
        joint_gains: PD gains of the braked joint control.
        plan: plan the operational mode with the advisor (switch sets before a singularity); False runs the
            starting set alone, as the paper does.
        switch_level: the plan replaces a set whose coupling measure falls below this (> the threshold).
        policy: one of :data:`~.supervisor.POLICIES`, for a singularity met despite the plan.
        switch_to: the components of ``operational_coords`` the ``"switch"`` policy makes active (default: the
            advisor's choice at that state).

    Attributes:
        plans: per leg, the plan of its operational mode (a list of :class:`~.p2p_planning.PlannedSegment`).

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
        plan: bool = True,
        switch_level: float = 0.03,
        policy: str = "raise",
        switch_to: Sequence[str] | None = None,
    ):
        if robot.nq != robot.nv:
            raise CoordinateError("point-to-point positioning needs revolute/prismatic joints (nq == nv)")
        if robot.n_active < robot.n_passive:
            raise CoordinateError(
                f"{robot.n_active} motors cannot stop {robot.n_passive} passive joints at once: the joint mode "
                "needs at least as many motors as passive joints")
        check_choice("policy", policy, POLICIES, "Pass policy='raise', 'brake' or 'switch'.")
        self.robot = robot
        self.target_coords = coords if coords is not None else Cartesian(robot, axes="xy")
        # the logged components are those of the operational mode
        self.coords = self.op_coords = operational_coords if operational_coords is not None else self.target_coords
        self.auto = active is None and operational_coords is None
        """Whether the advisor chooses the set that starts each operational mode."""
        names = self.op_coords.names
        self.active = tuple(active) if active is not None else tuple(names[: robot.n_active])
        self.gains = gains if gains is not None else PIDGains.triple_pole(10.0)
        self.times = times if times is not None else PointToPointTimes()
        self.targets = [np.asarray(t, dtype=float).reshape(self.target_coords.size) for t in targets]
        self.q_guess = q_guess
        self.start = start
        self.policy = policy
        self.planning = bool(plan)
        self.op = (OperationalSpaceController(robot, self.op_coords, self.active, self.gains)
                   if not self.auto or len(self.active) == robot.n_active else None)
        self.switch_to = None
        if switch_to is not None:
            self.switch_to = OperationalSpaceController(robot, self.op_coords, list(switch_to), self.gains)
        extra = list(robot.active_joints[: robot.n_active - robot.n_passive])
        self.joint_coords = JointCoordinates(robot, list(robot.passive_joints) + extra)
        self.jc = OperationalSpaceController(robot, self.joint_coords, list(self.joint_coords.names), self.gains)
        self.braked = BrakedJointControl(robot, joint_gains)
        self.planner = OperationalPlanner(robot, self.gains, switch_level=switch_level,
                                          threshold=self.jc.singularity_threshold, joint_controller=self.jc,
                                          joint_duration=self.times.joint)
        """Predicts the operational mode on the model and chooses the sets (:mod:`.p2p_planning`)."""
        self.goals: list[np.ndarray] = []
        self.plans: list[list[PlannedSegment]] = []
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
            if start is None or self.op is None:
                self._start["qa_setup"] = self._start["q"][self.robot.active_idx]
            else:
                x_start = self.op_coords.value(inverse_kinematics(self.target_coords, start, self._start["q"]))
                rows = self.op.active_rows
                qs = inverse_kinematics(self.op_coords, x_start[rows], self._start["q"],
                                        components=list(self.active), joints=list(self.robot.active_joints))
                self._start["qa_setup"] = qs[self.robot.active_idx]
        return self._start["qa_setup"]

    def _start_operational(self, q, v, events: list) -> None:
        """Plan the leg's operational mode from the state where the brakes came free."""
        goal = self.goals[min(self._k, len(self.goals) - 1)]
        T = self.times.operational
        first = None if self.auto else self.planner.segment(self.op, q, v, 0.0, T, goal, first=True)
        if self.planning or first is None:
            segs, plan = self.planner.plan(first, q, v, 0.0, T, goal)
        else:
            segs, plan = [first], [PlannedSegment(0.0, first.components, T, float("nan"))]
        if not segs:  # the advisor found no regular set here: the policy decides at the first command
            ctrl = self.op if self.op is not None else self.planner.controller(self.planner.pool.sets[0].components)
            segs = [self.planner.segment(ctrl, q, v, 0.0, T, goal, first=True)]
        self._planned = plan
        self._seg_i = 0
        self._left: set[tuple[str, ...]] = set()  # the sets this leg switched away from
        self._seg = segs[0]
        self._seg.controller.reset()
        self._report = self._seg.controller
        self.plans.append(plan)
        events.append({"kind": "plan", "target": self._k, "plan": describe(plan),
                       "segments": [p.as_event() for p in plan]})

    def _switch(self, seg: Segment, tau: float, q, v, events: list, reason: str, measure: float) -> None:
        events.append({"kind": "switch", "from": list(self._seg.components), "to": list(seg.components),
                       "reason": reason, "measure": float(measure)})
        self._left.add(tuple(self._seg.components))  # the guard never switches back to a set this leg left
        self._seg = seg
        self._guard_failed = False
        seg.controller.reset()

    def _replan(self, tau: float, q, v, events: list, reason: str, measure: float) -> bool:
        """Let the advisor choose the set that takes over now; False (nothing changed) when no set is predicted to
        complete the move from here.
        """
        goal = self.goals[min(self._k, len(self.goals) - 1)]
        segs, plan = self.planner.plan(None, q, v, tau, self.times.operational, goal,
                                       exclude=[tuple(self._seg.components), *sorted(self._left)])
        if not segs or not plan[-1].complete:
            events.append({"kind": "replan_failed", "reason": reason, "measure": float(measure)})
            return False
        self._switch(segs[0], tau, q, v, events, reason, measure)
        self._planned = self._planned[: self._seg_i + 1] + plan
        self._seg_i += 1
        events.append({"kind": "plan", "target": self._k, "plan": describe(plan),
                       "segments": [p.as_event() for p in plan]})
        return True

    def controllers(self) -> list:
        own = [c for c in (self.op, self.jc, self.switch_to) if c is not None]
        return own + [c for c in self.planner.controllers() if c not in own]

    def set_control_dt(self, dt: float) -> None:
        self.planner.dt = float(dt)
        super().set_control_dt(dt)

    def reset(self) -> None:
        for c in self.controllers():
            c.reset()
        self._k = 0  # target index
        self._mode = None
        self._t0 = 0.0
        self._start: dict = {}
        self.plans = []
        self._planned: list[PlannedSegment] = []
        self._seg: Segment | None = None
        self._seg_i = 0
        self._report = self.op
        self._braked_for_good = False
        self._guard_failed = False  # the guard found no set to take over the current segment: it does not retry
        self._left = set()
        self._hold: tuple | None = None

    def _enter(self, mode: str, t: float, q, v, events: list, **info) -> None:
        self._mode = mode
        self._t0 = t
        self._start = {"q": np.array(q), "v": np.array(v), **info}
        events.append({"kind": "mode", "mode": mode, "target": self._k})

    # ------------------------------------------------------------------ control
    def _operational(self, t, tau_elapsed, q, v, p, events):
        """One period of the operational mode (planned switches, the guard, the policy).

        Returns:
            (tau, x_des, xd_des, error, measure, whether the mode is over), or None when the 'brake' policy acts.
        """
        planned = self._planned
        nxt = self._seg_i + 1
        if nxt < len(planned) and tau_elapsed >= planned[nxt].t0 - 1e-9:
            goal = self.goals[min(self._k, len(self.goals) - 1)]
            p = planned[nxt]
            seg = self.planner.segment(self.planner.controller(p.components), q, v, tau_elapsed, p.duration, goal)
            self._switch(seg, tau_elapsed, q, v, events, "planned", self._seg.controller.measure(q))
            self._seg_i = nxt
        seg = self._seg
        x_des, xd_des, xdd = seg.reference(tau_elapsed)
        try:
            cmd = seg.controller.command(q, v, x_des, xd_des, xdd, t=t)
        except DynamicSingularityError as e:
            if self.policy == "raise":
                raise
            events.append({"kind": "singularity", "policy": self.policy, "measure": e.measure,
                           "threshold": e.threshold, "q": list(map(float, np.asarray(q)))})
            if self.policy == "switch":
                if (self.switch_to is not None and self._seg.controller is not self.switch_to
                        and tuple(self.switch_to.active) not in self._left):
                    goal = self.goals[min(self._k, len(self.goals) - 1)]
                    rest = max(seg.t_end - tau_elapsed, self.planner.min_duration)
                    self._switch(self.planner.segment(self.switch_to, q, v, tau_elapsed, rest, goal), tau_elapsed,
                                 q, v, events, "policy", e.measure)
                    self._planned = self._planned[: self._seg_i + 1]
                elif not self._replan(tau_elapsed, q, v, events, "policy", e.measure):
                    events.append({"kind": "fallback", "policy": "brake", "from": "switch", "measure": e.measure,
                                   "reason": "no candidate set that this leg has not left completes the move "
                                             "from here"})
                    return None  # no set completes the move from here: brake
                return self._operational(t, tau_elapsed, q, v, p, events)
            return None  # brake
        # the guard: a plant that differs from the model nears a singularity the plan did not foresee
        soon = nxt < len(planned) and planned[nxt].t0 - tau_elapsed < 0.05
        if (self.planning and cmd.measure < self.planner.switch_level and not soon and not self._guard_failed
                and self._seg_i < self.planner.max_switches):
            self._guard_failed = not self._replan(tau_elapsed, q, v, events, "guard", cmd.measure)
        seg_end = max(s.t0 + s.duration for s in self._planned) if self._planned else seg.t_end
        return cmd.tau, x_des, xd_des, x_des - self._values(seg.controller, p, q), cmd.measure, (
            tau_elapsed >= max(seg_end, seg.t_end))

    def _values(self, ctrl: OperationalSpaceController | None, p: np.ndarray, q) -> np.ndarray:
        """The values of ``ctrl``'s active components at q (``p`` holds those of the logged coordinates)."""
        if ctrl is None:
            return np.full(self.robot.n_active, np.nan)
        if ctrl.coords is self.op_coords:
            return p[ctrl.active_rows]
        return ctrl.coords.value(q)[ctrl.active_rows]

    def _brake_for_good(self, t: float, q, v, events, brake_engaged: bool = False) -> np.ndarray:
        """Brakes on for the rest of the run; the active joints come to rest smoothly (a quintic over
        ``times.stopping`` x 3 from their velocity, not a jump to a hold) and stay there.
        """
        ia = self.robot.active_idx
        if not self._braked_for_good:
            self._braked_for_good = True
            events.append({"kind": "mode", "mode": "braked", "target": self._k})
        if self._hold is None or (brake_engaged and not self._hold[5]):  # again once the brakes hold
            qa, va = self.robot.angles(q)[ia].copy(), np.asarray(v, dtype=float)[ia].copy()
            T = 3 * self.times.stopping
            self._hold = (t, qa, va, qa + 0.5 * va * T, T, brake_engaged)
        t0, qa, va, q_stop, T, _ = self._hold
        ref = quintic(qa, va, np.zeros_like(qa), q_stop, T, t - t0)
        return self.braked.torque(q, v, *ref)

    def step(self, t, q, v, brake_engaged):
        events: list[dict] = []
        r = self.robot
        ia = r.active_idx
        if self._mode is None:
            self._plan(np.asarray(q, dtype=float))
            if brake_engaged:
                self._enter("setup", t, q, v, events)
            else:  # released from the start: the operational move starts here
                self._enter("operational", t, q, v, events)
                self._start_operational(q, v, events)
        goal = self.goals[min(self._k, len(self.goals) - 1)]
        tau_elapsed = t - self._t0
        T = self.times
        p = self.op_coords.evaluate(q, v).value
        report = self._report
        nan = np.full(r.n_active, np.nan)
        x_goal = report.coords.value(goal)[report.active_rows] if report is not None else nan
        brake_cmd = None
        measure = float("nan")
        x_des, xd_des, err = nan, nan, nan  # set by the operational mode

        mode = "braked" if self._braked_for_good else self._mode
        zero_a = np.zeros(len(ia))
        if mode == "released_wait" and not brake_engaged:
            self._enter("operational", t, q, v, events)
            self._start_operational(q, v, events)
            mode, tau_elapsed = "operational", 0.0
        if mode == "braked":  # the 'brake' policy engaged the brakes for the rest of the run
            tau = self._brake_for_good(t, q, v, events, brake_engaged)
        elif mode in ("setup", "released_wait", "positioning", "hold"):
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
            out = self._operational(t, tau_elapsed, q, v, p, events)
            if out is None:  # the 'brake' policy
                tau, mode, brake_cmd = self._brake_for_good(t, q, v, events), "braked", True
            else:
                tau, x_des, xd_des, err, measure, done = out
                if done:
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
            try:
                cmd = self.jc.command(q, v, jr, jdr, jddr, t=t)
            except DynamicSingularityError as e:  # no other set can stop the passive joints: brake
                if self.policy == "raise":
                    raise
                events.append({"kind": "singularity", "policy": self.policy, "measure": e.measure,
                               "threshold": e.threshold, "q": list(map(float, np.asarray(q)))})
                tau, mode, brake_cmd = self._brake_for_good(t, q, v, events), "braked", True
            else:
                tau, measure = cmd.tau, cmd.measure
                if mode == "joint" and tau_elapsed >= T.joint:
                    brake_cmd = True
                    self._enter("stopping", t, q, v, events)
                elif mode == "stopping" and brake_engaged:
                    self._enter("positioning", t, q, v, events)
        else:  # pragma: no cover - exhaustive
            raise AssertionError(f"unknown mode {mode!r}")
        if mode != "operational":
            x_des, xd_des = x_goal, np.zeros(r.n_active)
            err = x_des - self._values(report, p, q)
        return StepOutput(np.asarray(tau, dtype=float), mode, p, x_des, xd_des, err, measure,
                          brake_command=brake_cmd, events=events)
