r"""The operational phase of a point-to-point move, planned with the advisor (Sec. II-C, Sec. II-D).

In the operational mode the r active components move to their values at the target configuration while the
passive joints move as the dynamics dictate, so whether a set of active components stays regular is only known
by predicting the motion. :class:`OperationalPlanner` predicts it on the controller's model: the closed loop of
:class:`~.operational_space.OperationalSpaceController` on the model, its torque held over each control period and
the model integrated by RK4 (a prediction, not the simulator). Where the current set's coupling measure falls
below ``switch_level`` it switches to another candidate set of the advisor
(:class:`~underactuated_os.advisor.SetPool`): it tries the sets that are regular there, predicts the rest of the
move with each, and keeps the one whose worst measure (over the rest of the move, and over the straight joint
path of the joint mode from where the move ends to the target configuration) is largest.

A :class:`Segment` is one set's part of the move: the first follows the minimum-jerk reference of the paper's
operational mode; a set that takes over follows a quintic from its components' values and rates at the switch to
their target values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..advisor import ComponentSet, SetPool
from ..model import Robot
from .gains import PIDGains
from .operational_space import OperationalSpaceController
from .prediction import Prediction, predict_loop

__all__ = ["OperationalPlanner", "PlannedSegment", "Segment", "describe", "minimum_jerk", "quintic"]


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


class _Quintic:
    """:func:`quintic` with its coefficients computed once (the planner evaluates it thousands of times)."""

    def __init__(self, p0, v0, a0, p1, T: float):
        p0, v0, a0, p1 = (np.asarray(x, dtype=float) for x in (p0, v0, a0, p1))
        d = p1 - p0
        self.T = float(T)
        self.c = (p0, v0, a0 / 2, (20 * d - 12 * v0 * T - 3 * a0 * T**2) / (2 * T**3),
                  (-30 * d + 16 * v0 * T + 3 * a0 * T**2) / (2 * T**4), (12 * d - 6 * v0 * T - a0 * T**2) / (2 * T**5))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = min(max(t, 0.0), self.T)
        c0, c1, c2, c3, c4, c5 = self.c
        p = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))))
        v = c1 + t * (2 * c2 + t * (3 * c3 + t * (4 * c4 + t * 5 * c5)))
        a = 2 * c2 + t * (6 * c3 + t * (12 * c4 + t * 20 * c5))
        return p, v, a


def minimum_jerk(x0, x1, T: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk move from rest at x0 to rest at x1 in T, at t (clamped to [0, T]): position, rate, accel."""
    s = min(max(t / T, 0.0), 1.0)
    d = np.asarray(x1, dtype=float) - np.asarray(x0, dtype=float)
    return (x0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5), d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            d * (60 * s - 180 * s**2 + 120 * s**3) / T**2)


@dataclass
class Segment:
    """One active-component set's part of the operational phase (times relative to the phase's start [s])."""

    controller: OperationalSpaceController
    t0: float
    """Start [s]."""
    duration: float
    """Length of its reference [s]."""
    x0: np.ndarray
    """The components' values at the start, shape (r,)."""
    xd0: np.ndarray
    """Their rates at the start (zero for the first segment), shape (r,)."""
    x_goal: np.ndarray
    """Their values at the target configuration, shape (r,)."""
    first: bool = False
    """The first segment follows the minimum-jerk reference from rest; later ones a quintic from (x0, xd0)."""

    def __post_init__(self):
        self._quintic = None if self.first else _Quintic(self.x0, self.xd0, np.zeros_like(self.x0), self.x_goal,
                                                          self.duration)

    @property
    def components(self) -> tuple[str, ...]:
        return self.controller.active

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, xd_d, xdd_d) at phase time t."""
        if self.first:
            return minimum_jerk(self.x0, self.x_goal, self.duration, t - self.t0)
        return self._quintic(t - self.t0)


@dataclass(frozen=True)
class PlannedSegment:
    """A segment of the plan: when its set takes over, which components, and its predicted worst measure."""

    t0: float
    """Start, relative to the operational phase's start [s]."""
    components: tuple[str, ...]
    duration: float
    """Length of its reference [s]."""
    min_measure: float
    """Predicted smallest coupling measure while it is active (on the model)."""
    complete: bool = True
    """For the last segment: the prediction reaches the target regular, with a joint mode that stops the passive
    joints (False: the best the planner found does not)."""

    def as_event(self) -> dict:
        return {"t0": self.t0, "components": list(self.components), "duration": self.duration,
                "min_measure": self.min_measure, "complete": self.complete}


@dataclass
class _Option:
    seg: Segment
    pred: Prediction
    score: float
    """Worst measure over the rest of the move and the joint mode (0 when either fails)."""
    clean: bool = False
    """The predicted joint mode leaves the passive joints slower than ``stop_speed`` for the brakes."""

    @property
    def key(self) -> tuple:
        return (self.pred.done and not self.pred.failed and self.clean, self.score, self.pred.t)


