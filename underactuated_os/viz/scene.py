r"""What a meshcat scene of a run holds: the actors (robot and log pairs), the colours, and each actor's content.

What the scene shows, for each robot (each under its own meshcat path ``/meshcat/uos/<prefix>``, offset in the
world by ``offset`` [m]):

- the robot, built from its Pinocchio visual model (``pin.buildGeomFromUrdf`` against ``robot.model``, so arms
  loaded with locked joints work too: the geometry is attached by frame name). The bodies whose parent joint is
  passive (the links a passive joint turns directly) are drawn in orange, the others in their URDF colours;
- the brake state: a sphere at each passive joint, red while the log's ``brake`` is engaged, green when released;
- the tip's trace: a line through every logged tip position (drawn whole from the start);
- the desired path: ``path_points`` (M, 3) [m] when given, else the reference point's own path (below) when it
  moves: a purple line;
- a ghost of the reference: a translucent blue sphere at the reference point. For Cartesian components (named
  ``x``, ``y``, ``z``) the point takes the log's ``x_des`` for the active components and the measured tip position
  for the others; active joint coordinates (named after a joint) are first substituted into the measured ``q``
  and the tip of that configuration is taken. Active components of other kinds (polar, user functions) are not
  shown; with none of the two kinds there is no ghost. The ghost is hidden where ``x_des`` is not finite.

Each actor's content is prepared once (:func:`_prepare`: visuals, and the poses and visibility of every node sampled
at the display frames); :func:`_draw_static` sends it and its first frame. The live playback
(:mod:`.playback`) then streams the frames, the HTML export (:mod:`.html`) records them as a meshcat animation.
Meshcat is imported lazily (:mod:`._lazy`).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidArgumentType, VisualizationError
from ..model import Robot
from ..model.resources import check_resource_file, check_urdf_resources
from ..simulation.log import SimulationLog
from ..sizes import Estimate, SizeLimits, frames_estimate, resolve_limits
from ._lazy import import_meshcat, import_meshcat_visualizer

__all__ = ["DEFAULT_FPS", "PASSIVE_RGBA", "Actor", "check_frames", "check_rate_fps", "robot_for_log"]

ROOT = "uos"
"""Meshcat path under which every robot's scene is drawn: ``/meshcat/uos/<prefix>``."""
PASSIVE_RGBA = (1.0, 0.55, 0.0, 1.0)
"""Colour of the bodies turned by a passive joint (orange)."""
BRAKE_ENGAGED_RGBA = (0.85, 0.1, 0.1, 0.8)
"""Colour of a passive joint's marker while its brake is engaged (red)."""
BRAKE_RELEASED_RGBA = (0.1, 0.7, 0.2, 0.8)
"""Colour of a passive joint's marker while its brake is released (green)."""
GHOST_RGBA = (0.25, 0.55, 1.0, 0.4)
"""Colour of the reference ghost (translucent blue)."""
TRACE_RGB = (0.08, 0.3, 0.75)
"""Colour of the tip's trace (blue)."""
PATH_RGB = (0.6, 0.15, 0.65)
"""Colour of the desired path (purple)."""
DEFAULT_FPS = 30.0
"""Frames per second of simulated time shown by :func:`play` and recorded by :func:`record_html`."""
_MESH_SUFFIXES = (".dae", ".stl", ".obj")


@dataclass
class Actor:
    """One robot and its run in a scene.

    Attributes:
        robot: the robot the log was recorded with (its ``model`` must have the log's nq).
        log: the run.
        prefix: meshcat path of this robot's scene under ``/meshcat/uos`` (default: the robot's name, made unique).
        offset: where the robot's base is put in the scene [m], shape (3,); ``None`` to place robots side by side
            along y automatically.
        path_points: the desired path to draw [m], shape (M, 3) (or (M, 2), then z = 0), in the robot's world frame.
        frame: the frame whose trace and reference ghost are drawn (default: ``robot.tip``).
    """

    robot: Robot
    log: SimulationLog
    prefix: str | None = None
    offset: Sequence[float] | None = None
    path_points: np.ndarray | None = None
    frame: str | None = None


