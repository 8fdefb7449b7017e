r"""Breakaway-aware compensation of the active joints' dry friction: the static level, in the commanded direction,
while a joint at rest is asked to move (optional, :class:`~.friction_compensation.FrictionCompensation`'s
``breakaway=True``).

The smooth compensation :math:`F(v)\tanh(v/v_\epsilon)` is 0 at zero speed: an active joint that has stopped
(the plant holds it exactly while the torque it feels is within its breakaway level :math:`F_s`) gets none, and
only the PID's integral frees it, slowly, by winding up until the torque exceeds :math:`F_s`; then it overshoots
and sticks again (stick-slip hunting: on arai2dof with 1.0 / 1.3 N m on the motor the tip hunts by ~1 mm).

**The law's own request.** The active joints' compensation enters the law only through
:math:`\tau = M_a\ddot q + b_a` (the square system's :math:`\ddot q` does not depend on :math:`b_a`), so the law's
joint accelerations :math:`\ddot q` are what the law asks of every joint whatever the active compensation is.
For an active joint i at rest (measured :math:`|v_i| \le v_{rest}`), its friction holds any torque up to
:math:`F_{s,i}`: the law's torque moves it only by what exceeds that. With the request
:math:`a_i = \ddot q_i` and its direction :math:`s_i = \operatorname{sign}(a_i)` the compensation is

.. math::

    \hat\tau_{f,i} = (1 + \min(\beta n_i, \beta_{max}))\, F_{s,i}\, s_i \quad\text{(engaged)},\qquad
    \text{engage when } |a_i| \ge a_{on},\ \text{hold while } s_i \text{ is unchanged and } |a_i| \ge a_{off}
    = \rho\, a_{on},

with :math:`n_i` the periods the engaged joint has stayed at rest (the whole torque of the joint's compensation is
then this: the smooth part at the measured velocity is replaced, not added to). Why this breaks the joint away: at
rest the friction torque :math:`\lambda_i` is what keeps :math:`\ddot q_i = 0`; with the law's torque alone it is
:math:`\lambda_i = a_i / (M^{-1})_{ii}` (the joint's own inverse inertia, the other joints free; the same argument
holds with the other stuck joints' columns removed), and with the added :math:`F_{s,i} s_i` it is
:math:`a_i / (M^{-1})_{ii} + F_{s,i} s_i`, of size :math:`|a_i| / (M^{-1})_{ii} + F_{s,i} > F_{s,i}` whenever
:math:`a_i \ne 0`: the joint leaves rest in the commanded direction in the period the torque is applied when the
model's :math:`F_s` is the plant's (:math:`n_i` stays 0, no boost). When the plant's breakaway level is higher
than the model's, the joint stays at rest and the kick grows by :math:`\beta F_s` per period (default 10 %, up to
twice :math:`F_s`) instead of waiting for the integral to wind up (which then overshoots: on arai2dof with the
plant's friction 20 % above the model's, 0.19 mm of hunting without the growth, 6 um with it).

**Moving** (:math:`|v_i| > v_{rest}`): the whole sliding level :math:`F_i(v_i)\operatorname{sign}(v_i)` while the
law drives the motion on (:math:`s_i v_i > 0`), the smooth form :math:`F_i(v_i)\tanh(v_i / v_\epsilon)` while it
brakes it. The whole level makes the slow joint frictionless for the law (with the smooth form it re-sticks at
once: kicked every other period); the smooth form while braking lets the plant's friction help stop the joint,
which keeps a model that overestimates the plant's friction from pushing the joint past its target (with the whole
level both ways, 20 % less friction in the plant than in the model makes a 0.3 mm limit cycle on arai2dof, 7 mm on
xarm7). A joint that comes back to rest needs a fresh :math:`|a_i| \ge a_{on}` to be kicked again; one that creeps
slowly (below :math:`v_{rest}`) against the request is not kicked (its friction already brakes it).

**No chattering.** With no request (:math:`a_i = 0`, or below :math:`a_{on}`) nothing is added: a joint held at
its target gets a zero compensation. The hysteresis (:math:`a_{off} < a_{on}`, and the direction kept while
engaged) keeps a request that hovers around :math:`a_{on}` from switching the level on and off every period.

**What it needs.** Only the nominal model's levels (:attr:`DryFriction.static_N_m`), the measured velocity and the
law's :math:`\ddot q`; :math:`v_{rest}` must sit above the measured velocity's noise and quantization (with an
encoder differenced over the period :math:`\Delta t`: more than one count per period,
:math:`2\pi / (N \Delta t)`), else a slowly sliding joint reads as at rest and is kicked on.
"""

from __future__ import annotations

import numpy as np

from ..checks import check_number
from ..model import DryFriction

__all__ = ["DEFAULT_BOOST_PER_PERIOD", "DEFAULT_MAX_BOOST", "DEFAULT_REQUEST_RAD_S2", "DEFAULT_REST_SPEED_RAD_S",
           "BreakawayState"]

DEFAULT_REST_SPEED_RAD_S = 1e-3
r""":math:`v_{rest}` [rad/s]: a measured speed at most this is at rest (the stuck detector's default too)."""

DEFAULT_REQUEST_RAD_S2 = 0.1
r""":math:`a_{on}` [rad/s^2]: the law's acceleration of a joint at rest from which it is kicked."""

DEFAULT_BOOST_PER_PERIOD = 0.1
r""":math:`\beta`: the kick grows by this fraction of :math:`F_s` per period that the kicked joint stays at rest."""

DEFAULT_MAX_BOOST = 1.0
r""":math:`\beta_{max}`: the kick grows to at most :math:`(1 + \beta_{max}) F_s`."""


