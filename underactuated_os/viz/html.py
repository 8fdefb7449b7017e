"""A run as a self-contained HTML file: meshcat's viewer script and the scene's commands inline, no server.

The commands that draw the scene (:mod:`.scene`) are recorded in memory (a stand-in for meshcat's window) and
replayed by meshcat's viewer script, inlined in the page, with the animation (a meshcat ``Animation``) at the end.
The page opens from disk with no network. It plays in a loop by default, with meshcat's controls open on its
"Animations" panel, a time readout and a line on how to replay (:mod:`.page`).
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..io import atomic_path
from ..model import Robot
from ..simulation.log import SimulationLog
from ..sizes import SizeLimits
from ._lazy import INSTALL_HINT, import_meshcat
from .camera import _frame_scene
from .page import ANIMATIONS_SCRIPT, CLOCK_PATH, HTML_REPLAY_HELP, PAGE_SCRIPT, PAGE_STYLE, overlay_html
from .scene import (
    DEFAULT_FPS,
    PASSIVE_RGBA,
    ROOT,
    Actor,
    _ActorScene,
    _as_actors,
    _draw_static,
    _prepare,
    check_frames,
    check_rate_fps,
)

__all__ = ["record_experiment_html", "record_html", "scene_commands"]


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
    loop: bool = True,
    passive_rgba: Sequence[float] = PASSIVE_RGBA,
    limits: SizeLimits | None = None,
) -> list[bytes]:
    """The meshcat commands (msgpack-encoded, in order) that draw the scene and set its animation.

    The arguments are those of :func:`play`; ``loop`` (default) repeats the animation forever, ``loop=False``
    plays it once. The frames (``fps``) are checked against ``limits`` first
    (:func:`~underactuated_os.viz.scene.check_frames`). The animation also moves the clock node
    (:data:`~underactuated_os.viz.page.CLOCK_PATH`) that the page's time readout reads.
    """
    check_rate_fps(rate, fps)
    mc = import_meshcat()
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    check_frames(actors, fps, rate, html=True, limits=limits)
    scenes = [_prepare(a, fps, passive_rgba) for a in actors]
    window = _RecordingWindow()
    vis = mc.Visualizer(window=window)
    _frame_scene(vis, scenes, camera)
    for s in scenes:
        _draw_static(vis, s)
    vis.set_animation(_animation(vis, scenes, fps, rate), play=True, repetitions=float("inf") if loop else 1)
    return window.commands


def _animation(vis, scenes: list[_ActorScene], fps: float, rate: float):
    """A meshcat Animation of every actor: position/quaternion tracks, and visibility tracks for the markers."""
    mc = import_meshcat()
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
    # the clock: its x is the simulated time shown [s] (linear between the first and the last frame), y the duration
    duration = max(float(s.frames.times[-1]) for s in scenes)
    clock = AnimationTrack("position", "vector3", [0.0, duration * fps], [[0.0, duration, 0.0],
                                                                         [duration, duration, 0.0]])
    anim.clips[vis[CLOCK_PATH].path] = AnimationClip(tracks={"position": clock}, fps=fps * rate)
    return anim


def _viewer_js() -> str:
    mc = import_meshcat()
    js_path = Path(mc.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    try:
        js = js_path.read_text(encoding="utf-8")
    except OSError as e:
        raise ImportError(f"meshcat's viewer script {js_path} is missing ({e}); reinstall: {INSTALL_HINT}") from e
    return js.replace("</script", "<\\/script")


def _html_document(commands: list[bytes], title: str, legend: str, controls_open: bool) -> str:
    """A standalone page: meshcat's viewer script inline, then the commands replayed in order (no network), then
    the page's script (:data:`~underactuated_os.viz.page.PAGE_SCRIPT`: the controls opened, the time readout).
    """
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
{PAGE_STYLE}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{overlay_html(html.escape(title), HTML_REPLAY_HELP)}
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
</script>
<script>
{PAGE_SCRIPT}
{ANIMATIONS_SCRIPT}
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
    loop: bool = True,
    controls_open: bool = True,
    passive_rgba: Sequence[float] = PASSIVE_RGBA,
    limits: SizeLimits | None = None,
) -> Path:
    """Write a self-contained HTML file that plays the run in a browser, atomically.

    The page holds meshcat's viewer script (read from the installed meshcat package) and the scene's commands
    inline: it opens from disk with no network and no server. The animation starts on load and plays in a loop at
    ``rate`` times real time (``loop=False``: once); meshcat's controls are open on its "Animations" panel, which
    pauses, replays (reset, play) and scrubs it (time) and sets its speed (timeScale). A readout at the top left
    shows the simulated time, with a line on how to replay. No server is started: the commands are recorded in
    memory.

    Args:
        robot: the robot, or a list of :class:`Actor` / ``(robot, log[, offset])`` with ``log=None``.
        log: the run of ``robot``.
        path: the HTML file to write.
        rate, path_points, prefix, offset, frame, fps, passive_rgba: as in :func:`play`.
        title: the page's title (default: the log's ``meta["title"]`` or the robot's name).
        loop: repeat the animation forever (default); False: play it once.
        controls_open: show meshcat's control panel open on "Animations" (default; else collapsed).
        limits: the most memory and time the frames may need (default 2 GB and a day;
            :data:`~underactuated_os.sizes.UNLIMITED` lifts them), see
            :func:`~underactuated_os.viz.scene.check_frames`.

    Returns:
        The path written.

    Raises:
        VisualizationError: a log does not match its robot, or the path points are malformed.
        ResourceLimitError: too many frames (``fps``) for ``limits``.
        ImportError: meshcat is not installed.
    """
    actors = _as_actors(robot, log, prefix=prefix, offset=offset, path_points=path_points, frame=frame)
    commands = scene_commands(actors, None, rate=rate, fps=fps, loop=loop, passive_rgba=passive_rgba,
                              limits=limits)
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