def _as_actors(robot, log, *, prefix=None, offset=None, path_points=None, frame=None) -> list[Actor]:
    """Normalise ``play``/``record_html``'s first arguments into a list of actors with prefixes and offsets."""
    if isinstance(robot, Robot):
        if not isinstance(log, SimulationLog):
            raise InvalidArgumentType("log", log, f"it must be a SimulationLog, not a {type(log).__name__}")
        actors = [Actor(robot, log, prefix, offset, path_points, frame)]
    else:
        if log is not None:
            raise InvalidArgumentType("log", log, "it must be None when the first argument is a list of Actor or "
                                      "(robot, log) pairs")
        if prefix is not None or offset is not None or path_points is not None:
            raise InvalidArgumentType("prefix/offset/path_points", (prefix, offset, path_points),
                                      "with several robots they are given per Actor")
        actors = []
        for item in robot:
            if isinstance(item, Actor):
                actors.append(Actor(item.robot, item.log, item.prefix, item.offset, item.path_points,
                                    item.frame or frame))
            elif isinstance(item, tuple | list) and len(item) in (2, 3):
                actors.append(Actor(item[0], item[1], offset=item[2] if len(item) == 3 else None, frame=frame))
            else:
                raise InvalidArgumentType("robot", item, "each entry must be an Actor or a (robot, log[, offset]) "
                                          "tuple")
        if not actors:
            raise VisualizationError("nothing to show: the list of robots is empty")
        for a in actors:
            if not isinstance(a.robot, Robot) or not isinstance(a.log, SimulationLog):
                raise InvalidArgumentType("robot", a, "each entry must pair a Robot with a SimulationLog")
    # unique prefixes
    used: set[str] = set()
    for a in actors:
        base = (a.prefix if a.prefix is not None else a.robot.name).strip("/")
        if not base:
            raise VisualizationError(f"invalid meshcat prefix {a.prefix!r}: give a non-empty path")
        name, i = base, 1
        while name in used:
            name, i = f"{base}_{i}", i + 1
        used.add(name)
        a.prefix = name
    # automatic offsets: side by side along y, centred on the origin
    spacing = 2.0 * max(a.robot.reach() for a in actors) + 0.3
    auto = [a for a in actors if a.offset is None]
    for i, a in enumerate(auto):
        a.offset = (0.0, (i - (len(auto) - 1) / 2) * spacing if len(auto) > 1 else 0.0, 0.0)
    for a in actors:
        off = np.asarray(a.offset, dtype=float).reshape(-1)
        if off.shape != (3,) or not np.all(np.isfinite(off)):
            raise VisualizationError(f"offset must be 3 finite numbers [m], got {a.offset!r}")
        a.offset = tuple(float(x) for x in off)
    return actors


def robot_for_log(log: SimulationLog, name: str | None = None, passive: Sequence[str] | None = None) -> Robot:
    """The robot to view a saved log with (what ``uos view`` loads).

    Args:
        log: the run (for instance read by ``SimulationLog.load``).
        name: bundled arm, URDF path or example-robot-data name. Default: the log's ``meta["plant"]`` when that name
            stands for the log's ``meta["plant_urdf"]`` (a bundled arm or an example-robot-data arm, whose meshes
            and defaults come with the name), else the file ``meta["plant_urdf"]`` when it exists, else
            ``"arai2dof"``; the joints locked in the run (``meta["plant_locked"]``) are locked again.
        passive: passive joints. Default: the log's joints without a motor (``log.joint_names`` not in
            ``log.active_joints``); if there are none, the robot's own spec decides.

    Returns:
        The loaded robot.
    """
    from ..model import load_robot, source_urdf

    source = name
    if source is None:
        plant, urdf = log.meta.get("plant"), log.meta.get("plant_urdf")
        named = source_urdf(plant) if plant else None
        if plant and named is not None and (urdf is None or _same_file(named, urdf)):
            source = plant
        elif urdf and Path(urdf).is_file():
            source = urdf
        else:
            source = plant or "arai2dof"
    if passive is None:
        passive = [j for j in log.joint_names if j not in set(log.active_joints)] or None
    locked = log.meta.get("plant_locked") if name is None else None
    return load_robot(source, passive=passive, lock=locked)


