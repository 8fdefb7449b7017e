"""A closed loop predicted on the controller's model: what the supervisors' guards and the planner look ahead with.

:func:`predict_loop` runs an :class:`~.operational_space.OperationalSpaceController` on a reference from a state,
on the controller's own model (not the simulator): the torque held over each control period, the model integrated
by classical RK4 at half the period, until an end time or until the coupling measure falls below a floor. The
point-to-point planner (:mod:`.p2p_planning`) predicts its segments with it; the tracking supervisor's 'switch'
policy (:mod:`.supervisor`) predicts with it whether switching back to the components it left would bring the arm
back into their singular set.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import DynamicSingularityError, KinematicSingularityError

__all__ = ["Prediction", "predict_loop"]


@dataclass
class Prediction:
    """The end of a predicted closed loop."""

    q: np.ndarray
    v: np.ndarray
    t: float
    """Where the prediction stopped [s]."""
    min_measure: float
    """The smallest coupling measure met (0 when it failed)."""
    done: bool
    """It ran to its end without falling below the floor."""
    failed: bool = False
    """It met a singularity, a non-finite state or a joint speed beyond the bound."""
    trace: list = field(default_factory=list)
    """(t, q, v, worst measure so far) every ``trace_s``, from the start."""


def predict_loop(ctrl, reference, q, v, t: float, t_end: float, *, dt: float, floor: float,
                 max_speed: float = 50.0, trace_s: float = 0.1) -> Prediction:
    """The closed loop of ``ctrl`` on ``reference(t) -> (x_d, xd_d, xdd_d)`` from (q, v) at time t until ``t_end``
    [s], or until its coupling measure falls below ``floor``.

    Args:
        ctrl: the operational-space controller (its integral is cleared before and after).
        dt: control period [s] (the torque is held over it; RK4 at dt / 2).
        floor: the prediction stops (``done`` False) at a measure below this.
        max_speed: a joint speed beyond this is a failure [rad/s or m/s].
        trace_s: spacing of the trace's samples [s].
    """
    ctrl.reset()
    r = ctrl.robot
    q, v = np.array(q, dtype=float), np.array(v, dtype=float)
    worst = 1.0
    h = dt / 2
    trace = []
    every = max(1, int(round(trace_s / dt)))
    k = 0
    try:
        while t < t_end - 1e-9:
            cmd = ctrl.command(q, v, *reference(t), t=t)
            if k % every == 0:
                trace.append((t, q.copy(), v.copy(), worst))
            worst = min(worst, cmd.measure)
            if cmd.measure < floor:
                return Prediction(q, v, t, worst, False, trace=trace)
            u = r.actuate(cmd.tau)
            for _ in range(2):
                k1v = r.forward_dynamics(q, v, u, check=False)
                k2v = r.forward_dynamics(q + h / 2 * v, v + h / 2 * k1v, u, check=False)
                k3v = r.forward_dynamics(q + h / 2 * (v + h / 2 * k1v), v + h / 2 * k2v, u, check=False)
                k4v = r.forward_dynamics(q + h * (v + h / 2 * k2v), v + h * k3v, u, check=False)
                q = q + h * v + h**2 / 6 * (k1v + k2v + k3v)
                v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            if not (np.isfinite(q).all() and np.abs(v).max() < max_speed):
                return Prediction(q, v, t, 0.0, False, failed=True, trace=trace)
            t += dt
            k += 1
    except (DynamicSingularityError, KinematicSingularityError, ValueError):
        return Prediction(q, v, t, 0.0, False, failed=True, trace=trace)
    finally:
        ctrl.reset()
    return Prediction(q, v, t, worst, True, trace=trace)
