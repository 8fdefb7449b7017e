"""Where meshcat's camera looks from: a view of every robot's whole workspace, and the scene's background.

Meshcat 0.3.2's orbit controls always look at the scene's origin, so the scene is framed by moving its content
(``/meshcat/uos``) to put the centre of the robots' workspaces at the origin, then placing the default camera.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import Robot
from .scene import ROOT, _ActorScene, _translation

__all__ = ["CAMERA_DIRECTION", "CAMERA_FOV_DEG", "default_camera", "set_camera"]

BACKGROUND_TOP_RGB = (0.98, 0.98, 0.98)
BACKGROUND_BOTTOM_RGB = (0.82, 0.83, 0.85)
"""Background gradient of the scene, top and bottom."""
CAMERA_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""
CAMERA_DIRECTION = (0.45, -1.0, 1.25)
"""Direction from the scene centre to the default camera (above, at an angle, from -y): normalised in use."""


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