class OperationalPlanner:
    """Plans, and re-plans, which active components carry the operational phase (see the module docstring).

    A set whose prediction falls below ``switch_level`` is replaced at the latest earlier moment (on a grid of
    ``trace_s``) from which a regular candidate set completes the move with a worst measure of at least ``good``
    (else at the moment that gives the best worst measure).

    Args:
        robot: the controller's model.
        gains: PID gains of the operational mode.
        dt: control period [s].
        switch_level: a set is replaced before its coupling measure falls below this (above the controllers'
            threshold, so the switch happens before the controller would refuse).
        threshold: the coupling threshold of the controllers it builds.
        tries: how many regular sets are predicted at a switch.
        max_switches: switches per operational phase at most.
        min_duration: a set that takes over gets at least this long to reach its target values [s].
        joint_controller: the joint mode's controller (the plan predicts the joint mode after the operational
            one, so that it stays regular and bounded too), or None.
        joint_duration: the joint mode's length [s].
        max_speed: a predicted joint speed above this counts as a failure [rad/s or m/s].
        stop_speed: the passive joints must end the predicted joint mode slower than this for the brakes to lock
            them where they should [rad/s or m/s].
        trace_s: spacing of the moments where a switch is considered [s].
        good: a worst measure that ends the search for an earlier switch.
        pool: the candidate sets (default: the advisor's for the robot).
    """

    def __init__(self, robot: Robot, gains: PIDGains, *, dt: float = 0.002, switch_level: float = 0.03,
                 threshold: float = 1e-2, tries: int = 3, max_switches: int = 4, min_duration: float = 0.5,
                 joint_controller: OperationalSpaceController | None = None, joint_duration: float = 1.0,
                 max_speed: float = 50.0, stop_speed: float = 2e-4, trace_s: float = 0.1, good: float = 0.1,
                 pool: SetPool | None = None):
        self.robot = robot
        self.gains = gains
        self.dt = float(dt)
        self.switch_level = float(switch_level)
        self.threshold = float(threshold)
        self.tries = int(tries)
        self.max_switches = int(max_switches)
        self.min_duration = float(min_duration)
        self.joint_controller = joint_controller
        self.joint_duration = float(joint_duration)
        self.max_speed = float(max_speed)
        self.stop_speed = float(stop_speed)
        self.trace_s = float(trace_s)
        self.good = float(good)
        self.pool = pool if pool is not None else SetPool(robot)
        self._controllers: dict[tuple[str, ...], OperationalSpaceController] = {}

    # ------------------------------------------------------------------ sets and their controllers
    def controller(self, components: Sequence[str]) -> OperationalSpaceController:
        """The operational-space controller of a candidate set (built once)."""
        key = tuple(components)
        if key not in self._controllers:
            cs = next((s for s in self.pool.sets if s.components == key), None)
            if cs is None:
                raise KeyError(key)
            self._controllers[key] = OperationalSpaceController(
                self.robot, cs.coordinates(self.robot, self.pool.frame), list(key), self.gains, dt=self.dt,
                singularity_threshold=self.threshold)
        ctrl = self._controllers[key]
        ctrl.dt = self.dt
        return ctrl

    def controllers(self) -> list[OperationalSpaceController]:
        """The controllers built so far (their control period follows the supervisor's)."""
        return list(self._controllers.values())

    def candidates(self, q: np.ndarray, exclude: Sequence[tuple[str, ...]] = ()) -> list[ComponentSet]:
        """The candidate sets regular at q with a measure of at least twice the switch level, best first."""
        kin, dyn = self.pool.at(self.robot.angles(q)[None])
        ok = [s for s in np.argsort(-dyn[0], kind="stable")
              if dyn[0, s] >= 2 * self.switch_level and kin[0, s] >= 1e-3
              and self.pool.sets[s].components not in exclude]
        return [self.pool.sets[s] for s in ok[: self.tries]]

    def segment(self, ctrl: OperationalSpaceController, q, v, t0: float, T: float, goal: np.ndarray,
                first: bool = False) -> Segment:
        """The segment of ``ctrl``'s components from the state (q, v) at phase time t0 to the target ``goal``."""
        s = ctrl.coords.evaluate(q, v)
        rows = ctrl.active_rows
        x0 = s.value[rows].copy()
        if first:  # the paper's operational mode: straight to the target's values
            x_goal = ctrl.coords.value(goal)[rows]
        else:  # the shortest way for angles (phi, joint angles that wrap)
            x_goal = x0 + ctrl.coords.error(ctrl.coords.value(goal), s.value)[rows]
        xd0 = np.zeros(len(rows)) if first else s.velocity[rows].copy()
        return Segment(ctrl, t0, T, x0, xd0, x_goal, first)

    # ------------------------------------------------------------------ prediction
    def predict(self, seg: Segment, q, v, t: float, t_end: float) -> Prediction:
        """Predict the closed loop of ``seg`` on the model from (q, v) at phase time t until ``t_end``, stopping
        early where its measure falls below the switch level.
        """
        return self._loop(seg.controller, seg.reference, q, v, t, t_end, self.switch_level)

    def predict_joint_mode(self, q, v, goal: np.ndarray) -> Prediction:
        """Predict the joint mode from (q, v): the joint components to their values at ``goal`` by a quintic."""
        jc = self.joint_controller
        s = jc.coords.evaluate(q, v)
        j0, jd0, j1 = s.value.copy(), s.velocity.copy(), jc.coords.value(goal)
        reference = _Quintic(j0, jd0, np.zeros_like(j0), j1, self.joint_duration)
        return self._loop(jc, reference, q, v, 0.0, self.joint_duration, self.threshold)

    def _loop(self, ctrl: OperationalSpaceController, reference, q, v, t: float, t_end: float,
              floor: float) -> Prediction:
        """The closed loop of ``ctrl`` on ``reference(t)`` on the model (:func:`.prediction.predict_loop`), until
        ``t_end`` or a measure below ``floor``.
        """
        return predict_loop(ctrl, reference, q, v, t, t_end, dt=self.dt, floor=floor, max_speed=self.max_speed,
                            trace_s=self.trace_s)

    def _choose(self, q, v, t: float, T: float, goal: np.ndarray, exclude) -> _Option | None:
        """The candidate set to take over at (q, v, t), predicted to the end of the move: the first (by measure
        at q) that completes it with a worst measure of at least ``good``, else the best; None if none is regular.
        """
        best = None
        for cs in self.candidates(q, exclude):
            seg = self.segment(self.controller(cs.components), q, v, t, max(T - t, self.min_duration), goal)
            opt = self._option(seg, q, v, goal)
            if best is None or opt.key > best.key:
                best = opt
            if best.key[0] and best.score >= self.good:
                break
        return best

    def _option(self, seg: Segment, q, v, goal) -> _Option:
        p = self.predict(seg, q, v, seg.t0, seg.t_end)
        score, clean = 0.0, False
        if p.done:
            score, clean = p.min_measure, True
            if self.joint_controller is not None:
                j = self.predict_joint_mode(p.q, p.v, goal)
                score = min(score, j.min_measure) if j.done else 0.0
                clean = j.done and float(np.abs(j.v[self.robot.passive_idx]).max()) < self.stop_speed
        return _Option(seg, p, score, clean)

    # ------------------------------------------------------------------ planning
    def plan(self, first: Segment | None, q, v, t: float, T: float, goal: np.ndarray,
             exclude: Sequence[tuple[str, ...]] = ()) -> tuple[list[Segment], list[PlannedSegment]]:
        """Plan the operational phase from the state (q, v) at phase time t.

        Args:
            first: the segment that starts now (the user's set), or None to let the advisor choose it.
            T: the nominal length of the phase [s] (a set that takes over at t gets ``max(T - t, min_duration)``).
            goal: the target configuration, shape (nq,).
            exclude: sets not to switch to.

        Returns:
            (the segments to run, their plan with predicted worst measures). An empty plan means that no
            candidate set is regular here.
        """
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        excluded = set(exclude)
        current = self._choose(q, v, t, T, goal, excluded) if first is None else self._option(first, q, v, goal)
        if current is None:
            return [], []
        segs: list[Segment] = []
        plan: list[PlannedSegment] = []
        for _ in range(self.max_switches):
            excluded.add(current.seg.components)
            if current.key[0] and current.score >= self.switch_level:
                break
            found: tuple[float, float, _Option] | None = None  # (switch time, worst before it, option)
            for ts, qs, vs, worst in reversed(current.pred.trace):
                if ts <= current.seg.t0 + 1e-9 and segs:
                    continue  # a set that just took over keeps at least one trace step
                opt = self._choose(qs, vs, ts, T, goal, excluded)
                if opt is not None and (found is None or opt.key > found[2].key):
                    found = (ts, worst, opt)
                if found is not None and found[2].key[0] and found[2].score >= self.good:
                    break
            if found is None or found[2].key <= current.key:
                break
            ts, worst, opt = found
            segs.append(current.seg)
            plan.append(PlannedSegment(current.seg.t0, current.seg.components, current.seg.duration, worst))
            current = opt
        segs.append(current.seg)
        plan.append(PlannedSegment(current.seg.t0, current.seg.components, current.seg.duration,
                                   current.pred.min_measure, bool(current.key[0])))
        return segs, plan

def describe(plan: Sequence[PlannedSegment]) -> str:
    """A one-line description of a plan, e.g. ``"x (0.00 s) -> joint1 (0.73 s)"``."""
    return " -> ".join(f"{', '.join(p.components)} ({p.t0:.2f} s)" for p in plan) if plan else "no regular set"

