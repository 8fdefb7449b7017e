r"""Settling a move whose internal motion does not settle: the passive brakes engage once the move is done.

Holding the active components still leaves an arm with passive joints free to move along its self-motion (the
null space of the active rows' Jacobian). Where the passive joints carry gravity that internal (zero) dynamics is
mostly unstable: the passive joint swings on with nothing to damp it, and the swing's sampling error keeps the
components off their target (so100 with its shoulder passive: 18 rad/s of swing after a 1 cm step). This is what
the paper's point-to-point motion (Sec. II-C) does at its end: the brakes engage and the arm, now fully actuated,
holds its place.

:class:`SettlingSupervisor` wraps a :class:`~.supervisor.TrackingSupervisor`. Once its reference is at rest
(``settle_after_s``) it waits for a turning point of the passive joints (their velocity changes sign, or falls
below ``speed_tol_rad_s``), commands the brakes there (the smallest impact), and with the passive joints locked
drives the active components to the reference with the locked arm's computed torque:
:math:`J_{x,a}\ddot q_a = \ddot x_c - (\dot J v)_x`, :math:`\tau = M_{aa}\ddot q_a + b_a` (:math:`v_p = 0`),
:math:`\ddot x_c` from eq. (9) with the controller's gains. The event is logged (``kind: "settle"``).
"""

from __future__ import annotations

import numpy as np

from ..exceptions import InvalidArgument, KinematicSingularityError
from .gains import PID
from .supervisor import StepOutput, Supervisor, TrackingSupervisor

__all__ = ["SettlingSupervisor"]


class SettlingSupervisor(Supervisor):
    """A tracking supervisor whose passive brakes engage at the first turning point of the passive joints after
    ``settle_after_s``; the active components are then held by the locked arm.

    Args:
        inner: the tracking supervisor of the move.
        settle_after_s: when the reference is at rest [s].
        speed_tol_rad_s: a passive speed below which the brakes may engage without waiting for a turning point.
    """

    def __init__(self, inner: TrackingSupervisor, settle_after_s: float, speed_tol_rad_s: float = 1e-3):
        if not isinstance(inner, TrackingSupervisor):
            raise InvalidArgument("inner", type(inner).__name__, "it must be a TrackingSupervisor",
                                  "Wrap TrackingSupervisor(controller, reference).")
        self.inner = inner
        self.robot = inner.robot
        self.coords = inner.coords
        self.active = inner.active
        self.settle_after_s = float(settle_after_s)
        self.speed_tol_rad_s = float(speed_tol_rad_s)
        self.pid = PID(inner.controller.gains, len(inner.active))
        self.dt = float(inner.controller.dt)
        self.reset()

    def controllers(self) -> list:
        return self.inner.controllers()

    def set_control_dt(self, dt: float) -> None:
        self.inner.set_control_dt(dt)
        self.dt = float(dt)

    def reset(self) -> None:
        self.inner.reset()
        self.pid.reset()
        self._commanded = False
        self._last_vp: np.ndarray | None = None

    def _turning_point(self, v) -> bool:
        vp = np.asarray(v, dtype=float)[self.robot.passive_idx]
        last, self._last_vp = self._last_vp, vp
        if np.abs(vp).max() < self.speed_tol_rad_s:
            return True
        return last is not None and bool(np.any(np.sign(vp) != np.sign(last)))

    def _locked_torque(self, t, q, v) -> StepOutput:
        ctrl = self.inner.controller
        rows = ctrl.active_rows
        r = self.robot
        ia = r.active_idx
        x_des, xd_des, xdd_des = (np.asarray(a, dtype=float).reshape(-1) for a in self.inner.reference(t))
        v_locked = np.array(v, dtype=float)
        v_locked[r.passive_idx] = 0.0
        state = self.coords.evaluate(q, v_locked)
        x = state.value[rows]
        desired = state.value.copy()
        desired[rows] = x_des
        e = self.coords.error(desired, state.value)[rows]
        ed = xd_des - state.velocity[rows]
        xdd = self.pid.acceleration(xdd_des, e, ed, self.dt)
        J_xa = state.jacobian[np.ix_(rows, ia)]
        try:
            qdd_a = np.linalg.solve(J_xa, xdd - state.bias[rows])
        except np.linalg.LinAlgError as err:
            raise KinematicSingularityError("the locked arm's active Jacobian is singular: the brakes hold the "
                                            "passive joints where the active joints cannot move the components",
                                            q=q, measure=0.0) from err
        terms = r.terms(q, v_locked, check=False)
        tau = terms.M[np.ix_(ia, ia)] @ qdd_a + terms.b_a
        return StepOutput(tau, "braked", state.value, x_des, xd_des, x_des - x)

    def step(self, t, q, v, brake_engaged):
        if brake_engaged and self._commanded:
            return self._locked_torque(t, q, v)
        out = self.inner.step(t, q, v, brake_engaged)
        if not self._commanded and t >= self.settle_after_s - 1e-12 and self._turning_point(v):
            self._commanded = True
            vp = np.asarray(v, dtype=float)[self.robot.passive_idx]
            out.brake_command = True
            out.events.append({"kind": "settle", "reason": "the move is done and the passive joints are at a "
                               "turning point: the brakes engage, the locked arm holds the components",
                               "passive_speed_rad_s": [float(x) for x in vp]})
        return out
