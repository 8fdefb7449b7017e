"""Desired paths the path tests share: a planar curve and a helix with exact derivatives, and one of each kind."""

from __future__ import annotations

import numpy as np

from underactuated_os.paths import ArcPath, CurvePath, LinePath
from underactuated_os.studies.paper.paths import path_paths


def _c(u):
    return np.array([0.3 + 0.1 * np.cos(u), 0.2 * np.sin(u) + 0.05 * u**2])


def curve(exact: bool = True):
    """A planar curve for u in [0, 2]; with its exact derivatives, or without (the path's own differences)."""
    if not exact:
        return CurvePath(_c, (0.0, 2.0))
    return CurvePath(_c, (0.0, 2.0), d1=lambda u: np.array([-0.1 * np.sin(u), 0.2 * np.cos(u) + 0.1 * u]),
                     d2=lambda u: np.array([-0.1 * np.cos(u), -0.2 * np.sin(u) + 0.1]),
                     d3=lambda u: np.array([0.1 * np.sin(u), -0.2 * np.cos(u)]))


def helix():
    """A helix of radius 0.3 m with a growing pitch, with its exact derivatives."""
    return CurvePath(lambda u: np.array([0.3 * np.cos(u), 0.3 * np.sin(u), 0.05 * u + 0.02 * u**2]), (0.0, 2.5),
                     d1=lambda u: np.array([-0.3 * np.sin(u), 0.3 * np.cos(u), 0.05 + 0.04 * u]),
                     d2=lambda u: np.array([-0.3 * np.cos(u), -0.3 * np.sin(u), 0.04]),
                     d3=lambda u: np.array([0.3 * np.sin(u), -0.3 * np.cos(u), 0.0]))


PATHS = {
    "line2d": LinePath([0.4, 0.0], [0.4, 0.3]),
    "line3d": LinePath([0.0, 0.0, 0.1], [0.3, 0.2, 0.4]),
    "arc_ccw": ArcPath([0.0, 0.0], 0.4, 0.0, 1.2),
    "arc_cw": ArcPath([0.1, 0.2], 0.3, 1.0, -2.0),
    "arc3d": ArcPath([0.0, 0.0, 0.2], 0.3, 0.5, 1.5, axis=[0.2, 0.1, 1.0]),
    "curve": curve(),
    "curve3d": helix(),
    "composite": path_paths()["composite"],
}
"""One path of each kind, planar and spatial, by name."""
