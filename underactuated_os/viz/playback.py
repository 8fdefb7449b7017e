r"""Meshcat views of a run: live playback, a self-contained HTML export, a local-only viewer server, ``uos view``.

What the scene shows, for each robot (each under its own meshcat path ``/meshcat/uos/<prefix>``, offset in the
world by ``offset`` [m]):

- the robot, built from its Pinocchio visual model (``pin.buildGeomFromUrdf`` against ``robot.model``, so arms
  loaded with locked joints work too: the geometry is attached by frame name). The bodies whose parent joint is
  passive (the links a passive joint turns directly) are drawn in orange, the others in their URDF colours;
- the brake state: a sphere at each passive joint, red while the log's ``brake`` is engaged, green when released;
- the tip's trace: a line through every logged tip position (drawn whole from the start);
- the desired path, when ``path_points`` (M, 3) [m] are given: a purple line;
- a ghost of the reference: a translucent blue sphere at the reference point. For Cartesian components (named
  ``x``, ``y``, ``z``) the point takes the log's ``x_des`` for the active components and the measured tip position
  for the others; active joint coordinates (named after a joint) are first substituted into the measured ``q``
  and the tip of that configuration is taken. Active components of other kinds (polar, user functions) are not
  shown; with none of the two kinds there is no ghost. The ghost is hidden where ``x_des`` is not finite.

Meshcat is imported lazily (only inside functions); without it, the functions raise an ``ImportError`` that says
``pip install meshcat``.

The viewer server (:class:`MeshcatServer`, :func:`start_viewer`) is meshcat's own web/ZMQ bridge run in a child
process, bound to 127.0.0.1 only (meshcat 0.3.2 listens on all interfaces by default) on free ports. It is shut
down when the parent exits: by an ``atexit`` hook, by a SIGTERM handler that then chains to the previous handler,
and, if the parent dies without running either (SIGKILL), by the child itself, which watches a pipe from the
parent and on Linux also asks for ``PR_SET_PDEATHSIG``. Two faults of the stock bridge are fixed there: its answer
to "wait" (block until a browser connects) left every later command unanswered with pyzmq >= 17, and a browser
closing during playback could leave a command unanswered.

The HTML export (:func:`record_html`) needs no server: the commands are recorded in memory and replayed by
meshcat's viewer script, inlined in the page, with the animation (a meshcat ``Animation``) at the end.
"""

from __future__ import annotations

import argparse
import atexit
import base64
import contextlib
import html
import io
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import ViewerServerError, VisualizationError
from ..io import atomic_path
from ..model import Robot
from ..simulation.log import SimulationLog

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

__all__ = [
    "Actor",
    "MeshcatServer",
    "ViewerServerError",
    "VisualizationError",
    "add_view_command",
    "default_camera",
    "play",
    "record_experiment_html",
    "record_html",
    "scene_commands",
    "set_camera",
    "start_viewer",
    "stop_viewer",
    "viewer_server",
]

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
BACKGROUND_TOP_RGB = (0.98, 0.98, 0.98)
BACKGROUND_BOTTOM_RGB = (0.82, 0.83, 0.85)
"""Background gradient of the scene, top and bottom."""
DEFAULT_FPS = 30.0
"""Frames per second of simulated time shown by :func:`play` and recorded by :func:`record_html`."""
CAMERA_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""
CAMERA_DIRECTION = (0.45, -1.0, 1.25)
"""Direction from the scene centre to the default camera (above, at an angle, from -y): normalised in use."""
_MESH_SUFFIXES = (".dae", ".stl", ".obj")
_INSTALL_HINT = "pip install meshcat"


# ---------------------------------------------------------------------------------------------------- meshcat import
def _meshcat():
    """Import meshcat (lazily) or raise an ImportError saying how to install it."""
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.path
        import umsgpack  # noqa: F401  (meshcat's own dependency, used to pack commands)
    except ImportError as e:
        raise ImportError(
            f"underactuated_os.viz.playback needs meshcat (and its dependencies): {_INSTALL_HINT}. "
            f"Importing it failed with: {e}"
        ) from e
    return meshcat


def _pinocchio_meshcat_visualizer():
    _meshcat()
    try:
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as e:  # pragma: no cover - ships with pinocchio
        raise ImportError(f"pinocchio.visualize.MeshcatVisualizer is unavailable ({e}); {_INSTALL_HINT}") from e
    return MeshcatVisualizer


