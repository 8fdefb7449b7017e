"""The sensors of N plants at once: each plant's :class:`~underactuated_os.simulation.Sensor`, its noise drawn in
advance from the plant's own generator in the order the scalar :class:`~underactuated_os.simulation.sensors.
SensorState` draws it (per sample: the position noise of every joint, then the velocity noise), so the measured
states are the scalar run's.
"""

from __future__ import annotations

import numpy as np

from ..simulation import Sensor

__all__ = ["BatchSensors"]


class BatchSensors:
    """Encoders, backward-difference velocities and Gaussian noise for N plants over ``rows`` samples.

    Args:
        sensors: one :class:`Sensor` or None per plant.
        plants: the plants (revolute and prismatic joints: their angles are their coordinates).
        dt: the control period [s].
        rows: the samples of the run (its noise is drawn for all of them at once).
    """

    def __init__(self, sensors: list[Sensor | None], plants, dt: float, rows: int):
        N, n = len(plants), plants[0].nv
        self.dt = dt
        self.exact = all(s is None or (s.counts_per_rev is None and s.position_noise_std == 0
                                       and s.velocity_noise_std == 0) for s in sensors)
        self.pos = np.zeros((rows, N, n))
        self.vel = np.zeros((rows, N, n))
        self.step = np.full((N, n), np.nan)  # encoder resolution [rad or m], NaN where none
        self.noisy = np.zeros(N, dtype=bool)
        for k, (s, plant) in enumerate(zip(sensors, plants, strict=True)):
            if s is None or (s.counts_per_rev is None and s.position_noise_std == 0 and s.velocity_noise_std == 0):
                continue
            self.noisy[k] = True
            rng = np.random.default_rng(s.seed)
            ps, vs = s.position_noise_std, s.velocity_noise_std
            width = (n if ps else 0) + (n if vs else 0)
            if width:
                z = rng.standard_normal((rows, width))
                if ps:
                    self.pos[:, k] = ps * z[:, :n]
                if vs:
                    self.vel[:, k] = vs * z[:, width - n:]
            if s.counts_per_rev is not None:
                c = float(s.counts_per_rev)
                self.step[k] = np.where(plant.prismatic, 1.0 / c, 2 * np.pi / c)
        self.quantized = np.isfinite(self.step).all(axis=1)
        self.prev: np.ndarray | None = None

    def measure(self, i: int, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured (q, v) of sample i of the true states (N, n)."""
        if self.exact:
            return q, v
        ang = q + self.pos[i]
        vm = v.copy()
        if self.quantized.any():
            qz = self.quantized
            step = self.step[qz]
            ang[qz] = np.round(ang[qz] / step) * step
            if self.prev is not None:
                vm[qz] = (ang[qz] - self.prev[qz]) / self.dt
            self.prev = ang.copy()
        vm = vm + self.vel[i]
        keep = ~self.noisy
        ang[keep], vm[keep] = q[keep], v[keep]
        return ang, vm
