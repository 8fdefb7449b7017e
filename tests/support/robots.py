"""The test suite's robots: the cases by name (loaded once per session and shared with the fixtures of
``conftest.py``), random states, and arms edited from a bundled URDF in a temporary directory.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

import underactuated_os as uos

# A block sliding on a prismatic joint, carrying a wheel (the stick-slip tests' block on a slope)
BLOCK_URDF = """<robot name="block">
  <link name="world"/>
  <link name="block"><inertial><origin xyz="0 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wheel"><inertial><origin xyz="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.002" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="slide" type="prismatic"><parent link="world"/><child link="block"/><axis xyz="1 0 0"/>
    <limit effort="100" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="spin" type="revolute"><parent link="block"/><child link="wheel"/><axis xyz="1 0 0"/>
    <limit effort="100" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="wheel"/><child link="tip"/><origin xyz="0 0.1 0"/></joint>
</robot>
"""
SLIDING_MASS = 2.5  # block + wheel [kg]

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
_loaded: dict[tuple, uos.Robot] = {}


def get_robot(case: str) -> uos.Robot:
    """The robot of a case of :data:`ROBOT_CASES`, loaded on first use and shared afterwards."""
    if case not in _cache:
        source, passive = ROBOT_CASES[case]
        _cache[case] = uos.load_robot(source, passive=passive)
    return _cache[case]


def load_cached(source: str, passive) -> uos.Robot:
    """``load_robot(source, passive=list(passive))``, loaded once per (source, passive joints)."""
    key = (source, tuple(passive))
    if key not in _loaded:
        _loaded[key] = uos.load_robot(source, passive=list(passive))
    return _loaded[key]


def random_state(robot: uos.Robot, rng: np.random.Generator, speed: float = 2.0):
    """A configuration of uniform angles in [-pi, pi) [rad] and joint speeds in [-speed, speed) [rad/s]."""
    q = robot.configuration(rng.uniform(-np.pi, np.pi, robot.nv))
    v = rng.uniform(-speed, speed, robot.nv)
    return q, v


def edited_robot(tmp_path, source: str, joints: dict[str, dict], passive=None) -> uos.Robot:
    """A bundled arm with some joints changed, loaded from a copy of its URDF and sidecar in ``tmp_path``.

    ``joints`` maps a joint name to its new ``type`` and, optionally, ``axis`` ("x y z") and ``limits``
    ((lower, upper) [m or rad]).
    """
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


def urdf_variant(tmp_path, old: str, new: str, name: str = "bad.urdf"):
    """A copy of the bundled arai2dof URDF in ``tmp_path`` with the first ``old`` replaced by ``new``."""
    text = (uos.model.urdf_dir() / "arai2dof.urdf").read_text()
    assert old in text
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p
