r"""The robot with passive joints and the dynamics terms of eq. (1); loading lives in :mod:`.loading`.

One :class:`Robot` owns a Pinocchio model and data. It knows which joints are passive (a holding brake and an
encoder, no motor), the rotor inertia (armature) and viscous friction of every joint, and the default end-effector
frame. Its results are read-only.

The equation of motion, paper eq. (1)-(3), with the rows of the passive joints separated:

.. math::

    M(q)\ddot q + b(q, \dot q) = u, \qquad
    b = h(q, \dot q) + \Gamma \dot q + g(q), \qquad
    u_a = \tau, \quad u_p = 0.

Pinocchio's RNEA and ABA include the armature but ignore ``model.damping``; the viscous term :math:`\Gamma\dot q`
is added here and in every simulation. Dry friction (:mod:`.friction`, ``robot.dry_friction``) is not in
:math:`b` unless asked for (``terms(..., dry_friction=True)`` adds its smooth model); the simulator makes it stick
and slip exactly.
"""


from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..checks import check_vector
from ..exceptions import ActuationError, FrameNotFound, InvalidArgument, InvalidArgumentType, JointNotFound
from .friction import DryFriction
from .payload import Payload, find_frame, merge_payload, payload_list

__all__ = ["SUPPORTED_JOINTS", "Payload", "Robot", "Terms", "merge_payload"]

