r"""Random torque perturbation profiles: seeded functions of time ``f(t) -> (n,)`` [N m].

A profile is what ``Hardware(torque_perturbation=...)`` adds to the motors' torque (and any function of t with
that shape will do there). Both are deterministic functions of the time and their seed, so a run that evaluates
them at other instants, or twice, sees the same profile.

- :class:`BandLimitedNoise`: a sum of M cosines with frequencies uniform in (0, ``bandwidth_Hz``] and uniform
  phases, amplitude :math:`\sigma\sqrt{2/M}` each: its time-averaged variance is :math:`\sigma^2` exactly (for
  distinct frequencies, over a long time), its spectrum holds nothing above the bandwidth.
- :class:`RandomSteps`: a piecewise-constant torque that jumps every ``interval_s`` to :math:`\pm` ``size_N_m``
  (a random sign per joint and interval), zero before ``start_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import check_int, check_number

__all__ = ["BandLimitedNoise", "RandomSteps"]


@dataclass(frozen=True)
class BandLimitedNoise:
    """Band-limited noise on ``n_joints`` torques (see the module doc).

    Attributes:
        std_N_m: its standard deviation per joint [N m].
        bandwidth_Hz: the highest frequency it holds [Hz].
        n_joints: how many torques (the active joints).
        seed: the seed of its frequencies and phases.
        components: the number M of cosines per joint.
    """

    std_N_m: float
    bandwidth_Hz: float
    n_joints: int
    seed: int = 0
    components: int = 32
    _table: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_number("BandLimitedNoise.std_N_m", self.std_N_m, low=0.0, unit="N m", fix="Pass a std >= 0.")
        check_number("BandLimitedNoise.bandwidth_Hz", self.bandwidth_Hz, low=0.0, low_open=True, unit="Hz",
                     fix="Pass the highest frequency of the noise, > 0.")
        for name, low in (("n_joints", 1), ("seed", 0), ("components", 1)):
            check_int(f"BandLimitedNoise.{name}", getattr(self, name), low=low, fix=f"Pass an integer >= {low}.")
        rng = np.random.default_rng(int(self.seed))
        shape = (int(self.n_joints), int(self.components))
        omega = 2 * np.pi * self.bandwidth_Hz * (1.0 - rng.uniform(0.0, 1.0, shape))  # in (0, 2 pi B]
        phase = rng.uniform(0.0, 2 * np.pi, shape)
        object.__setattr__(self, "_table", (omega, phase, self.std_N_m * math.sqrt(2.0 / self.components)))

    def __call__(self, t: float) -> np.ndarray:
        omega, phase, amplitude = self._table
        return amplitude * np.cos(omega * float(t) + phase).sum(axis=1)

    def to_json(self) -> dict:
        return {"kind": "band_limited_noise", "std_N_m": self.std_N_m, "bandwidth_Hz": self.bandwidth_Hz,
                "n_joints": int(self.n_joints), "seed": int(self.seed), "components": int(self.components)}


@dataclass(frozen=True)
class RandomSteps:
    """Random torque steps on ``n_joints`` torques (see the module doc).

    Attributes:
        size_N_m: the steps' level [N m]: every interval holds +size or -size per joint.
        interval_s: how long each level holds [s].
        n_joints: how many torques (the active joints).
        seed: the seed of the signs.
        start_s: the first step's time [s] (zero torque before).
    """

    size_N_m: float
    interval_s: float
    n_joints: int
    seed: int = 0
    start_s: float = 0.0

    def __post_init__(self):
        check_number("RandomSteps.size_N_m", self.size_N_m, low=0.0, unit="N m", fix="Pass a step size >= 0.")
        check_number("RandomSteps.interval_s", self.interval_s, low=0.0, low_open=True, unit="s",
                     fix="Pass how long each level holds, > 0.")
        check_number("RandomSteps.start_s", self.start_s, low=0.0, unit="s", fix="Pass the first step's time.")
        for name, low in (("n_joints", 1), ("seed", 0)):
            check_int(f"RandomSteps.{name}", getattr(self, name), low=low, fix=f"Pass an integer >= {low}.")

    def interval_index(self, t: float) -> int:
        """Which interval t [s] falls in (-1 before the start); a time within 1e-9 of an interval's start is in it."""
        x = (float(t) - self.start_s) / self.interval_s
        return -1 if x < -1e-9 else int(math.floor(x + 1e-9))

    def level(self, k: int) -> np.ndarray:
        """The torques of interval k [N m], shape (n_joints,): the same for the same seed and k."""
        rng = np.random.default_rng(np.random.SeedSequence(int(self.seed), spawn_key=(int(k),)))
        return self.size_N_m * np.where(rng.uniform(0.0, 1.0, int(self.n_joints)) < 0.5, -1.0, 1.0)

    def __call__(self, t: float) -> np.ndarray:
        k = self.interval_index(t)
        return np.zeros(int(self.n_joints)) if k < 0 else self.level(k)

    def to_json(self) -> dict:
        return {"kind": "random_steps", "size_N_m": self.size_N_m, "interval_s": self.interval_s,
                "n_joints": int(self.n_joints), "seed": int(self.seed), "start_s": self.start_s}