class BreakawayState:
    r"""The per-joint hysteresis of the breakaway compensation (module doc), advanced once per issued command.

    Args:
        friction: the model's dry friction (its ``static_N_m`` is the level added).
        joints: indices into v of the joints it acts on (the active joints with a breakaway level > 0).
        rest_speed_rad_s: :math:`v_{rest} > 0` [rad/s or m/s].
        request_rad_s2: :math:`a_{on} > 0` [rad/s^2 or m/s^2].
        release_ratio: :math:`\rho \in (0, 1]`, :math:`a_{off} = \rho a_{on}`.
        boost_per_period: :math:`\beta \ge 0`, the kick's growth per period at rest while engaged.
        max_boost: :math:`\beta_{max} \ge 0`, its largest growth.
    """

    def __init__(self, friction: DryFriction, joints: np.ndarray, *, rest_speed_rad_s: float = DEFAULT_REST_SPEED_RAD_S,
                 request_rad_s2: float = DEFAULT_REQUEST_RAD_S2, release_ratio: float = 0.5,
                 boost_per_period: float = DEFAULT_BOOST_PER_PERIOD, max_boost: float = DEFAULT_MAX_BOOST):
        self.rest_speed_rad_s = check_number("rest_speed_rad_s", rest_speed_rad_s, low=0.0, low_open=True,
                                             unit="rad/s", fix="Pass the speed below which a joint is at rest, "
                                             "above the measured velocity's noise, e.g. 1e-3.")
        self.request_rad_s2 = check_number("request_rad_s2", request_rad_s2, low=0.0, low_open=True, unit="rad/s^2",
                                           fix="Pass the law's acceleration from which a joint at rest is kicked, "
                                           "e.g. 0.1.")
        self.release_ratio = check_number("release_ratio", release_ratio, low=0.0, low_open=True, high=1.0,
                                          fix="Pass a ratio in (0, 1], e.g. 0.5.")
        self.boost_per_period = check_number("boost_per_period", boost_per_period, low=0.0,
                                             fix="Pass a fraction of the level >= 0 per period, e.g. 0.1 (0: none).")
        self.max_boost = check_number("max_boost", max_boost, low=0.0, fix="Pass a fraction >= 0, e.g. 1.0.")
        joints = np.asarray(joints, dtype=int)
        self.joints = joints[friction.static_N_m[joints] > 0]
        """The joints it acts on, int array (those of ``joints`` with a breakaway level > 0)."""
        self.level_N_m = friction.static_N_m[self.joints].copy()
        """Their breakaway levels :math:`F_s` [N m or N]."""
        self.friction = friction
        self.nv = friction.nv
        self.reset()

    def reset(self) -> None:
        """Every joint disengaged (a new run)."""
        self.direction = np.zeros(self.joints.size)
        """Per joint of :attr:`joints`: the direction of the engaged level (+1, -1), 0 when not engaged."""
        self.periods = np.zeros(self.joints.size, dtype=int)
        """Per joint of :attr:`joints`: the periods the engaged joint has stayed at rest (the kick's growth)."""
        self.last_N_m = np.zeros(self.nv)
        """The compensation of the last command on every joint [N m], shape (nv,) (what :meth:`step` returned)."""

    def step(self, v: np.ndarray, qdd: np.ndarray, smooth_N_m: np.ndarray | None = None) -> np.ndarray:
        r"""Advance the hysteresis at the measured velocity v and the law's accelerations qdd (shape (nv,) each);
        returns the compensation of every joint [N m or N], shape (nv,) (0 on the joints not in :attr:`joints`):
        :math:`F_s s` on an engaged joint at rest, :math:`F(v)\operatorname{sign}(v)` on a moving one that the law
        drives on, the smooth form on a moving one it brakes, 0 on a joint at rest that is not asked to move.
        ``smooth_N_m`` (nv,) [N m or N] is that smooth form at v (the compensation's own, with its smoothing and
        dead band); default the friction model's :meth:`DryFriction.torque`. Stores it in :attr:`last_N_m`.
        """
        j = self.joints
        v = np.asarray(v, dtype=float)
        vj = v[j]
        a = np.asarray(qdd, dtype=float)[j]
        s = np.sign(a)
        mag = np.abs(a)
        slow = np.abs(vj) <= self.rest_speed_rad_s
        # at rest: below v_rest, and not creeping against the request (the friction already opposes that motion)
        rest = slow & (vj * s >= 0.0)
        held = (self.direction != 0) & (s == self.direction) & (mag >= self.release_ratio * self.request_rad_s2)
        engaged = rest & (held | (mag >= self.request_rad_s2))
        self.periods = np.where(engaged & held, self.periods + 1, 0)  # kicked and still at rest: periods since
        self.direction = np.where(engaged, s, 0.0)
        boost = 1.0 + np.minimum(self.boost_per_period * self.periods, self.max_boost)
        out = np.zeros(self.nv)
        # moving: the whole sliding level while the law drives the motion on, the smooth form while it brakes it
        smooth = self.friction.torque(v) if smooth_N_m is None else np.asarray(smooth_N_m, dtype=float)
        sliding = np.where(s * vj > 0, self.friction.sliding_level(v)[j] * np.sign(vj), smooth[j])
        out[j] = np.where(slow, boost * self.level_N_m * self.direction, sliding)
        self.last_N_m = out
        return out

    def __repr__(self) -> str:
        return (f"BreakawayState(joints={self.joints.tolist()}, rest_speed_rad_s={self.rest_speed_rad_s:g}, "
                f"request_rad_s2={self.request_rad_s2:g}, release_ratio={self.release_ratio:g})")
