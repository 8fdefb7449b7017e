r"""Supervisors: what the simulator (or a real-time loop) calls once per control period.

A supervisor decides the mode (brakes on: joint control of the active joints; brakes off: operational-space
control), computes the torque and may command the brakes. :class:`TrackingSupervisor` runs one
:class:`~underactuated_os.controllers.OperationalSpaceController` on one reference, with an optional braked
launch phase (Sec. II-C).

With the passive joints locked, the active joints obey :math:`M_{aa}\ddot q_a + b_a = \tau`, so they follow a
joint reference by computed torque:
:math:`\tau = M_{aa}(\ddot q_{a,d} + K_v(\dot q_{a,d} - \dot q_a) + K_p(q_{a,d} - q_a)) + b_a`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..checks import check_choice, check_number
from ..exceptions import DynamicSingularityError, InvalidArgument, KinematicSingularityError, PathError
from ..kinematics import Launch
from ..model import Robot
from .gains import PIDGains
from .operational_space import OperationalSpaceController
from .prediction import predict_loop

__all__ = ["POLICIES", "BrakedJointControl", "StepOutput", "Supervisor", "TrackingSupervisor", "start_run"]


def start_run(sup) -> None:
    """A run's start (``simulate``, ``ControlLoop``): the supervisor's :meth:`reset`, and every controller's on-line
    estimate back to its initial value (its ``reset_estimate``, e.g. the payload estimator's ``initial_mass``), so
    that two runs on the same controller are the same run; ``reset`` alone (a brake release within a run) keeps
    what was learnt.
    """
    sup.reset()
    for c in sup.controllers() if hasattr(sup, "controllers") else []:
        reset_estimate = getattr(c, "reset_estimate", None)
        if callable(reset_estimate):
            reset_estimate()


@dataclass
class StepOutput:
    """What a supervisor returns for one control period."""

    tau: np.ndarray
    """Torques of the active joints [N m], shape (r,)."""
    mode: str
    """A short name of the mode ("braked", "operational", ...)."""
    p: np.ndarray
    """Operational components at the measured state, shape (k,)."""
    x_des: np.ndarray
    """Reference of the active components (NaN where none), shape (r,)."""
    xd_des: np.ndarray
    """Reference velocity of the active components, shape (r,)."""
    error: np.ndarray
    """x_des - x, shape (r,)."""
    measure: float = float("nan")
    """Dynamic-singularity measure (NaN in braked modes)."""
    brake_command: bool | None = None
    """True to engage the passive brakes, False to release them, None to leave them."""
    stop: str | None = None
    """A reason to end the run after this period."""
    events: list[dict] = field(default_factory=list)
    """Events to record (each with ``kind``; the simulator adds ``t``)."""


_F64 = np.dtype(np.float64)
_ND = np.ndarray


def _flat(a) -> np.ndarray:
    """``np.asarray(a, dtype=float).reshape(-1)``, without the calls when ``a`` is already a 1-D float64 array."""
    if type(a) is np.ndarray and a.dtype is _F64 and a.ndim == 1:
        return a
    return np.asarray(a, dtype=float).reshape(-1)


class Supervisor:
    """Protocol of a supervisor: ``robot``, ``coords``, ``active``, ``reset()`` and ``step(...)``."""

    robot: Robot

    def reset(self) -> None:  # pragma: no cover - protocol
        raise NotImplementedError

    def set_control_dt(self, dt: float) -> None:
        """Give every controller of the supervisor the control period [s] (their integrators use it)."""
        for ctrl in self.controllers():
            ctrl.dt = float(dt)

    def controllers(self) -> list:
        """The operational-space controllers the supervisor runs."""
        return []

    def step(self, t: float, q: np.ndarray, v: np.ndarray, brake_engaged: bool) -> StepOutput:  # pragma: no cover
        raise NotImplementedError


class BrakedJointControl:
    """Computed-torque control of the active joints while the passive joints are locked by their brakes.

    Args:
        robot: the controller's model.
        gains: PD gains of the joint loop (default: a double pole at 40 rad/s).
    """

    def __init__(self, robot: Robot, gains: PIDGains | None = None):
        self.robot = robot
        self.gains = gains if gains is not None else PIDGains.double_pole(40.0)
        self._kp, self._kv, _ = self.gains.arrays(robot.n_active)

    def torque(self, q, v, qa_des, qda_des, qdda_des) -> np.ndarray:
        """Torques [N m], shape (r,), for the active joints' reference (positions, velocities, accelerations)."""
        r = self.robot
        ia = r.active_idx
        v_locked = np.array(v, dtype=float)
        v_locked[r.passive_idx] = 0.0
        terms = r.terms(q, v_locked)
        qa = r.angles(q)[ia]
        a = qdda_des + self._kv * (qda_des - v_locked[ia]) + self._kp * (qa_des - qa)
        return terms.M[np.ix_(ia, ia)] @ a + terms.b_a


POLICIES = ("raise", "brake", "switch")
"""What a supervisor does when the controller nears a dynamic singularity (Sec. II-D)."""


class TrackingSupervisor(Supervisor):
    """Operational-space tracking of one reference, with an optional braked launch phase and a singularity policy.

    While the brakes are engaged the active joints follow ``launch`` (or hold where they were when the brakes
    engaged); when they are released the integrator is cleared and the operational-space controller takes over.

    Near a dynamic singularity (the controller's coupling measure below its ``singularity_threshold``) the policy
    decides, and every event goes to the log with its time and measure:

    - ``"raise"``: the :class:`~underactuated_os.exceptions.DynamicSingularityError` propagates (the simulator
      attaches the log so far);
    - ``"brake"``: the passive brakes are engaged and the active joints hold their position for the rest of the run;
    - ``"switch"``: the components ``switch_to`` become active (Sec. II-D: where one choice is singular the other
      generally is not); they continue at the velocity they had. The original components become active again
      only once they are clear of the singular set they left: their measure is above ``hysteresis`` times the
      threshold (the hysteresis) and a prediction on the model of their closed loop over the next ``guard_s``
      (:func:`~.prediction.predict_loop`) keeps it above that level (the guard: switching back must not bring the
      arm back into that set). Where the ``switch_to`` components are singular too (no regular set), the policy
      falls back to ``"brake"``, logged as an event ``kind: "fallback"``.

    Args:
        controller: the operational-space controller.
        reference: ``reference(t) -> (x_d, xd_d, xdd_d)`` of the active components.
        launch: an optional braked acceleration phase (see :func:`~underactuated_os.kinematics.plan_launch`).
        joint_control: the braked-mode joint controller (default :class:`BrakedJointControl`).
        stop_when: optional ``stop_when(t, q, v, output) -> str | None`` that ends the run with a reason.
        policy: one of :data:`POLICIES`.
        switch_to: the components made active by the ``"switch"`` policy (as many as the motors).
        hysteresis: factor on the threshold before switching back (> 1).
        guard_s: horizon of the prediction that must stay clear of the singular set before switching back [s].
        guard_every_s: how often, while switched, the prediction is tried again [s].
    """

    def __init__(
        self,
        controller: OperationalSpaceController,
        reference: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
        launch: Launch | None = None,
        joint_control: BrakedJointControl | None = None,
        stop_when: Callable | None = None,
        *,
        policy: str = "raise",
        switch_to: Sequence[str] | None = None,
        hysteresis: float = 2.0,
        guard_s: float = 0.2,
        guard_every_s: float = 0.02,
    ):
        check_choice("policy", policy, POLICIES, "Pass policy='raise', 'brake' or 'switch'.")
        self.controller = controller
        self.robot = controller.robot
        self.coords = controller.coords
        self.active = controller.active
        self.reference = reference
        self.launch = launch
        self.joint_control = joint_control if joint_control is not None else BrakedJointControl(self.robot)
        self.stop_when = stop_when
        self.policy = policy
        self.hysteresis = check_number("hysteresis", hysteresis, low=1.0, low_open=True,
                                       fix="Pass a factor > 1 on the threshold, e.g. 2.")
        self.guard_s = check_number("guard_s", guard_s, low=0.0, unit="s", fix="Pass e.g. 0.2 (0: no prediction).")
        self.guard_every_s = check_number("guard_every_s", guard_every_s, low=0.0, low_open=True, unit="s")
        self.alternate: OperationalSpaceController | None = None
        if policy == "switch":
            if switch_to is None:
                raise InvalidArgument("switch_to", None, "the 'switch' policy needs the components to make active",
                                      "Pass switch_to=[...] (as many components as motors).")
            self.alternate = OperationalSpaceController(
                self.robot, self.coords, list(switch_to), controller.gains, dt=controller.dt,
                singularity_threshold=controller.singularity_threshold,
                kinematic_threshold=controller.kinematic_threshold)
            if set(self.alternate.active) == set(self.active):
                raise InvalidArgument("switch_to", list(switch_to), "it must differ from the controller's active "
                                      f"components {list(self.active)}", "Name other components.")
        elif switch_to is not None:
            raise InvalidArgument("switch_to", list(switch_to), f"it is used by the 'switch' policy only, and the "
                                  f"policy is {policy!r}", "Pass policy='switch', or drop switch_to.")
        self._hold: np.ndarray | None = None
        self._was_braked: bool | None = None
        self._braked_for_good = False
        self._switched: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, x, xd) at the switch
        self._next_guard = 0.0  # while switched: when the switch-back prediction may be tried again [s]

    def controllers(self) -> list:
        return [c for c in (self.controller, self.alternate) if c is not None]

    def reset(self) -> None:
        self.controller.reset()
        if self.alternate is not None:
            self.alternate.reset()
        self._hold = None
        self._was_braked = None
        self._braked_for_good = False
        self._switched = None
        self._next_guard = 0.0

    def _components(self, q, v) -> np.ndarray:
        """The coordinates' values, NaN where they are undefined (a launch far from the path, say)."""
        try:
            return self.coords.evaluate(q, v).value
        except (PathError, KinematicSingularityError):
            return np.full(self.coords.size, np.nan)

    def _hold_torque(self, q, v):
        if self._hold is None:
            self._hold = self.robot.angles(q)[self.robot.active_idx].copy()
        z = np.zeros_like(self._hold)
        return self.joint_control.torque(q, v, self._hold, z, z)

    def step(self, t, q, v, brake_engaged):
        ctrl = self.controller
        x_des, xd_des, xdd_des = self.reference(t)
        if not (type(x_des) is _ND and type(xd_des) is _ND and type(xdd_des) is _ND and x_des.dtype is _F64
                and xd_des.dtype is _F64 and xdd_des.dtype is _F64 and x_des.ndim == xd_des.ndim == xdd_des.ndim == 1):
            x_des, xd_des, xdd_des = _flat(x_des), _flat(xd_des), _flat(xdd_des)
        events: list[dict] = []
        if not (brake_engaged or self._braked_for_good or self._was_braked or self._switched is not None):
            # the common period (operational, not switched): _operational's last lines, without its call
            try:
                cmd = ctrl.command(q, v, x_des, xd_des, xdd_des, t=t)
            except DynamicSingularityError as e:
                out = self._singular(e, t, q, v, x_des, xd_des, events)
            else:
                out = StepOutput(cmd.tau, "operational", cmd.p, x_des, xd_des, cmd.error, cmd.measure)
        elif brake_engaged or self._braked_for_good:
            if self.launch is not None and not self._braked_for_good:
                tau = self.joint_control.torque(q, v, *self.launch(t))
            else:
                if not self._was_braked and not self._braked_for_good:
                    self._hold = None  # hold where the brakes engaged
                tau = self._hold_torque(q, v)
            p = self._components(q, v)
            out = StepOutput(tau, "braked", p, x_des, xd_des, x_des - p[ctrl.active_rows])
        else:
            if self._was_braked:
                ctrl.reset()
                events.append({"kind": "mode", "mode": "operational", "reason": "brakes released"})
            out = self._operational(t, q, v, x_des, xd_des, xdd_des, events)
        self._was_braked = brake_engaged
        if events:
            out.events = events + out.events
        if self.stop_when is not None:
            out.stop = self.stop_when(t, q, v, out)
        return out

    def _clear_to_return(self, t: float, q, v, measure: float) -> bool:
        """Whether the original components may become active again at (q, v): their measure is above the
        hysteresis level and (the guard) their closed loop predicted on the model over ``guard_s`` stays above it.
        The prediction is tried at most every ``guard_every_s``; a failed one is logged.
        """
        level = self.hysteresis * self.controller.singularity_threshold
        if measure <= level or t < self._next_guard - 1e-12:
            return False
        if self.guard_s == 0:
            return True
        ctrl = self.controller
        pred = predict_loop(ctrl, self.reference, q, v, t, t + self.guard_s, dt=ctrl.dt, floor=level)
        if pred.done:
            return True
        self._next_guard = t + self.guard_every_s
        return False

    def _fallback_brake(self, t, q, v, x_des, xd_des, measure: float, events, reason: str) -> StepOutput:
        """No regular set: the 'switch' policy falls back to the brakes for the rest of the run (logged)."""
        events.append({"kind": "fallback", "policy": "brake", "from": "switch", "reason": reason,
                       "measure": float(measure)})
        self._braked_for_good = True
        self._switched = None
        self._hold = None
        tau = self._hold_torque(q, v)
        p = self._components(q, v)
        return StepOutput(tau, "braked", p, x_des, xd_des, x_des - p[self.controller.active_rows], measure,
                          brake_command=True)

    def _alternate_command(self, t, q, v, x_des, xd_des, measure, events) -> StepOutput:
        """One period of the switched mode: the ``switch_to`` components continue at the rate they had at the
        switch; if they are singular too, the fallback to the brakes.
        """
        t_s, x_s, xd_s = self._switched
        alt = self.alternate
        try:
            cmd = alt.command(q, v, x_s + xd_s * (t - t_s), xd_s, np.zeros_like(xd_s), t=t)
        except DynamicSingularityError as e:
            return self._fallback_brake(t, q, v, x_des, xd_des, e.measure, events,
                                        f"the switch_to components {list(alt.active)} are singular too "
                                        f"(measure {e.measure:.3e})")
        return StepOutput(cmd.tau, "switched", cmd.p, x_des, xd_des, x_des - cmd.p[self.controller.active_rows],
                          measure)

    def _operational(self, t, q, v, x_des, xd_des, xdd_des, events) -> StepOutput:
        ctrl = self.controller
        if self._switched is not None:
            measure = ctrl.measure(q)
            if self._clear_to_return(t, q, v, measure):
                events.append({"kind": "switch_back", "to": list(self.active), "measure": measure})
                self._switched = None
                ctrl.reset()
            else:
                return self._alternate_command(t, q, v, x_des, xd_des, measure, events)
        try:
            cmd = ctrl.command(q, v, x_des, xd_des, xdd_des, t=t)
        except DynamicSingularityError as e:
            return self._singular(e, t, q, v, x_des, xd_des, events)
        return StepOutput(cmd.tau, "operational", cmd.p, x_des, xd_des, cmd.error, cmd.measure)

    def _singular(self, e: DynamicSingularityError, t, q, v, x_des, xd_des, events) -> StepOutput:
        """The controller met a dynamic singularity (``e``) in operational mode: raise, brake or switch (the
        policy).
        """
        ctrl = self.controller
        if self.policy == "raise":
            raise e
        events.append({"kind": "singularity", "policy": self.policy, "measure": e.measure,
                       "threshold": e.threshold, "q": list(map(float, np.asarray(q)))})
        if self.policy == "brake":
            self._braked_for_good = True
            self._hold = None
            tau = self._hold_torque(q, v)
            p = self._components(q, v)
            return StepOutput(tau, "braked", p, x_des, xd_des, x_des - p[ctrl.active_rows], e.measure,
                              brake_command=True)
        alt = self.alternate
        s = self.coords.evaluate(q, v)
        self._switched = (t, s.value[alt.active_rows].copy(), s.velocity[alt.active_rows].copy())
        self._next_guard = t
        alt.reset()
        events.append({"kind": "switch", "from": list(self.active), "to": list(alt.active)})
        return self._alternate_command(t, q, v, x_des, xd_des, e.measure, events)