# ---------------------------------------------------------------------------------------------------- the actors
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
            raise TypeError(f"log must be a SimulationLog, got {type(log).__name__}")
        actors = [Actor(robot, log, prefix, offset, path_points, frame)]
    else:
        if log is not None:
            raise TypeError("pass log=None when the first argument is a list of Actor or (robot, log) pairs")
        if prefix is not None or offset is not None or path_points is not None:
            raise TypeError("with several robots, give prefix, offset and path_points per Actor")
        actors = []
        for item in robot:
            if isinstance(item, Actor):
                actors.append(Actor(item.robot, item.log, item.prefix, item.offset, item.path_points,
                                    item.frame or frame))
            elif isinstance(item, tuple | list) and len(item) in (2, 3):
                actors.append(Actor(item[0], item[1], offset=item[2] if len(item) == 3 else None, frame=frame))
            else:
                raise TypeError(f"expected an Actor or a (robot, log[, offset]) tuple, got {item!r}")
        if not actors:
            raise VisualizationError("nothing to show: the list of robots is empty")
        for a in actors:
            if not isinstance(a.robot, Robot) or not isinstance(a.log, SimulationLog):
                raise TypeError("each entry must pair a Robot with a SimulationLog")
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


# ---------------------------------------------------------------------------------------------------- scene content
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
    mg = _meshcat().geometry
    opacity = float(rgba[3]) if len(rgba) > 3 else 1.0
    return mg.MeshPhongMaterial(color=_rgba_to_int(rgba), opacity=opacity, transparent=opacity < 1.0)


def _build_visual_model(robot: Robot) -> pin.GeometryModel:
    """The Pinocchio visual model of ``robot``, built against ``robot.model`` (reduced models included)."""
    if robot.urdf_path is None:
        raise VisualizationError(
            f"{robot.name} has no URDF (robot.urdf_path is None), so it has no visual geometry: load it with "
            "load_robot(<urdf path or name>) to view it."
        )
    try:
        return pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL,
                                     package_dirs=list(robot.package_dirs))
    except (RuntimeError, ValueError) as e:
        raise VisualizationError(
            f"Could not build the visual model of {robot.name} from {robot.urdf_path}: {e}. Check that the meshes "
            f"are found under robot.package_dirs = {robot.package_dirs}."
        ) from e


def _load_visuals(robot: Robot, visual_model: pin.GeometryModel, passive_rgba) -> list[_Visual]:
    """Turn every visual geometry object into a meshcat geometry and material (or a ready-to-send mesh file)."""
    mg = _meshcat().geometry
    MeshcatVisualizer = _pinocchio_meshcat_visualizer()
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
    mg = _meshcat().geometry
    geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
    return mg.Line(geometry, mg.LineBasicMaterial(color=_rgba_to_int(rgb), linewidth=linewidth))


def _draw_static(vis, scene: _ActorScene) -> None:
    """Send an actor's objects and their first-frame placements."""
    mg = _meshcat().geometry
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


def _send_frame(vis, scene: _ActorScene, k: int, previous: int | None) -> None:
    """Send the placements (and visibility changes) of frame ``k`` of an actor."""
    root = vis[f"{ROOT}/{scene.actor.prefix}"]
    frames = scene.frames
    for node, poses in frames.poses.items():
        if node in frames.static:
            continue
        if previous is not None and np.array_equal(poses[k], poses[previous]):
            continue
        scale = frames.scales.get(node)
        root[node].set_transform(poses[k] if scale is None else _scaled(poses[k], scale))
    for node, flags in frames.visible.items():
        if previous is None or flags[k] != flags[previous]:
            root[node].set_property("visible", bool(flags[k]))


