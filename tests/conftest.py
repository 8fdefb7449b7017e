"""Shared fixtures: robots are loaded once per session."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos

# Robots with their passive joints, used across the test modules (ids are readable in pytest's output).
ROBOT_CASES = {
    "arai2dof": ("arai2dof", None),
    "planar3": ("planar3", None),
    "planar3_two_passive": ("planar3", ["joint2", "joint3"]),
    "vertical2": ("vertical2", None),
    "ur5": ("ur5", ["elbow_joint"]),
    "panda": ("panda", ["panda_joint4"]),
}

_cache: dict[str, uos.Robot] = {}


def get_robot(case: str) -> uos.Robot:
    if case not in _cache:
        source, passive = ROBOT_CASES[case]
        _cache[case] = uos.load_robot(source, passive=passive)
    return _cache[case]


@pytest.fixture(scope="session")
def arai() -> uos.Robot:
    return get_robot("arai2dof")


@pytest.fixture(scope="session", params=list(ROBOT_CASES), ids=list(ROBOT_CASES))
def any_robot(request) -> uos.Robot:
    return get_robot(request.param)


def edited_robot(tmp_path, source: str, joints: dict[str, dict], passive=None) -> uos.Robot:
    """A bundled arm with some joints changed, loaded from a copy of its URDF and sidecar in ``tmp_path``.

    ``joints`` maps a joint name to its new ``type`` and, optionally, ``axis`` ("x y z") and ``limits``
    ((lower, upper) [m or rad]).
    """
    import xml.etree.ElementTree as ET

    src = uos.load_robot(source)
    root = ET.parse(src.urdf_path).getroot()
    for j in root.iter("joint"):
        spec = joints.get(j.get("name"))
        if spec is None:
            continue
        j.set("type", spec["type"])
        if "axis" in spec:
            j.find("axis").set("xyz", spec["axis"])
        if "limits" in spec:
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit")
            lo, hi = spec["limits"]
            lim.attrib.update({"lower": str(lo), "upper": str(hi), "effort": "10", "velocity": "1"})
    path = tmp_path / f"{source}_edited.urdf"
    ET.ElementTree(root).write(path)
    path.with_suffix(".toml").write_text(src.urdf_path.with_suffix(".toml").read_text())
    return uos.load_robot(path, passive=passive)


SLIDE = {"joint3": {"type": "prismatic", "axis": "1 0 0", "limits": (-0.2, 0.2)}}
"""planar3's joint3 as a slide of +-0.2 m along link 3."""


def random_state(robot: uos.Robot, rng: np.random.Generator, speed: float = 2.0):
    q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
    v = rng.uniform(-speed, speed, robot.nv)
    return q, v


# The paper's closed-form 2-DOF model, eq. (36)-(38), with Table I's parameters.
L, M1, M2, JM, D1 = 0.3, 2.0, 1.0, 0.24, 2.2


def arai_M(q, payload_kg: float = 0.0):
    c = np.cos(q[1])
    M = np.array([
        [M1 * L**2 / 3 + 4 / 3 * M2 * L**2 + M2 * L**2 * c + JM, M2 * L**2 / 3 + M2 * L**2 * c / 2],
        [M2 * L**2 / 3 + M2 * L**2 * c / 2, M2 * L**2 / 3],
    ])
    if payload_kg:
        M = M + payload_kg * L**2 * np.array([[2 + 2 * c, 1 + c], [1 + c, 1]])
    return M


def arai_b(q, v):
    s = np.sin(q[1])
    return np.array([
        -M2 * L**2 * s * v[0] * v[1] - 0.5 * M2 * L**2 * s * v[1] ** 2 + D1 * v[0],
        0.5 * M2 * L**2 * s * v[0] ** 2,
    ])


def arai_xy(q):
    return L * np.array([np.cos(q[0]) + np.cos(q[0] + q[1]), np.sin(q[0]) + np.sin(q[0] + q[1])])


def arai_J(q):
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return L * np.array([[-s1 - s12, -s12], [c1 + c12, c12]])