def _same_file(a, b) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve()
    except OSError:  # pragma: no cover - an unreadable path
        return False


def check_rate_fps(rate: float, fps: float) -> None:
    """Check a playback speed ``rate`` (times real time) and ``fps`` (frames per simulated second).

    Raises:
        VisualizationError: either is not a finite positive number.
    """
    if not (np.isfinite(rate) and rate > 0):
        raise VisualizationError(f"rate must be a positive number (times real time), got {rate!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise VisualizationError(f"fps must be a positive number of frames per second, got {fps!r}")


def check_frames(actors: Sequence[Actor], fps: float, rate: float = 1.0, *, html: bool,
                 limits: SizeLimits | None = None) -> Estimate:
    """Estimate the display frames of a playback (``html``: of the HTML export) and refuse it past ``limits``.

    Every actor's log is sampled at ``fps`` frames per simulated second (:func:`_frame_indices`); each frame holds
    the placement of every scene node: about one per Pinocchio frame of the robot (its visuals), two per passive
    joint (the brake markers) and the ghost (:func:`underactuated_os.sizes.frames_estimate`). The live playback's
    time is the wall clock's: the longest log's duration / ``rate``.

    Raises:
        ResourceLimitError: the frames would need more memory or time than ``limits`` allow.
    """
    total = Estimate(0.0, 0.0)
    for a in actors:
        duration = float(a.log.t[-1] - a.log.t[0]) if len(a.log.t) else 0.0
        nodes = a.robot.model.nframes + 2 * a.robot.n_passive + 1
        e = frames_estimate(duration, fps, nodes, html=html, rate=rate)
        seconds = total.seconds + e.seconds if html else max(total.seconds, e.seconds)
        total = Estimate(total.memory_bytes + e.memory_bytes, seconds, e.detail if len(actors) == 1 else
                         f"{len(actors)} robots; the last: {e.detail}")
    field, value = ("fps", fps) if html else ("(fps, rate)", (fps, rate))
    return resolve_limits(limits).check(
        field, value, total, override="pass limits=SizeLimits(max_memory_gb=..., max_seconds=...) or "
                                      "limits=UNLIMITED (from underactuated_os.sizes), or --allow-large to uos view")


@dataclass
class _Visual:
    """One visual geometry object: what to draw and how to place it."""

    name: str
    geometry: Any  # meshcat geometry, meshcat Object, or pinocchio's DaeMeshGeometry (sent as is)
    material: Any  # meshcat material or None
    scale: np.ndarray  # mesh scale, shape (3,)
    moving: bool  # attached below a joint (not to the fixed base)


@dataclass
class _Frames:
    """Everything the animation needs, sampled at the display frames of one actor.

    ``poses[node]`` are world placements relative to the actor's root (before ``offset``), shape (F, 4, 4)
    without mesh scale; ``visible[node]`` shape (F,) bool.
    """

    times: np.ndarray  # simulated time since the log's start [s], shape (F,)
    poses: dict[str, np.ndarray] = field(default_factory=dict)
    scales: dict[str, np.ndarray] = field(default_factory=dict)
    visible: dict[str, np.ndarray] = field(default_factory=dict)
    static: set[str] = field(default_factory=set)


def _rgba_to_int(rgba) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


def _phong(rgba):
    mg = import_meshcat().geometry
    opacity = float(rgba[3]) if len(rgba) > 3 else 1.0
    return mg.MeshPhongMaterial(color=_rgba_to_int(rgba), opacity=opacity, transparent=opacity < 1.0)


def _build_visual_model(robot: Robot) -> pin.GeometryModel:
    """The Pinocchio visual model of ``robot``, built against ``robot.model`` (reduced models included).

    The URDF's resource names are checked first, and every mesh Pinocchio resolved (with the textures a Collada mesh
    names) after: only files inside the URDF's folder and its packages' folders are read
    (:mod:`underactuated_os.model.resources`).

    Raises:
        VisualizationError: no URDF, or Pinocchio cannot build the model.
        ResourcePathError: a resource is outside the allowed folders.
    """
    if robot.urdf_path is None:
        raise VisualizationError(
            f"{robot.name} has no URDF (robot.urdf_path is None), so it has no visual geometry: load it with "
            "load_robot(<urdf path or name>) to view it."
        )
    roots = check_urdf_resources(robot.urdf_path, robot.package_dirs)
    try:
        if robot.urdf_xml is not None:  # the normalized text the model was built from (a world base added)
            model = pin.buildGeomFromUrdfString(robot.model, robot.urdf_xml, pin.GeometryType.VISUAL,
                                                package_dirs=list(robot.package_dirs))
        else:
            model = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL,
                                          package_dirs=list(robot.package_dirs))
    except (RuntimeError, ValueError) as e:
        raise VisualizationError(
            f"Could not build the visual model of {robot.name} from {robot.urdf_path}: {e}. Check that the meshes "
            f"are found under robot.package_dirs = {robot.package_dirs}."
        ) from e
    for go in model.geometryObjects:
        # primitives have a shape's name as meshPath (CYLINDER, ...); a mesh file's is an absolute path
        if go.meshPath and (os.path.isabs(go.meshPath) or Path(go.meshPath).suffix.lower() in _MESH_SUFFIXES):
            check_resource_file(go.meshPath, roots, urdf=robot.urdf_path)
    return model


