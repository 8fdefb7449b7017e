"""Look-ahead: predict, before running it, whether a reference or path crosses a singularity, and when and where."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..checks import check_choice
from ..exceptions import DynamicSingularityError, KinematicSingularityError, SimulationError
from .log import SimulationLog
from .simulator import simulate

__all__ = ["LookAhead", "SingularityWarning", "look_ahead"]


class SingularityWarning(UserWarning):
    """The planned motion is predicted to meet a singularity."""


@dataclass(frozen=True)
class LookAhead:
    """Prediction of a planned motion on the controller's own model."""

    ok: bool
    """True when the nominal closed loop completes without meeting a singularity."""
    t: float | None
    """Predicted time of the crossing [s] (None when ok)."""
    q: np.ndarray | None
    """Predicted configuration there."""
    p: np.ndarray | None
    """Predicted operational components there."""
    kind: str | None
    """"dynamic", "kinematic" or "diverged"."""
    min_measure: float
    """Smallest dynamic-singularity measure met."""
    t_min_measure: float
    """When it was met [s]."""
    log: SimulationLog
    """The predicted run (up to the crossing)."""
    message: str
    """A sentence naming the time and place."""


def look_ahead(controller, q0, v0=None, duration: float = 1.0, *, reference=None, on_crossing: str = "warn",
               **simulate_kwargs) -> LookAhead:
    """Simulate the planned motion on the controller's own model and report a singular crossing.

    Args:
        controller: an operational-space controller (with ``reference``) or a supervisor.
        q0, v0: initial state.
        duration: planned duration [s].
        reference: the reference, for an operational-space controller.
        on_crossing: ``"warn"`` (a :class:`SingularityWarning`), ``"error"`` (raise the singularity error with the
            predicted time and place) or ``"ignore"``.
        **simulate_kwargs: passed to :func:`~underactuated_os.simulation.simulate` (launch, brakes, control_dt...).

    Returns:
        :class:`LookAhead`.
    """
    check_choice("on_crossing", on_crossing, ("warn", "error", "ignore"))
    robot = controller.robot
    names = list(controller.coords.names)
    err = None
    try:
        log = simulate(robot, controller, q0, v0, duration, reference=reference, **simulate_kwargs)
    except (DynamicSingularityError, KinematicSingularityError, SimulationError) as e:
        err = e
        log = e.log if hasattr(e, "log") else None
    finally:
        if hasattr(controller, "reset"):
            controller.reset()
    if log is None:  # pragma: no cover - the simulator always attaches its log
        raise err
    finite = np.isfinite(log.measure)
    k = int(np.nanargmin(np.where(finite, log.measure, np.inf))) if finite.any() else 0
    min_measure = float(log.measure[k]) if finite.any() else float("nan")
    if err is None:
        return LookAhead(True, None, None, None, None, min_measure, float(log.t[k]), log,
                         f"no singularity predicted over {duration:g} s (smallest measure {min_measure:.3g} at "
                         f"t = {log.t[k]:.3f} s)")
    kind = ("dynamic" if isinstance(err, DynamicSingularityError) else
            "kinematic" if isinstance(err, KinematicSingularityError) else "diverged")
    errors = log.events_of("error")
    t = float(errors[-1]["t"]) if errors else (float(log.t[-1]) if len(log) else 0.0)
    q = getattr(err, "q", None)
    if q is None:
        q = log.q[-1] if len(log) else np.asarray(q0, dtype=float)
    try:
        p = controller.coords.value(q)
    except (KinematicSingularityError, ValueError):
        p = log.p[-1] if len(log) else None
    place = ", ".join(f"{n} = {v:.4f}" for n, v in zip(names, p, strict=True)) if p is not None else "start"
    message = (f"the planned motion is predicted to meet a {kind} singularity at t = {t:.3f} s, at {place} "
               f"(q = {np.array2string(np.asarray(q), precision=4)})")
    t_min = float(log.t[k]) if len(log) else 0.0  # a run that failed at its first period has no row
    result = LookAhead(False, t, q, p, kind, min_measure, t_min, log, message)
    if on_crossing == "warn":
        warnings.warn(message, SingularityWarning, stacklevel=2)
    elif on_crossing == "error":
        err.args = (f"{message}. {err.args[0] if err.args else ''}",)
        raise err
    return result
