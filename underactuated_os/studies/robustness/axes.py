r"""Perturbation axes and perturbations: what a robustness campaign can change, by how much, and for which controller.

:data:`AXES` names the axes (the table of :mod:`underactuated_os.studies.robustness`), each an :class:`Axis`
that knows its unit, whether it draws random numbers, which way is worse and what it perturbs (plant, sensor, motor
or loop; the hardware axes' runs get a :class:`~underactuated_os.simulation.hardware.Hardware`, see
:mod:`.hardware_axes`).
A :class:`Perturbation` is one axis at one size faced by one controller; :func:`default_perturbations` lists the
default campaign's (:data:`DEFAULT_SIZES`) and :func:`perturbation_list` reads the forms a campaign accepts.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...exceptions import CampaignError, PerturbationError

__all__ = ["AXES", "CONTROLLERS", "DEFAULT_SIZES", "Axis", "Perturbation", "default_perturbations",
           "perturbation_list"]


@dataclass(frozen=True)
class Axis:
    """One perturbation axis.

    Attributes:
        name: its name (a key of :data:`AXES`).
        unit: the unit of its size.
        random: whether a run draws random numbers for it (else every replicate would be the same run: it is run
            once per size).
        worse_when: ``"larger"`` when a larger size is a larger perturbation, ``"smaller"`` when a smaller one is
            (encoder counts, torque limit).
        target: ``"plant"`` (the simulated arm), ``"sensor"``, ``"motor"`` (the torque the plant gets) or ``"loop"``
            (torque limit, delays).
        description: what the size does.
    """

    name: str
    unit: str
    random: bool
    worse_when: str
    target: str
    description: str

    def severity(self, size: float) -> float:
        """A number that grows with the perturbation (the size, or its inverse when smaller is worse)."""
        if self.worse_when == "larger":
            return float(size)
        return 1.0 / float(size)

    def check(self, size: float) -> float:
        """Validate a size; return it as a float. Raises :class:`PerturbationError`."""
        try:
            s = float(size)
        except (TypeError, ValueError):
            raise PerturbationError(f"the size of axis {self.name!r} must be a number [{self.unit}], "
                                    f"got {size!r}") from None
        if not np.isfinite(s):
            raise PerturbationError(f"the size of axis {self.name!r} must be finite [{self.unit}], got {s}")
        if self.unit == "fraction" and not (0.0 <= s < 1.0):
            raise PerturbationError(f"axis {self.name!r} takes a fraction in [0, 1) (a factor 1 +/- fraction must "
                                    f"stay positive), got {s}")
        if self.unit == "samples" and (s < 0 or s != int(s)):
            raise PerturbationError(f"axis {self.name!r} takes a whole number of control periods >= 0, got {s}")
        if self.worse_when == "smaller" and s <= 0:
            raise PerturbationError(f"axis {self.name!r} takes a positive size [{self.unit}], got {s}")
        if self.name == "quantization" and s != int(s):
            raise PerturbationError(f"axis 'quantization' takes a whole number of counts per revolution, got {s}")
        if s < 0:
            raise PerturbationError(f"axis {self.name!r} takes a size >= 0 [{self.unit}], got {s}")
        return s


AXES: dict[str, Axis] = {a.name: a for a in (
    Axis("mass", "fraction", True, "larger", "plant", "each body's mass and rotational inertia x (1 + d)"),
    Axis("inertia", "fraction", True, "larger", "plant", "each body's rotational inertia about its COM x (1 + d)"),
    Axis("com", "fraction", True, "larger", "plant", "each body's centre-of-mass lever x (1 + d)"),
    Axis("armature", "fraction", True, "larger", "plant", "each joint's rotor inertia x (1 + d)"),
    Axis("friction", "fraction", True, "larger", "plant", "each joint's viscous friction x (1 + d)"),
    Axis("passive_friction", "N m s/rad", False, "larger", "plant", "viscous friction added on the passive joints"),
    Axis("payload", "kg", False, "larger", "plant", "an unknown point mass at the tip"),
    Axis("quantization", "counts/rev", False, "smaller", "sensor", "encoder resolution on every joint"),
    Axis("position_noise", "rad", True, "larger", "sensor", "std of Gaussian noise on measured positions"),
    Axis("velocity_noise", "rad/s", True, "larger", "sensor", "std of Gaussian noise on measured velocities"),
    Axis("torque_limit", "N m", False, "smaller", "loop", "symmetric saturation of every motor torque"),
    Axis("delay", "samples", False, "larger", "loop", "control periods between measurement and torque"),
    Axis("measurement_delay", "samples", False, "larger", "loop", "control periods before a measurement is seen"),
    Axis("torque_noise", "N m", True, "larger", "motor", "std of Gaussian noise on every motor torque, per period"),
    Axis("torque_lag", "s", False, "larger", "motor", "time constant of every motor's first-order torque response"),
    Axis("torque_steps", "N m", True, "larger", "motor", "random +-size torque steps on every motor, every 0.25 s"),
    Axis("torque_band_noise", "N m", True, "larger", "motor", "std of 5 Hz band-limited noise on every motor"),
    Axis("active_coulomb", "N m", False, "larger", "plant", "Coulomb friction (breakaway at the same level) on the "
         "active joints"),
    Axis("passive_coulomb", "N m", False, "larger", "plant", "Coulomb friction (breakaway at the same level) on the "
         "passive joints"),
    Axis("active_static", "N m", False, "larger", "plant", "breakaway friction on the active joints, sliding at half"),
    Axis("passive_static", "N m", False, "larger", "plant", "breakaway friction on the passive joints, sliding at "
         "half"),
)}
"""The perturbation axes, by name."""

CONTROLLERS = ("nominal", "adaptive")
"""Controller variants: the nominal operational-space law, or the same with on-line payload identification."""

DEFAULT_SIZES: dict[str, tuple[float, ...]] = {
    "mass": (0.1, 0.2, 0.4, 0.6, 0.8),
    "inertia": (0.1, 0.2, 0.4, 0.6, 0.8),
    "com": (0.1, 0.2, 0.4, 0.6, 0.8),
    "armature": (0.1, 0.2, 0.4, 0.6, 0.8),
    "friction": (0.1, 0.2, 0.4, 0.6, 0.8),
    "passive_friction": (0.03, 0.1, 0.3, 1.0, 3.0),
    "payload": (0.1, 0.25, 0.5, 1.0, 2.0),
    "quantization": (16384, 4096, 1024, 256, 64),
    "position_noise": (1e-5, 1e-4, 3e-4, 1e-3, 3e-3),
    "velocity_noise": (1e-3, 1e-2, 3e-2, 0.1, 0.3),
    "torque_limit": (10.0, 5.0, 2.5, 1.5, 1.0),
    "delay": (4, 8, 16, 24, 32),
    "measurement_delay": (4, 8, 16, 24, 32),
    "torque_noise": (0.03, 0.1, 0.3, 1.0, 3.0),
    "torque_lag": (0.005, 0.01, 0.02, 0.05, 0.1),
    "torque_steps": (0.01, 0.03, 0.1, 0.3, 1.0),
    "torque_band_noise": (0.01, 0.03, 0.1, 0.3, 1.0),
    "active_coulomb": (0.03, 0.1, 0.3, 1.0, 3.0),
    "passive_coulomb": (0.003, 0.01, 0.03, 0.1, 0.3),
    "active_static": (0.03, 0.1, 0.3, 1.0, 3.0),
    "passive_static": (0.003, 0.01, 0.03, 0.1, 0.3),
}
"""Sizes of the default campaign, per axis (in each axis' unit, from mild to severe)."""


@dataclass(frozen=True)
class Perturbation:
    """One axis at one size, and the controller that faces it.

    Attributes:
        axis: a key of :data:`AXES`.
        size: the size, in the axis' unit (see :data:`AXES`).
        controller: ``"nominal"`` or ``"adaptive"`` (with
            :class:`~underactuated_os.controllers.adaptive.PayloadEstimatingController`).
    """

    axis: str
    size: float
    controller: str = "nominal"

    def __post_init__(self):
        if self.axis not in AXES:
            raise PerturbationError(f"unknown perturbation axis {self.axis!r}; choose among {list(AXES)}")
        object.__setattr__(self, "size", AXES[self.axis].check(self.size))
        if self.controller not in CONTROLLERS:
            raise PerturbationError(f"controller must be one of {CONTROLLERS}, got {self.controller!r}")

    @property
    def curve(self) -> str:
        """The name of the curve this perturbation belongs to: the axis, with ``+adaptive`` for that controller."""
        return self.axis if self.controller == "nominal" else f"{self.axis}+{self.controller}"

    def to_json(self) -> dict:
        return {"axis": self.axis, "size": self.size, "controller": self.controller}


def default_perturbations(axes: Iterable[str] | None = None, *, adaptive: bool = True,
                          sizes: Mapping[str, Sequence[float]] | None = None) -> list[Perturbation]:
    """The default campaign's perturbations: every size of :data:`DEFAULT_SIZES` (or ``sizes``) of each axis.

    Args:
        axes: the axes (default: all of :data:`AXES`).
        adaptive: also run the payload sizes with the payload-estimating controller.
        sizes: sizes that replace the defaults, per axis.
    """
    axes = list(AXES) if axes is None else list(axes)
    table = {**DEFAULT_SIZES, **(dict(sizes) if sizes else {})}
    out = []
    for a in axes:
        if a not in AXES:
            raise PerturbationError(f"unknown perturbation axis {a!r}; choose among {list(AXES)}")
        out += [Perturbation(a, s) for s in table[a]]
        if adaptive and a == "payload":
            out += [Perturbation(a, s, "adaptive") for s in table[a]]
    return out


def perturbation_list(perturbations) -> list[Perturbation]:
    """The perturbations a campaign was given, as :class:`Perturbation` s.

    Accepts ``{axis: sizes}``, or a sequence of :class:`Perturbation`, dicts of its fields or
    ``(axis, size[, controller])`` tuples. Raises :class:`PerturbationError` for anything else and
    :class:`CampaignError` when there is none.
    """
    if isinstance(perturbations, Mapping):
        return [Perturbation(a, s) for a, sizes in perturbations.items() for s in sizes]
    out = []
    for p in perturbations:
        if isinstance(p, Perturbation):
            out.append(p)
        elif isinstance(p, Mapping):
            out.append(Perturbation(**p))
        elif isinstance(p, Sequence) and not isinstance(p, str):
            out.append(Perturbation(*p))
        else:
            raise PerturbationError(f"a perturbation is a Perturbation, a dict or an (axis, size[, controller]) "
                                    f"tuple, got {p!r}")
    if not out:
        raise CampaignError("no perturbation given")
    return out