def _load_visuals(robot: Robot, visual_model: pin.GeometryModel, passive_rgba) -> list[_Visual]:
    """Turn every visual geometry object into a meshcat geometry and material (or a ready-to-send mesh file)."""
    mg = import_meshcat().geometry
    MeshcatVisualizer = import_meshcat_visualizer()
    loader = MeshcatVisualizer(robot.model, None, visual_model)
    passive_ids = {robot.model.getJointId(j) for j in robot.passive_joints}
    out = []
    for go in visual_model.geometryObjects:
        passive = go.parentJoint in passive_ids
        name = go.name.replace("/", "_")
        suffix = Path(go.meshPath).suffix.lower() if go.meshPath else ""
        material = None
        try:
            if suffix in _MESH_SUFFIXES:
                if passive and suffix == ".dae":
                    # meshcat's viewer ignores a material sent with a Collada object: send the mesh as a plain
                    # geometry, which takes ours.
                    geometry = mg.DaeMeshGeometry.from_file(go.meshPath)
                else:
                    geometry = loader.loadMeshFromFile(go)
                if geometry is not None and (passive or isinstance(geometry, mg.Geometry)):
                    material = _phong(passive_rgba if passive else go.meshColor)
            else:
                geometry = loader.loadPrimitive(go)
                material = _phong(passive_rgba if passive else go.meshColor)
        except Exception as e:  # a missing texture, an unreadable mesh: draw the rest
            warnings.warn(f"{robot.name}: cannot draw visual {go.name!r}: {e}", stacklevel=3)
            continue
        if geometry is None:
            continue
        out.append(_Visual(name, geometry, material, np.array(go.meshScale, dtype=float), go.parentJoint != 0))
    return out


