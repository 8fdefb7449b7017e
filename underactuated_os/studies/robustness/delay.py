"""The delayed loop of the ``delay`` axis: a supervisor whose torque reaches the motors some periods late.

The delay itself is :class:`~underactuated_os.simulation.delay.DelayLine`, the one the hardware model's command
delay (:class:`~underactuated_os.simulation.hardware.Hardware`, ``command_delay_periods``) uses: the campaign's
``delay`` axis runs through ``Hardware``; this wrapper stays for a supervisor that must carry its own delay.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ...controllers.supervisor import StepOutput, Supervisor
from ...exceptions import PerturbationError
from ...simulation.delay import DelayLine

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
        self._line = DelayLine(self.delay, fill="zero")

    def reset(self) -> None:
        self.inner.reset()
        self._line.reset()

    def step(self, t, q, v, brake_engaged) -> StepOutput:
        out = self.inner.step(t, q, v, brake_engaged)
        tau = self._line.push(np.asarray(out.tau, dtype=float).copy())
        return dataclasses.replace(out, tau=tau)
