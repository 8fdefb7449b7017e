r"""Robot models with passive joints: loading, validation and the dynamics terms of eq. (1).

One :class:`Robot` owns a Pinocchio model and data. It knows which joints are passive (a holding brake and an
encoder, no motor), the rotor inertia (armature) and viscous friction of every joint, and the default end-effector
frame. Its results are read-only.

The equation of motion, paper eq. (1)-(3), with the rows of the passive joints separated:

.. math::

    M(q)\ddot q + b(q, \dot q) = u, \qquad
    b = h(q, \dot q) + \Gamma \dot q + g(q), \qquad
    u_a = \tau, \quad u_p = 0.

Pinocchio's RNEA and ABA include the armature but ignore ``model.damping``; the viscous term :math:`\Gamma\dot q`
is added here and in every simulation.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import tomllib

from .exceptions import (
    ActuationError,
    FrameNotFound,
    JointNotFound,
    NonPhysicalModel,
    RobotNotFound,
    SpecError,
    UnsupportedJoint,
    URDFError,
)

__all__ = ["Payload", "Robot", "Terms", "bundled_robots", "load_robot", "urdf_dir"]

# Movable joint types in scope: revolute (any axis), prismatic (any axis) and continuous (unbounded revolute).
_SUPPORTED_JOINTS = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
)

_PRISMATIC_JOINTS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")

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
    return Path(__file__).resolve().parent.parent / "urdf"


def bundled_robots() -> list[str]:
    """Names of the bundled arms (those with a URDF and a sidecar spec in :func:`urdf_dir`)."""
    d = urdf_dir()
    return sorted(p.stem for p in d.glob("*.urdf") if (d / f"{p.stem}.toml").exists())


def _erd_names() -> list[str]:
    try:
        import example_robot_data

        return sorted(example_robot_data.ROBOTS)
    except ImportError:  # pragma: no cover - dependency always installed
        return []


@dataclass(frozen=True)
class Payload:
    """A rigid body attached to a frame of the robot (for instance the paper's 0.5 kg tip weight).

    Attributes:
        mass: mass [kg], > 0.
        frame: name of the frame it is attached to.
        com: centre of mass in the frame's axes [m], shape (3,).
        inertia: rotational inertia about the centre of mass, in the frame's axes [kg m^2], shape (3, 3);
            ``None`` for a point mass.
    """

    mass: float
    frame: str = "tip"
    com: Sequence[float] = (0.0, 0.0, 0.0)
    inertia: np.ndarray | None = None

    def spatial_inertia(self) -> pin.Inertia:
        """The payload's spatial inertia in the frame it is attached to."""
        if not np.isfinite(self.mass) or self.mass <= 0:
            raise ValueError(f"Payload mass must be a positive number of kg, got {self.mass!r}.")
        com = np.asarray(self.com, dtype=float).reshape(3)
        inertia = np.zeros((3, 3)) if self.inertia is None else np.asarray(self.inertia, dtype=float).reshape(3, 3)
        _check_inertia_tensor(f"payload on {self.frame!r}", self.mass, inertia)
        return pin.Inertia(float(self.mass), com, inertia)


@dataclass(frozen=True)
class Terms:
    r"""Dynamics terms at one state, eq. (1)-(3).

    ``M`` and ``b`` are in Pinocchio's joint order; the partitions take the rows of the active and passive joints.
    """

    M: np.ndarray
    """Joint-space inertia matrix with armature, shape (nv, nv) [kg m^2 or kg]."""
    b: np.ndarray
    r"""Bias :math:`h + \Gamma\dot q + g`: Coriolis/centrifugal + viscous friction + gravity, shape (nv,) [N m or N]."""
    active_idx: np.ndarray = field(repr=False)
    """Indices of the active joints into v, shape (r,)."""
    passive_idx: np.ndarray = field(repr=False)
    """Indices of the passive joints into v, shape (nv - r,)."""

    @property
    def M_a(self) -> np.ndarray:
        """Active rows of M, shape (r, nv)."""
        return self.M[self.active_idx]

    @property
    def M_p(self) -> np.ndarray:
        """Passive rows of M, shape (nv - r, nv) (printed as M_b in eq. (3))."""
        return self.M[self.passive_idx]

    @property
    def b_a(self) -> np.ndarray:
        """Active entries of b, shape (r,)."""
        return self.b[self.active_idx]

    @property
    def b_p(self) -> np.ndarray:
        """Passive entries of b, shape (nv - r,)."""
        return self.b[self.passive_idx]


def _check_inertia_tensor(where: str, mass: float, inertia: np.ndarray) -> None:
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


def _parse_urdf_checked(path: Path) -> ET.Element:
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
        _check_inertia_tensor(name, mass, inertia)
    for joint in root.iter("joint"):
        if joint.get("type") in ("floating", "planar"):
            raise UnsupportedJoint(
                f"Joint {joint.get('name')!r} of {path} is of type {joint.get('type')!r}: floating bases and "
                "planar joints are out of scope. underactuated_os controls fixed-base arms with revolute, "
                "prismatic and continuous joints; fix the base (make the joint 'fixed')."
            )
    return root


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
    _parse_urdf_checked(path)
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


def _find_frame(model: pin.Model, name: str) -> int:
    """Index of a frame by name; where a link and a joint share the name, the link (BODY) frame."""
    try:
        return model.getFrameId(name)
    except ValueError:  # several frames of that name
        return model.getFrameId(name, pin.BODY)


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
    erd = _erd_names()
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


class Robot:
    """A fixed-base arm with passive joints, owning its Pinocchio model and data.

    Build it with :func:`load_robot`. ``robot.model`` and ``robot.data`` are Pinocchio's, for power users.

    Attributes:
        name: the robot's name.
        model: the Pinocchio model (armature set, payloads merged, locked joints removed).
        data: a Pinocchio data for ``model``.
        urdf_path: the URDF it was built from.
        package_dirs: where meshes are looked up.
        joint_names: movable joints in model order (one degree of freedom each).
        active_joints, passive_joints: names, in model order.
        active_idx, passive_idx: their indices into v, int arrays.
        damping: viscous friction per joint [N m s/rad or N s/m], shape (nv,).
        tip: the default end-effector frame.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        passive: Sequence[str],
        damping: np.ndarray,
        tip: str,
        urdf_path: Path | None = None,
        package_dirs: Sequence[str] = (),
        locked: Mapping[str, float] | None = None,
        payloads: Sequence[Payload] = (),
    ):
        self.model = model
        self.data = model.createData()
        self.name = name
        self.urdf_path = urdf_path
        self.package_dirs = list(package_dirs)
        self.locked = dict(locked or {})
        self.payloads = tuple(payloads)
        self.joint_names = tuple(model.names[1:])
        for jname in passive:
            if jname not in self.joint_names:
                raise JointNotFound(jname, self.joint_names, " Name the passive joints among these.")
        passive_set = set(passive)
        if not passive_set:
            raise ActuationError(
                f"{name}: no passive joint declared. underactuated_os controls arms with passive joints: pass "
                f"passive=[...] (on the command line: --passive JOINT ...) with one or more of "
                f"{list(self.joint_names)}."
            )
        if passive_set == set(self.joint_names):
            raise ActuationError(
                f"{name}: every joint is passive, so nothing can be controlled. Leave at least one of "
                f"{list(self.joint_names)} active."
            )
        self.passive_joints = tuple(j for j in self.joint_names if j in passive_set)
        self.active_joints = tuple(j for j in self.joint_names if j not in passive_set)
        idx_v = {model.names[i]: model.joints[i].idx_v for i in range(1, model.njoints)}
        self.active_idx = np.array([idx_v[j] for j in self.active_joints], dtype=int)
        self.passive_idx = np.array([idx_v[j] for j in self.passive_joints], dtype=int)
        self.damping = np.array(damping, dtype=float)
        self.damping.setflags(write=False)
        self.model.damping = self.damping.copy()
        if not self.has_frame(tip):
            raise FrameNotFound(tip, self.frame_names, " Choose the tip frame among these.")
        self.tip = tip
        self._frame_ids: dict[str, int] = {}

    # ------------------------------------------------------------------ sizes and names
    @property
    def nq(self) -> int:
        """Size of a configuration vector q (2 per continuous joint)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom, the size of v."""
        return self.model.nv

    @property
    def n_active(self) -> int:
        """Number of motors, r."""
        return len(self.active_joints)

    @property
    def n_passive(self) -> int:
        """Number of passive joints, nv - r."""
        return len(self.passive_joints)

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia per joint [kg m^2 or kg], shape (nv,) (a copy)."""
        return np.array(self.model.armature)

    @property
    def frame_names(self) -> list[str]:
        """Names of all frames of the model."""
        return [f.name for f in self.model.frames]

    def has_frame(self, name: str) -> bool:
        """Whether the model has a frame of this name."""
        return self.model.existFrame(name)

    def frame_id(self, name: str | None = None) -> int:
        """Pinocchio index of a frame (default: the tip); raises :class:`FrameNotFound` listing valid names."""
        name = self.tip if name is None else name
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                raise FrameNotFound(name, self.frame_names)
            fid = _find_frame(self.model, name)
            self._frame_ids[name] = fid
        return fid

    def joint_index(self, name: str) -> int:
        """Index into v of a movable joint; raises :class:`JointNotFound` listing valid names."""
        if name not in self.joint_names:
            raise JointNotFound(name, self.joint_names)
        return self.model.joints[self.model.getJointId(name)].idx_v

    def is_passive(self, name: str) -> bool:
        """Whether the joint has no motor."""
        self.joint_index(name)
        return name in self.passive_joints

    # ------------------------------------------------------------------ configurations
    def neutral(self) -> np.ndarray:
        """The neutral configuration (all angles zero), shape (nq,)."""
        return pin.neutral(self.model)

    def configuration(self, angles: np.ndarray) -> np.ndarray:
        """Configuration q (nq) from one coordinate per joint (nv): angles [rad] or displacements [m]."""
        angles = np.asarray(angles, dtype=float)
        if angles.shape != (self.nv,):
            raise ValueError(f"angles must have shape ({self.nv},) (one per joint), got {angles.shape}")
        if self.nq == self.nv:
            return angles.copy()
        return pin.integrate(self.model, pin.neutral(self.model), angles)

    def angles(self, q: np.ndarray) -> np.ndarray:
        """One coordinate per joint (nv) from a configuration q (nq): inverse of :meth:`configuration`."""
        q = self.check_q(q)
        if self.nq == self.nv:
            return q.copy()
        return pin.difference(self.model, pin.neutral(self.model), q)

    def check_q(self, q: np.ndarray) -> np.ndarray:
        """Validate a configuration: shape (nq,) and finite, else ``ValueError`` saying what was expected."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},) for {self.name}, got {q.shape}")
        if not np.isfinite(q).all():
            raise ValueError(f"q must be finite, got {q}")
        if self.nq != self.nv and not pin.isNormalized(self.model, q, 1e-9):
            raise ValueError(f"q of {self.name} has continuous joints whose (cos, sin) pair is not of unit norm: "
                             "build q with robot.configuration(angles) or pin.normalize")
        return q

    def check_v(self, v: np.ndarray, what: str = "v") -> np.ndarray:
        """Validate a velocity-sized vector: shape (nv,) and finite, else ``ValueError``."""
        v = np.asarray(v, dtype=float)
        if v.shape != (self.nv,):
            raise ValueError(f"{what} must have shape ({self.nv},) for {self.name}, got {v.shape}")
        if not np.isfinite(v).all():
            raise ValueError(f"{what} must be finite, got {v}")
        return v

    # ------------------------------------------------------------------ dynamics
    def terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        r"""Inertia matrix M (CRBA, armature included) and bias b (RNEA at zero acceleration + friction), eq. (1).

        Args:
            q: configuration, shape (nq,).
            v: joint velocities [rad/s or m/s], shape (nv,).

        Returns:
            :class:`Terms` with ``M``, ``b`` and their active/passive partitions.
        """
        return self._terms(self.check_q(q), self.check_v(v))

    def _terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        """:meth:`terms` without the input checks (for callers that validated q and v already)."""
        M = pin.crba(self.model, self.data, q).copy()
        b = pin.nonLinearEffects(self.model, self.data, q, v) + self.damping * v
        M.setflags(write=False)
        b.setflags(write=False)
        return Terms(M=M, b=b, active_idx=self.active_idx, passive_idx=self.passive_idx)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        r"""Joint accelerations :math:`\ddot q = M^{-1}(u - b)` by ABA, with the viscous friction added.

        Args:
            q: configuration (nq,); v: velocities (nv,); u: generalized forces on every joint (nv,) [N m or N].
        """
        return pin.aba(self.model, self.data, q, v, np.asarray(u, dtype=float) - self.damping * v)

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        r"""Generalized forces :math:`u = M a + b` by RNEA, with the viscous friction added, shape (nv,)."""
        return pin.rnea(self.model, self.data, q, v, a) + self.damping * v

    def actuate(self, tau: np.ndarray) -> np.ndarray:
        """The full generalized-force vector u (nv) with ``tau`` (r) on the active joints and 0 on the passive."""
        u = np.zeros(self.nv)
        u[self.active_idx] = tau
        return u

    # ------------------------------------------------------------------ kinematics
    def update_kinematics(self, q: np.ndarray, v: np.ndarray) -> pin.Data:
        """Run forward kinematics at (q, v) with zero acceleration, joint Jacobians and frame placements.

        Afterwards ``robot.data`` holds placements, world Jacobians (``data.J``) and the zero-acceleration
        accelerations that :meth:`frame_bias` reads; operational coordinates read from it.
        """
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros(self.nv))
        pin.computeJointJacobians(self.model, self.data)
        pin.updateFramePlacements(self.model, self.data)
        return self.data

    def frame_placement(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """World placement of a frame (default: the tip)."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self.check_q(q))
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def frame_position(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """World position of a frame's origin [m], shape (3,)."""
        return self.frame_placement(q, frame).translation.copy()

    def frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Frame Jacobian in world-aligned axes at the frame origin, rows [linear; angular], shape (6, nv)."""
        fid = self.frame_id(frame)
        return pin.computeFrameJacobian(self.model, self.data, self.check_q(q), fid, pin.LOCAL_WORLD_ALIGNED)

    def frame_bias(self, q: np.ndarray, v: np.ndarray, frame: str | None = None) -> np.ndarray:
        r"""Classical acceleration of a frame at zero joint acceleration, :math:`\dot J v`, world-aligned.

        Returns:
            [linear (m/s^2); angular (rad/s^2)], shape (6,).
        """
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self.check_q(q), self.check_v(v), np.zeros(self.nv))
        return pin.getFrameClassicalAcceleration(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED).vector.copy()

    @property
    def prismatic(self) -> np.ndarray:
        """Per joint, in ``joint_names`` order: whether it is prismatic (bool array)."""
        m = self.model
        return np.array([m.joints[i].shortname() in _PRISMATIC_JOINTS for i in range(1, m.njoints)], dtype=bool)

    def prismatic_limits(self) -> list[tuple[str, int, int, float, float]]:
        """``(name, idx_q, idx_v, lower, upper)`` of each prismatic joint [m]; +-inf where the URDF sets none."""
        m = self.model
        return [(m.names[i], m.joints[i].idx_q, m.joints[i].idx_v, float(m.lowerPositionLimit[m.joints[i].idx_q]),
                 float(m.upperPositionLimit[m.joints[i].idx_q]))
                for i in range(1, m.njoints) if m.joints[i].shortname() in _PRISMATIC_JOINTS]

    def first_joint_axis(self) -> tuple[np.ndarray, np.ndarray]:
        """(unit axis, a point on it) of the first joint in the world [m]; fixed, as its parent is the base."""
        m = self.model
        data = m.createData()
        pin.computeJointJacobians(m, data, pin.neutral(m))
        axis = data.J[3:, m.joints[1].idx_v].copy()
        return axis / np.linalg.norm(axis), data.oMi[1].translation.copy()

    def reach(self) -> float:
        """An upper bound of the arm's reach [m]: the sum of the distances between successive joint origins and
        from the last joint to the tip, at the neutral configuration.
        """
        q0 = self.neutral()
        pin.forwardKinematics(self.model, self.data, q0)
        pin.updateFramePlacements(self.model, self.data)
        total = 0.0
        for i in range(1, self.model.njoints):
            parent = self.model.parents[i]
            total += np.linalg.norm(self.data.oMi[i].translation - self.data.oMi[parent].translation)
        tip_joint = self.model.frames[self.frame_id()].parentJoint
        total += np.linalg.norm(self.data.oMf[self.frame_id()].translation - self.data.oMi[tip_joint].translation)
        return float(total)

    # ------------------------------------------------------------------ reports
    def summary(self) -> str:
        """A human-readable description: joints (active/passive), armature, damping, masses, tip."""
        lines = [f"robot {self.name}: {self.nv} joints, {self.n_active} active, {self.n_passive} passive, "
                 f"tip frame {self.tip!r}"]
        if self.urdf_path is not None:
            lines.append(f"  URDF: {self.urdf_path}")
        g = self.model.gravity.linear
        lines.append(f"  gravity: [{g[0]:.3f}, {g[1]:.3f}, {g[2]:.3f}] m/s^2")
        lines.append(f"  {'joint':<24}{'kind':<9}{'type':<12}{'armature':>12}{'damping':>12}{'body mass':>12}")
        for i in range(1, self.model.njoints):
            jname = self.model.names[i]
            iv = self.model.joints[i].idx_v
            kind = "passive" if jname in self.passive_joints else "active"
            jtype = self.model.joints[i].shortname().replace("JointModel", "")
            lines.append(
                f"  {jname:<24}{kind:<9}{jtype:<12}{self.model.armature[iv]:>12.4g}{self.damping[iv]:>12.4g}"
                f"{self.model.inertias[i].mass:>12.4g}"
            )
        lines.append("  units: armature [kg m^2], damping [N m s/rad], mass [kg]")
        for p in self.payloads:
            lines.append(f"  payload: {p.mass} kg on frame {p.frame!r} at {list(p.com)} m")
        if self.locked:
            lines.append(f"  locked joints: {self.locked}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, active={list(self.active_joints)}, passive={list(self.passive_joints)}, "
                f"tip={self.tip!r})")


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
        if short not in _SUPPORTED_JOINTS:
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
        frame = tip_name if p.frame == "tip" and not model.existFrame("tip") else p.frame
        if not model.existFrame(frame):
            raise FrameNotFound(frame, [f.name for f in model.frames], " (the payload's frame)")
        f = model.frames[_find_frame(model, frame)]
        if f.parentJoint == 0:
            raise ValueError(f"Payload frame {frame!r} is fixed to the base: a payload there has no effect.")
        model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + f.placement.act(p.spatial_inertia())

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