SUPPORTED_JOINTS = (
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

PRISMATIC_JOINTS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")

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
        dry_friction: the joints' Coulomb and static friction (:class:`DryFriction`), or None when there is none.
        tip: the default end-effector frame.
        tip_source: where the tip came from: ``"given"``, ``"sidecar"``, ``"example-robot-data default"`` or
            ``"last link"`` (the origin of the serial chain's last link, when none was named).
        urdf_xml: the URDF text the model was built from when the loader had to normalize the file (a missing
            ``world`` base link), else None; :meth:`urdf_text` gives the text either way.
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
        urdf_xml: str | None = None,
        tip_source: str = "given",
        dry_friction: DryFriction | None = None,
    ):
        self.model = model
        self.urdf_xml = urdf_xml
        self.tip_source = tip_source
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
        if dry_friction is not None and (not isinstance(dry_friction, DryFriction) or dry_friction.nv != model.nv):
            raise InvalidArgument("dry_friction", dry_friction, f"it must be a DryFriction of {model.nv} joints",
                                  "Build it with DryFriction.from_levels(robot.nv, coulomb=..., static=...).")
        self.dry_friction = None if dry_friction is None or dry_friction.is_zero() else dry_friction
        self._frame_ids: dict[str, int] = {}

    # ------------------------------------------------------------------ copies (a Robot is never changed in place)
    def copy(self, *, name: str | None = None, model: pin.Model | None = None, damping: np.ndarray | None = None,
             payloads: Sequence[Payload] | None = None, dry_friction: DryFriction | None | str = "same") -> Robot:
        """A Robot with its own copy of the Pinocchio model (or ``model``), the same joints, passive joints and tip.

        Args:
            name: the copy's name (default: the same).
            model: a model to use instead of a copy of ``self.model`` (the copy takes ownership).
            damping: viscous friction per joint [N m s/rad or N s/m], shape (nv,) (default: the same).
            payloads: the payloads it is said to carry (default: the same; the model holds their inertia).
            dry_friction: the copy's :class:`DryFriction` (None: none; default ``"same"``: this robot's).
        """
        return Robot(pin.Model(self.model) if model is None else model, name=self.name if name is None else name,
                     passive=self.passive_joints, damping=self.damping.copy() if damping is None else damping,
                     tip=self.tip, urdf_path=self.urdf_path, package_dirs=self.package_dirs, locked=self.locked,
                     payloads=self.payloads if payloads is None else payloads, urdf_xml=self.urdf_xml,
                     tip_source=self.tip_source,
                     dry_friction=self.dry_friction if isinstance(dry_friction, str) else dry_friction)

    def with_payload(self, payload: Payload | Sequence[Payload], *, name: str | None = None) -> Robot:
        """A copy carrying one or several more :class:`Payload` (``frame="tip"`` means the robot's tip frame)."""
        new = payload_list(payload)
        model = pin.Model(self.model)
        for p in new:
            merge_payload(model, self.tip if p.frame == "tip" and not model.existFrame("tip") else p.frame, p)
        return self.copy(name=name, model=model, payloads=[*self.payloads, *new])

    def perturbed(self, *, mass_scale=1.0, inertia_scale=1.0, com_scale=1.0, armature_scale=1.0,
                  damping: np.ndarray | None = None, name: str | None = None,
                  dry_friction: DryFriction | None | str = "same") -> Robot:
        """A copy whose bodies' inertial parameters are scaled (the robustness campaign's perturbed plants).

        Per body i (a number, or an array over the model's ``njoints`` bodies; massless bodies are left alone):
        the mass by ``mass_scale[i]``, the rotational inertia about the centre of mass by
        ``mass_scale[i] * inertia_scale[i]`` (a denser body), the centre of mass's lever by ``com_scale[i]``.
        Positive factors keep the tensor positive and its triangle inequality. The armature is scaled per joint by
        ``armature_scale`` (shape (nv,) or a number); ``damping`` replaces the viscous friction, ``dry_friction``
        the dry friction (None: none; default: the same).
        """
        model = pin.Model(self.model)
        nb = model.njoints
        fix = "Scale factors are finite; those of masses, inertias and rotor inertias > 0."
        k_mass, k_inertia = (check_vector(n, k, (nb,), low=0.0, low_open=True, broadcast=True, fix=fix)
                             for n, k in (("mass_scale", mass_scale), ("inertia_scale", inertia_scale)))
        k_com = check_vector("com_scale", com_scale, (nb,), broadcast=True, fix=fix)
        armature_scale = check_vector("armature_scale", armature_scale, (self.nv,), low=0.0, low_open=True,
                                      broadcast=True, fix=fix)
        if damping is not None:
            damping = check_vector("damping", damping, (self.nv,), low=0.0, unit="N m s/rad or N s/m",
                                   fix="Pass one viscous friction >= 0 per joint.")
        for i in range(1, nb):
            Y = model.inertias[i]
            if Y.mass <= 0:
                continue
            model.inertias[i] = pin.Inertia(Y.mass * k_mass[i], Y.lever * k_com[i],
                                            Y.inertia * (k_mass[i] * k_inertia[i]))
        model.armature = np.asarray(model.armature) * armature_scale
        return self.copy(name=name, model=model, damping=damping, dry_friction=dry_friction)

    def fingerprint(self) -> str:
        """A hash (hex) of everything the dynamics and the run depend on: the whole Pinocchio model as Pinocchio
        serializes it (joint kinds, axes and placements, frames, inertias, armature, limits, gravity), the viscous
        friction, the dry friction (when there is some), which joints are passive and the tip. Equal robots give
        equal fingerprints; copies too.
        """
        h = hashlib.sha256()
        h.update(self.model.saveToString().encode())
        h.update(repr((self.joint_names, self.passive_joints, self.tip)).encode())
        h.update(np.asarray(self.damping, dtype=float).tobytes())
        if self.dry_friction is not None:  # absent: the fingerprint of a robot without dry friction is unchanged
            h.update(b"dry friction" + self.dry_friction.tobytes())
        return h.hexdigest()

    def urdf_text(self) -> str | None:
        """The URDF the model was built from, as text (:attr:`urdf_xml`, else the file's); None without a URDF."""
        if self.urdf_xml is not None:
            return self.urdf_xml
        return None if self.urdf_path is None else Path(self.urdf_path).read_text()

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
            fid = find_frame(self.model, name)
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
        if angles.shape != (self.nv,) or not np.isfinite(angles).all():
            raise InvalidArgument("angles", angles, f"it must be {self.nv} finite numbers (one per joint, in "
                                  f"{list(self.joint_names)}) [rad or m]", "Pass one finite angle per joint.")
        if self.nq == self.nv:
            return angles.copy()
        return pin.integrate(self.model, pin.neutral(self.model), angles)

    def angles(self, q: np.ndarray) -> np.ndarray:
        """One coordinate per joint (nv) from a configuration q (nq): inverse of :meth:`configuration`."""
        q = self.check_q(q)
        if self.nq == self.nv:
            return q.copy()
        return pin.difference(self.model, pin.neutral(self.model), q)

    def check_q(self, q: np.ndarray, what: str = "q") -> np.ndarray:
        """Validate a configuration: shape (nq,), finite, unit (cos, sin) pairs, else :class:`InvalidArgument`
        (a ``ValueError``) saying what was expected.
        """
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentType(what, q, f"it must be a configuration of {self.nq} numbers") from None
        if q.shape != (self.nq,):
            raise InvalidArgument(what, q, f"it must have shape ({self.nq},) for {self.name}, got shape {q.shape}",
                                  "Build it with robot.configuration(angles) (one angle per joint).")
        if not np.isfinite(q).all():
            raise InvalidArgument(what, q, f"{what} must be finite", "Pass finite joint positions [rad or m].")
        if self.nq != self.nv and not pin.isNormalized(self.model, q, 1e-9):
            raise InvalidArgument(what, q, f"the continuous joints of {self.name} have (cos, sin) pairs that are "
                                  "not of unit norm", "Build q with robot.configuration(angles) or pin.normalize.")
        return q

    def check_v(self, v: np.ndarray, what: str = "v") -> np.ndarray:
        """Validate a velocity-sized vector: shape (nv,) and finite, else :class:`InvalidArgument`."""
        try:
            v = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentType(what, v, f"it must be {self.nv} numbers") from None
        if v.shape != (self.nv,):
            raise InvalidArgument(what, v, f"it must have shape ({self.nv},) for {self.name} (one per joint), got "
                                  f"shape {v.shape}")
        if not np.isfinite(v).all():
            raise InvalidArgument(what, v, f"{what} must be finite", f"Pass {self.nv} finite numbers.")
        return v

    def _finite_result(self, out: np.ndarray, what: str, q, v) -> np.ndarray:
        """``out`` if finite, else :class:`InvalidArgument` naming the input that overflowed (v, typically)."""
        if not np.isfinite(out).all():
            raise InvalidArgument("v", v, f"{what} overflows at this state (|v| max {np.abs(v).max():.3g})",
                                  "Pass joint velocities of a physical size.")
        return out

    # ------------------------------------------------------------------ dynamics
    def terms(self, q: np.ndarray, v: np.ndarray, *, check: bool = True, dry_friction: bool = False) -> Terms:
        r"""Inertia matrix M (CRBA, armature included) and bias b (RNEA at zero acceleration + friction), eq. (1).

        Args:
            q: configuration, shape (nq,).
            v: joint velocities [rad/s or m/s], shape (nv,) (the measured ones, for a controller).
            check: validate q and v (shapes, finiteness); callers that validated them already pass False.
            dry_friction: add the smooth model of the dry friction at v, :meth:`DryFriction.torque` (the
                controller's model of it; nothing when the robot has none). Default False: ``b`` is the rigid
                body's with the viscous friction, as before dry friction existed.

        Returns:
            :class:`Terms` with ``M``, ``b`` and their active/passive partitions.
        """
        if check:
            q, v = self.check_q(q), self.check_v(v)
        M = pin.crba(self.model, self.data, q).copy()
        b = pin.nonLinearEffects(self.model, self.data, q, v) + self.damping * v
        if dry_friction and self.dry_friction is not None:
            b += self.dry_friction.torque(v)
        if check:
            self._finite_result(b, "the bias b", q, v)
        M.setflags(write=False)
        b.setflags(write=False)
        return Terms(M=M, b=b, active_idx=self.active_idx, passive_idx=self.passive_idx)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, u: np.ndarray, *, check: bool = True) -> np.ndarray:
        r"""Joint accelerations :math:`\ddot q = M^{-1}(u - b)` by ABA, with the viscous friction added.

        Args:
            q: configuration (nq,); v: velocities (nv,); u: generalized forces on every joint (nv,) [N m or N].
            check: validate the inputs (shapes, finiteness) and the result; inner loops that did pass False.
        """
        if not check:
            return pin.aba(self.model, self.data, q, v, np.asarray(u, dtype=float) - self.damping * v)
        q, v, u = self.check_q(q), self.check_v(v), self.check_v(u, "u")
        return self._finite_result(pin.aba(self.model, self.data, q, v, u - self.damping * v), "ABA", q, v)

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, check: bool = True) -> np.ndarray:
        r"""Generalized forces :math:`u = M a + b` by RNEA, with the viscous friction added, shape (nv,)."""
        if check:
            q, v, a = self.check_q(q), self.check_v(v), self.check_v(a, "a")
        out = pin.rnea(self.model, self.data, q, v, a) + self.damping * v
        return self._finite_result(out, "RNEA", q, v) if check else out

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
        return np.array([m.joints[i].shortname() in PRISMATIC_JOINTS for i in range(1, m.njoints)], dtype=bool)

    def prismatic_limits(self) -> list[tuple[str, int, int, float, float]]:
        """``(name, idx_q, idx_v, lower, upper)`` of each prismatic joint [m]; +-inf where the URDF sets none."""
        m = self.model
        return [(m.names[i], m.joints[i].idx_q, m.joints[i].idx_v, float(m.lowerPositionLimit[m.joints[i].idx_q]),
                 float(m.upperPositionLimit[m.joints[i].idx_q]))
                for i in range(1, m.njoints) if m.joints[i].shortname() in PRISMATIC_JOINTS]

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
        how = {"last link": " (none named: the last link's origin; choose another with tip=...)",
               "example-robot-data default": " (example-robot-data arm default)", "sidecar": " (sidecar spec)"}
        lines = [f"robot {self.name}: {self.nv} joints, {self.n_active} active, {self.n_passive} passive, "
                 f"tip frame {self.tip!r}{how.get(self.tip_source, '')}"]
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
        lines.append("  units: armature [kg m^2] ([kg] on a prismatic joint), damping [N m s/rad] ([N s/m]), mass [kg]")
        lines += ["  dry friction: none"] if self.dry_friction is None else self.dry_friction.summary_lines(
            self.joint_names)
        for p in self.payloads:
            lines.append(f"  payload: {p.mass} kg on frame {p.frame!r} at {list(p.com)} m")
        if self.locked:
            lines.append(f"  locked joints: {self.locked}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, active={list(self.active_joints)}, passive={list(self.passive_joints)}, "
                f"tip={self.tip!r})")


