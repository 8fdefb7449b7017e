r"""An independent plant: the closed loop of our controllers against MuJoCo, built from the same URDF.

:func:`underactuated_os.simulate` integrates the plant with Pinocchio, the same library the controller's model
uses, so a modelling error shared by both would go unnoticed. This engine builds the plant with MuJoCo's own URDF
parser and multibody dynamics (:func:`build_mujoco_model`) and runs the controller against it
(:func:`simulate_mujoco`), with the same conventions as :func:`~underactuated_os.simulate`:

- the torque of the active joints is held over each control period (zero-order hold: ``substeps`` calls of
  ``mj_step`` with the same ``ctrl``), integrated by MuJoCo's classical RK4 at ``control_dt / substeps``;
- the passive joints have no actuator; each active joint has one motor (gear 1, no control or force range);
- rotor inertia (``robot.model.armature``) and viscous friction (``robot.damping``) are set per joint name; the
  dry friction's Coulomb level (``robot.dry_friction``) is MuJoCo's ``frictionloss`` (a robot whose static level
  exceeds its Coulomb level, or with a Stribeck velocity, is refused: MuJoCo has one level); springs and joint
  limits are off; contacts cannot occur (visual and collision geometry is dropped);
- the plant's payloads are welded bodies on the MuJoCo body of their frame; locked joints (panda's fingers) are
  removed and their child bodies placed at the locked position; gravity is ``robot.model.gravity``.

``<mimic>`` tags are dropped, as Pinocchio's URDF parser (as called by :func:`~underactuated_os.load_robot`)
ignores them. MuJoCo's qpos/qvel and Pinocchio's q/v are mapped by joint name (:class:`MujocoJointMap`); a
continuous joint is one hinge angle in MuJoCo and (cos, sin) in Pinocchio. MuJoCo is imported only when one of
these functions is called.

The holding brakes of the passive joints are not modelled here: they are never engaged in this engine.

MuJoCo writes its warnings to ``MUJOCO_LOG.TXT`` in the current directory unless a warning handler is installed;
every MuJoCo call here runs under :func:`mujoco_warnings_captured`, which collects them instead (they go into the
error message of a diverged run), so no engine run writes a file.
"""

from __future__ import annotations

import contextlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..checks import check_number
from ..exceptions import (
    EngineError,
    FrameNotFound,
    SimulationError,
    StiffnessError,
    UnsupportedJoint,
    URDFError,
)
from ..model import Robot
from ..simulation.log import SimulationLog
from ..simulation.plant import register_engine
from ..simulation.simulator import simulate
from ..simulation.stiffness import StepControl

if TYPE_CHECKING:  # pragma: no cover - typing only
    import mujoco

__all__ = ["MujocoJointMap", "MujocoPlant", "build_mujoco_model", "compare_dynamics", "mujoco_urdf",
           "mujoco_warnings_captured", "simulate_mujoco"]

_REVOLUTE = ("RX", "RY", "RZ", "RevoluteUnaligned", "RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned")
_PRISMATIC = ("PX", "PY", "PZ", "PrismaticUnaligned")
_PAYLOAD_BODY = "uos_payload_{}"
_HUGE = 1e9  # a state entry beyond this [rad, m, rad/s or m/s] is a diverged run (MuJoCo's own limit is 1e10)


def _import_mujoco():
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - mujoco is a dev dependency
        raise ImportError(
            "the MuJoCo engine needs the mujoco package (MuJoCo >= 3.2 with MjSpec): pip install mujoco"
        ) from e
    return mujoco


@contextlib.contextmanager
def mujoco_warnings_captured():
    """Run MuJoCo calls with its warnings collected in a list (yielded) instead of written to
    ``MUJOCO_LOG.TXT`` in the current directory and printed; the previous warning handler is restored after.
    """
    mujoco = _import_mujoco()
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


