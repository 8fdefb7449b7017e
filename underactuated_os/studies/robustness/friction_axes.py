r"""The campaign's dry-friction axes: Coulomb and static (breakaway) friction on the active or the passive joints.

=====================  ======  ===================================================================================
axis                   size    the plant's dry friction (:class:`~underactuated_os.model.DryFriction`) on those joints
=====================  ======  ===================================================================================
``active_coulomb``     N m     Coulomb friction of that level on every active joint, breakaway at the same level
``passive_coulomb``    N m     the same on every passive joint
``active_static``      N m     a breakaway level of that size on every active joint, sliding at
                               :data:`SLIDING_FRACTION` of it (the level drops at breakaway)
``passive_static``     N m     the same on every passive joint
=====================  ======  ===================================================================================

The levels are added to the nominal arm's own dry friction (none on the bundled arms); the controller's model keeps
the nominal friction (no compensation). The simulator sticks and slips them exactly
(:mod:`underactuated_os.simulation.stick_slip`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...model import DryFriction, Robot

__all__ = ["FRICTION_AXES", "SLIDING_FRACTION", "plant_friction"]

FRICTION_AXES = ("active_coulomb", "passive_coulomb", "active_static", "passive_static")
"""The axes :func:`plant_friction` turns into dry friction."""

SLIDING_FRACTION = 0.5
"""The sliding level of the ``*_static`` axes, as a fraction of their breakaway level."""


def plant_friction(robot: Robot, axes: Mapping[str, float]) -> DryFriction | None:
    """The plant's dry friction for the sizes of :data:`FRICTION_AXES` in ``axes`` (the others ignored): the
    nominal arm's own (``robot.dry_friction``) plus the axes' levels [N m]; None when there is none.
    """
    sizes = {a: float(axes.get(a, 0.0)) for a in FRICTION_AXES}
    own = robot.dry_friction
    if not any(sizes.values()):
        return own
    nv = robot.nv
    fc = np.zeros(nv) if own is None else np.array(own.coulomb_N_m, dtype=float)
    fs = np.zeros(nv) if own is None else np.array(own.static_N_m, dtype=float)
    for side, idx in (("active", robot.active_idx), ("passive", robot.passive_idx)):
        idx = np.asarray(idx, dtype=int)
        coulomb, static = sizes[f"{side}_coulomb"], sizes[f"{side}_static"]
        fc[idx] += coulomb + SLIDING_FRACTION * static
        fs[idx] += coulomb + static
    if own is None:
        return DryFriction.from_levels(nv, coulomb=fc, static=fs)
    return own.with_levels(coulomb_N_m=fc, static_N_m=fs)
