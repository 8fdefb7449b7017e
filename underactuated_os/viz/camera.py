"""Where meshcat's camera looks from, the scene's background and its floor grid.

Meshcat 0.3.2's orbit controls always look at the scene's origin, so the scene is framed by moving its content
(``/meshcat/uos``) to put the centre of what is shown at the origin, then placing the default camera.
:func:`default_camera` frames every robot's whole reachable sphere; :func:`run_camera` (what :func:`play` and
:func:`record_html` use) frames the space the arms actually sweep in their runs, so the arm fills the picture.
Meshcat's floor grid (20 m wide) is shrunk to that space, so that no grid line runs to the horizon.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import Robot
from .scene import PASSIVE_RGBA, ROOT, _ActorScene, _as_actors, _prepare, _translation

__all__ = ["CAMERA_DIRECTION", "CAMERA_FOV_DEG", "SIDE_CAMERA_DIRECTION", "default_camera", "run_camera",
           "scene_camera", "set_camera"]

BACKGROUND_TOP_RGB = (0.98, 0.98, 0.98)
BACKGROUND_BOTTOM_RGB = (0.82, 0.83, 0.85)
"""Background gradient of the scene, top and bottom."""
CAMERA_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""
CAMERA_DIRECTION = (0.45, -1.0, 1.25)
"""Direction from the scene centre to the default camera (above, at an angle, from -y): normalised in use."""
SIDE_CAMERA_DIRECTION = (0.35, -1.0, 0.45)
"""Direction to the camera for a motion mostly in a vertical plane (low, from -y): normalised in use."""
PANEL_FRACTION = 0.3
"""How far right of the framed centre the camera looks, as a fraction of the half width of a 4:3 picture (the
control panel covers about the right 30 % of an 800 px wide page)."""
GRID_SIZE_M = 20.0
"""Width of meshcat's floor grid before it is scaled [m]."""
_SAMPLES = 200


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


def _swept_points(robot: Robot, q: np.ndarray, offset) -> np.ndarray:
    """Every frame origin of ``robot`` at (up to :data:`_SAMPLES`) configurations of ``q``, offset [m], (k, 3)."""
    import pinocchio as pin

    q = np.asarray(q, dtype=float).reshape(-1, robot.nq)
    q = q[np.unique(np.linspace(0, len(q) - 1, min(len(q), _SAMPLES)).round().astype(int))]
    model, data = robot.model, robot.model.createData()
    out = []
    for qi in q:
        pin.framesForwardKinematics(model, data, qi)
        out.extend(f.translation for f in data.oMf)
    return np.asarray(out) + np.asarray(offset, dtype=float).reshape(1, 3)