# ---------------------------------------------------------------------------------------------------- model
@dataclass(frozen=True)
class MujocoJointMap:
    """Where each of the robot's joints sits in a MuJoCo model, and the conversions between the two states.

    Every index array is in Pinocchio's velocity order (``robot.joint_names``, entry i for ``v[i]``).

    Attributes:
        joint_names: the robot's joints, in Pinocchio's velocity order.
        qpos_idx: MuJoCo qpos index of each joint, shape (nv,) int.
        dof_idx: MuJoCo dof (qvel) index of each joint, shape (nv,) int.
        actuator_idx: MuJoCo actuator (ctrl) index of each active joint, in ``robot.active_joints`` order,
            shape (r,) int.
        robot: the robot the model was built from (for the continuous joints' (cos, sin) conversion).
    """

    joint_names: tuple[str, ...]
    qpos_idx: np.ndarray
    dof_idx: np.ndarray
    actuator_idx: np.ndarray
    robot: Robot = field(repr=False, compare=False)

    def to_mujoco(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo (qpos, qvel) of a Pinocchio state.

        Args:
            q: configuration, shape (nq,) (cos, sin per continuous joint).
            v: joint velocities [rad/s or m/s], shape (nv,).

        Returns:
            qpos [rad or m] and qvel [rad/s or m/s], shape (nv,) each.
        """
        r = self.robot
        angles = r.angles(r.check_q(q))
        v = r.check_v(v)
        qpos = np.empty(r.nv)
        qvel = np.empty(r.nv)
        qpos[self.qpos_idx] = angles
        qvel[self.dof_idx] = v
        return qpos, qvel

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, v) of a MuJoCo state: the inverse of :meth:`to_mujoco`.

        Args:
            qpos: MuJoCo positions [rad or m], shape (nv,).
            qvel: MuJoCo velocities [rad/s or m/s], shape (nv,).

        Returns:
            q, shape (nq,), and v, shape (nv,).
        """
        qpos = np.asarray(qpos, dtype=float)
        qvel = np.asarray(qvel, dtype=float)
        return self.robot.configuration(qpos[self.qpos_idx]), qvel[self.dof_idx].copy()

    def generalized(self, x: np.ndarray) -> np.ndarray:
        """A MuJoCo dof-sized vector (qacc, qfrc_...) reordered to Pinocchio's v order, shape (nv,)."""
        return np.asarray(x, dtype=float)[self.dof_idx].copy()


def mujoco_urdf(robot: Robot) -> str:
    """The robot's URDF prepared for MuJoCo's parser, as a string.

    Drops every ``<visual>`` and ``<collision>`` (so no mesh file is needed and no contact can occur) and every
    ``<mimic>`` (Pinocchio ignores them), and replaces any ``<mujoco>`` block by compiler settings that keep every
    link as a body (``fusestatic="false"``) and take the inertias from the ``<inertial>`` tags only.

    Raises:
        URDFError: the robot was not loaded from a URDF file, or it does not parse.
    """
    if robot.urdf_path is None:
        raise URDFError(robot.name, "the MuJoCo engine builds its model from the robot's URDF, and this robot has "
                        "none (urdf_path is None)")
    try:  # the text the model was built from (a missing world base link added), else the file's
        root = ET.fromstring(robot.urdf_text())
    except (OSError, ET.ParseError) as e:
        raise URDFError(str(robot.urdf_path), f"cannot be read for MuJoCo: {e}") from e
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for joint in root.iter("joint"):
        for el in joint.findall("mimic"):
            joint.remove(el)
    for el in root.findall("mujoco"):
        root.remove(el)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", discardvisual="true", fusestatic="false", balanceinertia="false",
                  inertiafromgeom="false", strippath="false")
    return ET.tostring(root, encoding="unicode")


def _lock_joint(mujoco, spec, name: str, value: float) -> None:
    """Remove a joint and place its child body at the joint's position ``value`` [rad or m]."""
    joint = spec.joint(name)
    if joint is None:
        raise UnsupportedJoint(f"locked joint {name!r} is not a joint of the MuJoCo model")
    body = joint.parent
    axis = np.array(joint.axis, dtype=float)
    axis /= np.linalg.norm(axis)
    quat = np.array(body.quat, dtype=float)
    quat /= np.linalg.norm(quat)
    shift = np.zeros(3)
    if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        # A rotation by `value` about the axis through the joint's anchor p: x -> R x + (p - R p).
        rot = np.zeros(4)
        mujoco.mju_axisAngle2Quat(rot, axis, float(value))
        anchor = np.array(joint.pos, dtype=float)
        rotated = np.zeros(3)
        mujoco.mju_rotVecQuat(rotated, anchor, rot)
        local_shift = anchor - rotated
        new_quat = np.zeros(4)
        mujoco.mju_mulQuat(new_quat, quat, rot)
        body.quat = new_quat
    elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        local_shift = axis * float(value)
    else:
        raise UnsupportedJoint(f"locked joint {name!r} is neither a hinge nor a slide in MuJoCo")
    mujoco.mju_rotVecQuat(shift, local_shift, quat)
    body.pos = np.array(body.pos, dtype=float) + shift
    spec.delete(joint)


