"""Physical checks of what Pinocchio does not validate: inertial parameters, joints and the URDF's numbers.

Pinocchio parses a URDF without physical validation (a NaN in an ``<origin>`` silently becomes a zero, an axis
``0 0 0`` a joint that moves nothing) and reports a parse error only as a generic ``ValueError`` (its reason goes to
stderr); these checks run first and raise typed errors that name the element, its value and the fix:

- every ``<origin>``: ``xyz`` and ``rpy`` are three finite numbers, the offsets at most ``MAX_LENGTH_M``;
- every ``<inertial>``: a finite mass in (0, ``MAX_MASS_KG``] (or 0 with no inertia: a frame link), an inertia
  tensor that is symmetric, positive semi-definite, within ``MAX_INERTIA_KG_M2`` and obeys the triangle
  inequality of its principal moments;
- every joint: a known type, a non-zero finite axis, ordered finite limits, non-negative effort and velocity
  limits, non-negative damping and friction;
- once the model is built (:func:`check_moving_mass`): every movable joint moves some inertia.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import NonPhysicalModel, UnsupportedJoint, URDFError

__all__ = ["MAX_INERTIA_KG_M2", "MAX_LENGTH_M", "MAX_MASS_KG", "NUMERIC_ATTRIBUTES", "check_inertia_tensor",
           "check_moving_mass", "check_urdf"]

MAX_MASS_KG = 1e6
"""The largest link or payload mass accepted [kg] (a 1e308 kg link overflows the dynamics)."""
MAX_INERTIA_KG_M2 = 1e6
"""The largest principal moment of inertia accepted [kg m^2]."""
MAX_LENGTH_M = 1e4
"""The largest offset accepted in an ``<origin>`` or a centre of mass [m]."""

URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def check_inertia_tensor(where: str, mass: float, inertia: np.ndarray) -> None:
    """Raise :class:`NonPhysicalModel` unless the mass is finite and at most ``MAX_MASS_KG`` and the tensor is
    finite, symmetric, positive semi-definite, within ``MAX_INERTIA_KG_M2`` and obeys the triangle inequality of
    principal moments (``where`` names the body in the message).
    """
    if not np.all(np.isfinite(inertia)) or not np.isfinite(mass):
        raise NonPhysicalModel(where, f"non-finite mass or inertia (mass {mass!r} kg, inertia "
                                      f"{np.asarray(inertia).tolist()})")
    if mass > MAX_MASS_KG:
        raise NonPhysicalModel(where, f"mass {mass:g} kg is beyond {MAX_MASS_KG:g} kg (the dynamics would "
                                      "overflow); check the unit (kg)")
    if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        raise NonPhysicalModel(where, "inertia tensor is not symmetric")
    ev = np.linalg.eigvalsh(inertia)
    if ev[-1] > MAX_INERTIA_KG_M2:
        raise NonPhysicalModel(where, f"principal moment {ev[-1]:g} kg m^2 is beyond {MAX_INERTIA_KG_M2:g} kg m^2; "
                                      "check the unit (kg m^2)")
    scale = max(abs(ev).max(), 1e-300)
    if ev[0] < -1e-9 * scale:
        raise NonPhysicalModel(where, f"inertia tensor is not positive (principal moments {ev})")
    if ev[0] + ev[1] < ev[2] * (1 - 1e-9) - 1e-15:
        raise NonPhysicalModel(
            where, f"principal moments {ev} break the triangle inequality I1 + I2 >= I3"
        )


def _triple(path: Path, el: ET.Element, key: str, where: str, default: str = "0 0 0") -> np.ndarray:
    """The attribute ``key`` of ``el`` as three finite numbers (``where`` names the element in the message)."""
    text = el.get(key, default)
    try:
        x = np.array([float(t) for t in text.split()], dtype=float)
    except ValueError:
        x = np.array([np.nan])
    if x.shape != (3,) or not np.isfinite(x).all():
        raise URDFError(str(path), f"{where}: {key}={text!r} is not three finite numbers",
                        f"Write {key}=\"X Y Z\" with three finite numbers.")
    return x


def _check_origins(path: Path, parent: ET.Element, where: str) -> None:
    origin = parent.find("origin")
    if origin is None:
        return
    xyz = _triple(path, origin, "xyz", f"{where} <origin>")
    _triple(path, origin, "rpy", f"{where} <origin>")
    if np.abs(xyz).max() > MAX_LENGTH_M:
        raise URDFError(str(path), f"{where} <origin xyz={origin.get('xyz')!r}> is beyond {MAX_LENGTH_M:g} m",
                        "Check the unit of the offsets (metres).")


def _attribute(path: Path, el: ET.Element, key: str, where: str) -> float | None:
    """A numeric attribute (None when absent); a value that is not a finite number is a :class:`URDFError`."""
    text = el.get(key)
    if text is None:
        return None
    try:
        x = float(text)
    except ValueError:
        x = float("nan")
    if not np.isfinite(x):
        raise URDFError(str(path), f"{where}: {key}={text!r} is not a finite number",
                        f"Give {key} a finite number (or remove the attribute).")
    return x


def _check_joint(path: Path, joint: ET.Element) -> None:
    """A joint's type, axis, limits and dynamics."""
    name = joint.get("name", "?")
    jtype = joint.get("type")
    if jtype not in URDF_JOINT_TYPES:
        raise URDFError(str(path), f"joint {name!r} has type {jtype!r}",
                        f"Use one of {list(URDF_JOINT_TYPES)} (revolute, continuous and prismatic move).")
    _check_origins(path, joint, f"joint {name!r}")
    if jtype in ("revolute", "continuous", "prismatic"):
        axis_el = joint.find("axis")
        if axis_el is not None:
            axis = _triple(path, axis_el, "xyz", f"joint {name!r} <axis>", default="1 0 0")
            if np.linalg.norm(axis) < 1e-9:
                raise URDFError(str(path), f"joint {name!r} has the axis xyz={axis_el.get('xyz')!r}, of zero length "
                                           "(the joint would move nothing)",
                                f"Give joint {name!r} a unit axis, e.g. <axis xyz=\"0 0 1\"/>.")
    limit = joint.find("limit")
    if limit is not None:
        where = f"joint {name!r} <limit>"
        lower, upper = (_attribute(path, limit, k, where) for k in ("lower", "upper"))
        if jtype in ("revolute", "prismatic") and lower is not None and upper is not None and lower > upper:
            raise NonPhysicalModel(name, f"lower limit {lower:g} > upper limit {upper:g}",
                                   f"Swap them (lower <= upper) in joint {name!r}'s <limit>.", what="Joint")
        for key in ("effort", "velocity"):
            x = _attribute(path, limit, key, where)
            if x is not None and x < 0:
                raise NonPhysicalModel(name, f"<limit {key}=\"{x:g}\"> is negative",
                                       f"Give {key} a value >= 0 (0 means none).", what="Joint")
    dynamics = joint.find("dynamics")
    if dynamics is not None:
        for key in ("damping", "friction"):
            x = _attribute(path, dynamics, key, f"joint {name!r} <dynamics>")
            if x is not None and x < 0:
                raise NonPhysicalModel(name, f"<dynamics {key}=\"{x:g}\"> is negative (it would feed energy "
                                             "into the joint)", f"Give {key} a value >= 0.", what="Joint")