def _animation(vis, scenes: list[_ActorScene], fps: float, rate: float):
    """A meshcat Animation of every actor: position/quaternion tracks, and visibility tracks for the markers."""
    mc = _meshcat()
    AnimationClip, AnimationTrack = mc.animation.AnimationClip, mc.animation.AnimationTrack
    anim = mc.animation.Animation(default_framerate=fps * rate)
    for scene in scenes:
        root = vis[f"{ROOT}/{scene.actor.prefix}"]
        frames = scene.frames
        keys = (frames.times * fps).tolist()  # in frames of the clip
        tracks: dict[str, dict] = {}
        for node, poses in frames.poses.items():
            if node in frames.static:
                continue
            pos = poses[:, :3, 3].tolist()
            quat = [pin.Quaternion(R).normalized().coeffs().tolist() for R in poses[:, :3, :3]]  # x, y, z, w
            tracks.setdefault(node, {})["position"] = AnimationTrack("position", "vector3", list(keys), pos)
            tracks[node]["quaternion"] = AnimationTrack("quaternion", "quaternion", list(keys), quat)
        for node, flags in frames.visible.items():
            change = sorted({0, len(flags) - 1} | {k for k in range(1, len(flags)) if flags[k] != flags[k - 1]})
            tracks.setdefault(node, {})["visible"] = AnimationTrack(
                "visible", "boolean", [keys[k] for k in change], [bool(flags[k]) for k in change])
        for node, node_tracks in tracks.items():  # one clip per node: a second clip would replace the first
            anim.clips[root[node].path] = AnimationClip(tracks=node_tracks, fps=fps * rate)
    return anim


# ---------------------------------------------------------------------------------------------------- camera
def default_camera(robots: Sequence[Robot] | Robot, offsets: Sequence[Sequence[float]] | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """A camera that sees every robot's whole workspace from above at an angle.

    The workspace of each robot is bounded by a sphere of radius ``robot.reach()`` around its base (at its
    offset); the camera looks at the centre of the spheres' bounding sphere from :data:`CAMERA_DIRECTION`, far
    enough for that sphere to fit in meshcat's vertical field of view (:data:`CAMERA_FOV_DEG`). For a 0.6 m planar
    arm in the x-y plane the camera is about 1.1 m from its base, 50 degrees above the plane.

    Args:
        robots: a robot or several.
        offsets: the base position of each robot in the scene [m], shape (n, 3) (default: all at the origin).

    Returns:
        (centre, position): the point to look at and the camera position, in the frame of the offsets [m], shape
        (3,) each. :func:`play` and :func:`record_html` shift the content by ``-centre`` and put the camera at
        ``position - centre`` (:func:`set_camera`).
    """
    robots = [robots] if isinstance(robots, Robot) else list(robots)
    offs = np.zeros((len(robots), 3)) if offsets is None else np.asarray(offsets, dtype=float).reshape(-1, 3)
    reach = np.array([max(r.reach(), 0.05) for r in robots])
    centre = offs.mean(axis=0)
    radius = float(np.max(np.linalg.norm(offs - centre, axis=1) + reach))
    distance = 1.1 * radius / np.sin(np.radians(CAMERA_FOV_DEG) / 2)
    direction = np.asarray(CAMERA_DIRECTION, dtype=float)
    return centre, centre + distance * direction / np.linalg.norm(direction)


def set_camera(vis, eye: Sequence[float]) -> None:
    """Put meshcat's default camera at ``eye`` [m], looking at the scene's origin (world frame, z up).

    Meshcat 0.3.2's orbit controls always look at, and turn about, the scene's origin: to look at another point,
    move the content instead (:func:`play` and :func:`record_html` shift ``/meshcat/uos`` so that the centre of
    their robots' workspaces is at the origin).
    """
    d = np.asarray(eye, dtype=float).reshape(3)
    vis["/Cameras/default"].set_transform(np.eye(4))
    # the camera node is rotated by +90 deg about x (three.js is y-up): world (dx, dy, dz) is (dx, dz, -dy) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(d[0]), float(d[2]), float(-d[1])])


def _frame_scene(vis, scenes: list[_ActorScene], camera: bool) -> None:
    """Background, and with ``camera``: the content centred on the origin and the default camera on it."""
    _set_background(vis)
    if not camera:
        return
    centre, position = default_camera([s.actor.robot for s in scenes], [s.actor.offset for s in scenes])
    vis[ROOT].set_transform(_translation(-centre))
    set_camera(vis, position - centre)


def _set_background(vis) -> None:
    """A light grey gradient (meshcat's default is blue), on which the colours of the scene read well."""
    vis["/Background"].set_property("top_color", list(BACKGROUND_TOP_RGB))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM_RGB))


