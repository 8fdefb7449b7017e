"""Sensors between the plant and the controller: encoder quantization, velocity by differences, noise."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Robot
from .arguments import check_sensor

__all__ = ["Sensor", "SensorState", "encoder_steps", "quantize", "wrapped_difference"]


def encoder_steps(counts, prismatic: np.ndarray) -> np.ndarray:
    """Encoder resolution per joint: 2 pi / counts [rad] for revolute joints, 1 / counts [m] for prismatic ones
    (``counts`` a number or one per joint: counts per revolution, or per metre, of the joint).
    """
    return np.where(prismatic, 1.0 / counts, 2 * np.pi / counts)


def quantize(angles: np.ndarray, step: np.ndarray) -> np.ndarray:
    """The encoder reading of ``angles``: the nearest whole number of ``step`` s (per joint) [rad or m]."""
    return np.round(angles / step) * step


def wrapped_difference(angles: np.ndarray, previous: np.ndarray, continuous: np.ndarray) -> np.ndarray:
    """``angles - previous``, the continuous joints' (``continuous``: bool per joint) taken in [-pi, pi) so that a
    crossing of +-pi does not jump.
    """
    d = angles - previous
    d[continuous] = (d[continuous] + np.pi) % (2 * np.pi) - np.pi
    return d


@dataclass(frozen=True)
class Sensor:
    """Encoders and noise between the plant and the controller.

    Attributes:
        counts_per_rev: encoder resolution (counts per revolution, or per metre for prismatic joints); None for
            exact positions. With encoders the velocity is the backward difference of the quantized positions.
        position_noise_std: Gaussian noise on each joint position [rad or m].
        velocity_noise_std: Gaussian noise on each joint velocity [rad/s or m/s].
        seed: seed of the noise generator (runs are reproducible).
    """

    counts_per_rev: int | None = None
    position_noise_std: float = 0.0
    velocity_noise_std: float = 0.0
    seed: int = 0

    def __post_init__(self):
        check_sensor(self)  # InvalidArgument: zero counts, a negative or NaN noise level, ...


class SensorState:
    """A :class:`Sensor` in a run: its noise generator and the last quantized angles (for the velocity)."""

    def __init__(self, sensor: Sensor | None, robot: Robot, dt: float):
        self.sensor = sensor
        self.robot = robot
        self.dt = dt
        self.rng = np.random.default_rng(None if sensor is None else sensor.seed)
        self.prev: np.ndarray | None = None
        m = robot.model
        self._prismatic = robot.prismatic
        self._continuous = np.array([m.joints[i].nq == 2 for i in range(1, m.njoints)])

    @property
    def exact(self) -> bool:
        """Whether :meth:`measure` returns the true state as it is (no sensor, or one without quantization and
        noise).
        """
        s = self.sensor
        return s is None or (s.counts_per_rev is None and s.position_noise_std == 0 and s.velocity_noise_std == 0)

    def measure(self, q, v):
        """The measured (q, v) of the true state (q, v); exact when there is no sensor."""
        if self.exact:
            return q, v
        s = self.sensor
        r = self.robot
        ang = r.angles(q)
        vm = np.array(v, dtype=float)
        if s.position_noise_std:
            ang = ang + self.rng.normal(0.0, s.position_noise_std, ang.shape)
        if s.counts_per_rev is not None:
            ang = quantize(ang, encoder_steps(s.counts_per_rev, self._prismatic))
            if self.prev is not None:
                vm = wrapped_difference(ang, self.prev, self._continuous) / self.dt  # no jump across pi
            self.prev = ang.copy()
        if s.velocity_noise_std:
            vm = vm + self.rng.normal(0.0, s.velocity_noise_std, vm.shape)
        return r.configuration(ang), vm
