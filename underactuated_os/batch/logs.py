"""The logs of a batch's plants: one plant's rows of the batch's arrays wrapped into the
:class:`~underactuated_os.simulation.SimulationLog` its own ``simulate`` writes (the same meta, events and flags).
"""

from __future__ import annotations

import numpy as np

from ..simulation import SimulationLog, closed_loop_pole

__all__ = ["plant_log"]


def plant_log(plant, run: dict, step, monitor, dt: float, meta0: dict, rows: dict) -> SimulationLog:
    """The log of ``plant``'s run (``run``: its supervisor, limit and limit source; ``step``: its StepControl;
    ``monitor``: its LimitMonitor, its events so far) from ``rows``: arrays q, v, tau, p, x_des, xd_des, error,
    measure, saturated of its samples.
    """
    n_rows = len(rows["q"])
    sup = run["sup"]
    poles = [closed_loop_pole(c.pid) for c in sup.controllers() if getattr(c, "pid", None) is not None]
    lim = run["limit"]
    log = SimulationLog.empty(plant, sup, n_rows, {
        **meta0, "engine": "pinocchio", "closed_loop_pole_rad_s": max(poles) if poles else None,
        "torque_limit_source": run["source"],
        "torque_limit_N_m": None if lim is None else [float(x) if np.isfinite(x) else None for x in lim],
        **step.meta})
    log.t[:] = np.arange(n_rows) * dt
    for name in ("q", "v", "tau", "p", "x_des", "xd_des", "error", "measure", "saturated"):
        getattr(log, name)[:] = rows[name]
    log.mode[:] = "operational"
    log.events += monitor.events
    log.meta.update(step.meta)
    log.meta["saturated_samples"] = int(np.count_nonzero(log.saturated))
    log.meta.update(monitor.meta())
    return log