# ---------------------------------------------------------------------------------------------------- live playback
def play(
    robot: Robot | Sequence[Actor | tuple],
    log: SimulationLog | None = None,
    *,
    rate: float = 1.0,
    viewer=None,
    path_points: np.ndarray | None = None,
    prefix: str | None = None,
    offset: Sequence[float] | None = None,
    frame: str | None = None,
    fps: float = DEFAULT_FPS,
    camera: bool = True,
    wait_for_browser: bool = False,
    open_browser: bool = False,
    passive_rgba: Sequence[float] = PASSIVE_RGBA,
) -> meshcat.Visualizer:
    """Play a run (or several side by side) in meshcat at ``rate`` times real time.

    The robot's bodies are placed at the log's q of each display frame (the latest sample at or before the
    frame's time); frames that fall behind the wall clock are skipped, so the playback keeps to real time. Each
    robot's path ``/meshcat/uos/<prefix>`` is cleared and redrawn; other robots already in the scene stay (clear
    them with ``viewer["uos"].delete()``).

    Args:
        robot: the robot, or a list of :class:`Actor` / ``(robot, log)`` / ``(robot, log, offset)`` (then
            ``log=None``) to show several robots in one scene, each under its own prefix.
        log: the run of ``robot``.
        rate: playback speed, times real time (> 0).
        viewer: a ``meshcat.Visualizer``; default: the package's local server (:func:`start_viewer`), whose URL is
            printed.
        path_points: desired path to draw [m], shape (M, 3) (single robot; per :class:`Actor` otherwise).
        prefix: meshcat path of the robot under ``/meshcat/uos`` (default: its name).
        offset: base position of the robot in the scene [m], shape (3,).
        frame: the frame whose trace and reference ghost are drawn (default: the robot's tip).
        fps: display frames per second of simulated time.
        camera: centre the scene on the origin and set the default camera to see all of it
            (:func:`default_camera`); else the camera is left as it is.
        wait_for_browser: block until a browser shows the scene before starting (package server only).
        open_browser: open the viewer's URL in the default web browser.
        passive_rgba: colour of the bodies turned by a passive joint, RGBA in [0, 1].

    Returns:
        The visualizer used.

    Raises:
        VisualizationError: a log does not match its robot, or the path points are malformed.
        ViewerServerError: the local meshcat server could not be started or stopped answering.
        ImportError: meshcat is not installed.
    """
    _check_rate_fps(rate, fps)
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    scenes = [_prepare(a, fps, passive_rgba) for a in actors]
    server = None
    if viewer is None:
        viewer, url = start_viewer()
        server = viewer_server()
        print(f"meshcat viewer: {url}")
    if open_browser:
        import webbrowser

        webbrowser.open(viewer.url(), new=2)
    try:
        _frame_scene(viewer, scenes, camera)
        for s in scenes:
            _draw_static(viewer, s)
        if wait_for_browser:  # the server sends the scene drawn so far to a browser that connects
            _wait_for_browser(viewer, server)
        last = [None] * len(scenes)
        n_frames = [len(s.frames.times) for s in scenes]
        start = time.perf_counter()
        while True:
            sim = (time.perf_counter() - start) * rate
            k_all = int(np.floor(sim * fps + 1e-9))
            for i, s in enumerate(scenes):
                k = min(k_all, n_frames[i] - 1)
                if k != last[i]:
                    _send_frame(viewer, s, k, last[i])
                    last[i] = k
            if all(last[i] == n_frames[i] - 1 for i in range(len(scenes))):
                break
            wake = start + (k_all + 1) / fps / rate
            time.sleep(max(0.0, wake - time.perf_counter()))
    except _zmq_again() as e:
        raise ViewerServerError("the meshcat server stopped answering during playback") from e
    return viewer


def _check_rate_fps(rate: float, fps: float) -> None:
    if not (np.isfinite(rate) and rate > 0):
        raise VisualizationError(f"rate must be a positive number (times real time), got {rate!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise VisualizationError(f"fps must be a positive number of frames per second, got {fps!r}")


def _zmq_again():
    try:
        import zmq

        return zmq.Again
    except ImportError:  # pragma: no cover - meshcat depends on pyzmq
        return ()


def _wait_for_browser(vis, server: MeshcatServer | None, poll_s: float = 0.5) -> None:
    """Block until a browser is connected to the meshcat server (while the server is alive)."""
    import zmq

    sock = vis.window.zmq_socket
    sock.send(b"wait")
    while not sock.poll(int(poll_s * 1000), zmq.POLLIN):
        if server is not None and not server.alive:
            raise ViewerServerError("the meshcat server exited while waiting for a browser")
    sock.recv()


# ---------------------------------------------------------------------------------------------------- HTML export
class _RecordingWindow:
    """Stands in for meshcat's ViewerWindow: keeps the packed commands instead of sending them."""

    web_url = "about:blank"

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))


