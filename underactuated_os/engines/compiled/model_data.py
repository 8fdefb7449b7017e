"""The generated part of the compiled backend: a robot's parameters, a controller's coordinates and gains, and a
plant's period as C data (``static const`` arrays and ``#define`` sizes) for the kernel (:mod:`.kernel`), so the
generated code grows linearly with the number of joints.

Every number is written with ``repr`` (17 significant digits): the C doubles are the Python ones exactly.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ...coordinates import Cartesian, JointCoordinates, Stack
from ...exceptions import CompiledBackendError
from ...model import Robot
from .kernel import KERNEL
from .templates import LAW, LOOP_DRIVER, PERIOD, PLANT_DRIVER

__all__ = ["check_no_continuous_joints", "law_data", "loop_source", "model_data", "plant_data", "plant_source"]

_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2, "JointModelPX": 0, "JointModelPY": 1,
         "JointModelPZ": 2}


def check_no_continuous_joints(*robots: Robot) -> None:
    """Raise :class:`CompiledBackendError` if a robot has continuous joints (nq > nv)."""
    if any(r.nq != r.nv for r in robots):
        raise CompiledBackendError("the compiled backend does not handle continuous joints (nq > nv)")


def _joint_axis(jm) -> tuple[bool, np.ndarray]:
    """(prismatic?, the unit axis in the joint frame) of a Pinocchio joint model."""
    short = jm.shortname()
    if short in _AXES:
        a = np.zeros(3)
        a[_AXES[short]] = 1.0
        return short.startswith("JointModelP"), a
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return short == "JointModelPrismaticUnaligned", np.array(jm.extract().axis, dtype=float).reshape(3)
    raise CompiledBackendError(f"the compiled backend handles revolute and prismatic joints, not {short}")


def _c(name: str, values: Iterable, ctype: str = "double") -> str:
    vals = [repr(float(x)) if ctype == "double" else str(int(x)) for x in values] or ["0"]
    return f"static const {ctype} {name}[{len(vals)}] = {{{', '.join(vals)}}};\n"


def _cross(c: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])


def model_data(robot: Robot, tag: str) -> str:
    """The C definition of the ``uos_model`` ``UOS_MODEL_<tag>`` of ``robot``: parents, joint kinds and axes,
    placements, inertias at the joint frames' origins, armature, viscous friction, gravity.

    Raises:
        CompiledBackendError: a joint other than revolute or prismatic (one degree of freedom each).
    """
    check_no_continuous_joints(robot)
    m = robot.model
    n = m.njoints - 1
    if n != robot.nv:
        raise CompiledBackendError(f"the compiled backend needs one degree of freedom per joint ({n} joints for "
                                   f"nv = {robot.nv})")
    prismatic, axes, R0, p0, mass, h, Io = [], [], [], [], [], [], []
    for i in range(1, m.njoints):
        jm = m.joints[i]
        if jm.idx_v != i - 1 or jm.nv != 1:
            raise CompiledBackendError(f"joint {m.names[i]!r}: the compiled backend needs joints in velocity order")
        pr, a = _joint_axis(jm)
        prismatic.append(int(pr))
        axes.extend(a)
        X = m.jointPlacements[i]
        R0.extend(np.asarray(X.rotation).ravel())
        p0.extend(np.asarray(X.translation).ravel())
        inertia = m.inertias[i]
        c = np.asarray(inertia.lever, dtype=float).reshape(3)
        cx = _cross(c)
        mass.append(inertia.mass)
        h.extend(inertia.mass * c)
        Io.extend((np.asarray(inertia.inertia, dtype=float) - inertia.mass * cx @ cx).ravel())
    parents = [int(m.parents[i]) - 1 for i in range(1, m.njoints)]
    t = tag
    out = [_c(f"UOS_M{t}_PARENT", parents, "int"), _c(f"UOS_M{t}_PRISMATIC", prismatic, "int"),
           _c(f"UOS_M{t}_AXIS", axes), _c(f"UOS_M{t}_R0", R0), _c(f"UOS_M{t}_P0", p0), _c(f"UOS_M{t}_MASS", mass),
           _c(f"UOS_M{t}_H", h), _c(f"UOS_M{t}_IO", Io), _c(f"UOS_M{t}_ARMATURE", np.asarray(m.armature)),
           _c(f"UOS_M{t}_DAMPING", robot.damping), _c(f"UOS_M{t}_GRAVITY", np.asarray(m.gravity.linear))]
    fields = ", ".join(f"UOS_M{t}_{f}" for f in ("PARENT", "PRISMATIC", "AXIS", "R0", "P0", "MASS", "H", "IO",
                                                  "ARMATURE", "DAMPING", "GRAVITY"))
    out.append(f"static const uos_model UOS_MODEL_{t} = {{{n}, {fields}}};\n")
    return "".join(out)


def _components(coords) -> list[tuple]:
    """The components of Cartesian / joint coordinates (and stacks) as ("joint", v index) or
    ("point", body joint index or -1, point (3,), axis).
    """
    if isinstance(coords, Stack):
        return [c for part in coords.parts for c in _components(part)]
    if isinstance(coords, JointCoordinates):
        return [("joint", int(i)) for i in coords.v_indices]
    if isinstance(coords, Cartesian):
        f = coords.robot.model.frames[coords.frame_id]
        t = np.asarray(f.placement.translation, dtype=float).reshape(3)
        return [("point", int(f.parentJoint) - 1, t, int(k)) for k in coords.axis_indices]
    raise CompiledBackendError(
        f"the compiled backend handles Cartesian and joint coordinates (and stacks), not {type(coords).__name__}")


def law_data(controller, dt: float) -> str:
    """The C data of an operational-space controller's law: its coordinates' components (joints, points and
    axes), active rows, active and passive joints, gains and the control period ``dt`` [s].

    Raises:
        CompiledBackendError: the controller compensates dry friction (the compiled law has no such term).
    """
    if getattr(controller, "friction_compensation", None) is not None:
        raise CompiledBackendError("the compiled law has no dry-friction compensation, and the controller has "
                                   "one (friction_compensation=...): run it with simulate(..., engine='pinocchio')")
    robot = controller.robot
    comps = _components(controller.coords)
    points: list[tuple] = []
    kind, src, axis = [], [], []
    for c in comps:
        if c[0] == "joint":
            kind.append(1)
            src.append(c[1])
            axis.append(0)
            continue
        key = (c[1], tuple(float(x) for x in c[2]))
        if key not in points:
            points.append(key)
        kind.append(0)
        src.append(points.index(key))
        axis.append(c[3])
    pid = controller.pid
    return "".join([
        f"#define UOS_NR {robot.n_active}\n#define UOS_NK {len(comps)}\n#define UOS_NPT {len(points)}\n",
        f"#define UOS_DT {float(dt)!r}\n",
        _c("UOS_C_KIND", kind, "int"), _c("UOS_C_SRC", src, "int"), _c("UOS_C_AXIS", axis, "int"),
        _c("UOS_PT_BODY", [p[0] for p in points], "int"), _c("UOS_PT_T", [x for p in points for x in p[1]]),
        _c("UOS_ROWS", controller.active_rows, "int"), _c("UOS_IA", robot.active_idx, "int"),
        _c("UOS_IP", robot.passive_idx, "int"), _c("UOS_KP", pid.kp), _c("UOS_KV", pid.kv), _c("UOS_KI", pid.ki),
        model_data(robot, "C")])


def plant_data(plant: Robot, control_dt: float, substeps: int) -> str:
    """The C data of a plant's control period: the model, its active joints, the RK4 step and substeps."""
    return "".join([f"#define UOS_SUBSTEPS {int(substeps)}\n#define UOS_H {float(control_dt) / int(substeps)!r}\n",
                    f"#define UOS_NR_P {plant.n_active}\n", _c("UOS_ACT_P", plant.active_idx, "int"),
                    model_data(plant, "P")])


def _header(nv: int) -> str:
    return f"#define UOS_NV {nv}\n#define UOS_NMAX {nv}\n"


def loop_source(controller, plant: Robot, control_dt: float, substeps: int) -> str:
    """The whole C source of :func:`~.loop.compile_loop`: kernel, data, law, period and drivers."""
    if plant.nv != controller.robot.nv:
        raise CompiledBackendError(f"the plant has {plant.nv} joints and the controller's model "
                                   f"{controller.robot.nv}: they must be the same arm")
    return (_header(plant.nv) + KERNEL + law_data(controller, control_dt) + plant_data(plant, control_dt, substeps)
            + LAW + PERIOD + LOOP_DRIVER)


def plant_source(plant: Robot, control_dt: float, substeps: int) -> str:
    """The whole C source of :func:`~.plant.compile_plant`: kernel, data, period and its driver."""
    return _header(plant.nv) + KERNEL + plant_data(plant, control_dt, substeps) + PERIOD + PLANT_DRIVER
