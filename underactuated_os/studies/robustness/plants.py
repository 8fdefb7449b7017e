r"""Perturbed plants: the simulated arm of a run, apart from the controller's model along the plant axes.

One run draws its numbers in [-1, 1] with :func:`draw_numbers` (always the same amount, in the same order, whatever
the axes); :func:`plant_from_draws` turns them and the sizes into a plant through
:meth:`Robot.perturbed <underactuated_os.model.robot.Robot.perturbed>` (masses, inertias, levers, armature, friction)
and :meth:`Robot.with_payload <underactuated_os.model.robot.Robot.with_payload>` (the unknown tip mass, added to the
already-perturbed body). :func:`perturbed_robot` does both from a generator; :func:`copy_robot` is
:meth:`Robot.copy <underactuated_os.model.robot.Robot.copy>`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from ...exceptions import PerturbationError
from ...model import Payload, Robot
from .axes import AXES
from .friction_axes import plant_friction

__all__ = ["PLANT_AXES", "copy_robot", "draw_numbers", "perturbed_robot", "plant_from_draws"]

PLANT_AXES = tuple(a for a, ax in AXES.items() if ax.target == "plant")
"""The axes :func:`perturbed_robot` applies."""


def copy_robot(robot: Robot, *, name: str | None = None, damping: np.ndarray | None = None,
               payloads: Sequence[Payload] | None = None, model: pin.Model | None = None) -> Robot:
    """A :class:`Robot` with its own copy of ``robot``'s Pinocchio model (or ``model``), the same joints and tip.

    The same as :meth:`Robot.copy <underactuated_os.model.robot.Robot.copy>`.

    Args:
        robot: the robot to copy.
        name: the copy's name (default: the same).
        damping: viscous friction per joint [N m s/rad] (default: the same).
        payloads: the payloads it is said to carry (default: the same; only reported, the model holds them).
        model: a model to use instead of a copy of ``robot.model``.
    """
    return robot.copy(name=name, model=model, damping=damping, payloads=payloads)


def draw_numbers(rng: np.random.Generator, robot: Robot) -> dict[str, np.ndarray]:
    """The random numbers in [-1, 1] of one run, always drawn in the same order whatever the axes.

    One per body (``robot.model.njoints``) for ``mass``, ``inertia`` and ``com``, then one per joint (``nv``) for
    ``armature`` and ``friction``.
    """
    nb = robot.model.njoints
    nv = robot.nv
    return {"mass": rng.uniform(-1.0, 1.0, nb), "inertia": rng.uniform(-1.0, 1.0, nb),
            "com": rng.uniform(-1.0, 1.0, nb), "armature": rng.uniform(-1.0, 1.0, nv),
            "friction": rng.uniform(-1.0, 1.0, nv)}


def plant_from_draws(robot: Robot, draws: Mapping[str, np.ndarray], axes: Mapping[str, float]) -> Robot:
    """The plant of a run: ``robot`` perturbed by ``draws`` (from :func:`draw_numbers`) scaled by the sizes.

    A fraction f of ``mass``, ``inertia``, ``com``, ``armature`` or ``friction`` scales the quantity by
    1 + f d (d the run's number for that body or joint; mass and rotational inertia scale together, a denser
    body). ``passive_friction`` [N m s/rad] is added to the passive joints' friction, the dry-friction axes
    (:mod:`.friction_axes`: ``active_coulomb``, ``passive_coulomb``, ``active_static``, ``passive_static`` [N m]) give
    the plant Coulomb and breakaway friction, and a ``payload`` [kg] is a
    point mass at the tip, merged into the already-perturbed body. The sizes are taken as they are (checked by the
    caller); the plant is named ``<name>~perturbed`` when any size is nonzero.
    """
    f = {a: float(axes.get(a, 0.0)) for a in ("mass", "inertia", "com", "armature", "friction")}
    damping = robot.damping * (1.0 + f["friction"] * draws["friction"])
    extra = float(axes.get("passive_friction", 0.0))
    if extra:
        damping[robot.passive_idx] += extra
    perturbed = any(axes.get(a) for a in axes)
    name = f"{robot.name}~perturbed" if perturbed else robot.name
    # positive factors keep the tensor positive and the triangle inequality, any lever is physical
    plant = robot.perturbed(mass_scale=1.0 + f["mass"] * draws["mass"],
                            inertia_scale=1.0 + f["inertia"] * draws["inertia"],
                            com_scale=1.0 + f["com"] * draws["com"],
                            armature_scale=1.0 + f["armature"] * draws["armature"],
                            damping=damping, name=name, dry_friction=plant_friction(robot, axes))
    mass = float(axes.get("payload", 0.0))
    if mass > 0:
        plant = plant.with_payload(Payload(mass, frame=robot.tip), name=name)
    return plant


def perturbed_robot(robot: Robot, rng: np.random.Generator, axes: Mapping[str, float]) -> Robot:
    r"""A copy of ``robot`` whose inertial parameters, armature and friction are off along the given axes.

    The generator is always advanced by the same amount (one number in [-1, 1] per body for ``mass``, ``inertia``
    and ``com``, one per joint for ``armature`` and ``friction``, in this order), whatever the axes, so an axis'
    factors depend on the generator's state only.

    Args:
        robot: the nominal arm (it is not modified).
        rng: the run's generator.
        axes: ``{axis: size}`` for axes of :data:`PLANT_AXES`: fractions for ``mass``, ``inertia``, ``com``,
            ``armature``, ``friction``; N m s/rad for ``passive_friction``; kg for ``payload``; N m for the
            dry-friction axes.

    Returns:
        The perturbed :class:`Robot` (its own model; same joints, passive joints and tip).

    Raises:
        PerturbationError: an unknown axis, an axis that is not a plant's, or a size out of range.
    """
    sizes = {}
    for a, s in axes.items():
        if a not in AXES:
            raise PerturbationError(f"unknown perturbation axis {a!r}; choose among {list(AXES)}")
        if a not in PLANT_AXES:
            raise PerturbationError(f"axis {a!r} perturbs the {AXES[a].target}, not the plant: perturbed_robot takes "
                                    f"only {list(PLANT_AXES)}")
        sizes[a] = AXES[a].check(s)
    return plant_from_draws(robot, draw_numbers(rng, robot), sizes)