def scene_commands(
    robot: Robot | Sequence[Actor | tuple],
    log: SimulationLog | None = None,
    *,
    rate: float = 1.0,
    path_points: np.ndarray | None = None,
    prefix: str | None = None,
    offset: Sequence[float] | None = None,
    frame: str | None = None,
    fps: float = DEFAULT_FPS,
    camera: bool = True,
    loop: bool = False,
    passive_rgba: Sequence[float] = PASSIVE_RGBA,
) -> list[bytes]:
    """The meshcat commands (msgpack-encoded, in order) that draw the scene and set its animation.

    The arguments are those of :func:`play`; ``loop`` repeats the animation forever instead of once.
    """
    _check_rate_fps(rate, fps)
    mc = _meshcat()
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    scenes = [_prepare(a, fps, passive_rgba) for a in actors]
    window = _RecordingWindow()
    vis = mc.Visualizer(window=window)
    _frame_scene(vis, scenes, camera)
    for s in scenes:
        _draw_static(vis, s)
    vis.set_animation(_animation(vis, scenes, fps, rate), play=True, repetitions=float("inf") if loop else 1)
    return window.commands


def _viewer_js() -> str:
    mc = _meshcat()
    js_path = Path(mc.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    try:
        js = js_path.read_text(encoding="utf-8")
    except OSError as e:
        raise ImportError(f"meshcat's viewer script {js_path} is missing ({e}); reinstall: {_INSTALL_HINT}") from e
    return js.replace("</script", "<\\/script")


def _html_document(commands: list[bytes], title: str, legend: str, controls_open: bool) -> str:
    """A standalone page: meshcat's viewer script inline, then the commands replayed in order (no network)."""
    payload = json.dumps([base64.b64encode(c).decode("ascii") for c in commands])
    close = "" if controls_open else "viewer.gui.close();\n"
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#uos-legend {{ position: fixed; left: 8px; bottom: 8px; font: 12px sans-serif; color: #222;
  background: rgba(255, 255, 255, 0.75); padding: 4px 6px; border-radius: 4px; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="uos-legend">{legend}</div>
<script>
{_viewer_js()}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var uosCommands = {payload};
uosCommands.forEach(function (b64) {{
  var bin = atob(b64);
  var bytes = new Uint8Array(bin.length);
  for (var i = 0; i < bin.length; i++) {{ bytes[i] = bin.charCodeAt(i); }}
  viewer.handle_command_bytearray(bytes);
}});
{close}</script>
</body>
</html>
"""


def _legend(actors: list[Actor]) -> str:
    names = ", ".join(html.escape(f"{a.robot.name} ({a.prefix})") for a in actors)
    return (f"{names} &mdash; <span style='color:#e68a00'>&#9632;</span> passive links, "
            "<span style='color:#d91a1a'>&#9679;</span>/<span style='color:#1ab333'>&#9679;</span> brake "
            "engaged/released, <span style='color:#4d8cff'>&#9679;</span> reference, "
            "<span style='color:#144dbf'>&#8212;</span> tip trace, "
            "<span style='color:#9926a6'>&#8212;</span> desired path")


def record_html(
    robot: Robot | Sequence[Actor | tuple],
    log: SimulationLog | None,
    path: str | os.PathLike,
    *,
    rate: float = 1.0,
    path_points: np.ndarray | None = None,
    prefix: str | None = None,
    offset: Sequence[float] | None = None,
    frame: str | None = None,
    fps: float = DEFAULT_FPS,
    title: str | None = None,
    loop: bool = False,
    controls_open: bool = True,
    passive_rgba: Sequence[float] = PASSIVE_RGBA,
) -> Path:
    """Write a self-contained HTML file that plays the run in a browser, atomically.

    The page holds meshcat's viewer script (read from the installed meshcat package) and the scene's commands
    inline: it opens from disk with no network and no server. The animation starts on load and plays once at
    ``rate`` times real time (``loop=True``: forever); meshcat's "Animations" panel pauses, replays and scrubs it.
    No server is started: the commands are recorded in memory.

    Args:
        robot: the robot, or a list of :class:`Actor` / ``(robot, log[, offset])`` with ``log=None``.
        log: the run of ``robot``.
        path: the HTML file to write.
        rate, path_points, prefix, offset, frame, fps, passive_rgba: as in :func:`play`.
        title: the page's title (default: the log's ``meta["title"]`` or the robot's name).
        loop: repeat the animation forever.
        controls_open: show meshcat's control panel open (else collapsed).

    Returns:
        The path written.

    Raises:
        VisualizationError: a log does not match its robot, or the path points are malformed.
        ImportError: meshcat is not installed.
    """
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    commands = scene_commands(actors, None, rate=rate, fps=fps, loop=loop, passive_rgba=passive_rgba)
    if title is None:
        first = actors[0]
        title = str(first.log.meta.get("title") or f"{first.robot.name}: underactuated_os run")
    document = _html_document(commands, title, _legend(actors), controls_open)
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(document, encoding="utf-8")
    return path


def record_experiment_html(robot: Robot, log: SimulationLog, path: str | os.PathLike, **kwargs) -> Path:
    """:func:`record_html` for one run (the entry point of the paper's reproduction); see it for ``kwargs``."""
    return record_html(robot, log, path, **kwargs)


# ---------------------------------------------------------------------------------------------------- the server
_SERVER_BOOT = "from underactuated_os.viz.playback import _server_main; _server_main()"


def _server_main(argv: Sequence[str] | None = None) -> None:  # pragma: no cover - runs in the child process
    """Entry point of the server child: meshcat's bridge bound to 127.0.0.1 on free ports.

    Prints ``zmq_url=...`` and ``web_url=...`` on stdout, then serves until stdin reaches end of file (the parent
    is gone), a SIGTERM, or, with ``--pdeathsig`` on Linux, the death of the parent thread that started it.
    """
    p = argparse.ArgumentParser(prog="underactuated_os meshcat server")
    p.add_argument("--parent-pid", type=int, required=True)
    p.add_argument("--pdeathsig", action="store_true")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    if args.pdeathsig and sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != args.parent_pid:  # the parent died before we could watch it
        os._exit(0)

    def watch_parent():
        with contextlib.suppress(OSError, ValueError):
            while os.read(0, 4096):
                pass
        os._exit(0)

    threading.Thread(target=watch_parent, name="parent-watch", daemon=True).start()

    import tornado.httpserver
    import tornado.netutil
    import tornado.websocket
    import zmq
    from meshcat.servers import zmqserver

    class LocalBridge(zmqserver.ZMQWebSocketBridge):
        """Meshcat's bridge with its web server bound to 127.0.0.1 (the stock one listens on every interface)."""

        def make_app(self):
            app = super().make_app()

            def listen(port, address=None, **kwargs):
                server = tornado.httpserver.HTTPServer(app, **kwargs)
                sockets = tornado.netutil.bind_sockets(port, address="127.0.0.1")
                server.add_sockets(sockets)
                app.uos_port = sockets[0].getsockname()[1]
                return server

            app.listen = listen
            return app

        def wait_for_websockets(self):
            # The stock bridge answers "wait" on the raw socket from a timer, outside of its ZMQStream: with pyzmq
            # >= 17 the stream then misses the next request (edge-triggered events) and every later command hangs.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

        def forward_to_websockets(self, frames):
            # The stock bridge lets a browser that just closed raise here: the command is then never answered and
            # the client waits forever. Drop such a browser instead.
            data = frames[2]
            for websocket in list(self.websocket_pool):
                try:
                    websocket.write_message(data, binary=True)
                except tornado.websocket.WebSocketClosedError:
                    self.websocket_pool.discard(websocket)

    bridge = LocalBridge(zmq_url="tcp://127.0.0.1:*", host="127.0.0.1", port=0)
    bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
    bridge.fileserver_port = bridge.app.uos_port
    bridge.web_url = f"http://127.0.0.1:{bridge.fileserver_port}/static/"
    sys.stdout.write(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}\n")
    sys.stdout.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # nobody reads our stdout any more: never block on a full pipe
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115
    bridge.run()


class MeshcatServer:
    """A meshcat server in a child process, bound to 127.0.0.1 on free ports, stopped when this process exits.

    Attributes:
        pid: the child's process id.
        zmq_url: where meshcat clients connect (``tcp://127.0.0.1:PORT``).
        web_url: where a browser opens the viewer (``http://127.0.0.1:PORT/static/``).
        port: the web port.
    """

    def __init__(self, *, timeout_s: float = 30.0):
        _meshcat()
        env = dict(os.environ)
        package_parent = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH", "")) if p)
        cmd = [sys.executable, "-u", "-c", _SERVER_BOOT, "--parent-pid", str(os.getpid())]
        if threading.current_thread() is threading.main_thread():
            cmd.append("--pdeathsig")  # tied to the thread that forks: only safe from the main thread
        self._stderr = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                      env=env, close_fds=True)
        self.pid = self._proc.pid
        self._owner = os.getpid()  # a forked copy of this process must not stop our server
        self._visualizers: list = []
        _SERVERS.add(self)
        _install_exit_handlers()
        try:
            lines = self._read_urls(timeout_s)
        except BaseException:
            self.close()
            raise
        self.zmq_url = lines["zmq_url"]
        self.web_url = lines["web_url"]
        self.port = int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])

    def _read_urls(self, timeout_s: float) -> dict[str, str]:
        fd = self._proc.stdout.fileno()
        buf = b""
        deadline = time.monotonic() + timeout_s
        while buf.count(b"\n") < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerServerError(f"the meshcat server did not start within {timeout_s} s{self._errors()}")
            ready, _, _ = select.select([fd], [], [], min(remaining, 0.5))
            if ready:
                chunk = os.read(fd, 4096)
                if not chunk:
                    self._proc.wait(timeout=5)
                    raise ViewerServerError(
                        f"the meshcat server exited with code {self._proc.returncode}{self._errors()}")
                buf += chunk
        out = {}
        for line in buf.decode().splitlines():
            key, _, value = line.partition("=")
            out[key.strip()] = value.strip()
        if "zmq_url" not in out or "web_url" not in out:
            raise ViewerServerError(f"unexpected output of the meshcat server: {buf!r}{self._errors()}")
        return out

    def _errors(self) -> str:
        with contextlib.suppress(OSError, ValueError):
            self._stderr.seek(0)
            text = self._stderr.read().decode(errors="replace").strip()
            if text:
                return f":\n{text[-2000:]}"
        return ""

    @property
    def alive(self) -> bool:
        """Whether the server process is running."""
        return self._proc.poll() is None

    def visualizer(self) -> meshcat.Visualizer:
        """A new ``meshcat.Visualizer`` connected to this server (its requests time out after 30 s)."""
        mc = _meshcat()
        import zmq

        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
            vis = mc.Visualizer(zmq_url=self.zmq_url)
        sock = vis.window.zmq_socket
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, 30_000)
        sock.setsockopt(zmq.SNDTIMEO, 30_000)
        self._visualizers.append(vis)
        return vis

    def close(self, timeout_s: float = 5.0) -> None:
        """Stop the server (SIGTERM, then SIGKILL after ``timeout_s``) and close its clients' sockets.

        In a forked child of the process that started it, only forget it (the server is the parent's).
        """
        if os.getpid() != self._owner:
            _SERVERS.discard(self)
            return
        for vis in self._visualizers:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.close(linger=0)
        self._visualizers.clear()
        proc = self._proc
        with contextlib.suppress(OSError):
            proc.stdin.close()  # the child's pipe watch ends it too
        if proc.poll() is None:
            with contextlib.suppress(OSError):
                proc.terminate()
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        with contextlib.suppress(OSError):
            proc.stdout.close()
        with contextlib.suppress(OSError):
            self._stderr.close()
        _SERVERS.discard(self)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.alive else "stopped"
        return f"MeshcatServer(pid={self.pid}, web_url={getattr(self, 'web_url', None)!r}, {state})"


