"""The plant's joint limits in a run: effort limits saturate the motor torques, velocity and position limits are
reported when crossed.

The URDF's ``<limit effort= velocity= lower= upper=>`` reach Pinocchio's ``model.effortLimit``,
``model.velocityLimit`` and ``model.lowerPositionLimit`` / ``upperPositionLimit``. In
:func:`~underactuated_os.simulation.simulate`:

- the effort limits of the active joints clip the commanded torque (:func:`effort_limits`; ``+inf`` or ``0``
  means no limit), unless ``torque_limit=`` is given, which takes precedence;
- the velocity and position limits do not change the motion; :class:`LimitMonitor` records an event
  (``kind: "limit"``) the first time each joint crosses each of its limits, and counts the samples beyond any.

Both run once per control period, so their common case (every torque within its limit, every joint within its
limits) is decided in Python floats for arms of up to :data:`SCALAR_JOINTS` joints, without numpy calls (each
costs about a microsecond whatever the size); any sample that is not clearly inside (beyond a limit, NaN) takes the
array path, which decides and records exactly as before.
"""

from __future__ import annotations

import numpy as np

from ..model import Robot

__all__ = ["SCALAR_JOINTS", "LimitMonitor", "TorqueLimit", "effort_limits"]

SCALAR_JOINTS = 8
"""Up to this many joints (or motors) the per-period checks run on Python floats first."""


