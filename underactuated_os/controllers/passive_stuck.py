r"""A passive joint stuck by its dry friction: detected from the measured state, reported, and a policy.

The law's passive rows :math:`(M\ddot q)_p + b_p = 0` assume a passive joint moves as the dynamics say. A passive
joint with dry friction at rest stays at rest while the torque it feels is below its breakaway level (the
simulator's stick-slip, :mod:`underactuated_os.simulation.stick_slip`); then it does not move as the law assumes,
and the operational components move with the passive joint locked instead.

**Detection** (:class:`PassiveStuckDetector`) uses only what a real controller has: the measured velocity and the
model's predicted acceleration :math:`\hat{\ddot q} = M^{-1}([\tau; 0] - b)` under the torque it commands (the law's
own accelerations: the square system solves exactly this, with the controller's friction compensation in b,
:meth:`~.operational_space.OperationalSpaceController.law_terms`). A period counts against a passive joint when its
measured speed is at most ``speed_rad_s`` (:math:`v_{tol}`) while the predicted acceleration exceeds

.. math:: a_{min} = \frac{2 v_{tol}}{(k - 1)\,\Delta t}:

k samples span k - 1 periods, over which a free joint accelerating at more than :math:`a_{min}` changes its
velocity by more than the whole band :math:`[-v_{tol}, v_{tol}]`. A joint that moves as predicted (an exact model
and sensors, its acceleration above :math:`a_{min}` over the window) therefore never counts k periods in a row;
after ``periods`` (k >= 2) such periods in a row it is reported stuck: an event
``{"kind": "passive_stuck", "joint": name, "t": t, ...}``. It is reported released (``"passive_released"``) as
soon as its measured speed exceeds :math:`v_{tol}`. While the brakes hold the passive joints the detector rests
(and starts afresh when they release).

**Policies** (:data:`STUCK_POLICIES`), applied by :class:`StuckPassiveSupervisor`, which wraps any supervisor:

- ``"wait"`` (default): keep commanding the law; only the events are logged;
- ``"dither"``: while a stuck joint's predicted acceleration exceeds :math:`a_{min}` (the law needs it to move),
  add to the active torques :math:`\tau_d \sin(2\pi f (t - t_0))` (:math:`t_0` the detection, f ``dither_hz``,
  default 25 Hz: ten control periods of 4 ms, fast enough that the tip's response :math:`\sim a / (2\pi f)^2` is
  small). Its amplitude :math:`\tau_d` is, unless ``dither_N_m`` gives it, the least-norm active torque whose
  coupling torque on the stuck joints (on the model, with them held and the other joints free, at zero velocity:
  :math:`\varphi_S = M_{SF} M_{FF}^{-1} E_A \tau_d`) is ``dither_margin`` (default 2) times their breakaway levels:
  since a stuck joint's holding torque is below its breakaway level, a margin of 2 takes it beyond at some phase
  of every cycle. Events ``{"kind": "dither", ...}`` at its start, with the amplitude;
- ``"brake"``: engage the passive brakes (``brake_command=True``) and hold the active joints where they are for the
  rest of the run (as the tracking supervisor's singularity policy ``"brake"``); an event
  ``{"kind": "stuck_policy", "policy": "brake", ...}``;
- ``"locked"``: while passive joints are reported stuck, the wrapped supervisor's controllers run their law with
  those joints locked (:attr:`~.operational_space.OperationalSpaceController.locked_joints`: their columns out of
  the square system, the passive rows of the joints still free kept, the controller's own PID and integral), from
  the period after the report; when the detector reports a joint released the law takes it back. Events
  ``{"kind": "stuck_policy", "policy": "locked", "joints": [...]}`` whenever the locked set changes (``[]``: the
  normal law again). The predictions of the joints still free are then made with the stuck ones held.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..checks import check_choice, check_int, check_number, check_vector
from ..exceptions import InvalidArgument, InvalidArgumentType
from ..model import Robot
from .operational_space import OperationalSpaceController
from .supervisor import BrakedJointControl, Supervisor

__all__ = ["STUCK_POLICIES", "PassiveStuckDetector", "StuckPassiveSupervisor", "predicted_accelerations"]

STUCK_POLICIES = ("wait", "dither", "brake", "locked")
"""What :class:`StuckPassiveSupervisor` does while a passive joint is stuck."""


def predicted_accelerations(controller, q: np.ndarray, v: np.ndarray, tau: np.ndarray, data=None,
                            held=None) -> np.ndarray:
    r"""The controller's model's accelerations :math:`M^{-1}([\tau; 0] - b)` under the active torques ``tau`` at
    the measured state (its law's terms, friction compensation included), shape (nv,).

    For a controller on its robot's own dynamics this is one ``pin.aba`` (on ``data``, a Pinocchio data of the
    robot's model, default a new one) with the viscous friction and the compensation moved to the torque side;
    a controller that overrides ``model_terms`` (an identified payload) gets the solve on its terms. ``held``
    (joint indices): those joints held still (their accelerations 0, the others' from the rows and columns left).
    """
    robot = controller.robot
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    u = np.zeros(robot.nv)
    u[robot.active_idx] = tau
    comp = getattr(controller, "friction_compensation", None)
    if comp is not None and comp.last_breakaway_N_m is not None:  # the static level the law expects at rest
        u -= comp.last_breakaway_N_m
    if held is not None and len(held):
        terms = controller.law_terms(q, v)
        ns = np.setdiff1d(np.arange(robot.nv), np.asarray(held, dtype=int))
        out = np.zeros(robot.nv)
        out[ns] = np.linalg.solve(terms.M[np.ix_(ns, ns)], (u - terms.b)[ns])
        return out
    if type(controller).model_terms is OperationalSpaceController.model_terms:
        u -= robot.damping * v
        if comp is not None:
            u -= comp.torque(v)
        return pin.aba(robot.model, robot.model.createData() if data is None else data, q, v, u)
    terms = controller.law_terms(q, v)
    return np.linalg.solve(terms.M, u - terms.b)


class PassiveStuckDetector:
    r"""Which passive joints are stuck, from the measured velocity and the predicted acceleration (module doc).

    Args:
        robot: the controller's model (its passive joints are watched).
        speed_rad_s: :math:`v_{tol}` [rad/s or m/s]: a measured speed at most this counts as at rest (set it above
            the velocity's noise and quantization).
        periods: k >= 2, the periods in a row at rest against a predicted motion before the joint is reported
            stuck.
        accel_rad_s2: :math:`a_{min}` [rad/s^2 or m/s^2]; default :math:`2 v_{tol} / ((k - 1) \Delta t)`.
    """

    def __init__(self, robot: Robot, *, speed_rad_s: float = 1e-3, periods: int = 5, accel_rad_s2: float | None = None):
        self.robot = robot
        self.speed_rad_s = check_number("speed_rad_s", speed_rad_s, low=0.0, low_open=True, unit="rad/s",
                                        fix="Pass the speed below which a passive joint counts as at rest, e.g. 1e-3.")
        self.periods = check_int("periods", periods, low=2, fix="Pass a number of control periods >= 2, e.g. 5.")
        self.accel_rad_s2 = None if accel_rad_s2 is None else check_number(
            "accel_rad_s2", accel_rad_s2, low=0.0, low_open=True, unit="rad/s^2",
            fix="Pass a predicted acceleration > 0, or None for 2 speed_rad_s / ((periods - 1) dt).")
        self.idx = np.asarray(robot.passive_idx, dtype=int)
        self.names = tuple(robot.passive_joints)
        self.reset()

    def reset(self) -> None:
        """Forget every count and flag (no event)."""
        self.count = np.zeros(self.idx.size, dtype=int)
        self.stuck = np.zeros(self.idx.size, dtype=bool)
        """Per passive joint (in ``robot.passive_joints`` order): reported stuck and not released since."""
        self.since = np.full(self.idx.size, np.nan)
        """When each stuck joint was reported [s] (NaN where none)."""

    def threshold(self, dt: float) -> float:
        """:math:`a_{min}` [rad/s^2] for the control period ``dt`` [s]."""
        if self.accel_rad_s2 is not None:
            return self.accel_rad_s2
        return 2.0 * self.speed_rad_s / ((self.periods - 1) * float(dt))

    @property
    def stuck_joints(self) -> tuple[str, ...]:
        """Names of the passive joints reported stuck now."""
        return tuple(n for n, s in zip(self.names, self.stuck, strict=True) if s)

    def update(self, t: float, v: np.ndarray, qdd: np.ndarray, dt: float) -> list[dict]:
        """One period: the measured velocities ``v`` (nv,) and the predicted accelerations ``qdd`` (nv,); returns the
        events (``passive_stuck``, ``passive_released``) of this period.
        """
        a_min = self.threshold(dt)
        events = []
        for k, j in enumerate(self.idx):
            speed, accel = abs(float(v[j])), float(qdd[j])
            if self.stuck[k]:
                if speed > self.speed_rad_s:
                    self.stuck[k], self.count[k], self.since[k] = False, 0, np.nan
                    events.append({"kind": "passive_released", "joint": self.names[k], "t": float(t),
                                   "v_rad_s": float(v[j])})
                continue
            self.count[k] = self.count[k] + 1 if (speed <= self.speed_rad_s and abs(accel) > a_min) else 0
            if self.count[k] >= self.periods:
                self.stuck[k], self.since[k] = True, float(t)
                events.append({"kind": "passive_stuck", "joint": self.names[k], "t": float(t),
                               "predicted_accel_rad_s2": accel, "v_rad_s": float(v[j]), "periods": self.periods})
        return events


class StuckPassiveSupervisor(Supervisor):
    """Wraps a supervisor: reports stuck passive joints (:class:`PassiveStuckDetector`) and applies a policy.

    Args:
        inner: the supervisor that controls the arm (e.g. a
            :class:`~underactuated_os.controllers.supervisor.TrackingSupervisor`); its first controller's law
            gives the predicted accelerations.
        policy: one of :data:`STUCK_POLICIES` (module doc).
        detector: the detector (default :class:`PassiveStuckDetector` with its defaults).
        dither_hz: the dither's frequency f [Hz].
        dither_margin: the dither's coupling torque on the stuck joints over their breakaway levels (> 0).
        dither_N_m: the dither's amplitude on the active joints [N m], a number or shape (r,), instead of the
            model-based one (needed when the controller's model has no dry friction).
        joint_control: the joint controller that holds the active joints under the ``"brake"`` policy.
    """

    def __init__(self, inner: Supervisor, *, policy: str = "wait", detector: PassiveStuckDetector | None = None,
                 dither_hz: float = 25.0, dither_margin: float = 2.0, dither_N_m=None,
                 joint_control: BrakedJointControl | None = None):
        check_choice("policy", policy, STUCK_POLICIES, "Pass policy='wait', 'dither', 'brake' or 'locked'.")
        if not isinstance(inner, Supervisor) or not inner.controllers():
            raise InvalidArgumentType("inner", inner, "it must be a supervisor with an operational-space controller",
                                      "Wrap e.g. TrackingSupervisor(controller, reference).")
        self.inner = inner
        self.policy = policy
        self.controller = inner.controllers()[0]
        self.robot = inner.robot
        self.coords = inner.coords
        self.active = inner.active
        self.detector = detector if detector is not None else PassiveStuckDetector(self.robot)
        self.dither_hz = check_number("dither_hz", dither_hz, low=0.0, low_open=True, unit="Hz",
                                      fix="Pass a frequency > 0, e.g. 25 Hz.")
        self.dither_margin = check_number("dither_margin", dither_margin, low=0.0, low_open=True,
                                          fix="Pass a factor on the breakaway level, e.g. 2.")
        r = self.robot.n_active
        self.dither_N_m = None if dither_N_m is None else check_vector(
            "dither_N_m", dither_N_m, (r,), broadcast=True, unit="N m", fix="Pass one amplitude per motor, or one.")
        comp = getattr(self.controller, "friction_compensation", None)
        self.friction = comp.friction if comp is not None else self.robot.dry_friction
        if policy == "dither" and self.dither_N_m is None and self.friction is None:
            raise InvalidArgument("dither_N_m", None, "the controller's model has no dry friction to size the "
                                  "dither from", "Pass dither_N_m=... (the active torque amplitude [N m]).")
        self.joint_control = joint_control if joint_control is not None else BrakedJointControl(self.robot)
        self._data = self.robot.model.createData()  # the predictions' own Pinocchio data
        self.reset()

    @property
    def launch(self):
        """The wrapped supervisor's braked launch, if any (the simulator reads it)."""
        return getattr(self.inner, "launch", None)

    def controllers(self) -> list:
        return self.inner.controllers()

    def set_control_dt(self, dt: float) -> None:
        self.inner.set_control_dt(dt)

    def reset(self) -> None:
        self.inner.reset()
        self.detector.reset()
        self._braked = False
        self._hold: np.ndarray | None = None
        self._dither: tuple[float, np.ndarray] | None = None  # (t0, amplitude (r,)) while dithering
        self._lock(())

    # ------------------------------------------------------------------ the policies
    def dither_amplitude(self, q: np.ndarray, stuck: np.ndarray) -> np.ndarray:
        r"""The dither's active torque amplitude [N m], shape (r,), for the stuck passive joints ``stuck`` (bool
        over ``robot.passive_joints``) at configuration q (module doc).
        """
        if self.dither_N_m is not None:
            return self.dither_N_m.copy()
        robot = self.robot
        M = robot.terms(q, np.zeros(robot.nv), check=False).M
        S = np.asarray(robot.passive_idx)[stuck]
        free = np.setdiff1d(np.arange(robot.nv), S)
        E = np.zeros((free.size, robot.n_active))  # active torques into the free joints' rows
        E[np.searchsorted(free, robot.active_idx), np.arange(robot.n_active)] = 1.0
        C = M[np.ix_(S, free)] @ np.linalg.solve(M[np.ix_(free, free)], E)
        target = self.dither_margin * np.asarray(self.friction.static_N_m)[S]
        return np.linalg.lstsq(C, target, rcond=None)[0]

    def _hold_torque(self, q, v) -> np.ndarray:
        if self._hold is None:
            self._hold = self.robot.angles(q)[self.robot.active_idx].copy()
        z = np.zeros_like(self._hold)
        return self.joint_control.torque(q, v, self._hold, z, z)

    def _lock(self, joints: tuple[str, ...]) -> list[dict]:
        """Give every controller of the wrapped supervisor the locked joints; an event when the set changes."""
        changed = tuple(joints) != tuple(self.controller.locked_joints)
        for ctrl in self.inner.controllers():
            ctrl.locked_joints = joints
        return [{"kind": "stuck_policy", "policy": "locked", "joints": list(joints)}] if changed else []

    def step(self, t, q, v, brake_engaged):
        lock_events = []
        if self.policy == "locked":  # the joints reported stuck up to the last period are locked in the law
            lock_events = self._lock(() if brake_engaged else self.detector.stuck_joints)
        out = self.inner.step(t, q, v, brake_engaged)
        if lock_events:
            out.events = out.events + lock_events
        if self._braked:
            out.tau, out.mode = self._hold_torque(q, v), "braked"
            return out
        if brake_engaged:
            self.detector.reset()
            self._dither = None
            return out
        held = (np.asarray(self.detector.idx)[self.detector.stuck] if self.policy == "locked" else None)
        qdd = predicted_accelerations(self.controller, q, v, np.asarray(out.tau, dtype=float), self._data, held)
        dt = self.controller.dt
        events = self.detector.update(t, v, qdd, dt)
        stuck = self.detector.stuck
        if self.policy == "brake" and stuck.any():
            self._braked = True
            events.append({"kind": "stuck_policy", "policy": "brake", "joints": list(self.detector.stuck_joints)})
            out.tau, out.mode, out.brake_command = self._hold_torque(q, v), "braked", True
        elif self.policy == "dither":
            wanted = stuck & (np.abs(qdd[self.detector.idx]) > self.detector.threshold(dt))
            if not wanted.any():
                self._dither = None
            else:
                if self._dither is None:
                    amplitude = self.dither_amplitude(q, wanted)
                    self._dither = (float(t), amplitude)
                    events.append({"kind": "dither", "joints": [n for n, w in zip(self.detector.names, wanted,
                                                                                  strict=True) if w],
                                   "amplitude_N_m": amplitude.tolist(), "hz": self.dither_hz})
                t0, amplitude = self._dither
                out.tau = np.asarray(out.tau, dtype=float) + amplitude * math.sin(2 * math.pi * self.dither_hz
                                                                                  * (t - t0))
        out.events = out.events + events
        return out
