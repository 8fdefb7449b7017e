"""Physical checks of what Pinocchio does not validate: inertial parameters and the URDF's structure.

Pinocchio parses a URDF without physical validation and reports a parse error only as a generic ``ValueError``
(its reason goes to stderr); these checks run first and raise typed errors that name the link and the fix.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..exceptions import NonPhysicalModel, UnsupportedJoint, URDFError

__all__ = ["check_inertia_tensor", "check_urdf"]


def check_inertia_tensor(where: str, mass: float, inertia: np.ndarray) -> None:
    """Raise :class:`NonPhysicalModel` unless the tensor is finite, symmetric, positive semi-definite and obeys
    the triangle inequality of principal moments (``where`` names the body in the message).
    """
    if not np.all(np.isfinite(inertia)) or not np.isfinite(mass):
        raise NonPhysicalModel(where, "non-finite mass or inertia")
    if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        raise NonPhysicalModel(where, "inertia tensor is not symmetric")
    ev = np.linalg.eigvalsh(inertia)
    scale = max(abs(ev).max(), 1e-300)
    if ev[0] < -1e-9 * scale:
        raise NonPhysicalModel(where, f"inertia tensor is not positive (principal moments {ev})")
    if ev[0] + ev[1] < ev[2] * (1 - 1e-9) - 1e-15:
        raise NonPhysicalModel(
            where, f"principal moments {ev} break the triangle inequality I1 + I2 >= I3"
        )



def check_urdf(path: Path) -> ET.Element:
    """Parse the URDF as XML and check what Pinocchio does not: the reason of a failure and physical inertials."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise URDFError(str(path), f"XML error: {e}") from e
    if root.tag != "robot":
        raise URDFError(str(path), f"the root element is <{root.tag}>, a URDF's is <robot>")
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass_el = inertial.find("mass")
        inertia_el = inertial.find("inertia")
        try:
            mass = float(mass_el.get("value")) if mass_el is not None else 0.0
            a = {k: float(inertia_el.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")} if (
                inertia_el is not None
            ) else dict.fromkeys(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), 0.0)
        except (TypeError, ValueError) as e:
            raise URDFError(str(path), f"link {name!r}: inertial values are not numbers ({e})") from e
        inertia = np.array(
            [[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]]
        )
        if mass < 0 or not np.isfinite(mass):
            raise NonPhysicalModel(name, f"mass {mass} kg is not positive")
        if mass == 0:
            # A massless link is how URDF writes a plain frame (ur5's tool0, panda's hand_tcp): allowed only
            # when it carries no inertia at all.
            if np.any(inertia != 0):
                raise NonPhysicalModel(name, "mass 0 kg with a non-zero inertia tensor")
            continue
        check_inertia_tensor(name, mass, inertia)
    for joint in root.iter("joint"):
        if joint.get("type") in ("floating", "planar"):
            raise UnsupportedJoint(
                f"Joint {joint.get('name')!r} of {path} is of type {joint.get('type')!r}: floating bases and "
                "planar joints are out of scope. underactuated_os controls fixed-base arms with revolute, "
                "prismatic and continuous joints; fix the base (make the joint 'fixed')."
            )
    return root


