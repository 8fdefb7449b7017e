"""Loading an arm: a bundled URDF, any URDF file (with its ``.toml`` sidecar) or an example-robot-data name.

:func:`load_robot` resolves the source (example-robot-data names through :mod:`.erd`), checks the URDF
(:mod:`.validation`) and reads its tree (:mod:`.urdf`: a missing ``world`` base, mimic joints, the default tip),
builds the Pinocchio model, locks joints, sets rotor inertia, viscous and dry friction per joint (the dry friction
from the URDF's ``<dynamics friction>`` and the sidecar, :mod:`.friction`) and gravity, merges payloads and declares
the passive joints.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..checks import check_number, check_strings, check_vector
from ..exceptions import (
    ActuationError,
    InvalidArgument,
    InvalidArgumentType,
    JointNotFound,
    RobotNotFound,
    SpecError,
    UnsupportedJoint,
    URDFError,
)
from ..sizes import SizeLimits, chain_estimate, resolve_limits
from .erd import ERD_DEFAULTS, captured_stderr, erd_floating, erd_names, erd_urdf
from .friction import DEFAULT_SMOOTHING_RAD_S, DryFriction
from .payload import Payload, merge_payload, payload_list
from .robot import SUPPORTED_JOINTS, Robot
from .urdf import UrdfTree, read_urdf_tree
from .validation import check_moving_mass, check_urdf

__all__ = ["bundled_robots", "erd_names", "load_robot", "movable_joint_names", "source_urdf", "urdf_dir"]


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


def _build_model(path: Path) -> tuple[pin.Model, UrdfTree, str | None]:
    """The Pinocchio model of a URDF file, its tree, and the normalized text it was built from (None: the file).

    A ``parent="world"`` with no world link is read as the fixed base (see :meth:`UrdfTree.normalized_xml`).
    """
    element = check_urdf(path)
    tree = read_urdf_tree(element, path)
    xml = tree.normalized_xml(element)
    with captured_stderr() as captured:
        try:
            model = pin.buildModelFromUrdf(str(path)) if xml is None else pin.buildModelFromXML(xml)
            err = None
        except (ValueError, RuntimeError) as e:
            err = e
    text = captured()
    if err is not None:
        # Pinocchio's (urdfdom's) reason without its C++ source locations ("at line 586 in .../joint.cpp")
        reason = "; ".join(ln.strip().removeprefix("Error:").strip() for ln in text.splitlines()
                           if ln.strip() and not ln.strip().startswith("at line "))
        raise URDFError(str(path), f"the URDF parser says: {reason or err}") from err
    return model, tree, xml



MAX_GRAVITY_M_S2 = 1e4
"""The largest gravity component ``load_robot`` takes [m/s^2] (about 1000 g)."""
_SPEC_KEYS = {"description", "passive", "tip", "plane", "armature", "damping", "lock", "friction", "static_friction",
              "stribeck_velocity", "friction_smoothing", "gravity"}
_PER_JOINT_KEYS = ("armature", "damping", "friction", "static_friction", "stribeck_velocity", "friction_smoothing")


SPEC_PLANES = ("horizontal", "vertical")
"""The values of a sidecar's ``plane``: the plane the arm moves in (horizontal: no gravity in it)."""


def _spec_names(path: Path, spec: dict, key: str) -> None:
    """``spec[key]`` as a list of joint names (a single name is accepted), else :class:`SpecError`."""
    value = spec[key]
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(j, str) for j in value):
        raise SpecError(str(path), f"{key} = {value!r} must be a joint name or a list of joint names, e.g. "
                                   f"{key} = [\"joint2\"]")
    spec[key] = value


