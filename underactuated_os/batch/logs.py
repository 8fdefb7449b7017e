"""The logs of a batch's plants: one plant's rows of the batch's arrays wrapped into the
:class:`~underactuated_os.simulation.SimulationLog` its own ``simulate`` writes (the same meta, events and flags).
"""

from __future__ import annotations

import numpy as np

from ..simulation import SimulationLog, closed_loop_pole

__all__ = ["closed_loop_poles", "plant_log"]

_ROWS = tuple((name, float) for name in ("q", "v", "tau", "p", "x_des", "xd_des", "error", "measure")) + (
    ("saturated", bool),)


def closed_loop_poles(runs) -> dict:
    """The closed-loop pole [rad/s] of each run's supervisor (``run["pole"]``), computed once per set of
    controllers (the plants of a batch share them).
    """
    seen: dict[tuple, float | None] = {}
    for run in runs:
        ctrls = [c for c in run["sup"].controllers() if getattr(c, "pid", None) is not None]
        key = tuple(id(c) for c in ctrls)
        if key not in seen:
            seen[key] = max(closed_loop_pole(c.pid) for c in ctrls) if ctrls else None
        run["pole"] = seen[key]
    return seen


def plant_log(plant, run: dict, step, monitor, dt: float, meta0: dict, rows: dict) -> SimulationLog:
    """The log of ``plant``'s run (``run``: its supervisor, limit, limit source and pole; ``step``: its StepControl;
    ``monitor``: its LimitMonitor, its events so far) from ``rows``: arrays q, v, tau, p, x_des, xd_des, error,
    measure, saturated of its samples.
    """
    n_rows = len(rows["q"])
    sup = run["sup"]
    lim = run["limit"]
    log = SimulationLog.empty(plant, sup, 0, {
        **meta0, "engine": "pinocchio", "closed_loop_pole_rad_s": run["pole"],
        "gravity_m_s2": [float(g) for g in plant.model.gravity.linear],
        "torque_limit_source": run["source"],
        "torque_limit_N_m": None if lim is None else [float(x) if np.isfinite(x) else None for x in lim],
        **step.meta})
    # the batch's rows as they are when contiguous and of the log's dtype (no copy), the rest filled here
    log.t = np.arange(n_rows) * dt
    for name, dtype in _ROWS:
        setattr(log, name, np.ascontiguousarray(rows[name], dtype=dtype))
    log.brake = np.zeros(n_rows, dtype=bool)
    log.mode = np.full(n_rows, "operational", dtype=log.mode.dtype)
    log.events += monitor.events
    log.meta.update(step.meta)
    log.meta["saturated_samples"] = int(np.count_nonzero(log.saturated))
    log.meta.update(monitor.meta())
    return log
