r"""Reference trajectories of the active components: step, ramp up then down (Fig. 7), minimum jerk.

A reference is a callable ``ref(t) -> (x_d, xd_d, xdd_d)``, each of shape (r,) [m, m/s, m/s^2 or rad, ...].
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..checks import check_number
from ..exceptions import InvalidArgument

__all__ = ["Constant", "MinimumJerk", "Ramp", "Reference", "Step"]

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _vec(x, what: str) -> np.ndarray:
    a = np.atleast_1d(np.asarray(x, dtype=float)).copy()
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise InvalidArgument(what, x, "it must be a finite number or a 1-D array of finite numbers (one per active "
                              "component)")
    return a


class Constant:
    """Hold ``value`` for all time."""

    def __init__(self, value):
        self.value = _vec(value, "value")

    def __call__(self, t: float):
        z = np.zeros_like(self.value)
        return self.value.copy(), z, z.copy()


class Step:
    """A step from ``initial`` to ``target`` at time ``t_step`` [s] (zero velocity and acceleration)."""

    def __init__(self, target, initial=None, t_step: float = 0.0):
        self.target = _vec(target, "target")
        self.initial = self.target.copy() if initial is None else _vec(initial, "initial")
        if self.initial.shape != self.target.shape:
            raise InvalidArgument("initial", initial, f"it must have the shape of target {self.target.shape}")
        self.t_step = check_number("t_step", t_step, unit="s")
        self._zero = np.zeros(self.target.shape)

    def __call__(self, t: float):
        x = self.target if t >= self.t_step else self.initial
        z = self._zero if self._zero.shape == x.shape else np.zeros(x.shape)  # (a target reassigned since)
        return x.copy(), z.copy(), z.copy()


class Ramp:
    """Constant velocity up from ``start``, then down at the same speed back to ``start`` (Fig. 7).

    Args:
        start: initial value, shape (r,).
        velocity: signed rate of the rise [m/s or rad/s], shape (r,) or a number.
        rise_time: duration of the rise [s]; the fall lasts as long, then the reference holds ``start``.
        t0: start time [s].
        fall: if False, hold the peak after the rise instead of coming back.
    """

    def __init__(self, start, velocity, rise_time: float, t0: float = 0.0, fall: bool = True):
        self.start = _vec(start, "start")
        self.velocity = np.broadcast_to(_vec(velocity, "velocity"), self.start.shape).copy()
        self.rise_time = check_number("rise_time", rise_time, low=0.0, low_open=True, unit="s")
        self.t0 = check_number("t0", t0, unit="s")
        self.fall = fall

    def __call__(self, t: float):
        s = t - self.t0
        T = self.rise_time
        z = np.zeros_like(self.start)
        if s <= 0:
            return self.start.copy(), z, z.copy()
        if s <= T:
            return self.start + self.velocity * s, self.velocity.copy(), z
        if not self.fall:
            return self.start + self.velocity * T, z, z.copy()
        if s <= 2 * T:
            return self.start + self.velocity * (2 * T - s), -self.velocity, z
        return self.start.copy(), z, z.copy()


class MinimumJerk:
    r"""Minimum-jerk move from ``start`` to ``goal`` in ``duration`` [s] from ``t0``: zero velocity and acceleration
    at both ends, :math:`x = x_0 + (x_1 - x_0)(10\sigma^3 - 15\sigma^4 + 6\sigma^5)`, :math:`\sigma = (t-t_0)/T`.
    """

    def __init__(self, start, goal, duration: float, t0: float = 0.0):
        self.start = _vec(start, "start")
        self.goal = _vec(goal, "goal")
        if self.start.shape != self.goal.shape:
            raise InvalidArgument("goal", goal, f"it must have the shape of start {self.start.shape}")
        self.duration = check_number("duration", duration, low=0.0, low_open=True, unit="s")
        self.t0 = check_number("t0", t0, unit="s")

    def __call__(self, t: float):
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        d = self.goal - self.start
        pos = 10 * s**3 - 15 * s**4 + 6 * s**5
        vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        acc = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return self.start + d * pos, d * vel, d * acc