def _read_spec(path: Path) -> dict:
    """Read and check a sidecar spec (TOML): known keys, a list of passive joints, a tip frame name, a plane, locked
    joints (names, or a table of finite positions), finite non-negative numbers per joint.
    """
    try:
        with open(path, "rb") as f:
            spec = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(str(path), f"it is not valid TOML ({e})") from e
    except OSError as e:
        raise SpecError(str(path), f"it cannot be read ({e.strerror or e})") from e
    unknown = sorted(set(spec) - _SPEC_KEYS)
    if unknown:
        raise SpecError(str(path), f"unknown key(s) {unknown}; the keys are {sorted(_SPEC_KEYS)}")
    for key in ("description", "tip"):
        if key in spec and not isinstance(spec[key], str):
            raise SpecError(str(path), f"{key} = {spec[key]!r} must be a string"
                                       + (" (the name of the end-effector frame)" if key == "tip" else ""))
    if "plane" in spec and spec["plane"] not in SPEC_PLANES:
        raise SpecError(str(path), f"plane = {spec['plane']!r} must be one of {list(SPEC_PLANES)}")
    if "passive" in spec:
        _spec_names(path, spec, "passive")
    lock = spec.get("lock")
    if isinstance(lock, dict):
        for j, val in lock.items():
            if isinstance(val, bool) or not isinstance(val, int | float) or not np.isfinite(val):
                raise SpecError(str(path), f"lock.{j} = {val!r} must be a finite position [rad or m]")
    elif lock is not None:
        _spec_names(path, spec, "lock")
    gravity = spec.get("gravity")
    if gravity is not None and not (isinstance(gravity, list) and len(gravity) == 3 and all(
            isinstance(g, int | float) and not isinstance(g, bool) and np.isfinite(g) for g in gravity)):
        raise SpecError(str(path), f"gravity = {gravity!r} must be 3 finite numbers [m/s^2], e.g. gravity = "
                                   "[0.0, 0.0, -9.81]")
    for key in _PER_JOINT_KEYS:
        table = spec.get(key, {})
        if not isinstance(table, dict):
            raise SpecError(str(path), f"[{key}] must be a table of joint = number, got {table!r}")
        for j, val in table.items():
            if isinstance(val, bool) or not isinstance(val, int | float):
                raise SpecError(str(path), f"{key}.{j} = {val!r} is not a number")
            if not (np.isfinite(val) and val >= 0):
                raise SpecError(str(path), f"{key}.{j} = {val!r} must be a finite number >= 0")
            if key == "friction_smoothing" and val == 0:  # the smooth model divides by it
                raise SpecError(str(path), f"{key}.{j} = {val!r} must be > 0 [rad/s] (the smooth friction model's "
                                "velocity; default 0.01)")
    spec["_path"] = str(path)
    return spec


def _file_package_dirs(p: Path) -> list[str]:
    """Where a URDF file's meshes are looked up: its directory, then every directory above it (a
    ``package://PKG/...`` mesh is found when the file sits inside PKG's tree, as example-robot-data's do).
    """
    p = p.resolve()
    return [str(p.parent), *(str(a) for a in p.parents[1:])]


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
        if p.suffix == ".urdf" and spec_path.is_symlink() and not spec_path.exists():
            raise SpecError(str(spec_path), f"it is a symbolic link to {os.readlink(spec_path)!r}, which does not "
                                            "exist; point the link at the sidecar or remove it")
        if p.suffix == ".urdf" and spec_path.exists() and not spec_path.is_file():
            raise SpecError(str(spec_path), "it is not a file (a directory?); the sidecar must be a TOML file")
        spec = _read_spec(spec_path) if spec_path.is_file() and p.suffix == ".urdf" else {}
        return p, _file_package_dirs(p), spec, p.stem
    erd = erd_names()
    if s in erd:
        if erd_floating(s):
            raise UnsupportedJoint(
                f"example-robot-data's {s!r} is a floating-base robot (legged, humanoid or flying): out of scope. "
                f"underactuated_os controls fixed-base arms; `uos list` lists the ones it accepts.")
        found = erd_urdf(s)
        if found is None:
            raise RobotNotFound(s, bundled, [n for n in erd if n != s],
                                reason="example-robot-data has no URDF for it (SDF only)")
        return found[0], [str(found[1])], dict(ERD_DEFAULTS.get(s, {})), s
    raise RobotNotFound(s, bundled, erd)


