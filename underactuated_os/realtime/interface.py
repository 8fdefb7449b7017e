"""The arm interface: what a driver gives :class:`~underactuated_os.realtime.ControlLoop` each control period.

A user implements :class:`ArmInterface` for their arm's driver (a fieldbus master, a vendor SDK, a UDP bridge): read
the measured state with its timestamp, write the active joints' torques, command and read the passive joints'
brakes, report the driver's faults. The package implements it three times: the in-process simulator
(:class:`~underactuated_os.realtime.simulated.SimulatedArm`, any engine, MuJoCo included), and the UDP client of the
virtual arm (:class:`~underactuated_os.realtime.udp_client.VirtualArmClient`).

Timestamps are the sensor's own clock [s] (the time the encoders were sampled), strictly increasing from one new
sample to the next; a driver that has no new sample returns the last one again (same timestamp), which the loop's
watchdog counts as stale.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..model import Robot

__all__ = ["ArmInterface", "Measurement"]


@dataclass(frozen=True)
class Measurement:
    """One sample of the arm's encoders.

    Attributes:
        q: measured configuration, shape (nq,).
        v: measured joint velocities [rad/s or m/s], shape (nv,).
        stamp_s: the sensor's timestamp of the sample [s] (its own clock, increasing).
        seq: the sample's sequence number (increasing; -1 when the driver has none).
        brakes_engaged: whether the passive joints' brakes hold, as the arm reports it.
    """

    q: np.ndarray
    v: np.ndarray
    stamp_s: float
    seq: int = -1
    brakes_engaged: bool = False


@runtime_checkable
class ArmInterface(Protocol):
    """A driver of one arm, as the control loop sees it.

    Attributes:
        robot: the arm's model (joints, passive joints, limits).
        has_brakes: whether the passive joints have brakes the driver can command.
        name: a short name for the log (``log.meta["arm"]``).
    """

    robot: Robot
    has_brakes: bool
    name: str

    def open(self) -> None:
        """Connect to the arm (called once before the first read)."""

    def read(self) -> Measurement:
        """The latest sample of the encoders (the previous one again when none is new)."""

    def write_torque(self, tau: np.ndarray) -> None:
        """Command the active joints' torques tau (r,) [N m or N], held until the next write."""

    def command_brakes(self, engage: bool) -> None:
        """Engage (True) or release (False) the passive joints' brakes."""

    def brakes_engaged(self) -> bool:
        """Whether the brakes hold now (as last reported)."""

    def faults(self) -> list[str]:
        """The driver's active faults, each a sentence (empty when none)."""

    def close(self) -> None:
        """Disconnect (called once, after the safe state was commanded)."""