def run_camera(robots: Sequence[Robot] | Robot, qs: Sequence[np.ndarray] | np.ndarray,
               offsets: Sequence[Sequence[float]] | None = None, extra_points: Sequence[np.ndarray] = ()
               ) -> tuple[np.ndarray, np.ndarray, float]:
    """A camera that frames the space the robots sweep in their runs (what :func:`play` and :func:`record_html` use).

    The points framed are every frame origin of each robot (its links, joints and tip) at up to 200 of its logged
    configurations, plus ``extra_points`` (a desired path, a trace) [m]; the camera looks at the centre of their
    bounding box from :data:`CAMERA_DIRECTION` (:data:`SIDE_CAMERA_DIRECTION` when the box is taller than half its
    width: a motion in a vertical plane), far enough for the box's bounding sphere (at least 5 cm in radius) to fit
    in the vertical field of view with a 15 % margin. The camera looks a little to the right of that centre
    (:data:`PANEL_FRACTION` of a 4:3 picture's width) so that the robots are drawn clear of meshcat's control panel,
    which the pages open on the right.

    Args:
        robots: a robot or several.
        qs: each robot's configurations [rad], shape (N, nq) each (a single array for a single robot).
        offsets: the base position of each robot in the scene [m] (default: all at the origin).
        extra_points: more points to keep in view [m], each of shape (M, 3), in the frame of the offsets.

    Returns:
        (centre, position, radius): the point looked at (put at the scene's origin) and the camera position [m],
        shape (3,) each, and the radius of the sphere framed [m].
    """
    robots = [robots] if isinstance(robots, Robot) else list(robots)
    qs = [qs] if len(robots) == 1 and not isinstance(qs, list | tuple) else list(qs)
    offs = np.zeros((len(robots), 3)) if offsets is None else np.asarray(offsets, dtype=float).reshape(-1, 3)
    pts = [_swept_points(r, q, o) for r, q, o in zip(robots, qs, offs, strict=True)]
    pts += [np.asarray(p, dtype=float).reshape(-1, 3) for p in extra_points if p is not None and len(p)]
    allp = np.vstack(pts)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(allp - centre, axis=1).max()), 0.05)
    extent = hi - lo
    vertical = extent[2] > 0.5 * max(extent[0], extent[1])
    direction = np.asarray(SIDE_CAMERA_DIRECTION if vertical else CAMERA_DIRECTION, dtype=float)
    direction /= np.linalg.norm(direction)
    distance = 1.15 * radius / np.sin(np.radians(CAMERA_FOV_DEG) / 2)
    right = np.cross(-direction, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    half_width = distance * np.tan(np.radians(CAMERA_FOV_DEG) / 2) * 4 / 3
    look = centre + right * PANEL_FRACTION * half_width
    return look, look + distance * direction, radius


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


def scenes_camera(scenes: list[_ActorScene]) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`run_camera` of prepared scenes: their robots, logs, offsets, traces and desired paths."""
    extra = []
    for s in scenes:
        off = np.asarray(s.actor.offset, dtype=float)
        extra += [s.trace + off] + ([s.path + off] if s.path is not None else [])
    return run_camera([s.actor.robot for s in scenes], [np.asarray(s.actor.log.q) for s in scenes],
                      [s.actor.offset for s in scenes], extra)


def scene_camera(robot, log=None, *, fps: float = 30.0, **actor_kwargs) -> tuple[np.ndarray, np.ndarray, float]:
    """Where :func:`play` and :func:`record_html` put the camera for these arguments (the same ``robot``, ``log``,
    ``path_points``, ``prefix``, ``offset``, ``frame``): ``(centre, position, radius)`` of :func:`run_camera`.

    The scene's content is shifted by ``-centre`` and the camera put at ``position - centre`` [m].
    """
    actors = _as_actors(robot, log, **actor_kwargs)
    return scenes_camera([_prepare(a, fps, PASSIVE_RGBA) for a in actors])


def _frame_scene(vis, scenes: list[_ActorScene], camera: bool) -> None:
    """Background, and with ``camera``: the content centred on the origin, the camera on it, the grid under it."""
    _set_background(vis)
    if not camera:
        return
    centre, position, radius = scenes_camera(scenes)
    vis[ROOT].set_transform(_translation(-centre))
    set_camera(vis, position - centre)
    _fit_grid(vis, centre, radius)
    vis["/Axes"].set_property("visible", False)  # meshcat's axes would stand at the framed centre, not at a base


def _fit_grid(vis, centre: np.ndarray, radius: float) -> None:
    """Meshcat's floor grid shrunk to 3 radii wide, on the floor (z = 0 of the robots' world) under the centre."""
    T = np.diag([1.0, 1.0, 1.0, 1.0])
    T[:3, :3] *= 3.0 * radius / GRID_SIZE_M
    T[2, 3] = -float(centre[2])
    vis["/Grid"].set_transform(T)


def _set_background(vis) -> None:
    """A light grey gradient (meshcat's default is blue), on which the colours of the scene read well."""
    vis["/Background"].set_property("top_color", list(BACKGROUND_TOP_RGB))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM_RGB))