def source_urdf(source: str | os.PathLike) -> Path | None:
    """The URDF file a bundled arm, a URDF path or an example-robot-data name stands for (no model is built);
    None when the source is unknown or refused.
    """
    try:
        return _resolve_source(source)[0]
    except (RobotNotFound, UnsupportedJoint, SpecError, OSError):
        return None


def _reduce(model: pin.Model, joint_ids: list[int], q_ref: np.ndarray) -> pin.Model:
    """``pin.buildReducedModel`` that also works when a link and a joint share a name (so100's ``gripper``).

    Pinocchio's reduction looks frames up by name alone; the frames that share a joint's name are renamed for the
    call and given their names back afterwards.
    """
    joint_names = set(model.names)
    renamed = {}
    for i, f in enumerate(model.frames):
        if f.name in joint_names and f.type != pin.FrameType.JOINT:
            tmp = f"{f.name}__uos_frame_{i}"
            renamed[tmp] = f.name
            f.name = tmp
            model.frames[i] = f
    reduced = pin.buildReducedModel(model, joint_ids, q_ref)
    for i, f in enumerate(reduced.frames):
        if f.name in renamed:
            f.name = renamed[f.name]
            reduced.frames[i] = f
    return reduced


def _lock_joints(model: pin.Model, lock_spec: Mapping[str, float]) -> pin.Model:
    """The model with the joints of ``lock_spec`` ({name: position [rad or m]}) removed, fixed at their position."""
    all_names = list(model.names[1:])
    q_ref = pin.neutral(model)
    ids = []
    for jname, val in lock_spec.items():
        if jname not in all_names:
            raise JointNotFound(jname, all_names, " (in 'lock')")
        jid = model.getJointId(jname)
        joint = model.joints[jid]
        if joint.nq == 1:
            q_ref[joint.idx_q] = float(val)
        elif joint.nq == 2 and joint.nv == 1:  # a continuous joint: (cos, sin) of the angle
            q_ref[joint.idx_q:joint.idx_q + 2] = np.cos(float(val)), np.sin(float(val))
        else:
            raise UnsupportedJoint(f"Only one-degree-of-freedom joints can be locked, {jname!r} has "
                                   f"{joint.nv}; remove it from lock=[...]")
        ids.append(jid)
    return _reduce(model, ids, q_ref)


def _per_joint(
    values: Mapping[str, float] | None, joint_names: Sequence[str], what: str, unit: str
) -> dict[str, float]:
    if values is None:
        return {}
    if not isinstance(values, Mapping):
        raise InvalidArgumentType(what, values, f"it must be a dict {{joint name: value [{unit}]}}, not a "
                                                f"{type(values).__name__}", f"Pass e.g. {what}={{'joint1': 0.1}}.")
    out = {}
    for jname, val in values.items():
        if jname not in joint_names:
            raise JointNotFound(jname, joint_names, f" ({what} is given per joint name)")
        out[jname] = check_number(f"{what}[{jname!r}]", val, low=0.0, unit=unit,
                                  fix=f"Give joint {jname!r} a {what} >= 0.")
    return out


def _per_joint_or_all(values, joint_names: Sequence[str], what: str, unit: str) -> dict[str, float]:
    """``values`` given per joint name, or as one number for every joint, as ``{joint: value >= 0}``."""
    if isinstance(values, int | float | np.floating | np.integer) and not isinstance(values, bool):
        number = check_number(what, values, low=0.0, unit=unit, fix=f"Pass {what} >= 0, or one per joint name.")
        return dict.fromkeys(joint_names, number)
    return _per_joint(values, joint_names, what, unit)