_SERVERS: set[MeshcatServer] = set()
_SHARED: dict[str, MeshcatServer] = {}
_HANDLERS = {"atexit": False, "sigterm": False}
_LOCK = threading.Lock()


def _close_all_servers() -> None:
    for server in list(_SERVERS):
        with contextlib.suppress(Exception):
            server.close()
    _SHARED.clear()


def _install_exit_handlers() -> None:
    """Install an atexit hook and a SIGTERM handler (main thread only) that stop the servers, then chain."""
    if not _HANDLERS["atexit"]:
        atexit.register(_close_all_servers)
        _HANDLERS["atexit"] = True
    if _HANDLERS["sigterm"] or threading.current_thread() is not threading.main_thread():
        return
    previous = signal.getsignal(signal.SIGTERM)

    def on_sigterm(signum, frame):
        _close_all_servers()
        if callable(previous):
            previous(signum, frame)
        elif previous == signal.SIG_IGN:
            return
        else:  # the default action: die of the signal, as without this handler
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)

    signal.signal(signal.SIGTERM, on_sigterm)
    _HANDLERS["sigterm"] = True


def start_viewer(*, open_browser: bool = False) -> tuple[meshcat.Visualizer, str]:
    """Start the package's meshcat server (or reuse the running one) and connect a visualizer to it.

    The server listens on 127.0.0.1 only, on free ports, and stops when this process exits (also on SIGTERM).

    Args:
        open_browser: open the viewer's URL in the default web browser.

    Returns:
        (visualizer, url): a ``meshcat.Visualizer`` and the URL to open in a browser.

    Raises:
        ViewerServerError: the server could not be started.
        ImportError: meshcat is not installed.
    """
    with _LOCK:
        server = _SHARED.get("server")
        if server is None or not server.alive:
            server = MeshcatServer()
            _SHARED["server"] = server
    vis = server.visualizer()
    if open_browser:
        import webbrowser

        webbrowser.open(server.web_url, new=2)
    return vis, server.web_url


