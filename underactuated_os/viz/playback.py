"""Live playback of a run (or several side by side) in a meshcat window, at a chosen speed against the wall clock.

The scene (:mod:`.scene`) is drawn once, then each display frame's placements are sent when the wall clock reaches
it; frames that fall behind are skipped. By default the viewer is the package's local server (:mod:`.server`),
whose page opens meshcat's controls and shows the simulated time (:mod:`.page`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import ViewerServerError
from ..model import Robot
from ..simulation.log import SimulationLog
from ..sizes import SizeLimits
from .camera import _frame_scene
from .page import CLOCK_PATH, clock_transform
from .scene import (
    DEFAULT_FPS,
    PASSIVE_RGBA,
    ROOT,
    Actor,
    _ActorScene,
    _as_actors,
    _draw_static,
    _prepare,
    _scaled,
    check_frames,
    check_rate_fps,
)
from .server import MeshcatServer, start_viewer, viewer_server

if TYPE_CHECKING:  # pragma: no cover
    import meshcat

__all__ = ["play"]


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
    limits: SizeLimits | None = None,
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
        limits: the most memory the frames and wall-clock time the playback may take (default 2 GB and a day;
            :data:`~underactuated_os.sizes.UNLIMITED` lifts them), see :func:`check_frames`.

    Returns:
        The visualizer used.

    Raises:
        VisualizationError: a log does not match its robot, or the path points are malformed.
        ResourceLimitError: too many frames (``fps``) or too long a playback (``rate``) for ``limits``.
        ViewerServerError: the local meshcat server could not be started or stopped answering.
        ImportError: meshcat is not installed.
    """
    check_rate_fps(rate, fps)
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    check_frames(actors, fps, rate, html=False, limits=limits)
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
        duration = max(float(s.frames.times[-1]) for s in scenes)
        clock = viewer[CLOCK_PATH]
        start = time.perf_counter()
        while True:
            sim = (time.perf_counter() - start) * rate
            k_all = int(np.floor(sim * fps + 1e-9))
            for i, s in enumerate(scenes):
                k = min(k_all, n_frames[i] - 1)
                if k != last[i]:
                    _send_frame(viewer, s, k, last[i])
                    last[i] = k
            clock.set_transform(clock_transform(min(k_all / fps, duration), duration))  # the page's time readout
            if all(last[i] == n_frames[i] - 1 for i in range(len(scenes))):
                break
            wake = start + (k_all + 1) / fps / rate
            time.sleep(max(0.0, wake - time.perf_counter()))
    except _zmq_again() as e:
        raise ViewerServerError("the meshcat server stopped answering during playback") from e
    return viewer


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