def _dry_friction(model: pin.Model, spec_tables: Mapping[str, dict], friction, static_friction,
                  stribeck_velocity) -> DryFriction | None:
    """The dry friction: the URDF's ``<dynamics friction>`` (Pinocchio's ``model.friction``, the Coulomb level),
    then the sidecar's tables, then the arguments (``friction`` may be a whole :class:`DryFriction`).
    """
    if isinstance(friction, DryFriction):
        if static_friction is not None or stribeck_velocity is not None:
            field, value = (("static_friction", static_friction) if static_friction is not None
                            else ("stribeck_velocity", stribeck_velocity))
            raise InvalidArgument(field, value, "a DryFriction passed as friction= holds every level already",
                                  f"Pass the levels in the DryFriction, or friction per joint name with {field}=... "
                                  "beside it.")
        check_vector("friction", friction.coulomb_N_m, (model.nv,),
                     fix=f"Pass a DryFriction of the {model.nv} movable joints (in model order).")
        return friction
    names = list(model.names[1:])
    idx = {j: model.joints[model.getJointId(j)].idx_v for j in names}
    levels = {"friction": np.array(model.friction, dtype=float), "static_friction": None,
              "stribeck_velocity": np.zeros(model.nv), "friction_smoothing": np.full(model.nv, DEFAULT_SMOOTHING_RAD_S)}
    units = {"friction": "N m", "static_friction": "N m", "stribeck_velocity": "rad/s", "friction_smoothing": "rad/s"}
    given = {"friction": friction, "static_friction": static_friction, "stribeck_velocity": stribeck_velocity}
    for key in levels:
        table = _per_joint(spec_tables.get(key), names, key, units[key])
        table.update({} if given.get(key) is None else _per_joint_or_all(given[key], names, key, units[key]))
        if key == "static_friction":
            levels[key] = levels["friction"].copy()  # default: no breakaway excess
        for j, val in table.items():
            levels[key][idx[j]] = val
    fc, fs = levels["friction"], levels["static_friction"]
    low = np.flatnonzero(fs < fc)
    if low.size:
        j = names[[idx[n] for n in names].index(int(low[0]))]
        raise InvalidArgument(f"static_friction[{j!r}]", float(fs[low[0]]), f"the breakaway level must be >= the "
                              f"Coulomb friction {fc[low[0]]:.6g} N m of {j!r}", "Raise the static friction (sidecar "
                              "[static_friction] or static_friction=...) to at least the Coulomb friction.")
    found = DryFriction(fc, fs, levels["stribeck_velocity"], levels["friction_smoothing"])
    return None if found.is_zero() else found


def _lock_spec(lock) -> dict[str, float]:
    """``lock`` (names, or ``{name: position}``) as ``{name: finite position [rad or m]}``."""
    fix = "Pass lock=['joint', ...] (locked at 0) or lock={'joint': position}."
    if isinstance(lock, Mapping):
        return {j: check_number(f"lock[{j!r}]", val, unit="rad or m", fix=fix) for j, val in lock.items()}
    return dict.fromkeys(check_strings("lock", lock, fix), 0.0)


