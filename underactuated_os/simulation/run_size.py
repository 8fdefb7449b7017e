"""How long a run is: its duration as a whole number of control periods, and its size checked before it starts.

A run's log has one row per control period plus the final state, at ``t_i = i * control_dt``, and every engine holds
the torque over whole periods, so a run ends on a period boundary. :func:`run_periods` refuses a ``duration`` that
is not a whole number of periods (:class:`~underactuated_os.exceptions.DurationMismatch`, with the two nearest valid
durations): ending on the last whole period before it would give a run shorter than the one asked for, and a
partial last period would integrate with another step than the rest of the run; either would have to be noticed in
``meta`` to be known. :func:`check_run_size` estimates the log's memory and the loop's time
(:func:`underactuated_os.sizes.simulation_estimate`) and refuses a run past the limits before its log is allocated.
"""

from __future__ import annotations

import math

from ..exceptions import DurationMismatch
from ..sizes import Estimate, SizeLimits, resolve_limits, simulation_estimate

__all__ = ["check_run_size", "run_periods"]

PERIOD_TOLERANCE = 1e-9
"""How far ``duration / control_dt`` may be from a whole number, in periods relative to the number of periods (when
above 1): float round-off (``1.0 / 0.002 = 500.00000000000006``, some 1e-16 relative) passes, a millionth of a
period in a run of a thousand periods does not."""


def run_periods(duration: float, control_dt: float) -> int:
    """The number of control periods of a run of ``duration`` [s] at ``control_dt`` [s] (both already checked finite,
    ``duration >= 0`` and ``control_dt > 0``).

    Raises:
        DurationMismatch: ``duration`` is not a whole number of periods (the nearest valid durations are given).
    """
    ratio = duration / control_dt
    n = round(ratio)
    if abs(ratio - n) > PERIOD_TOLERANCE * max(1.0, abs(ratio)):
        raise DurationMismatch(duration, control_dt, math.floor(ratio) * control_dt, math.ceil(ratio) * control_dt)
    return int(n)


def check_run_size(plant, n_components: int, periods: int, substeps: int, limits: SizeLimits | None = None,
                   *, field: str = "duration", value=None) -> Estimate:
    """Estimate a run of ``periods`` periods of ``plant`` (a :class:`~underactuated_os.model.Robot`) whose
    supervisor has ``n_components`` operational components, and refuse it past ``limits``.

    Raises:
        ResourceLimitError: the log or the loop would exceed the limits.
    """
    estimate = simulation_estimate(periods, substeps, plant.nq, plant.nv, plant.n_active, n_components)
    return resolve_limits(limits).check(
        field, value, estimate,
        override="pass limits=SizeLimits(max_memory_gb=..., max_seconds=...) or limits=UNLIMITED to simulate "
                 "(from underactuated_os.sizes), or --allow-large on the command line")