def _finite_positive(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.where(np.isfinite(x) & (x > 0), x, np.inf)


def effort_limits(robot: Robot) -> np.ndarray | None:
    """The URDF effort limits of the active joints [N m or N], shape (r,), ``inf`` where the URDF sets none
    (``+inf`` or ``0``); None when no active joint has one.
    """
    limits = _finite_positive(np.asarray(robot.model.effortLimit, dtype=float)[robot.active_idx])
    return limits if np.isfinite(limits).any() else None


class TorqueLimit:
    """The symmetric torque limit of a run: ``apply(tau)`` clips the active torques to ``[-limit, limit]``.

    Args:
        limit: the limit per active joint [N m or N], shape (r,), ``inf`` where none.
    """

    def __init__(self, limit):
        self.limit = np.asarray(limit, dtype=float)
        self._bounds = self.limit.tolist() if self.limit.ndim == 1 and self.limit.size <= SCALAR_JOINTS else None

    def apply(self, tau: np.ndarray) -> tuple[np.ndarray, bool]:
        """(the clipped torque, whether the limit clipped it): ``np.clip(tau, -limit, limit)`` and whether that
        changed an entry (NaN counts as changed). A torque within the limit is returned as it is.
        """
        bounds = self._bounds
        if bounds is not None and type(tau) is np.ndarray and tau.ndim == 1:
            values = tau.tolist()
            if len(values) == len(bounds):
                for x, lim in zip(values, bounds, strict=True):
                    if not -lim <= x <= lim or lim == 0.0:  # beyond it, NaN, or a zero limit (np.clip gives +0.0)
                        break
                else:
                    return tau, False
        clipped = np.clip(tau, -self.limit, self.limit)
        return clipped, bool(np.any(clipped != tau))


class LimitMonitor:
    """Reports the samples where a joint is beyond its velocity or position limit (the motion is not changed).

    Velocity limits apply where ``model.velocityLimit`` is finite and > 0; position limits to the one-coordinate
    joints (not the continuous ones) whose lower limit is below the upper one, both finite.

    Attributes:
        events: the ``kind: "limit"`` events so far: ``t`` (the first time) [s], ``joint``, ``limit_type``
            (``"velocity"`` or ``"position"``), ``value`` (the velocity [rad/s or m/s] or position [rad or m] at
            that sample) and ``limit`` (the bound it crossed, signed).
        samples: per limit type, the number of samples at which some joint was beyond its limit.
    """

    def __init__(self, robot: Robot):
        m = robot.model
        self.names = list(robot.joint_names)
        self.v_limit = _finite_positive(np.asarray(m.velocityLimit, dtype=float))
        idx_q, idx_v, lower, upper = [], [], [], []
        for i in range(1, m.njoints):
            j = m.joints[i]
            lo, hi = float(m.lowerPositionLimit[j.idx_q]), float(m.upperPositionLimit[j.idx_q])
            if j.nq == 1 and np.isfinite(lo) and np.isfinite(hi) and lo < hi:
                idx_q.append(j.idx_q)
                idx_v.append(j.idx_v)
                lower.append(lo)
                upper.append(hi)
        self.idx_q, self.idx_v = np.array(idx_q, dtype=int), np.array(idx_v, dtype=int)
        self.lower, self.upper = np.array(lower), np.array(upper)
        self.active = bool(np.isfinite(self.v_limit).any() or len(self.idx_q))
        # the common case in Python floats: (velocity limits, (q index, lower, upper) per position-limited joint)
        self._scalar = None
        self._nq = m.nq
        if self.active and m.nv <= SCALAR_JOINTS:
            self._scalar = (self.v_limit.tolist(), list(zip(self.idx_q.tolist(), lower, upper, strict=True)))
        self.events: list[dict] = []
        self.samples = {"velocity": 0, "position": 0}
        self._seen: set[tuple[str, str, int]] = set()

    def check(self, t: float, q: np.ndarray, v: np.ndarray) -> list[dict]:
        """Check one sample (configuration q (nq,), velocities v (nv,)); returns the new events (also kept)."""
        if not self.active:
            return []
        if self._scalar is not None:  # _inside, without its call: every joint clearly within its limits
            v_limits, positions = self._scalar
            if type(v) is np.ndarray and type(q) is np.ndarray:
                vs, qs = v.tolist(), q.tolist()
                if len(vs) == len(v_limits) and len(qs) == self._nq:
                    for x, lim in zip(vs, v_limits, strict=True):
                        if not -lim <= x <= lim:
                            break
                    else:
                        for i, lo, hi in positions:
                            if not lo <= qs[i] <= hi:
                                break
                        else:
                            return []
            elif self._inside(q, v):
                return []
        new: list[dict] = []
        over = np.abs(v) > self.v_limit
        if over.any():
            self.samples["velocity"] += 1
            for iv in np.flatnonzero(over):
                new += self._event(t, iv, "velocity", float(v[iv]), float(np.copysign(self.v_limit[iv], v[iv])))
        if len(self.idx_q):
            x = q[self.idx_q]
            below, above = x < self.lower, x > self.upper
            if below.any() or above.any():
                self.samples["position"] += 1
                for k in np.flatnonzero(below | above):
                    bound = self.lower[k] if below[k] else self.upper[k]
                    new += self._event(t, self.idx_v[k], "position", float(x[k]), float(bound))
        self.events += new
        return new

    def _inside(self, q: np.ndarray, v: np.ndarray) -> bool:
        """Whether every joint is clearly within its limits (False also for NaN and odd inputs: the array path
        then decides).
        """
        v_limits, positions = self._scalar
        try:
            vs, qs = v.tolist(), q.tolist()
        except AttributeError:
            return False
        if len(vs) != len(v_limits) or len(qs) != self._nq:
            return False
        for x, lim in zip(vs, v_limits, strict=True):
            if not -lim <= x <= lim:
                return False
        for i, lo, hi in positions:
            if not lo <= qs[i] <= hi:
                return False
        return True

    def _event(self, t: float, iv: int, kind: str, value: float, limit: float) -> list[dict]:
        key = (self.names[iv], kind, int(np.sign(limit)))
        if key in self._seen:
            return []
        self._seen.add(key)
        return [{"t": t, "kind": "limit", "joint": self.names[iv], "limit_type": kind, "value": value,
                 "limit": limit}]

    def meta(self) -> dict:
        """The counts for the log's meta: ``velocity_limit_samples``, ``position_limit_samples``, ``limit_events``."""
        return {"velocity_limit_samples": self.samples["velocity"],
                "position_limit_samples": self.samples["position"], "limit_events": len(self.events)}
