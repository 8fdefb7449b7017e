r"""Model-based compensation of dry friction in the operational-space law (optional, off by default).

The controller's model of the arm carries a :class:`~underactuated_os.model.DryFriction` (``robot.dry_friction``,
or one given here). With compensation on, the law's bias :math:`b` of eq. (1) gets, per compensated joint i, the
friction torque the joint's motion is expected to meet at the **measured** velocity :math:`v_i`:

.. math::

    \hat\tau_{f,i}(v_i) = F_i(v_i)\,\operatorname{sign}(v_i)\,
        \tanh\!\Big(\frac{\max(|v_i| - v_{d,i},\ 0)}{v_{\epsilon,i}}\Big),

with :math:`F_i` the sliding level (Coulomb, with its Stribeck rise, :meth:`DryFriction.sliding_level`),
:math:`v_{d,i}` the **dead band** (``dead_band_rad_s``, default 0) and :math:`v_{\epsilon,i}` the **smoothing
velocity** (``smoothing_rad_s``, default the friction model's own, 0.01 rad/s:
:data:`~underactuated_os.model.friction.DEFAULT_SMOOTHING_RAD_S`). With the default dead band this is exactly the
friction model's smooth form :meth:`DryFriction.torque` (the one ``Robot.terms(..., dry_friction=True)`` adds).

Where it enters the law (:mod:`.law`, the square system :math:`[J_x; M_p]\ddot q = [\ddot x_c - \dot J\dot q;
-b_p]`, :math:`\tau = M_a\ddot q + b_a`):

- **active joints** (``active=True``): in :math:`b_a`, so the motors add the friction torque their joints lose;
- **passive joints** (``passive=True``): in :math:`b_p`: a sliding passive joint's friction is part of the passive
  rows :math:`(M\ddot q)_p + b_p = 0`, so the law's predicted accelerations are those of the frictional arm (on
  Fig. 7(a)'s ramp with 0.02 N m on the sliding passive elbow, the friction's effect on the error drops from 0.52 to
  0.03 mm). A stuck
  passive joint (:math:`v_p = 0`) gets nothing: its rows no longer hold at all, which
  :mod:`.passive_stuck` detects and reports.

**Why the smooth form by default, not a hard dead band.** Near zero speed the compensation must vanish (the
friction of a joint at rest is not known: anything up to its breakaway level). A hard dead band (full level above
:math:`v_d`, nothing below) removes the whole level at once when the joint slows through :math:`v_d`, which stops
the joint short of its target: on the paper's Fig. 6(a) step with the identified DFKI levels (0.16 / 0.12 N m) the
active joint sticks with 0.017 mm left, more than the 0.010 mm of no compensation at all, while the tanh form lets
the PID take over the friction continuously and the error decays to 1e-5 mm by 4 s (see
tests/test_friction_compensation.py). The smooth form is continuous in v, so velocity noise of size
:math:`\delta` makes torque noise of about :math:`F\delta / v_\epsilon` instead of flips of the whole level. Use a
dead band :math:`v_d` above the velocity's noise level with a measured (encoder-differenced) velocity; it keeps the
rise continuous (the tanh starts from zero at :math:`v_d`).

**Breakaway** (``breakaway=True``, :mod:`.breakaway`; off by default, docs/breakaway.md for its measurements): an
active joint at rest that the law asks to move (its :math:`\ddot q_i` from the square system) gets its static level
:math:`F_{s,i}` in the commanded direction instead, with a hysteresis, until it moves; moving, the whole sliding
level while the law drives the motion on, the smooth form above while it brakes it. It is added to the law's torque
after the square system (:meth:`breakaway_torque`, called by the controller once per issued command), which is
exact: the active joints' compensation changes only :math:`\tau = M_a\ddot q + b_a`, not :math:`\ddot q`.

The fast path (:class:`~.fast.LeanLaw`) includes the compensation (the same torque, added to its b); the compiled
law (:mod:`underactuated_os.engines.compiled`) refuses a compensating controller.
"""

from __future__ import annotations

import numpy as np

