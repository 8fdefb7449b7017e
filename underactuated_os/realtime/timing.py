"""Per-period timing of the control loop: latency (sample read -> torque written), wake-up jitter (the start of a
period after its deadline), the period actually kept, and overruns; p50 / p99 / max and a histogram for the log.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HISTOGRAM_BINS", "TimingStats"]

HISTOGRAM_BINS = 40
"""Bins of the latency and jitter histograms, evenly spaced from 0 to one period (one more bin: beyond it)."""


class TimingStats:
    """The timing of up to ``n`` periods of a loop with period ``period_s`` [s].

    Attributes:
        latency_s: per executed period, the time from the sample's read to the torque's write [s].
        jitter_s: per executed period, how late it started after its deadline [s] (>= 0).
        overruns: periods whose torque was written after the next deadline (their successors were skipped).
        skipped: deadlines skipped after overruns.
    """

    def __init__(self, n: int, period_s: float):
        self.period_s = float(period_s)
        self.latency_s = np.zeros(n)
        self.jitter_s = np.zeros(n)
        self.start_s = np.zeros(n)
        self.count = 0
        self.overruns = 0
        self.skipped = 0

    def record(self, start_s: float, deadline_s: float, read_s: float, written_s: float) -> None:
        """One executed period: when it started, its deadline, when the sample was read and the torque written."""
        i = self.count
        if i >= len(self.latency_s):
            return
        self.start_s[i] = start_s
        self.jitter_s[i] = max(0.0, start_s - deadline_s)
        self.latency_s[i] = written_s - read_s
        self.count = i + 1

    @staticmethod
    def _summary(x: np.ndarray) -> dict:
        if x.size == 0:
            return {"p50": None, "p99": None, "max": None, "mean": None}
        return {"p50": float(np.percentile(x, 50)), "p99": float(np.percentile(x, 99)), "max": float(x.max()),
                "mean": float(x.mean())}

    def histogram(self, x: np.ndarray) -> dict:
        """Counts over :data:`HISTOGRAM_BINS` bins from 0 to one period, the last count the samples beyond."""
        edges = np.linspace(0.0, self.period_s, HISTOGRAM_BINS + 1)
        counts, _ = np.histogram(np.clip(x, 0.0, None), bins=edges)
        return {"edges_s": [float(e) for e in edges], "counts": [int(c) for c in counts],
                "beyond_period": int(np.count_nonzero(x > self.period_s))}

    def meta(self) -> dict:
        """The summary recorded in ``log.meta["timing"]``: p50 / p99 / max / mean of the latency, of the wake-up
        jitter and of the periods kept [s], the overruns and skipped deadlines, the histograms.
        """
        n = self.count
        lat, jit = self.latency_s[:n], self.jitter_s[:n]
        periods = np.diff(self.start_s[:n])
        return {
            "period_s": self.period_s,
            "periods": n,
            "latency_s": self._summary(lat),
            "jitter_s": self._summary(jit),
            "period_kept_s": self._summary(periods),
            "period_error_s": self._summary(np.abs(periods - self.period_s)),
            "overruns": int(self.overruns),
            "skipped_deadlines": int(self.skipped),
            "latency_histogram": self.histogram(lat),
            "jitter_histogram": self.histogram(jit),
        }
