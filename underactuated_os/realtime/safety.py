"""What stops the control loop: the sensor watchdog (stale, frozen or non-monotonic samples), the joint limits, the
arm's faults, and the signals (SIGINT, SIGTERM) that ask for a stop.

Every check returns None (carry on) or the reason, a sentence that names the cause, the values and the limit; the
loop then commands the safe state (:meth:`~underactuated_os.realtime.loop.ControlLoop.run`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading

import numpy as np

from ..simulation.limits import LimitMonitor
from .interface import Measurement

__all__ = ["SensorWatchdog", "StopSignals", "limit_reason", "realtime_priority"]


class SensorWatchdog:
    """Watches the samples' timestamps: a new sample must come within ``timeout_s`` of the last new one [s]
    (wall time of the loop's clock), with a larger timestamp (and sequence number, where the driver has one).

    Attributes:
        stale_reads: reads that returned no new sample.
    """

    def __init__(self, timeout_s: float):
        self.timeout_s = float(timeout_s)
        self.stale_reads = 0
        self._stamp: float | None = None
        self._seq = -1
        self._fresh_at = 0.0

    def check(self, m: Measurement, now_s: float) -> str | None:
        """None for a good sample (new or not yet too old), else the reason to stop."""
        if not (np.all(np.isfinite(m.q)) and np.all(np.isfinite(m.v)) and np.isfinite(m.stamp_s)):
            return f"non-finite sensor data (sample {m.seq}, timestamp {m.stamp_s!r})"
        if self._stamp is None:
            self._stamp, self._seq, self._fresh_at = m.stamp_s, m.seq, now_s
            return None
        if m.stamp_s < self._stamp or (m.seq >= 0 and self._seq >= 0 and m.seq < self._seq):
            return (f"non-monotonic sensor data: sample {m.seq} at timestamp {m.stamp_s:.6f} s came after sample "
                    f"{self._seq} at {self._stamp:.6f} s")
        if m.stamp_s > self._stamp:
            self._stamp, self._seq, self._fresh_at = m.stamp_s, m.seq, now_s
            return None
        self.stale_reads += 1
        age = now_s - self._fresh_at
        if age > self.timeout_s:
            return (f"stale sensor data: no new sample for {age * 1e3:.1f} ms (the timestamp stayed at "
                    f"{self._stamp:.6f} s, sample {m.seq}; watchdog timeout {self.timeout_s * 1e3:.1f} ms)")
        return None


def limit_reason(monitor: LimitMonitor, t: float, q, v) -> tuple[str | None, list[dict]]:
    """The reason to stop when a joint crossed its URDF velocity or position limit at (q, v), and the events."""
    events = monitor.check(t, q, v)
    if not events:
        return None, []
    e = events[0]
    unit = "rad/s or m/s" if e["limit_type"] == "velocity" else "rad or m"
    return (f"{e['limit_type']} limit crossed: joint {e['joint']} at {e['value']:.4g} {unit} (limit "
            f"{e['limit']:.4g})"), events


class StopSignals:
    """SIGINT and SIGTERM set :attr:`received` (the loop stops safely at its next period) while installed; the old
    handlers come back on exit. Outside the main thread (where Python cannot install handlers) it does nothing.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, enabled: bool = True):
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.received: int | None = None
        self._old: dict = {}

    def _handler(self, signum, frame) -> None:
        self.received = signum

    def __enter__(self) -> StopSignals:
        if self.enabled:
            for s in self.SIGNALS:
                self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            with contextlib.suppress(ValueError, TypeError):
                signal.signal(s, old)
        self._old.clear()

    def reason(self) -> str | None:
        if self.received is None:
            return None
        return f"signal {signal.Signals(self.received).name} received: stop requested"


@contextlib.contextmanager
def realtime_priority(priority: int | None):
    """Run the calling thread under ``SCHED_FIFO`` at ``priority`` inside the block (where the platform and the
    process's rights allow it), the previous policy restored after; yields whether it was granted.
    """
    if priority is None or not hasattr(os, "sched_setscheduler"):
        yield False
        return
    try:
        old_policy, old_param = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except OSError:  # no rights (not root, no CAP_SYS_NICE): the normal scheduler
        yield False
        return
    try:
        yield True
    finally:
        with contextlib.suppress(OSError):
            os.sched_setscheduler(0, old_policy, old_param)
