"""Payloads: rigid bodies attached to a frame of an arm, checked when built and merged into the model's inertias.

A :class:`Payload` is checked at construction (a finite positive mass of at most
:data:`~.validation.MAX_MASS_KG`, a finite centre of mass, a physical inertia tensor), so that a NaN never reaches
the model; :func:`merge_payload` adds it to the body that carries its frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..checks import check_number, check_vector
from ..exceptions import FrameNotFound, InvalidArgumentType, NonPhysicalModel
from .validation import MAX_LENGTH_M, MAX_MASS_KG, check_inertia_tensor

__all__ = ["Payload", "find_frame", "merge_payload", "payload_list"]


@dataclass(frozen=True)
class Payload:
    """A rigid body attached to a frame of the robot (for instance the paper's 0.5 kg tip weight).

    Attributes:
        mass: mass [kg], > 0.
        frame: name of the frame it is attached to.
        com: centre of mass in the frame's axes [m], shape (3,).
        inertia: rotational inertia about the centre of mass, in the frame's axes [kg m^2], shape (3, 3);
            ``None`` for a point mass.

    Raises:
        InvalidArgument: a mass that is not a positive finite number, a centre of mass that is not three finite
            numbers, a frame that is not a name.
        NonPhysicalModel: an inertia tensor that is not physical.
    """

    mass: float
    frame: str = "tip"
    com: Sequence[float] = (0.0, 0.0, 0.0)
    inertia: np.ndarray | None = None

    def __post_init__(self):
        check_number("Payload.mass", self.mass, low=0.0, low_open=True, high=MAX_MASS_KG, unit="kg",
                     fix="Give the payload a positive mass in kg.")
        if not isinstance(self.frame, str):
            raise InvalidArgumentType("Payload.frame", self.frame, "it must be a frame name (a string)",
                                      "Pass frame='tip' or the name of a frame of the robot.")
        com = check_vector("Payload.com", self.com, (3,), unit="m", fix="Pass com=(x, y, z) in the frame's axes.")
        if np.abs(com).max() > MAX_LENGTH_M:
            raise NonPhysicalModel(f"payload on {self.frame!r}", f"centre of mass {com.tolist()} m is beyond "
                                   f"{MAX_LENGTH_M:g} m from its frame; check the unit (m)")
        if self.inertia is not None:
            inertia = check_vector("Payload.inertia", self.inertia, (3, 3), unit="kg m^2",
                                   fix="Pass a 3x3 inertia tensor about the centre of mass, or None for a point mass.")
            check_inertia_tensor(f"payload on {self.frame!r}", float(self.mass), inertia)

    def spatial_inertia(self) -> pin.Inertia:
        """The payload's spatial inertia in the frame it is attached to."""
        com = np.asarray(self.com, dtype=float).reshape(3)
        inertia = np.zeros((3, 3)) if self.inertia is None else np.asarray(self.inertia, dtype=float).reshape(3, 3)
        return pin.Inertia(float(self.mass), com, inertia)


def payload_list(payload) -> list[Payload]:
    """One :class:`Payload` or a sequence of them as a list; anything else is :class:`InvalidArgumentType`."""
    items = [payload] if isinstance(payload, Payload) else payload
    if isinstance(items, str | bytes) or not isinstance(items, Sequence | tuple | list):
        items = [items]
    for p in items:
        if not isinstance(p, Payload):
            raise InvalidArgumentType("payload", p, f"it must be a Payload (or a list of them), not a "
                                                    f"{type(p).__name__}", "Pass payload=Payload(mass, frame=...).")
    return list(items)


def find_frame(model: pin.Model, name: str) -> int:
    """Index of a frame by name; where a link and a joint share the name, the link (BODY) frame."""
    try:
        return model.getFrameId(name)
    except ValueError:  # several frames of that name
        return model.getFrameId(name, pin.BODY)


def merge_payload(model: pin.Model, frame: str, payload: Payload) -> None:
    """Add ``payload``'s spatial inertia, rigidly attached at ``frame``, to the inertia of the frame's parent body
    of ``model`` (a model the caller owns: load_robot's new model, or a copy in :meth:`Robot.with_payload`).

    Raises:
        FrameNotFound: no such frame.
        NonPhysicalModel: the frame is fixed to the base (no effect there).
    """
    if not model.existFrame(frame):
        raise FrameNotFound(frame, [f.name for f in model.frames], " (the payload's frame)")
    f = model.frames[find_frame(model, frame)]
    if f.parentJoint == 0:
        raise NonPhysicalModel(f"payload on {frame!r}", "the frame is fixed to the base, so a payload there has no "
                               "effect; attach it to a frame of a moving link")
    model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + f.placement.act(payload.spatial_inertia())
