"""The physical checks of a URDF before Pinocchio reads it (model/validation.py): XML, inertials, joint types."""

from __future__ import annotations

import pytest
from support.robots import urdf_variant

import underactuated_os as uos


def test_malformed_xml_reason(tmp_path):
    p = urdf_variant(tmp_path, "</robot>", "")
    with pytest.raises(uos.URDFError, match="XML error"):
        uos.load_robot(p, passive=["joint2"])


@pytest.mark.parametrize(
    "old,new,match",
    [
        ('<mass value="1.0"/>', '<mass value="-1.0"/>', "mass"),
        ('<mass value="1.0"/>', '<mass value="0.0"/>', "mass 0"),
        ('ixx="0.0001125"', 'ixx="-0.5"', "not positive"),
        ('ixx="0.0001125"', 'ixx="0.1"', "triangle"),
    ],
)
def test_non_physical_inertials(tmp_path, old, new, match):
    p = urdf_variant(tmp_path, old, new)
    with pytest.raises(uos.NonPhysicalModel, match=match) as e:
        uos.load_robot(p, passive=["joint2"])
    assert e.value.link == "link2"


def test_floating_joint_refused(tmp_path):
    p = urdf_variant(tmp_path, 'type="revolute"', 'type="floating"')
    with pytest.raises(uos.UnsupportedJoint, match="floating"):
        uos.load_robot(p, passive=["joint2"])