NUMERIC_ATTRIBUTES = {
    "origin": ("xyz", "rpy"), "axis": ("xyz",), "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "limit": ("lower", "upper", "effort", "velocity"), "dynamics": ("damping", "friction"),
    "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"),
    "calibration": ("rising", "falling"), "mimic": ("multiplier", "offset"),
    "box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",), "capsule": ("radius", "length"),
    "mesh": ("scale",), "color": ("rgba",),
}
"""The URDF elements and their numeric attributes: every number in them must be finite."""
COUNTS = {("origin", "xyz"): 3, ("origin", "rpy"): 3, ("axis", "xyz"): 3, ("box", "size"): 3, ("mesh", "scale"): 3,
          ("color", "rgba"): 4}
"""How many numbers the vector attributes hold (the others hold one)."""
NON_NEGATIVE_ATTRIBUTES = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",),
                           "capsule": ("radius", "length"), "color": ("rgba",)}


def _check_numbers(path: Path, root: ET.Element) -> None:
    """Every number of :data:`NUMERIC_ATTRIBUTES` is finite (geometry sizes and colours >= 0): a NaN anywhere is
    refused here, before a parser reads it as 0 or a viewer draws nothing.
    """
    parents = {child: parent for parent in root.iter() for child in parent}
    for el in root.iter():
        for key in NUMERIC_ATTRIBUTES.get(el.tag, ()):
            text = el.get(key)
            if text is None:
                continue
            try:
                values = [float(t) for t in text.split()]
            except ValueError:
                values = [float("nan")]
            owner = parents.get(el)
            while owner is not None and owner.get("name") is None:
                owner = parents.get(owner)
            where = f"<{el.tag} {key}={text!r}>" + (f" in <{owner.tag} name={owner.get('name')!r}>"
                                                   if owner is not None else "")
            n = COUNTS.get((el.tag, key), 1)
            if len(values) != n or not all(np.isfinite(values)):
                what = "a finite number" if n == 1 else f"{n} finite numbers"
                raise URDFError(str(path), f"{where}: not {what}",
                                f"Write {what} in {key} (a NaN or inf would be read as 0 or break the model).")
            if key in NON_NEGATIVE_ATTRIBUTES.get(el.tag, ()) and min(values) < 0:
                raise URDFError(str(path), f"{where}: negative", f"Give {key} values >= 0.")