def _locked_model(path: Path, spec: dict, lock, limits: SizeLimits | None = None
                  ) -> tuple[pin.Model, UrdfTree, str | None, dict[str, float]]:
    """The model of a resolved source with its joints locked (``lock``, else the spec's, plus mimic followers):
    (model, tree, normalized text or None, {locked joint: position}). The model's size is checked against
    ``limits`` before any Pinocchio data (whose memory grows as n^3) is made.
    """
    model, tree, xml = _build_model(path)
    resolve_limits(limits).check("joints", model.nv, chain_estimate(model.nv),
                                 override="pass load_robot(..., limits=SizeLimits(max_memory_gb=...)) or "
                                          "limits=UNLIMITED")
    lock_spec = _lock_spec(spec.get("lock", {}) if lock is None else lock)
    for jname in lock_spec:
        if jname not in model.names[1:]:
            raise JointNotFound(jname, list(model.names[1:]), " (in 'lock')")
    lock_spec.update(tree.mimic_locks(lock_spec))  # mimic followers of locked joints are locked with them
    if lock_spec:
        model = _lock_joints(model, lock_spec)
    for i in range(1, model.njoints):
        short = model.joints[i].shortname()
        if short not in SUPPORTED_JOINTS:
            raise UnsupportedJoint(
                f"Joint {model.names[i]!r} is a {short}: only revolute, prismatic and continuous joints are "
                "supported (a floating base is out of scope). Lock it with lock=[...] or fix it in the URDF."
            )
    if model.nv < 2:
        what = "no movable joint" if model.nv == 0 else f"one movable joint ({model.names[1]!r})"
        raise ActuationError(
            f"{path} has {what}{' once ' + str(sorted(lock_spec)) + ' are locked' if lock_spec else ''} "
            f"({len(tree.links)} link(s), {len(tree.joints)} joint(s), all others fixed): an arm with passive "
            "joints needs at least two movable joints (revolute, prismatic or continuous), one passive and one "
            "active. Make joints movable in the URDF, or unlock some.")
    return model, tree, xml, lock_spec


def movable_joint_names(source: str | os.PathLike, *, lock: Mapping[str, float] | Iterable[str] | None = None
                        ) -> list[str]:
    """The movable joints :func:`load_robot` gives ``source`` (in model order), before any is declared passive.

    Raises what :func:`load_robot` raises about the source and ``lock``.
    """
    path, _, spec, _ = _resolve_source(source)
    return list(_locked_model(path, spec, lock)[0].names[1:])