def viewer_server() -> MeshcatServer | None:
    """The server started by :func:`start_viewer`, if any."""
    return _SHARED.get("server")


def stop_viewer() -> None:
    """Stop the server started by :func:`start_viewer` (it is stopped at exit anyway)."""
    server = _SHARED.pop("server", None)
    if server is not None:
        server.close()


# ---------------------------------------------------------------------------------------------------- uos view
def add_view_command(subparsers) -> argparse.ArgumentParser:
    """Register ``uos view LOG`` on an argparse subparsers object; its ``func`` returns an exit code."""
    p = subparsers.add_parser(
        "view", help="play a saved run (.npz log) in meshcat, or export it to a self-contained HTML file",
        description="Play a run saved by SimulationLog.save_npz in a local meshcat viewer (127.0.0.1 only), or "
                    "write it as an HTML file that plays offline (--html).")
    p.add_argument("log", help="the .npz log")
    p.add_argument("--robot", default=None,
                   help="bundled arm, URDF path or example-robot-data name (default: the log's meta['plant'], "
                        "else arai2dof)")
    p.add_argument("--passive", nargs="+", metavar="JOINT",
                   help="passive joints (default: the log's joints without a motor)")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed, times real time (default 1)")
    p.add_argument("--fps", type=float, default=DEFAULT_FPS, help=f"frames per simulated second (default "
                                                                  f"{DEFAULT_FPS:g})")
    p.add_argument("--html", metavar="OUT", help="write a self-contained HTML animation to OUT instead of serving")
    p.add_argument("--open", action="store_true", help="open the viewer in the default web browser")
    p.add_argument("--no-wait", action="store_true", help="play at once, without waiting for a browser")
    p.add_argument("--loop", action="store_true", help="replay until Ctrl-C (HTML: loop the animation)")
    p.set_defaults(func=_cmd_view)
    return p