def _payload_body_name(robot: Robot, frame: str, link_names: set[str], joint_child: dict[str, str]) -> str:
    """The URDF link (MuJoCo body) a payload frame is attached to, resolved as :func:`load_robot` does."""
    if frame == "tip" and not robot.has_frame("tip"):
        frame = robot.tip
    if frame in link_names:
        return frame
    if frame in joint_child:  # a joint frame coincides with its child link's frame
        return joint_child[frame]
    raise FrameNotFound(frame, sorted(link_names | set(joint_child)), " (a payload's frame, for MuJoCo)")


_FRICTION_TIMECONST_STEPS = 2.0
"""MuJoCo's frictionloss is a soft constraint: its time constant (``solref_friction``) in steps (MuJoCo's least)."""


def _frictionloss(robot: Robot, name: str, iv: int) -> float:
    """MuJoCo's ``frictionloss`` of a joint: its Coulomb level; EngineError for levels MuJoCo cannot hold."""
    dry = robot.dry_friction
    if dry is None:
        return 0.0
    fc, fs, vs = (float(a[iv]) for a in (dry.coulomb_N_m, dry.static_N_m, dry.stribeck_rad_s))
    if fs > fc:
        raise EngineError(f"joint {name!r} has static friction {fs:.6g} N m above its Coulomb friction {fc:.6g} N m"
                          f"{f' (Stribeck velocity {vs:.6g} rad/s)' if vs > 0 else ''}: MuJoCo's frictionloss is "
                          "one level; use engine='pinocchio', or make the static level equal to the Coulomb one")
    return fc


