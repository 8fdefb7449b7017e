"""Reading what the viewers send: meshcat commands decoded from an HTML page, a live scene or a command list, and
a synthetic log to draw. Import it after ``pytest.importorskip("umsgpack")``.
"""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import umsgpack

import underactuated_os as uos

ORANGE = 0xFF8C00  # visualization.PASSIVE_RGBA as an int


def synthetic_log(robot: uos.Robot, duration: float = 1.0, dt: float = 0.01) -> uos.SimulationLog:
    """A log that swings every joint by 0.3 rad, brakes on for the first fifth."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    angles = 0.4 + 0.3 * np.sin(np.pi * t / duration)[:, None] * np.ones(robot.nv)
    q = np.array([robot.configuration(a) for a in angles])
    n, r = len(t), robot.n_active
    return uos.SimulationLog(
        t=t, q=q, v=np.zeros((n, robot.nv)), tau=np.zeros((n, r)), p=np.zeros((n, 0)), x_des=np.zeros((n, 0)),
        xd_des=np.zeros((n, 0)), error=np.zeros((n, 0)), measure=np.full(n, np.nan), brake=t < duration / 5,
        mode=np.array(["operational"] * n), joint_names=list(robot.joint_names),
        active_joints=list(robot.active_joints), meta={"plant": robot.name},
    )


def decode_html(text: str) -> list[dict]:
    """The meshcat commands embedded in a page written by record_html."""
    m = re.search(r"var uosCommands = (\[.*?\]);", text, re.S)
    assert m, "no command array in the page"
    return [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(m.group(1))]


def unpack(commands: list[bytes]) -> list[dict]:
    return [umsgpack.unpackb(c) for c in commands]


def decode_server_scene(text: str) -> list[dict]:
    """The meshcat commands in the static HTML of a live server's scene."""
    return [umsgpack.unpackb(base64.b64decode(c)) for c in re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", text)]


def by_path(commands: list[dict], kind: str) -> dict[str, dict]:
    """The last command of a kind for each path."""
    return {c["path"]: c for c in commands if c["type"] == kind}


def object_colour(cmd: dict) -> int | None:
    mats = cmd["object"].get("materials") or []
    return mats[0]["color"] if mats else None


def matrix(cmd: dict) -> np.ndarray:
    return np.array(cmd["matrix"], dtype=float).reshape(4, 4).T  # meshcat sends column-major


def clips(commands: list[dict]) -> dict[str, dict]:
    anim = [c for c in commands if c["type"] == "set_animation"]
    assert len(anim) == 1
    return {a["path"]: {t["name"].lstrip("."): t for t in a["clip"]["tracks"]} for a in anim[0]["animations"]}


def frame_samples(log: uos.SimulationLog, fps: float) -> np.ndarray:
    t = log.t - log.t[0]
    times = np.arange(int(np.floor(t[-1] * fps + 1e-9)) + 1) / fps
    if t[-1] - times[-1] > 1e-9:
        times = np.append(times, t[-1])
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)