def _robot_for_log(log: SimulationLog, name: str | None, passive: Sequence[str] | None) -> Robot:
    from ..model import load_robot

    source = name or log.meta.get("plant") or "arai2dof"
    urdf = log.meta.get("plant_urdf")
    if name is None and urdf and Path(urdf).is_file():
        from ..model import bundled_robots

        if source not in bundled_robots():  # a robot loaded from a file path: load that file again
            source = urdf
    if passive is None:
        passive = [j for j in log.joint_names if j not in set(log.active_joints)] or None
    return load_robot(source, passive=passive)


def _cmd_view(args) -> int:
    try:
        log = SimulationLog.load(args.log)
    except (OSError, KeyError, ValueError) as e:
        raise VisualizationError(f"cannot read the log {args.log!r}: {e}. Give a .npz written by "
                                 "SimulationLog.save_npz.") from e
    robot = _robot_for_log(log, args.robot, args.passive)
    if args.html:
        out = record_html(robot, log, args.html, rate=args.rate, fps=args.fps, loop=args.loop)
        print(f"wrote {out}")
        return 0
    _check_rate_fps(args.rate, args.fps)
    vis, url = start_viewer(open_browser=args.open)
    print(f"meshcat viewer: {url}")
    try:
        if not args.no_wait:
            print("waiting for a browser to open it (Ctrl-C to quit) ...")
        play(robot, log, rate=args.rate, fps=args.fps, viewer=vis, wait_for_browser=not args.no_wait)
        while args.loop:
            play(robot, log, rate=args.rate, fps=args.fps, viewer=vis, camera=False)
        print("done; the viewer stays up until Ctrl-C")
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        return 0
    finally:
        stop_viewer()