def _frame_indices(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Display times (since the log's start) [s] and the index of the latest sample at or before each."""
    t = np.asarray(t, dtype=float)
    duration = float(t[-1] - t[0])
    n = int(np.floor(duration * fps + 1e-9)) + 1
    times = np.arange(n) / fps
    if duration - times[-1] > 1e-9:
        times = np.append(times, duration)
    idx = np.searchsorted(t - t[0], times + 1e-12, side="right") - 1
    return times, np.clip(idx, 0, len(t) - 1)


def _check_log(robot: Robot, log: SimulationLog) -> None:
    if len(log.t) == 0:
        raise VisualizationError("the log is empty: nothing to play")
    q = np.asarray(log.q)
    if q.ndim != 2 or q.shape[1] != robot.nq:
        raise VisualizationError(
            f"the log's q has shape {q.shape} but {robot.name} has nq = {robot.nq}: view the log with the robot it "
            f"was recorded with (log joints: {list(log.joint_names)}, robot joints: {list(robot.joint_names)})."
        )
    if not np.all(np.isfinite(q)):
        raise VisualizationError("the log's q has non-finite values")
    if np.any(np.diff(log.t) < 0):
        raise VisualizationError("the log's time stamps t are not in increasing order")


def _check_path_points(path_points) -> np.ndarray | None:
    if path_points is None:
        return None
    pts = np.asarray(path_points, dtype=float)
    if pts.ndim == 2 and pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2 or not np.all(np.isfinite(pts)):
        raise VisualizationError(
            f"path_points must be a finite array of shape (M, 3) (or (M, 2)) with M >= 2 [m], got shape {pts.shape}"
        )
    return pts


def _tip_positions(robot: Robot, q: np.ndarray, fid: int) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    out = np.empty((len(q), 3))
    for i, qi in enumerate(q):
        pin.forwardKinematics(model, data, qi)
        out[i] = pin.updateFramePlacement(model, data, fid).translation
    return out


def _reference_points(robot: Robot, log: SimulationLog, fid: int, measured: np.ndarray) -> np.ndarray | None:
    """Reference point of each sample [m], shape (N, 3), NaN where unknown; None when no component is usable.

    Active joint coordinates replace their joint in the measured q (the tip of that configuration is taken);
    active Cartesian components x, y, z then replace their axis; the other axes keep the measured tip position.
    """
    names = list(log.active_components)
    x_des = np.asarray(log.x_des, dtype=float).reshape(len(log.t), -1)
    if x_des.shape[1] != len(names):
        return None
    cart = [(("x", "y", "z").index(n), c) for c, n in enumerate(names) if n in ("x", "y", "z")]
    joints = []
    for c, n in enumerate(names):
        if n in robot.joint_names and n not in ("x", "y", "z"):
            jid = robot.model.getJointId(n)
            if robot.model.joints[jid].nq == 1:
                joints.append((robot.model.joints[jid].idx_q, c))
    if not cart and not joints:
        return None
    used = [c for _, c in cart] + [c for _, c in joints]
    bad = ~np.all(np.isfinite(x_des[:, used]), axis=1)
    if joints:
        q_ref = np.array(log.q, dtype=float)
        for iq, c in joints:
            q_ref[:, iq] = np.where(bad, q_ref[:, iq], x_des[:, c])
        ref = _tip_positions(robot, q_ref, fid)
    else:
        ref = measured.copy()
    for axis, c in cart:
        ref[:, axis] = x_des[:, c]
    ref[bad] = np.nan
    return ref


def _marker_radius(robot: Robot, fraction: float, lo: float, hi: float) -> float:
    return float(np.clip(fraction * robot.reach(), lo, hi))


@dataclass
class _ActorScene:
    """An actor's static content and its sampled motion."""

    actor: Actor
    visuals: list[_Visual]
    frames: _Frames
    trace: np.ndarray  # tip positions drawn as a line [m], shape (n, 3)
    path: np.ndarray | None
    marker_radius: float
    ghost_radius: float
    has_ghost: bool


def _prepare(actor: Actor, fps: float, passive_rgba) -> _ActorScene:
    robot, log = actor.robot, actor.log
    _check_log(robot, log)
    path = _check_path_points(actor.path_points)
    fid = robot.frame_id(actor.frame)
    visual_model = _build_visual_model(robot)
    visuals = _load_visuals(robot, visual_model, passive_rgba)
    visual_data = pin.GeometryData(visual_model)
    model, data = robot.model, robot.model.createData()
    q = np.asarray(log.q, dtype=float)
    times, idx = _frame_indices(log.t, fps)
    frames = _Frames(times=times)
    geom_ids = {go.name.replace("/", "_"): i for i, go in enumerate(visual_model.geometryObjects)}
    shown = [v for v in visuals if v.name in geom_ids]
    for v in shown:
        frames.poses[f"visuals/{v.name}"] = np.empty((len(times), 4, 4))
        frames.scales[f"visuals/{v.name}"] = v.scale
        if not v.moving:
            frames.static.add(f"visuals/{v.name}")
    passive_ids = [(j, robot.model.getJointId(j)) for j in robot.passive_joints]
    for j, _ in passive_ids:
        frames.poses[f"brakes/{j}"] = np.empty((len(times), 4, 4))
    for k, i in enumerate(idx):
        pin.forwardKinematics(model, data, q[i])
        pin.updateGeometryPlacements(model, data, visual_model, visual_data)
        for v in shown:
            frames.poses[f"visuals/{v.name}"][k] = visual_data.oMg[geom_ids[v.name]].homogeneous
        for j, jid in passive_ids:
            frames.poses[f"brakes/{j}"][k] = data.oMi[jid].homogeneous
    brake = np.asarray(log.brake, dtype=bool).reshape(-1)
    if brake.shape != (len(log.t),):
        brake = np.zeros(len(log.t), dtype=bool)
    for j, _ in passive_ids:
        frames.visible[f"brakes/{j}/engaged"] = brake[idx]
        frames.visible[f"brakes/{j}/released"] = ~brake[idx]
    tips = _tip_positions(robot, q, fid)
    ref = _reference_points(robot, log, fid, tips)
    has_ghost = ref is not None
    if has_ghost:
        pts = ref[idx]
        ok = np.all(np.isfinite(pts), axis=1)
        poses = np.tile(np.eye(4), (len(times), 1, 1))
        poses[:, :3, 3] = np.where(ok[:, None], pts, 0.0)
        frames.poses["ghost"] = poses
        frames.visible["ghost"] = ok
    step = max(1, int(np.ceil(len(tips) / 4000)))
    trace = np.vstack([tips[::step], tips[-1:]])
    if path is None and has_ghost:  # no desired path given: the reference's own, where it moves
        wanted = ref[np.all(np.isfinite(ref), axis=1)][::step]
        if len(wanted) >= 2 and np.ptp(wanted, axis=0).max() > 1e-6:
            path = wanted
    return _ActorScene(actor, shown, frames, trace, path, _marker_radius(robot, 0.07, 0.02, 0.08),
                       _marker_radius(robot, 0.05, 0.015, 0.06), has_ghost)


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _scaled(T: np.ndarray, scale: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ np.diag(scale)
    return out


def _line(points: np.ndarray, rgb, linewidth: float = 2.0):
    mg = import_meshcat().geometry
    geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
    return mg.Line(geometry, mg.LineBasicMaterial(color=_rgba_to_int(rgb), linewidth=linewidth))


def _draw_static(vis, scene: _ActorScene) -> None:
    """Send an actor's objects and their first-frame placements."""
    mg = import_meshcat().geometry
    root = vis[f"{ROOT}/{scene.actor.prefix}"]
    root.delete()
    root.set_transform(_translation(scene.actor.offset))
    frames = scene.frames
    for v in scene.visuals:
        node = root[f"visuals/{v.name}"]
        if isinstance(v.geometry, mg.Object):
            node.set_object(v.geometry)
        elif isinstance(v.geometry, mg.Geometry):
            node.set_object(v.geometry, v.material)
        else:  # pinocchio's Collada mesh (keeps its own materials and textures)
            v.geometry.path = node.path
            node.window.send(v.geometry)
        node.set_transform(_scaled(frames.poses[f"visuals/{v.name}"][0], v.scale))
    root["trace"].set_object(_line(scene.trace, TRACE_RGB))
    if scene.path is not None:
        root["path"].set_object(_line(scene.path, PATH_RGB, 3.0))
    for j in scene.actor.robot.passive_joints:
        root[f"brakes/{j}/engaged"].set_object(mg.Sphere(scene.marker_radius), _phong(BRAKE_ENGAGED_RGBA))
        root[f"brakes/{j}/released"].set_object(mg.Sphere(scene.marker_radius), _phong(BRAKE_RELEASED_RGBA))
        root[f"brakes/{j}"].set_transform(frames.poses[f"brakes/{j}"][0])
    if scene.has_ghost:
        root["ghost"].set_object(mg.Sphere(scene.ghost_radius), _phong(GHOST_RGBA))
        root["ghost"].set_transform(frames.poses["ghost"][0])
    for node, vis_flags in frames.visible.items():
        root[node].set_property("visible", bool(vis_flags[0]))