def load_robot(
    source: str | os.PathLike = "arai2dof",
    *,
    passive: Iterable[str] | None = None,
    armature: Mapping[str, float] | None = None,
    damping: Mapping[str, float] | None = None,
    payload: Payload | Sequence[Payload] | None = None,
    tip: str | None = None,
    lock: Mapping[str, float] | Iterable[str] | None = None,
    limits: SizeLimits | None = None,
    friction: Mapping[str, float] | float | DryFriction | None = None,
    static_friction: Mapping[str, float] | float | None = None,
    stribeck_velocity: Mapping[str, float] | float | None = None,
    gravity: Sequence[float] | None = None,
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
        tip: the default end-effector frame; overrides the sidecar. Without one (here or in the sidecar), the
            origin of the last link of the serial chain (:meth:`UrdfTree.default_tip`; a tree needs a tip).
        lock: joints to remove from the model, as names (locked at 0) or ``{name: position}``; overrides the
            sidecar (panda's fingers are locked by default). A joint that ``<mimic>``-s a locked joint is locked
            with it (at ``multiplier * position + offset``).
        limits: the most memory and time loading may take (default :data:`~underactuated_os.sizes.DEFAULT_LIMITS`).
        friction: Coulomb (sliding) friction per joint name, or one number for every joint [N m (N)]; overrides the
            URDF's ``<dynamics friction>`` and the sidecar's ``[friction]``. Or a whole
            :class:`~underactuated_os.model.friction.DryFriction` (of the movable joints, in model order).
        static_friction: breakaway friction per joint name, or one number [N m (N)], >= the Coulomb level;
            overrides the sidecar's ``[static_friction]``; default: the Coulomb level.
        stribeck_velocity: Stribeck velocity per joint name, or one number [rad/s (m/s)], 0 for none; overrides
            the sidecar's ``[stribeck_velocity]``. (The smooth model's velocity is the sidecar's
            ``[friction_smoothing]``, default 0.01 rad/s.)
        gravity: the gravity vector in the world frame [m/s^2], 3 numbers (default the sidecar's ``gravity``, else
            the URDF convention [0, 0, -9.81]).

    Returns:
        A validated :class:`Robot`.

    Raises:
        RobotNotFound: the source is unknown (the valid names are listed).
        URDFError: the URDF does not parse (the parser's reason is given).
        NonPhysicalModel: an inertial is not physical.
        UnsupportedJoint: a floating, planar or spherical joint; a ``<mimic>`` joint whose leader is not locked.
        TipError: no tip given and the movable joints form a tree.
        JointNotFound, FrameNotFound: an unknown name (the valid ones are listed).
        ActuationError: no passive joint, or no active joint.
        ResourceLimitError: the model is so large that its Pinocchio data would need more memory or time than
            ``limits`` allow (default :data:`~underactuated_os.sizes.DEFAULT_LIMITS`: about 290 joints).
    """
    path, package_dirs, spec, name = _resolve_source(source)
    model, tree, xml, lock_spec = _locked_model(path, spec, lock, limits)
    joint_names = list(model.names[1:])

    # Armature (rotor inertia) and damping (viscous friction); the sidecar's entries for joints locked away are moot
    # (the user's own arguments stay strict)
    def _movable(table):
        return None if table is None else {j: val for j, val in table.items() if j in joint_names or
                                           j not in lock_spec}

    arm = _per_joint(_movable(spec.get("armature")), joint_names, "armature", "kg m^2")
    arm.update(_per_joint(armature, joint_names, "armature", "kg m^2"))
    model.armature = np.array(model.armature)  # own copy
    for jname, val in arm.items():
        model.armature[model.joints[model.getJointId(jname)].idx_v] = val
    damp = np.array(model.damping, dtype=float)  # parsed from <dynamics damping=...>
    spec_damp = _per_joint(_movable(spec.get("damping")), joint_names, "damping", "N m s/rad")
    spec_damp.update(_per_joint(damping, joint_names, "damping", "N m s/rad"))
    for jname, val in spec_damp.items():
        damp[model.joints[model.getJointId(jname)].idx_v] = val

    dry = _dry_friction(model, {k: _movable(spec.get(k)) for k in _PER_JOINT_KEYS[2:]}, friction, static_friction,
                        stribeck_velocity)
    g = spec.get("gravity") if gravity is None else gravity
    if g is not None:
        g = check_vector("gravity", g, (3,), unit="m/s^2",
                         fix="Pass gravity=[gx, gy, gz] in the world frame, e.g. [0, 0, -9.81].")
        if np.abs(g).max() > MAX_GRAVITY_M_S2:
            raise InvalidArgument("gravity", g.tolist(), f"a component of {np.abs(g).max():.4g} m/s^2 is beyond "
                                  f"{MAX_GRAVITY_M_S2:g} m/s^2 (about 1000 g): the dynamics overflow long before",
                                  "Pass gravity in m/s^2, e.g. [0, 0, -9.81] (Earth) or [0, 0, -1.62] (Moon).")
        model.gravity.linear = g

    # Payloads.
    payloads = [] if payload is None else payload_list(payload)
    tip_name, tip_source = tip, "given"
    if tip_name is None and spec.get("tip") is not None:
        tip_name, tip_source = spec["tip"], "sidecar" if "_path" in spec else "example-robot-data default"
    if tip_name is None:
        tip_name, tip_source = tree.default_tip(lock_spec), "last link"
    for p in payloads:
        merge_payload(model, tip_name if p.frame == "tip" and not model.existFrame("tip") else p.frame, p)

    passive_names = list(spec.get("passive", [])) if passive is None else check_strings(
        "passive", passive, "Pass passive=['joint', ...], the names of the joints without motor.")
    if passive is None and "_path" in spec:
        unknown = [j for j in passive_names if j not in joint_names]
        if unknown:
            raise JointNotFound(unknown[0], joint_names, f" (in 'passive' of {spec['_path']})")
    check_moving_mass(model, name)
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
        urdf_xml=xml,
        tip_source=tip_source,
        dry_friction=dry,
    )
