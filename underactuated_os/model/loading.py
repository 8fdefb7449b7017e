"""Loading an arm: a bundled URDF, any URDF file (with its ``.toml`` sidecar) or an example-robot-data name.

:func:`load_robot` resolves the source, checks the URDF (:mod:`.validation`), builds the Pinocchio model, locks
joints, sets rotor inertia and viscous friction per joint, merges payloads and declares the passive joints.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..exceptions import JointNotFound, RobotNotFound, SpecError, UnsupportedJoint, URDFError
from .robot import SUPPORTED_JOINTS, Payload, Robot, merge_payload
from .validation import check_urdf

__all__ = ["bundled_robots", "erd_names", "load_robot", "urdf_dir"]

# Defaults for example-robot-data arms: joints to lock (grippers) and the end-effector frame.
_ERD_DEFAULTS: dict[str, dict] = {
    "ur3": {"tip": "tool0"},
    "ur5": {"tip": "tool0"},
    "ur10": {"tip": "tool0"},
    "panda": {"tip": "panda_hand_tcp", "lock": ["panda_finger_joint1", "panda_finger_joint2"]},
    "kinova": {"tip": "j2s6s200_end_effector"},
    "z1": {"tip": "gripperStator", "lock": ["jointGripper"]},
    "so101": {"tip": "gripper_frame_link", "lock": ["gripper"]},
    "so100": {"tip": "gripper_frame_link", "lock": ["gripper"]},
    "xarm7": {"tip": "link7"},
    "double_pendulum": {},
}


def urdf_dir() -> Path:
    """Directory of the bundled URDF models and their sidecar specs (``NAME.urdf`` + ``NAME.toml``)."""
    try:
        from importlib.resources import files

        path = Path(str(files("underactuated_os.urdf")))
        if (path / "arai2dof.urdf").exists():
            return path
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - source checkout without install
        pass
    return Path(__file__).resolve().parents[2] / "urdf"


def bundled_robots() -> list[str]:
    """Names of the bundled arms (those with a URDF and a sidecar spec in :func:`urdf_dir`)."""
    d = urdf_dir()
    return sorted(p.stem for p in d.glob("*.urdf") if (d / f"{p.stem}.toml").exists())


def erd_names() -> list[str]:
    try:
        import example_robot_data

        return sorted(example_robot_data.ROBOTS)
    except ImportError:  # pragma: no cover - dependency always installed
        return []


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (Pinocchio prints URDF errors there)."""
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


def _build_model(path: Path) -> pin.Model:
    check_urdf(path)
    text = ""
    with _captured_stderr() as captured:
        try:
            model = pin.buildModelFromUrdf(str(path))
            err = None
        except (ValueError, RuntimeError) as e:
            err = e
    text = captured()
    if err is not None:
        raise URDFError(str(path), text or str(err)) from err
    return model


_SPEC_KEYS = {"description", "passive", "tip", "plane", "armature", "damping", "lock"}


def _read_spec(path: Path) -> dict:
    """Read and check a sidecar spec (TOML): known keys, a list of passive joints, numbers per joint."""
    try:
        with open(path, "rb") as f:
            spec = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(str(path), f"it is not valid TOML ({e})") from e
    unknown = sorted(set(spec) - _SPEC_KEYS)
    if unknown:
        raise SpecError(str(path), f"unknown key(s) {unknown}; the keys are {sorted(_SPEC_KEYS)}")
    if isinstance(spec.get("passive"), str):
        spec["passive"] = [spec["passive"]]
    for key in ("armature", "damping"):
        table = spec.get(key, {})
        if not isinstance(table, dict):
            raise SpecError(str(path), f"[{key}] must be a table of joint = number")
        for j, val in table.items():
            if isinstance(val, bool) or not isinstance(val, int | float):
                raise SpecError(str(path), f"{key}.{j} = {val!r} is not a number")
    spec["_path"] = str(path)
    return spec


def _resolve_source(source: str | os.PathLike) -> tuple[Path, list[str], dict, str]:
    """Return (urdf path, package dirs, spec defaults, name) for a bundled name, a URDF path or an ERD name."""
    s = str(source)
    bundled = bundled_robots()
    if s in bundled:
        d = urdf_dir()
        return d / f"{s}.urdf", [str(d)], _read_spec(d / f"{s}.toml"), s
    p = Path(s).expanduser()
    if not p.is_file() and (s.endswith((".urdf", ".xml")) or os.sep in s):
        raise RobotNotFound(s, bundled, [], reason=f"no such file: {p}")
    if p.is_file():
        spec_path = p.with_suffix(".toml")
        spec = _read_spec(spec_path) if spec_path.is_file() and p.suffix == ".urdf" else {}
        return p, [str(p.parent)], spec, p.stem
    erd = erd_names()
    if s in erd:
        from example_robot_data import robots_loader

        loader_cls = robots_loader.ROBOTS[s] if hasattr(robots_loader, "ROBOTS") else None
        with _captured_stderr():
            inst = robots_loader.loader(s) if loader_cls is None else loader_cls()
        if not getattr(inst, "urdf_filename", ""):
            raise RobotNotFound(s, bundled, [n for n in erd if n != s])
        if getattr(inst, "free_flyer", False) and s not in _ERD_DEFAULTS:
            raise UnsupportedJoint(
                f"example-robot-data's {s!r} is a floating-base robot (legged, humanoid or flying): out of scope. "
                f"underactuated_os controls fixed-base arms; the arms it knows: {sorted(_ERD_DEFAULTS)}")
        return Path(inst.df_path), [str(Path(inst.model_path).parent.parent)], dict(_ERD_DEFAULTS.get(s, {})), s
    raise RobotNotFound(s, bundled, erd)