from ..checks import check_vector
from ..exceptions import InvalidArgument, InvalidArgumentType
from ..model import DryFriction, Robot, Terms
from .breakaway import DEFAULT_REQUEST_RAD_S2, DEFAULT_REST_SPEED_RAD_S, BreakawayState

__all__ = ["FrictionCompensation"]


class FrictionCompensation:
    r"""The friction torques the law adds to its bias at the measured velocity (see the module doc).

    Args:
        robot: the controller's model (its joints, and its ``dry_friction`` unless ``friction`` is given).
        active: compensate the active joints' friction (in :math:`b_a`).
        passive: include the passive joints' friction in the passive rows (in :math:`b_p`).
        dead_band_rad_s: :math:`v_d \ge 0` [rad/s or m/s], a number or one per joint (shape (nv,)): no compensation
            at speeds below it.
        smoothing_rad_s: :math:`v_\epsilon > 0` [rad/s or m/s], a number or one per joint; default the friction
            model's ``smoothing_rad_s``.
        friction: the dry friction to compensate (default ``robot.dry_friction``).
        breakaway: the active joints' static level while at rest and asked to move (:mod:`.breakaway`; default
            off: the compensation is a function of the measured velocity alone).
        rest_speed_rad_s: with ``breakaway``: :math:`v_{rest}` [rad/s or m/s], a measured speed at most this is at
            rest (above the velocity's noise and quantization).
        request_rad_s2: with ``breakaway``: :math:`a_{on}` [rad/s^2 or m/s^2], the law's acceleration of a joint at
            rest from which its static level is added.

    Raises:
        InvalidArgument: no dry friction to compensate, nothing to compensate (``active`` and ``passive`` both
            False), ``breakaway`` without ``active``, or a velocity out of its domain.
    """

    def __init__(self, robot: Robot, *, active: bool = True, passive: bool = True, dead_band_rad_s=0.0,
                 smoothing_rad_s=None, friction: DryFriction | None = None, breakaway: bool = False,
                 rest_speed_rad_s: float = DEFAULT_REST_SPEED_RAD_S, request_rad_s2: float = DEFAULT_REQUEST_RAD_S2):
        if not isinstance(robot, Robot):
            raise InvalidArgumentType("robot", robot, f"it must be a Robot, not a {type(robot).__name__}",
                                      "Pass the controller's robot.")
        friction = robot.dry_friction if friction is None else friction
        if friction is None:
            raise InvalidArgument("friction", None, f"the robot {robot.name!r} has no dry friction to compensate",
                                  "Load it with friction=... (load_robot), or pass friction=DryFriction(...).")
        if not isinstance(friction, DryFriction) or friction.nv != robot.nv:
            raise InvalidArgument("friction", friction, f"it must be a DryFriction of the robot's {robot.nv} joints",
                                  "Build it with DryFriction.from_levels(robot.nv, coulomb=..., static=...).")
        if not (active or passive):
            raise InvalidArgument("active", active, "with passive=False too there is nothing to compensate",
                                  "Pass active=True and/or passive=True, or no compensation at all.")
        if breakaway and not active:
            raise InvalidArgument("breakaway", breakaway, "the breakaway level is for the active joints, and "
                                  "active=False", "Pass active=True with breakaway=True, or breakaway=False.")
        chosen = [i for i in (list(robot.active_idx) if active else []) + (list(robot.passive_idx) if passive else [])
                  if friction.static_N_m[i] > 0]
        if not chosen:
            which = "active and passive" if active and passive else "active" if active else "passive"
            raise InvalidArgument("friction", friction, f"the robot {robot.name!r} has no dry friction on its {which} "
                                  "joints: this compensation would compensate nothing",
                                  "Compensate the joints that have friction (active=... / passive=...), or none.")
        if breakaway and not any(friction.static_N_m[i] > 0 for i in robot.active_idx):
            raise InvalidArgument("breakaway", breakaway, f"the robot {robot.name!r} has no dry friction on its active "
                                  "joints, whose breakaway it would add", "Pass breakaway=False.")
        nv = robot.nv
        self.robot = robot
        self.friction = friction
        self.active = bool(active)
        self.passive = bool(passive)
        self.dead_band_rad_s = check_vector("dead_band_rad_s", dead_band_rad_s, (nv,), low=0.0, broadcast=True,
                                            unit="rad/s", fix="Pass a dead band >= 0 (0: none).")
        smoothing = friction.smoothing_rad_s if smoothing_rad_s is None else smoothing_rad_s
        self.smoothing_rad_s = check_vector("smoothing_rad_s", smoothing, (nv,), low=0.0, low_open=True,
                                            broadcast=True, unit="rad/s", fix="Pass a smoothing velocity > 0.")
        mask = np.zeros(nv, dtype=bool)
        if active:
            mask[robot.active_idx] = True
        if passive:
            mask[robot.passive_idx] = True
        self.mask = mask
        """Which joints are compensated, bool (nv,)."""
        for a in (self.dead_band_rad_s, self.smoothing_rad_s, self.mask):
            a.setflags(write=False)
        # per step as few numpy calls as possible (the fast path adds this to every command)
        self._plain = not self.dead_band_rad_s.any()
        self._weight = mask.astype(float)
        self._level = None if friction.stribeck_rad_s.any() else friction.coulomb_N_m * self._weight
        self.breakaway: BreakawayState | None = BreakawayState(
            friction, robot.active_idx, rest_speed_rad_s=rest_speed_rad_s, request_rad_s2=request_rad_s2) \
            if breakaway else None
        """The breakaway hysteresis of the active joints (:mod:`.breakaway`), or None (off)."""
        self.last_breakaway_N_m: np.ndarray | None = None
        """What :meth:`breakaway_torque` returned last, shape (nv,) (None before any command, after :meth:`reset`)."""

    def torque(self, v: np.ndarray) -> np.ndarray:
        r"""The compensation :math:`\hat\tau_f(v)` [N m or N], shape (nv,), zero on the joints not compensated."""
        v = np.asarray(v, dtype=float)
        level = self._level if self._level is not None else self.friction.sliding_level(v) * self._weight
        if self._plain:
            return level * np.tanh(v / self.smoothing_rad_s)
        beyond = np.maximum(np.abs(v) - self.dead_band_rad_s, 0.0)
        return level * np.sign(v) * np.tanh(beyond / self.smoothing_rad_s)

    def breakaway_torque(self, v: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        r"""What the breakaway adds to the law's torque at the measured v for the law's accelerations qdd, shape
        (nv,) [N m or N] (zero without ``breakaway``): on each active joint with a breakaway level, the breakaway
        compensation (:meth:`.BreakawayState.step`: :math:`F_s s` at rest when asked to move, the sliding level
        when moving, 0 at rest otherwise) minus the smooth form :math:`\hat\tau_f(v)` already in the law's b; 0
        elsewhere. It advances the hysteresis: call it once per issued command (the controller does).
        """
        state = self.breakaway
        if state is None:
            return np.zeros(self.robot.nv)
        j = state.joints
        smooth = self.torque(v)  # what the law's b has; braking, the breakaway keeps it (its smoothing, dead band)
        extra = state.step(v, qdd, smooth).copy()  # the state's last_N_m stays what its step returned
        extra[j] -= smooth[j]
        self.last_breakaway_N_m = extra
        return extra

    def reset(self) -> None:
        """Forget the breakaway hysteresis (a new run; the controller's ``reset`` calls it)."""
        if self.breakaway is not None:
            self.breakaway.reset()
        self.last_breakaway_N_m = None

    def apply(self, terms: Terms, v: np.ndarray) -> Terms:
        """``terms`` with the compensation at v added to b (a new :class:`Terms`; M is shared)."""
        b = terms.b + self.torque(v)
        b.setflags(write=False)
        return Terms(terms.M, b, terms.active_idx, terms.passive_idx)

    def __repr__(self) -> str:
        return (f"FrictionCompensation({self.robot.name!r}, active={self.active}, passive={self.passive}, "
                f"dead_band_rad_s={self.dead_band_rad_s.tolist()}, smoothing_rad_s={self.smoothing_rad_s.tolist()}"
                + (f", breakaway={self.breakaway!r}" if self.breakaway is not None else "") + ")")
