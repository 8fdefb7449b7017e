"""The loop's clocks: the monotonic wall clock it keeps its period on, and an ideal clock for runs without waiting.

Both give ``now()`` [s] and ``sleep_until(t_s)``. :class:`MonotonicClock` reads ``time.monotonic`` (never set back,
not slewed by NTP jumps) and sleeps to absolute deadlines, so the period does not drift; :class:`IdealClock` is a
counter that ``sleep_until`` moves to the deadline at once (the control law and the plant then run back to back,
as in :func:`~underactuated_os.simulation.simulate`).
"""

from __future__ import annotations

import time

__all__ = ["IdealClock", "MonotonicClock"]


class MonotonicClock:
    """Wall time from ``time.monotonic`` [s]; ``sleep_until`` sleeps to an absolute deadline."""

    ideal = False

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, t_s: float) -> None:
        """Sleep until ``now() >= t_s`` (returns at once when the deadline is past)."""
        while True:
            left = t_s - time.monotonic()
            if left <= 0:
                return
            time.sleep(left)


class IdealClock:
    """Simulated time [s]: ``sleep_until`` jumps to the deadline; nothing else moves it (every period's work takes
    no time).
    """

    ideal = True

    def __init__(self, t0_s: float = 0.0):
        self.t_s = float(t0_s)

    def now(self) -> float:
        return self.t_s

    def sleep_until(self, t_s: float) -> None:
        self.t_s = max(self.t_s, float(t_s))
