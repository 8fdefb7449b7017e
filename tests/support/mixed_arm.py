"""A 3-joint arm with a revolute, a prismatic and an unaligned revolute joint, inertias off their frames' axes
(the kernels' cases that the bundled arms, all revolute about frame axes, do not reach)."""

from __future__ import annotations

from pathlib import Path

import underactuated_os as uos

MIXED_URDF = """<robot name="mixed">
  <link name="world"/>
  <link name="l1"><inertial><origin xyz="0.1 0.02 0.0" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.002" izz="0.04"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0.0 0.05" rpy="0 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.15 0.01 -0.02" rpy="0.3 0 0.1"/><mass value="0.7"/>
    <inertia ixx="0.005" ixy="0.0005" ixz="0.0001" iyy="0.006" iyz="0" izz="0.004"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="world"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0" rpy="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="50" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.25 0.05 0" rpy="0 0.4 0"/>
    <axis xyz="0.3 0.5 0.8124"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.3 0 0.02"/></joint>
</robot>
"""


def mixed_arm(directory: Path, passive=("j3",)):
    """The arm written to ``directory/mixed.urdf`` and loaded (tip frame ``tip``)."""
    path = Path(directory) / "mixed.urdf"
    path.write_text(MIXED_URDF)
    return uos.load_robot(str(path), passive=list(passive), tip="tip")