def _per_joint(
    values: Mapping[str, float] | None, joint_names: Sequence[str], what: str, unit: str
) -> dict[str, float]:
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise TypeError(f"{what} must be a dict {{joint name: value [{unit}]}}, got {type(values).__name__}")
    out = {}
    for jname, val in values.items():
        if jname not in joint_names:
            raise JointNotFound(jname, joint_names, f" ({what} is given per joint name)")
        val = float(val)
        if not np.isfinite(val) or val < 0:
            raise ValueError(f"{what} of joint {jname!r} must be a finite number >= 0 [{unit}], got {val}")
        out[jname] = val
    return out


def load_robot(
    source: str | os.PathLike = "arai2dof",
    *,
    passive: Iterable[str] | None = None,
    armature: Mapping[str, float] | None = None,
    damping: Mapping[str, float] | None = None,
    payload: Payload | Sequence[Payload] | None = None,
    tip: str | None = None,
    lock: Mapping[str, float] | Iterable[str] | None = None,
) -> Robot:
    """Load an arm from a URDF and declare its passive joints.

    Args:
        source: a bundled arm (see :func:`bundled_robots`; default ``"arai2dof"``, the paper's arm), the path of a
            URDF file (a ``.toml`` sidecar beside it is read when present), or an example-robot-data name
            (``"ur5"``, ``"panda"`` with its fingers locked, ...).
        passive: names of the joints without motor; overrides the sidecar.
        armature: rotor inertia per joint name [kg m^2 (kg for prismatic)]; overrides the sidecar.
        damping: viscous friction per joint name [N m s/rad (N s/m)]; overrides the URDF's ``<dynamics damping>``
            and the sidecar.
        payload: one or several :class:`Payload` rigidly attached to frames (merged into the model's inertias).
        tip: the default end-effector frame; overrides the sidecar.
        lock: joints to remove from the model, as names (locked at 0) or ``{name: position}``; overrides the
            sidecar (panda's fingers are locked by default).

    Returns:
        A validated :class:`Robot`.

    Raises:
        RobotNotFound: the source is unknown (the valid names are listed).
        URDFError: the URDF does not parse (the parser's reason is given).
        NonPhysicalModel: an inertial is not physical.
        UnsupportedJoint: a floating, planar or spherical joint.
        JointNotFound, FrameNotFound: an unknown name (the valid ones are listed).
        ActuationError: no passive joint, or no active joint.
    """
    path, package_dirs, spec, name = _resolve_source(source)
    model = _build_model(path)

    # Lock joints (grippers) at fixed positions.
    lock_spec = spec.get("lock", {}) if lock is None else lock
    if not isinstance(lock_spec, Mapping):
        lock_spec = dict.fromkeys(lock_spec, 0.0)
    all_names = list(model.names[1:])
    if lock_spec:
        q_ref = pin.neutral(model)
        ids = []
        for jname, val in lock_spec.items():
            if jname not in all_names:
                raise JointNotFound(jname, all_names, " (in 'lock')")
            jid = model.getJointId(jname)
            if model.joints[jid].nq != 1:
                raise UnsupportedJoint(f"Only one-coordinate joints can be locked, {jname!r} has nq > 1.")
            q_ref[model.joints[jid].idx_q] = float(val)
            ids.append(jid)
        model = pin.buildReducedModel(model, ids, q_ref)

    for i in range(1, model.njoints):
        short = model.joints[i].shortname()
        if short not in SUPPORTED_JOINTS:
            raise UnsupportedJoint(
                f"Joint {model.names[i]!r} is a {short}: only revolute, prismatic and continuous joints are "
                "supported (a floating base is out of scope). Lock it with lock=[...] or fix it in the URDF."
            )
    joint_names = list(model.names[1:])

    # Armature (rotor inertia) and damping (viscous friction).
    arm = _per_joint(spec.get("armature"), joint_names, "armature", "kg m^2")
    arm.update(_per_joint(armature, joint_names, "armature", "kg m^2"))
    model.armature = np.array(model.armature)  # own copy
    for jname, val in arm.items():
        model.armature[model.joints[model.getJointId(jname)].idx_v] = val
    damp = np.array(model.damping, dtype=float)  # parsed from <dynamics damping=...>
    spec_damp = _per_joint(spec.get("damping"), joint_names, "damping", "N m s/rad")
    spec_damp.update(_per_joint(damping, joint_names, "damping", "N m s/rad"))
    for jname, val in spec_damp.items():
        damp[model.joints[model.getJointId(jname)].idx_v] = val

    # Payloads.
    payloads: list[Payload] = []
    if payload is not None:
        payloads = [payload] if isinstance(payload, Payload) else list(payload)
    tip_name = tip if tip is not None else spec.get("tip")
    if tip_name is None:
        tip_name = model.frames[len(model.frames) - 1].name
    for p in payloads:
        if not isinstance(p, Payload):
            raise TypeError(f"payload must be a Payload (or a list of them), got {type(p).__name__}")
        merge_payload(model, tip_name if p.frame == "tip" and not model.existFrame("tip") else p.frame, p)

    passive_names = list(spec.get("passive", [])) if passive is None else (
        [passive] if isinstance(passive, str) else list(passive))
    if passive is None and "_path" in spec:
        unknown = [j for j in passive_names if j not in joint_names]
        if unknown:
            raise JointNotFound(unknown[0], joint_names, f" (in 'passive' of {spec['_path']})")
    return Robot(
        model,
        name=name,
        passive=passive_names,
        damping=damp,
        tip=tip_name,
        urdf_path=path,
        package_dirs=package_dirs,
        locked={k: float(v) for k, v in lock_spec.items()},
        payloads=payloads,
    )
