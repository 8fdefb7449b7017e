"""A delay line of whole control periods: what a delayed measurement or a delayed command is made of.

:class:`DelayLine` returns, at each push, the value pushed ``periods`` pushes earlier. Before that many values
have been pushed it returns its ``fill``: the hardware's command delay (:mod:`.hardware_run`) fills with zero
torque (nothing computed yet, the motors off), its measurement delay with the first measurement (the arm was at
rest in it before the run started). The robustness campaign's
:class:`~underactuated_os.studies.robustness.delay.DelayedSupervisor` is built on it too.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..checks import check_choice, check_int

__all__ = ["DelayLine"]


class DelayLine:
    """A first-in first-out line that delays values by ``periods`` pushes.

    Args:
        periods: the delay in pushes (control periods), an integer >= 0 (0: every value comes out at once).
        fill: what comes out before ``periods`` values went in: ``"zero"`` (zeros shaped like the first value) or
            ``"first"`` (the first value pushed, repeated).
    """

    def __init__(self, periods: int, fill: str = "zero"):
        self.periods = check_int("periods", periods, low=0, fix="Pass the delay as a whole number of control "
                                                                "periods >= 0.")
        self.fill = check_choice("fill", fill, ("zero", "first"), "Pass fill='zero' or fill='first'.")
        self._queue: deque = deque()
        self._first = None

    def reset(self) -> None:
        """Empty the line (a new run)."""
        self._queue.clear()
        self._first = None

    def push(self, value):
        """Put ``value`` in; return the value pushed ``periods`` pushes ago (or the fill before there is one)."""
        if self.periods == 0:
            return value
        if self._first is None:
            self._first = value
        self._queue.append(value)
        if len(self._queue) > self.periods:
            return self._queue.popleft()
        if self.fill == "first":
            return self._first
        return np.zeros_like(np.asarray(value, dtype=float))