def build_mujoco_model(robot: Robot, timestep: float = 0.0005) -> tuple[mujoco.MjModel, MujocoJointMap]:
    """Build the MuJoCo model of a robot from its URDF, with the robot's actuation, armature, damping and payloads.

    Args:
        robot: the arm (its ``urdf_path``, passive joints, ``model.armature``, ``damping``, ``payloads``,
            ``locked`` joints and ``model.gravity`` are used).
        timestep: the integration step [s] (``opt.timestep``); the integrator is RK4.

    Returns:
        (model, joint map): the compiled ``mujoco.MjModel`` and the :class:`MujocoJointMap` between MuJoCo's and
        Pinocchio's state vectors.

    Raises:
        ImportError: mujoco is not installed.
        URDFError: the robot has no URDF, or MuJoCo cannot compile it.
        UnsupportedJoint: the MuJoCo and Pinocchio joints disagree (names, types or number).
    """
    mujoco = _import_mujoco()
    check_number("timestep", timestep, low=0.0, low_open=True, unit="s", fix="Pass e.g. timestep=0.0005.")
    xml = mujoco_urdf(robot)
    try:
        with mujoco_warnings_captured():
            spec = mujoco.MjSpec.from_string(xml)
    except (ValueError, RuntimeError) as e:
        raise URDFError(str(robot.urdf_path), f"MuJoCo cannot parse it: {e}") from e
    spec.compiler.fusestatic = False
    spec.compiler.balanceinertia = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE

    for name, value in robot.locked.items():
        _lock_joint(mujoco, spec, name, value)

    mj_joints = [j.name for j in spec.joints]
    if sorted(mj_joints) != sorted(robot.joint_names):
        raise UnsupportedJoint(
            f"MuJoCo's joints {mj_joints} differ from the robot's {list(robot.joint_names)} (locked: "
            f"{list(robot.locked)}); the MuJoCo engine needs the same movable joints"
        )
    pm = robot.model
    for name in robot.joint_names:
        jid = pm.getJointId(name)
        iv = pm.joints[jid].idx_v
        short = pm.joints[jid].shortname().replace("JointModel", "")
        joint = spec.joint(name)
        expected = mujoco.mjtJoint.mjJNT_HINGE if short in _REVOLUTE else (
            mujoco.mjtJoint.mjJNT_SLIDE if short in _PRISMATIC else None)
        if expected is None or joint.type != expected:
            raise UnsupportedJoint(f"joint {name!r} is a {short} in Pinocchio and a {joint.type} in MuJoCo")
        joint.armature = float(pm.armature[iv])
        damping = np.zeros_like(np.asarray(joint.damping, dtype=float))
        damping.reshape(-1)[0] = float(robot.damping[iv])
        joint.damping = damping
        joint.frictionloss = _frictionloss(robot, name, iv)
        if joint.frictionloss > 0:  # the stiffest soft constraint MuJoCo allows at this step: closest to sticking
            joint.solref_friction = [_FRICTION_TIMECONST_STEPS * float(timestep), 1.0]
            joint.solimp_friction = [0.99, 0.9999, 0.001, 0.5, 2.0]
        joint.stiffness = np.zeros_like(np.asarray(joint.stiffness, dtype=float))
        joint.springref = 0.0
        joint.ref = 0.0
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE

    # Payloads: welded bodies on the body of their frame, inertia about their centre of mass in the frame's axes.
    link_names = {b.name for b in spec.bodies}
    joint_child = {}
    for el in ET.fromstring(xml).iter("joint"):
        child = el.find("child")
        if el.get("name") and child is not None:
            joint_child[el.get("name")] = child.get("link")
    for k, p in enumerate(robot.payloads):
        parent = spec.body(_payload_body_name(robot, p.frame, link_names, joint_child))
        inertia = np.zeros((3, 3)) if p.inertia is None else np.asarray(p.inertia, dtype=float).reshape(3, 3)
        # Principal axes computed here (a proper rotation), so that MuJoCo gets diagonal inertia and its iquat.
        moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        iquat = np.zeros(4)
        mujoco.mju_mat2Quat(iquat, axes.reshape(-1))
        payload = parent.add_body(name=_PAYLOAD_BODY.format(k))
        payload.pos = np.zeros(3)
        payload.quat = np.array([1.0, 0.0, 0.0, 0.0])
        payload.mass = float(p.mass)
        payload.ipos = np.asarray(p.com, dtype=float).reshape(3)
        payload.iquat = iquat
        payload.inertia = np.maximum(moments, 0.0)
        payload.explicitinertial = True

    for name in robot.active_joints:
        act = spec.add_actuator(name=f"motor_{name}", target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        act.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE

    spec.option.gravity = np.asarray(pm.gravity.linear, dtype=float)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = float(timestep)
    try:
        with mujoco_warnings_captured():
            model = spec.compile()
    except (ValueError, RuntimeError) as e:
        raise URDFError(str(robot.urdf_path), f"MuJoCo cannot compile it: {e}") from e

    if model.nq != robot.nv or model.nv != robot.nv or model.nu != robot.n_active:
        raise UnsupportedJoint(f"MuJoCo model has nq={model.nq}, nv={model.nv}, nu={model.nu}; expected "
                               f"{robot.nv}, {robot.nv}, {robot.n_active}")
    qpos_idx = np.empty(robot.nv, dtype=int)
    dof_idx = np.empty(robot.nv, dtype=int)
    for name in robot.joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        iv = robot.joint_index(name)
        qpos_idx[iv] = model.jnt_qposadr[jid]
        dof_idx[iv] = model.jnt_dofadr[jid]
    actuator_idx = np.array(
        [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor_{n}") for n in robot.active_joints], dtype=int)
    for arr in (qpos_idx, dof_idx, actuator_idx):
        arr.setflags(write=False)
    jmap = MujocoJointMap(tuple(robot.joint_names), qpos_idx, dof_idx, actuator_idx, robot)
    _check_same_inertia(mujoco, model, jmap, robot)
    return model, jmap


def _check_same_inertia(mujoco, model, jmap: MujocoJointMap, robot: Robot) -> None:
    """The MuJoCo model is built from the URDF: refuse a robot whose Pinocchio model was changed after loading
    (``Robot.perturbed``, ``copy(model=...)``), which MuJoCo would silently simulate unchanged.
    """
    data = mujoco.MjData(model)
    q = robot.configuration(np.linspace(0.3, 0.9, robot.nv))
    data.qpos[:], data.qvel[:] = jmap.to_mujoco(q, np.zeros(robot.nv))
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    theirs = full[np.ix_(jmap.dof_idx, jmap.dof_idx)]
    ours = robot.terms(q, np.zeros(robot.nv)).M
    if not np.allclose(theirs, ours, rtol=0, atol=1e-8 * max(1.0, float(np.abs(ours).max()))):
        raise EngineError(
            f"the MuJoCo model of {robot.name!r}, built from {robot.urdf_path}, has another inertia matrix than the "
            f"robot (largest difference {float(np.abs(theirs - ours).max()):.3g}): the robot's model was changed "
            "after loading (Robot.perturbed or copy(model=...)), which the MuJoCo engine cannot rebuild. Use "
            "engine='pinocchio' for perturbed plants, or load the changed robot from a URDF.")


def _set_forces(data, jmap: MujocoJointMap, robot: Robot, u: np.ndarray) -> None:
    """Active entries of u through the motors (ctrl), passive entries as applied generalized forces."""
    u = robot.check_v(u, "u")
    data.ctrl[jmap.actuator_idx] = u[robot.active_idx]
    data.qfrc_applied[:] = 0.0
    data.qfrc_applied[jmap.dof_idx[robot.passive_idx]] = u[robot.passive_idx]


def compare_dynamics(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray,
    u: np.ndarray,
    *,
    mujoco_model: tuple[mujoco.MjModel, MujocoJointMap] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint accelerations of the same state and forces by Pinocchio (ours) and by MuJoCo.

    MuJoCo receives the active entries of ``u`` through its motors (``ctrl``) and the passive entries as
    ``qfrc_applied``; ``mj_forward`` then gives ``qacc``.

    Args:
        robot: the arm.
        q: configuration, shape (nq,).
        v: joint velocities [rad/s or m/s], shape (nv,).
        u: generalized forces on every joint [N m or N], shape (nv,).
        mujoco_model: a ``(model, joint map)`` from :func:`build_mujoco_model` (built when omitted).

    Returns:
        (ours, mujoco): :meth:`Robot.forward_dynamics` and MuJoCo's ``qacc`` in Pinocchio's order
        [rad/s^2 or m/s^2], shape (nv,) each.
    """
    mujoco = _import_mujoco()
    model, jmap = build_mujoco_model(robot) if mujoco_model is None else mujoco_model
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = jmap.to_mujoco(q, v)
    _set_forces(data, jmap, robot, np.asarray(u, dtype=float))
    with mujoco_warnings_captured():
        mujoco.mj_forward(model, data)
    ours = np.array(robot.forward_dynamics(robot.check_q(q), robot.check_v(v), u), dtype=float)
    return ours, jmap.generalized(data.qacc)


# ---------------------------------------------------------------------------------------------------- the plant
_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL", "mjWARN_INERTIA")


def _mujoco_warnings(mujoco, data) -> list[str]:
    return [n for n in _WARNINGS if data.warning[getattr(mujoco.mjtWarning, n)].number > 0]


def _sane(values: list[float]) -> bool:
    """Whether every entry is finite and below :data:`_HUGE` in magnitude (False for NaN)."""
    for x in values:
        if not -_HUGE < x < _HUGE:
            return False
    return True


class MujocoPlant:
    """The MuJoCo plant of a run: ``simulate(..., engine="mujoco")``.

    The torque of the active joints is held over each control period (``substeps`` calls of ``mj_step`` with the
    same ``ctrl``), integrated by MuJoCo's classical RK4 at ``control_dt / substeps``. The substeps are explicit or
    chosen from the plant's stiffness as for the Pinocchio engine, and every period passes the same energy guard
    (:class:`~underactuated_os.simulation.stiffness.StepControl`): a period that blows up is redone with more
    substeps (automatic) or raises :class:`~underactuated_os.exceptions.StiffnessError` (explicit) before MuJoCo's
    own checks (``mjWARN_BADQACC``) fire. It has no brakes.

    Args:
        robot: the simulated arm (the model is built from its URDF, see :func:`build_mujoco_model`).
        control_dt: control period [s]; substeps: MuJoCo steps per period, or None for the automatic choice.
    """

    engine = "mujoco"
    has_brakes = False

    def __init__(self, robot: Robot, control_dt: float, substeps: int | None = None):
        self._mujoco = _import_mujoco()
        self.robot = robot
        self.control_dt = float(control_dt)
        self.step = StepControl(robot, control_dt, substeps, engine=self.engine)
        self.model, self.jmap = build_mujoco_model(robot, timestep=self.step.h)
        self.data = self._mujoco.MjData(self.model)
        self.disturbance: np.ndarray | None = None
        # live views of the warning counters a period checks (read once per substep: no lookups by name)
        self._warning_stats = [self.data.warning[int(getattr(self._mujoco.mjtWarning, n))] for n in _WARNINGS]

    def set_disturbance(self, u_ext: np.ndarray | None) -> None:
        """Generalized forces (nv,) [N m or N] added over the next periods (MuJoCo's ``qfrc_applied``)."""
        self.disturbance = None if u_ext is None else np.asarray(u_ext, dtype=float)

    @property
    def substeps(self) -> int:
        """MuJoCo steps per control period (the current choice)."""
        return self.step.substeps

    @property
    def meta(self) -> dict:
        """MuJoCo's version and integrator, the step's settings and the stiffness met, for ``log.meta``."""
        return {"mujoco_version": self._mujoco.__version__, "integrator": "RK4", "timestep_s": self.step.h,
                **self.step.meta}

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        self._mujoco.mj_resetData(self.model, self.data)  # a reused plant starts clean (warnings, time)
        self.data.qpos[:], self.data.qvel[:] = self.jmap.to_mujoco(q, v)
        self.step.start(q, v)
        self.model.opt.timestep = self.step.h

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.jmap.from_mujoco(self.data.qpos, self.data.qvel)

    def lock(self) -> None:  # pragma: no cover - simulate refuses brakes for this engine
        raise SimulationError("the MuJoCo engine has no brakes")

    def _period(self, messages: list[str]) -> bool:
        """``substeps`` MuJoCo steps in one call; False when the state diverged or MuJoCo warned (its words into
        ``messages``).

        A state that diverges within the period either is still beyond :data:`_HUGE` (or NaN) at its end, or went
        beyond MuJoCo's own limit (1e10) or NaN, where MuJoCo resets it and sets a warning counter: both are read at
        the end, on Python floats, so a diverged period is never accepted (the energy guard then checks the rest).
        Its warnings' text is collected as by :func:`mujoco_warnings_captured`, with the handler swapped inline.
        """
        mujoco, data = self._mujoco, self.data
        said: list[str] = []
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(said.append)
        try:
            mujoco.mj_step(self.model, data, self.step.substeps)
        finally:
            mujoco.set_mju_user_warning(previous)
            messages[:] = said
        if not (_sane(data.qpos.tolist()) and _sane(data.qvel.tolist())):
            return False
        for w in self._warning_stats:
            if w.number > 0:
                return False
        return True

    def advance(self, tau: np.ndarray, engaged: bool) -> None:
        if engaged:  # pragma: no cover - simulate refuses brakes for this engine
            raise SimulationError("the MuJoCo engine has no brakes")
        data, step = self.data, self.step
        q, v = self.state()
        if step.before_period(q, v, tau):
            self.model.opt.timestep = step.h
        saved = (data.qpos.copy(), data.qvel.copy(), float(data.time))
        data.ctrl[self.jmap.actuator_idx] = tau
        data.qfrc_applied[:] = 0.0
        if self.disturbance is not None:
            data.qfrc_applied[self.jmap.dof_idx] = self.disturbance
        messages: list[str] = []
        while True:
            finished = self._period(messages)
            warnings = _mujoco_warnings(self._mujoco, data)
            if finished:
                q1, v1 = self.state()
                if step.accept(q, v, q1, v1, tau, self.disturbance):
                    return
            if not step.refine(q, v, tau):
                error = step.error(q, v, tau, self.engine)
                if warnings and not isinstance(error, StiffnessError):
                    said = f"; MuJoCo says: {' '.join(messages)}" if messages else ""
                    error = SimulationError(f"{error} (MuJoCo warnings: {', '.join(warnings)}){said}")
                raise error
            self.model.opt.timestep = step.h
            data.qpos[:], data.qvel[:], data.time = saved
            for w in data.warning:
                w.number = 0
            data.ctrl[self.jmap.actuator_idx] = tau


register_engine("mujoco", MujocoPlant)


def simulate_mujoco(plant: Robot, controller, q0: np.ndarray, v0: np.ndarray | None = None, duration: float = 1.0,
                    control_dt: float = 0.002, **kwargs) -> SimulationLog:
    """``simulate(..., engine="mujoco")``: the closed loop of our controller against a MuJoCo plant."""
    return simulate(plant, controller, q0, v0, duration, control_dt, engine="mujoco", **kwargs)
