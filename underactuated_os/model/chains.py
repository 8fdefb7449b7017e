"""Generated arm models: n-link planar chains of uniform rods, written as URDF with yourdfpy.

The bundled arms in ``urdf/`` (``arai2dof``, ``planar3``, ``vertical2``) were written by
:func:`write_bundled_models`; ``uos models --out urdf`` rewrites them. Scaling studies use
:func:`planar_chain`, which writes a chain of any length to a temporary directory and loads it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..checks import check_choice, check_vector
from ..exceptions import InvalidArgument, JointNotFound
from ..sizes import SizeLimits, chain_estimate, resolve_limits

__all__ = ["planar_chain", "write_planar_chain", "write_bundled_models"]

ROD_RADIUS_M = 0.015
"""Radius used for the small moment of inertia about a rod's own axis [m] and for its visual."""

_PLANES = {
    # plane: (joint axis, gravity acts in the plane?)
    "horizontal": (np.array([0.0, 0.0, 1.0]), False),
    "vertical": (np.array([0.0, 1.0, 0.0]), True),
}


def _origin(xyz=(0.0, 0.0, 0.0), rpy_y: float = 0.0) -> np.ndarray:
    c, s = np.cos(rpy_y), np.sin(rpy_y)
    T = np.eye(4)
    T[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    T[:3, 3] = xyz
    return T


def _rod_inertia(mass: float, length: float) -> np.ndarray:
    """Inertia of a uniform rod along x about its centre [kg m^2]: exact m L^2 / 12 about the joint axis."""
    axial = 0.5 * mass * ROD_RADIUS_M**2
    transverse = mass * length**2 / 12.0
    return np.diag([axial, transverse, transverse])


def write_planar_chain(
    path: str | os.PathLike,
    n: int,
    *,
    lengths: float | Sequence[float] = 0.3,
    masses: float | Sequence[float] = 1.0,
    plane: str = "horizontal",
    passive: Sequence[str] | None = None,
    armature: Mapping[str, float] | None = None,
    damping: Mapping[str, float] | None = None,
    name: str | None = None,
    description: str = "",
) -> Path:
    """Write an n-link planar chain of uniform rods as URDF, with a sidecar ``.toml`` spec beside it.

    Joints are ``joint1..jointN``, revolute about z (``plane="horizontal"``: no gravity in the plane of motion) or
    about y (``plane="vertical"``: gravity -z acts in the x-z plane). Link i is a rod of ``lengths[i]`` [m] and
    ``masses[i]`` [kg] along its x axis; a ``tip`` frame sits at the end of the last link.

    Args:
        path: the ``.urdf`` file to write; the sidecar goes to the same name with ``.toml``.
        n: number of links and joints (>= 2).
        lengths, masses: per link, or one number for all.
        plane: ``"horizontal"`` or ``"vertical"``.
        passive: joint names without motor, written to the sidecar (default: the last joint).
        armature: rotor inertia per joint name [kg m^2], written to the sidecar.
        damping: viscous friction per joint name [N m s/rad], written to the URDF's ``<dynamics>``.
        name: robot name (default: the file's stem).
        description: a line for the sidecar.

    Returns:
        The URDF path.
    """
    import yourdfpy as u

    if n < 2:
        raise InvalidArgument("n", n, "a chain needs n >= 2 links (one passive and one active joint)")
    check_choice("plane", plane, sorted(_PLANES))
    L = check_vector("lengths", lengths, (n,), low=0.0, low_open=True, unit="m", broadcast=True)
    m = check_vector("masses", masses, (n,), low=0.0, low_open=True, unit="kg", broadcast=True)
    path = Path(path)
    name = name or path.stem
    axis, _ = _PLANES[plane]
    damping = dict(damping or {})
    joint_names = [f"joint{i + 1}" for i in range(n)]
    for j in list(damping) + list(armature or {}) + list(passive or []):
        if j not in joint_names:
            raise JointNotFound(j, joint_names, " (the chain's joints)")

    grey = u.Material(name="grey", color=u.Color(rgba=np.array([0.6, 0.6, 0.65, 1.0])))
    dark = u.Material(name="dark", color=u.Color(rgba=np.array([0.2, 0.2, 0.25, 1.0])))
    links = [u.Link(name="base_link", visuals=[
        u.Visual(name="base", origin=_origin((0, 0, -0.03)),
                 geometry=u.Geometry(cylinder=u.Cylinder(radius=0.05, length=0.04)), material=dark)])]
    joints = []
    parent = "base_link"
    for i in range(n):
        lname = f"link{i + 1}"
        rod = u.Visual(
            name=f"{lname}_rod",
            origin=_origin((L[i] / 2, 0, 0), np.pi / 2),
            geometry=u.Geometry(cylinder=u.Cylinder(radius=ROD_RADIUS_M, length=float(L[i]))),
            material=grey,
        )
        hub = u.Visual(name=f"{lname}_hub", origin=_origin(),
                       geometry=u.Geometry(sphere=u.Sphere(radius=0.03)), material=dark)
        links.append(u.Link(
            name=lname,
            inertial=u.Inertial(origin=_origin((L[i] / 2, 0, 0)), mass=float(m[i]),
                                inertia=_rod_inertia(float(m[i]), float(L[i]))),
            visuals=[rod, hub],
        ))
        jname = joint_names[i]
        d = damping.get(jname)
        joints.append(u.Joint(
            name=jname, type="revolute", parent=parent, child=lname,
            origin=_origin((0.0 if i == 0 else float(L[i - 1]), 0, 0)), axis=axis.copy(),
            limit=u.Limit(effort=1000.0, velocity=100.0, lower=-2 * np.pi, upper=2 * np.pi),
            dynamics=u.Dynamics(damping=float(d), friction=0.0) if d is not None else None,
        ))
        parent = lname
    links.append(u.Link(name="tip", visuals=[
        u.Visual(name="tip_marker", origin=_origin(), geometry=u.Geometry(sphere=u.Sphere(radius=0.02)),
                 material=dark)]))
    joints.append(u.Joint(name="tip_joint", type="fixed", parent=parent, child="tip",
                          origin=_origin((float(L[-1]), 0, 0))))
    urdf = u.URDF(robot=u.Robot(name=name, links=links, joints=joints, materials=[grey, dark]),
                  build_scene_graph=False, load_meshes=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".urdf.tmp")
    urdf.write_xml_file(str(tmp))
    os.replace(tmp, path)

    passive = list(passive) if passive is not None else [joint_names[-1]]
    lines = [f"# Sidecar spec of {path.name}: which joints are passive, rotor inertia, damping, tip frame."]
    if description:
        lines.append(f'description = "{description}"')
    lines.append(f"passive = [{', '.join(repr(j).replace(chr(39), chr(34)) for j in passive)}]")
    lines.append('tip = "tip"')
    lines.append(f'plane = "{plane}"')
    lines.append("")
    lines.append("[armature]  # rotor inertia reflected to the joint [kg m^2]")
    for j, val in (armature or {}).items():
        lines.append(f"{j} = {float(val)!r}")
    lines.append("")
    lines.append("[damping]  # viscous friction [N m s/rad] (also in the URDF's <dynamics>)")
    for j, val in damping.items():
        lines.append(f"{j} = {float(val)!r}")
    spec = path.with_suffix(".toml")
    tmp = spec.with_suffix(".toml.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, spec)
    return path


def planar_chain(n: int, *, passive: Sequence[str] | None = None, directory: str | os.PathLike | None = None,
                 limits: SizeLimits | None = None, **kwargs):
    """Write an n-link chain with :func:`write_planar_chain` (to a temporary directory by default) and load it.

    Keyword arguments go to :func:`write_planar_chain`; ``passive`` defaults to the last joint. Pinocchio's data of
    an n-joint model holds n x n x n tensors (some 35 n^3 bytes: 0.28 GB at n = 200, 4.3 GB at n = 500, and 0.6 s
    and 10 s to create), so ``n`` is checked against ``limits`` before anything is written
    (:func:`underactuated_os.sizes.chain_estimate`; with the default 2 GB, n <= 293).

    Args:
        limits: the most memory and time loading may take (default :data:`~underactuated_os.sizes.DEFAULT_LIMITS`;
            :data:`~underactuated_os.sizes.UNLIMITED` lifts them).

    Returns:
        The loaded :class:`~underactuated_os.model.robot.Robot`.

    Raises:
        ResourceLimitError: the chain would need more memory or time than ``limits`` allow.
    """
    from .loading import load_robot

    if isinstance(n, int | np.integer) and not isinstance(n, bool):
        resolve_limits(limits).check("n", n, chain_estimate(int(n)),
                                     override="pass limits=SizeLimits(max_memory_gb=...) or limits=UNLIMITED "
                                              "(from underactuated_os.sizes) to planar_chain")
    directory = Path(directory) if directory is not None else Path(tempfile.mkdtemp(prefix="uos_chain_"))
    path = write_planar_chain(directory / f"chain{n}.urdf", n, passive=passive, **kwargs)
    return load_robot(path)


def write_bundled_models(directory: str | os.PathLike) -> list[Path]:
    """Write the bundled arms (``arai2dof``, ``planar3``, ``vertical2``) into ``directory``."""
    d = Path(directory)
    return [
        write_planar_chain(
            d / "arai2dof.urdf", 2, lengths=0.3, masses=[2.0, 1.0], plane="horizontal", passive=["joint2"],
            armature={"joint1": 0.24}, damping={"joint1": 2.2},
            description="Arai, Tanie, Tachi (1993) Table I: horizontal 2-link arm, joint 2 passive",
        ),
        write_planar_chain(
            d / "planar3.urdf", 3, lengths=[0.3, 0.25, 0.2], masses=[1.5, 1.0, 0.5], plane="horizontal",
            passive=["joint3"], armature={"joint1": 0.05, "joint2": 0.02}, damping={"joint1": 0.5, "joint2": 0.2},
            description="horizontal 3-link arm, joint 3 passive (use passive=['joint2', 'joint3'] for two)",
        ),
        write_planar_chain(
            d / "vertical2.urdf", 2, lengths=0.3, masses=[1.0, 0.5], plane="vertical", passive=["joint2"],
            armature={"joint1": 0.05}, damping={"joint1": 0.3},
            description="2-link arm in a vertical plane under gravity, passive elbow (acrobot-like)",
        ),
    ]