def check_urdf(path: Path) -> ET.Element:
    """Parse the URDF as XML and check what Pinocchio does not: the reason of a failure and physical inertials."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise URDFError(str(path), f"XML error: {e}") from e
    if root.tag != "robot":
        raise URDFError(str(path), f"the root element is <{root.tag}>, a URDF's is <robot>")
    _check_numbers(path, root)
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        _check_origins(path, inertial, f"link {name!r} <inertial>")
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
            raise NonPhysicalModel(name, f"mass {mass} kg is not a positive finite number")
        if not all(np.isfinite(list(a.values()))):
            raise NonPhysicalModel(name, f"non-finite inertia {a}")
        if mass == 0:
            # A massless link is how URDF writes a plain frame (ur5's tool0, panda's hand_tcp): allowed only
            # when it carries no inertia at all.
            if np.any(inertia != 0):
                raise NonPhysicalModel(name, "mass 0 kg with a non-zero inertia tensor")
            continue
        check_inertia_tensor(name, mass, inertia)
    for joint in root.findall("joint"):  # direct children only (<transmission> has <joint> tags too)
        _check_joint(path, joint)
        if joint.get("type") in ("floating", "planar"):
            raise UnsupportedJoint(
                f"Joint {joint.get('name')!r} of {path} is of type {joint.get('type')!r}: floating bases and "
                "planar joints are out of scope. underactuated_os controls fixed-base arms with revolute, "
                "prismatic and continuous joints; fix the base (make the joint 'fixed')."
            )
    return root


def check_moving_mass(model: pin.Model, where: str) -> None:
    """Raise :class:`NonPhysicalModel` when some movable joint of a built model moves no inertia: the joint-space
    inertia matrix (armature included) is singular at the neutral configuration and at a generic one (a massless
    passive link; two coincident axes with nothing between them). ``where`` names the robot.
    """
    if model.nv == 0:
        return
    data = model.createData()
    worst = None
    for angles in (np.zeros(model.nv), 0.3 + 0.37 * np.arange(model.nv)):
        q = pin.integrate(model, pin.neutral(model), angles)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        ev, vec = np.linalg.eigh(M)
        if ev[0] > 1e-10 * max(ev[-1], 1e-300):
            return
        worst = vec[:, 0]
    iv = int(np.argmax(np.abs(worst)))
    jname = next(model.names[i] for i in range(1, model.njoints) if model.joints[i].idx_v == iv)
    raise NonPhysicalModel(jname, f"the joint-space inertia matrix of {where} is singular: joint {jname!r} (with "
                                  "the links after it) moves no mass or inertia",
                           f"Give the links after joint {jname!r} a positive mass and inertia, give the joint a rotor "
                           "inertia (armature), or lock it.", what="Joint")
