r"""Stick-slip: the Pinocchio plant's integration of dry friction, event-exact.

Each frictional joint (``robot.dry_friction``, :mod:`underactuated_os.model.friction`) is, at every instant, either

- **stuck**: its velocity is exactly zero and stays so; the friction takes whatever torque holds it,
  :math:`\varphi_S = M_{SF} a_F + b_S - u_S` (the rows of eq. (1) with :math:`a_S = 0`), as long as
  :math:`|\varphi_i| \le F_{s,i}` (the breakaway level); or
- **sliding** in a direction :math:`s_i = \pm 1`: the friction is :math:`-s_i F_i(v_i)` (the sliding level, with
  its Stribeck drop), a smooth function while the direction holds.

A braked passive joint is held by its brake (no limit). Between events the modes are fixed and the dynamics are
smooth: classical RK4 (:func:`~.integrators.rk4_step`) on :math:`M a + b = u + \varphi` with the stuck and braked
joints' rows removed (ABA when none is). Two events end a mode: a sliding joint's velocity reaching zero
(:math:`s_i v_i = 0`), and a stuck joint's holding torque reaching its breakaway level
(:math:`|\varphi_i| = F_{s,i}`). When a step of length :math:`\tau` has one, the earliest instant is found by the
Illinois method on :math:`\tau` (each trial is one RK4 step from the step's start, a smooth function of
:math:`\tau`) to :data:`EVENT_TOL` (velocities [rad/s], holding torques relative to their level) and the step is
taken to just past it; the rest of the substep follows in the new modes.

At an event and at the start of each step the modes are decided from the state alone (the scheme holds no memory):
a frictional joint with :math:`v_i = 0` exactly is stuck when the torque that holds it is within its breakaway level;
otherwise the one furthest beyond its level (ratio :math:`|\varphi_i| / F_{s,i}`) is released in the direction
:math:`s_i = -\operatorname{sign}\varphi_i` and the others are looked at again. A joint that reaches zero velocity
is stopped by the inelastic projection :math:`v^+ = v - M^{-1}S^T(SM^{-1}S^T)^{-1}Sv` (S selecting it with the
joints already at rest: the same impact as a brake's, :func:`~.integrators.lock_impact`), so its velocity is exactly
zero afterwards: no chattering at rest. The projection never adds kinetic energy, and the sliding friction's power
:math:`-s_i F_i v_i \le 0` holds up to the located event: friction never creates energy.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model import Robot
from .integrators import rk4_step

__all__ = ["EVENT_TOL", "MAX_EVENTS_PER_STEP", "StickSlip"]

EVENT_TOL = 1e-12
"""Event location tolerance: |v| [rad/s or m/s] of a joint stopping; |holding torque| / breakaway level - 1."""

MAX_EVENTS_PER_STEP = 64
"""Events located within one RK4 substep at most; beyond, the substep is finished in its last modes."""

_MAX_ITERATIONS = 200


class StickSlip:
    """The dry-friction integrator of one robot (see the module doc).

    Args:
        robot: the simulated arm; ``robot.dry_friction`` must be set.

    Attributes:
        stop_events: sliding joints whose velocity reached zero (then stuck, or released the other way at once),
            counted over the plant's life.
        breakaway_events: joints released from rest (their holding torque beyond the breakaway level).
    """

    def __init__(self, robot: Robot):
        if robot.dry_friction is None:
            raise ValueError("StickSlip needs a robot with dry friction")
        self.robot, self.friction = robot, robot.dry_friction
        self.model, self.data = robot.model, robot.data
        self.joints = self.friction.joints
        self.static = np.array(self.friction.static_N_m, dtype=float)
        self.passive = np.zeros(robot.nv, dtype=bool)
        self.passive[robot.passive_idx] = True
        self.stop_events = 0
        self.breakaway_events = 0
        # the sliding level's parts, once (DryFriction.sliding_level's arithmetic, without its checks and masks)
        self._coulomb = np.array(self.friction.coulomb_N_m, dtype=float)
        vs = np.asarray(self.friction.stribeck_rad_s, dtype=float)
        self._stribeck = np.flatnonzero(vs > 0)
        self._stribeck_v = vs[self._stribeck]
        self._stribeck_drop = (np.asarray(self.friction.static_N_m, dtype=float) - self._coulomb)[self._stribeck]
        self._damping = np.array(robot.damping, dtype=float)
        self._free_index: dict[bytes, tuple] = {}
        self._cache: dict[tuple, tuple] = {}
        if robot.nq == robot.nv:
            self._move = np.add
        else:
            def move(qq, dq):
                return pin.integrate(robot.model, qq, dq)
            self._move = move

    # ------------------------------------------------------------------ the modes
    def _friction_force(self, v, s) -> np.ndarray:
        """The sliding joints' friction :math:`-s_i F_i(v_i)` (zero elsewhere), shape (nv,): the numbers of
        :meth:`DryFriction.sliding_level <underactuated_os.model.friction.DryFriction.sliding_level>`, bit for bit.
        """
        level = self._coulomb.copy()
        j = self._stribeck
        if j.size:
            level[j] = level[j] + self._stribeck_drop * np.exp(-np.square(v[j] / self._stribeck_v))
        return -s * level

    def _accelerations(self, q, v, u, held, s):
        """Accelerations with the ``held`` joints' rows removed (a = 0 there), and the torques that hold them.

        The result of the last few states is kept (read-only arrays): a substep's end, the next substep's modes
        and its first RK4 stage ask for the same state, and get the same numbers without computing them again.
        """
        key = (q.tobytes(), v.tobytes(), u.tobytes(), held.tobytes(), s.tobytes())
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        out = self._compute_accelerations(q, v, u, held, s)
        if len(self._cache) >= 8:
            self._cache.clear()
        for a in out:
            if a is not None:
                a.setflags(write=False)
        self._cache[key] = out
        return out

    def _compute_accelerations(self, q, v, u, held, s):
        rhs = u + self._friction_force(v, s)
        if not held.any():
            return pin.aba(self.model, self.data, q, v, rhs - self._damping * v), None
        model, data = self.model, self.data
        M = pin.crba(model, data, q)  # the same M and b as Robot.terms, without its copies and checks
        b = pin.nonLinearEffects(model, data, q, v) + self._damping * v
        hk = held.tobytes()
        index = self._free_index.get(hk)
        if index is None:
            free = np.flatnonzero(~held)
            index = self._free_index[hk] = (free, np.ix_(free, free), np.flatnonzero(held))
        free, block, rows = index
        a = np.zeros(self.robot.nv)
        if free.size == 1:  # one free joint: a division (LAPACK's 1 x 1 solve, to round-off)
            k = int(free[0])
            a[k] = (rhs[k] - b[k]) / M[k, k]
        elif free.size:
            a[free] = np.linalg.solve(M[block], rhs[free] - b[free])
        hold = M[rows] @ a + b[rows] - rhs[rows]
        return a, hold

    def modes(self, q, v, u, locked: bool) -> tuple[np.ndarray, np.ndarray]:
        """(held, s) at a state: which joints are held (braked, or stuck within their breakaway level), and the
        sliding direction of each frictional joint that moves or breaks away (0 elsewhere).
        """
        nv = self.robot.nv
        s = np.zeros(nv)
        s[self.joints] = np.sign(v[self.joints])
        held = self.passive.copy() if locked else np.zeros(nv, dtype=bool)
        stuck = np.zeros(nv, dtype=bool)
        stuck[self.joints] = v[self.joints] == 0.0
        stuck &= ~held
        held |= stuck
        while stuck.any():
            _, hold = self._accelerations(q, v, u, held, s)
            phi = np.zeros(nv)
            phi[held] = hold
            ratio = np.where(stuck, np.abs(phi) / np.where(stuck, self.static, 1.0), 0.0)
            worst = int(np.argmax(ratio))
            if ratio[worst] <= 1.0:
                break
            stuck[worst] = held[worst] = False
            s[worst] = -np.sign(phi[worst])
            self.breakaway_events += 1
        return held, s

    # ------------------------------------------------------------------ one smooth step and its events
    def _rk4(self, q, v, u, h, held, s):
        def acc(qq, vv):
            return self._accelerations(qq, vv, u, held, s)[0]
        return rk4_step(acc, self._move, q, v, h)

    def _margin(self, q, v, u, held, s, locked: bool, start: bool = False) -> float:
        r"""The smallest event function at a state (> 0: no event yet): :math:`s_i v_i` of the sliding joints (those
        that start from rest excluded at the step's start), :math:`1 - |\varphi_i| / F_{s,i}` of the stuck ones.
        """
        g = np.inf
        sliding = s != 0
        if start:
            sliding &= v != 0.0
        if sliding.any():
            g = float(np.min(s[sliding] * v[sliding]))
        stuck = held & ~self.passive if locked else held
        if stuck.any():
            _, hold = self._accelerations(q, v, u, held, s)
            phi = np.zeros(self.robot.nv)
            phi[held] = hold
            g = min(g, float(np.min(1.0 - np.abs(phi[stuck]) / self.static[stuck])))
        return g

    def _stop(self, q, v, s, held) -> np.ndarray:
        """Stop the sliding joints whose velocity reached zero: the inelastic projection (see the module doc)."""
        stopping = (s != 0) & (s * v <= 0.0)
        if not stopping.any():
            return v
        self.stop_events += int(np.count_nonzero(stopping))
        rest = stopping | held
        rest[self.joints] |= v[self.joints] == 0.0
        M = self.robot.terms(q, np.zeros(self.robot.nv), check=False).M
        S = np.flatnonzero(rest)
        minv_st = np.linalg.solve(M, np.eye(self.robot.nv)[:, S])
        v = v - minv_st @ np.linalg.solve(minv_st[S], v[S])
        v[S] = 0.0
        return v

    def substep(self, q, v, u, h: float, locked: bool):
        """Advance (q, v) by h [s] under the generalized forces u (nv,) [N m or N], the passive joints braked while
        ``locked``; returns (q, v).
        """
        remaining = float(h)
        for _ in range(MAX_EVENTS_PER_STEP):
            held, s = self.modes(q, v, u, locked)
            q1, v1 = self._rk4(q, v, u, remaining, held, s)
            if not (np.isfinite(q1).all() and np.isfinite(v1).all()):
                return q1, v1
            g1 = self._margin(q1, v1, u, held, s, locked)
            if g1 > 0.0:
                return q1, v1
            t_event = self._locate(q, v, u, remaining, held, s, locked, g1)
            q, v = self._rk4(q, v, u, t_event, held, s)
            v = self._stop(q, v, s, held)
            remaining -= t_event
            if remaining <= 1e-15 * h:
                return q, v
        held, s = self.modes(q, v, u, locked)
        return self._rk4(q, v, u, remaining, held, s)

    def _locate(self, q, v, u, h, held, s, locked, g_end) -> float:
        """The step length at (just past) the earliest event within (0, h]: Illinois on the event function,
        bracketed, to :data:`EVENT_TOL`.
        """
        g0 = self._margin(q, v, u, held, s, locked, start=True)
        a, b, ga, gb = 0.0, h, (g0 if np.isfinite(g0) else 1.0), g_end
        side = 0
        for it in range(_MAX_ITERATIONS):
            if -gb <= EVENT_TOL or (b - a) <= 1e-14 * h:
                break
            c = b - gb * (b - a) / (gb - ga) if it % 4 != 3 else 0.5 * (a + b)  # a bisection every fourth
            if not a < c < b:
                c = 0.5 * (a + b)
            qc, vc = self._rk4(q, v, u, c, held, s)
            gc = self._margin(qc, vc, u, held, s, locked)
            if gc > 0.0:
                a, ga = c, gc
                if side == -1:
                    gb *= 0.5
                side = -1
            else:
                b, gb = c, gc
                if side == 1:
                    ga *= 0.5
                side = 1
        return b

    def period(self, q, v, u, h: float, substeps: int, locked: bool):
        """``substeps`` substeps of h [s] (one control period) under u (nv,); returns (q, v)."""
        for _ in range(int(substeps)):
            q, v = self.substep(q, v, u, h, locked)
        return q, v

    @property
    def meta(self) -> dict:
        """The frictional joints with their levels (Coulomb and static [N m], Stribeck velocity [rad/s]) and the
        events met, for ``log.meta``.
        """
        f = self.friction
        return {"dry_friction_joints": [self.robot.joint_names[i] for i in self.joints],
                "dry_friction": {self.robot.joint_names[i]: {
                    "coulomb_N_m": float(f.coulomb_N_m[i]), "static_N_m": float(f.static_N_m[i]),
                    "stribeck_rad_s": float(f.stribeck_rad_s[i])} for i in self.joints},
                "stop_events": self.stop_events, "breakaway_events": self.breakaway_events}
