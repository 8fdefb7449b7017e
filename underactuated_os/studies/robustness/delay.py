"""The delayed loop of the ``delay`` axis: a supervisor whose torque reaches the motors some periods late."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...controllers.supervisor import StepOutput, Supervisor
from ...exceptions import PerturbationError

__all__ = ["DelayedSupervisor"]


class DelayedSupervisor(Supervisor):
    """A supervisor whose torque reaches the motors ``delay`` control periods after it is computed.

    The first ``delay`` periods apply zero torque (nothing computed yet); everything else of the step (mode,
    components, brake commands, events) is passed on at once.

    Args:
        inner: the supervisor computing the torque.
        delay: the delay in control periods (>= 0).
    """

    def __init__(self, inner: Supervisor, delay: int):
        if delay < 0 or int(delay) != delay:
            raise PerturbationError(f"delay must be a whole number of control periods >= 0, got {delay}")
        self.inner = inner
        self.delay = int(delay)
        self.robot = inner.robot
        self.coords = inner.coords
        self.active = inner.active
        self.launch = getattr(inner, "launch", None)
        self._queue: list[np.ndarray] = []

    def reset(self) -> None:
        self.inner.reset()
        self._queue = []

    def step(self, t, q, v, brake_engaged) -> StepOutput:
        out = self.inner.step(t, q, v, brake_engaged)
        self._queue.append(np.asarray(out.tau, dtype=float).copy())
        if len(self._queue) > self.delay:
            tau = self._queue.pop(0)
        else:
            tau = np.zeros_like(self._queue[0])
        return dataclasses.replace(out, tau=tau)
