"""example-robot-data: its robot names, where their URDFs are, the arms' defaults, and which names are arms.

The loaders of example-robot-data build a full Pinocchio model (meshes included) when instantiated; here the URDF
path is computed from the loader class's attributes instead (:func:`erd_urdf`), so that resolving a name and
probing every name (:func:`erd_catalog`, what ``uos list`` prints) read only the URDF's XML. Nothing is cached on
disk.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import NonPhysicalModel, TipError, UnderactuatedError, UnsupportedJoint

__all__ = ["ERD_DEFAULTS", "ErdEntry", "captured_stderr", "erd_catalog", "erd_names", "erd_urdf"]

ERD_DEFAULTS: dict[str, dict] = {
    "ur3": {"tip": "tool0"},
    "ur5": {"tip": "tool0"},
    "ur10": {"tip": "tool0"},
    "panda": {"tip": "panda_hand_tcp", "lock": ["panda_finger_joint1", "panda_finger_joint2"]},
    "kinova": {"tip": "j2s6s200_end_effector"},
    "z1": {"tip": "gripperStator", "lock": ["jointGripper"]},
    "so101": {"tip": "gripper_frame_link", "lock": ["gripper"]},
    # so100's URDF has no tool frame: the jaw link's origin (on the gripper joint's axis, 3 cm off the wrist roll
    # axis) is the tip, a frame that exists whether or not the gripper is locked.
    "so100": {"tip": "jaw", "lock": ["gripper"]},
    "xarm7": {"tip": "link7"},
    **{n: {"tip": "tool0"} for n in ("ur3_limited", "ur5_limited", "ur10_limited", "ur3_gripper", "ur5_gripper")},
    "double_pendulum": {},
}
"""Defaults of the example-robot-data arms: the joints to lock (grippers) and the end-effector frame. These names
are arms even where example-robot-data's loader adds a floating base (so100, so101)."""


@contextlib.contextmanager
def captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (Pinocchio prints URDF errors there); yields a function
    that returns the captured text once the block has ended.
    """
    buf = tempfile.TemporaryFile(mode="w+b")
    try:
        saved = os.dup(2)
    except OSError:  # pragma: no cover - no stderr at all
        yield lambda: ""
        return
    os.dup2(buf.fileno(), 2)
    out = {"text": ""}
    try:
        yield lambda: out["text"]
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        buf.seek(0)
        out["text"] = buf.read().decode(errors="replace")
        buf.close()


def erd_names() -> list[str]:
    """The robot names example-robot-data knows (arms, legged robots, humanoids, ...), sorted."""
    try:
        import example_robot_data

        return sorted(example_robot_data.ROBOTS)
    except ImportError:  # pragma: no cover - dependency always installed
        return []


def _loader_class(name: str):
    from example_robot_data import robots_loader

    return getattr(robots_loader, "ROBOTS", {}).get(name)


def erd_urdf(name: str, *, instantiate: bool | None = None) -> tuple[Path, Path] | None:
    """(URDF file, package directory for its ``package://`` meshes) of an example-robot-data name.

    Computed from the loader class's attributes, as its constructor does, without building the model; a loader
    with its own constructor is instantiated (``instantiate=None``: only then). None when the robot has no URDF
    (an SDF-only model) or the name is unknown.
    """
    cls = _loader_class(name)
    own_init = cls is None or any("__init__" in vars(b) for b in cls.__mro__ if b.__name__ != "RobotLoader"
                                  and b is not object)
    if instantiate or (instantiate is None and own_init):
        from example_robot_data import robots_loader

        with captured_stderr():
            inst = robots_loader.loader(name) if cls is None else cls()
        if not getattr(inst, "urdf_filename", ""):
            return None
        return Path(inst.df_path), Path(inst.model_path).parent.parent
    if not cls.urdf_filename:
        return None
    from example_robot_data.robots_loader import getModelPath

    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    model_path = cls.model_path or getModelPath(sub)
    return Path(os.path.join(model_path, sub)), Path(model_path).parent.parent


def erd_floating(name: str) -> bool:
    """Whether example-robot-data loads the robot with a floating base (and it is not one of the known arms)."""
    cls = _loader_class(name)
    return bool(getattr(cls, "free_flyer", False)) and name not in ERD_DEFAULTS


@dataclass(frozen=True)
class ErdEntry:
    """What the probe of one example-robot-data name found.

    Attributes:
        name: the name.
        kind: ``"arm"`` (load_robot accepts it as it is), ``"tree"`` (fixed base, its movable joints branch: it
            loads with ``tip=``), ``"floating"`` (a floating base or floating/planar joints: refused), ``"mimic"``
            (mimic joints whose leaders move: loads with ``lock=[...]``), ``"non-physical"`` (an inertial that
            :func:`~underactuated_os.model.validation.check_urdf` refuses), ``"no-urdf"`` (SDF only) or ``"broken"``
            (the URDF does not read).
        reason: why, for the kinds other than ``"arm"``.
    """

    name: str
    kind: str
    reason: str = ""


def probe(name: str) -> ErdEntry:
    """Classify one example-robot-data name as :func:`~underactuated_os.model.load_robot` would treat it, from the
    loader's ``free_flyer`` flag and the URDF's XML only (no model is built).
    """
    from .urdf import read_urdf_tree
    from .validation import check_urdf

    if erd_floating(name):
        return ErdEntry(name, "floating", "example-robot-data loads it with a floating base")
    try:
        found = erd_urdf(name, instantiate=False)
    except (OSError, AttributeError) as e:
        return ErdEntry(name, "broken", f"its URDF is not found ({e})")
    if found is None:
        return ErdEntry(name, "no-urdf", "example-robot-data has it as SDF only")
    path = found[0]
    try:
        tree = read_urdf_tree(check_urdf(path), path)
    except UnsupportedJoint as e:
        return ErdEntry(name, "floating", str(e).split(":")[0])
    except NonPhysicalModel as e:
        return ErdEntry(name, "non-physical", f"link {e.link!r}: {e.reason}")
    except (OSError, UnderactuatedError) as e:
        return ErdEntry(name, "broken", str(e))
    defaults = ERD_DEFAULTS.get(name, {})
    locked = dict.fromkeys(defaults.get("lock", []), 0.0)
    try:
        locked.update(tree.mimic_locks(locked))
    except UnderactuatedError:
        followers = [j.name for j in tree.joints if j.movable and j.mimic is not None and j.name not in locked]
        return ErdEntry(name, "mimic", f"mimic joints {followers} follow moving joints: lock them with lock=[...]")
    if not tree.movable_joints(locked):
        return ErdEntry(name, "broken", "no movable joint")
    if defaults.get("tip") is None:
        try:
            tree.default_tip(locked)
        except TipError as e:
            return ErdEntry(name, "tree", str(e))
    return ErdEntry(name, "arm")


def erd_catalog() -> list[ErdEntry]:
    """:func:`probe` of every example-robot-data name, sorted by name (a fraction of a second in all)."""
    return [probe(n) for n in erd_names()]
