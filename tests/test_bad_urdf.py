"""Hostile URDFs and sidecars (model/validation.py, model/urdf.py, model/loading.py): every corruption gets a typed
error that names the element, its value and the fix, never a silent model (issue 15, items 1 and 7)."""

from __future__ import annotations

import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.robots import urdf_variant

import underactuated_os as uos

TEXT = (uos.model.urdf_dir() / "arai2dof.urdf").read_text()
SPEC = (uos.model.urdf_dir() / "arai2dof.toml").read_text()


@pytest.mark.parametrize("old,new,error,match", [
    # a NaN in an inertial origin used to give the link mass 0 ("Singular matrix" later)
    ('<origin xyz="0.15 0.0 0.0" rpy="0.0 0.0 0.0"/>\n      <mass value="1.0"/>',
     '<origin xyz="nan 0.0 0.0" rpy="0.0 0.0 0.0"/>\n      <mass value="1.0"/>', uos.URDFError, "link2"),
    ('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 0 0"/>', uos.URDFError, "zero length"),
    ('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 1"/>', uos.URDFError, "3 finite numbers"),
    ('<mass value="1.0"/>', '<mass value="1e308"/>', uos.NonPhysicalModel, "beyond"),
    ('<mass value="1.0"/>', '<mass value="nan"/>', uos.URDFError, "finite"),
    ('damping="2.2"', 'damping="-5"', uos.NonPhysicalModel, "negative"),
    ('lower="-6.283185307179586" upper="6.283185307179586"', 'lower="1.0" upper="-1.0"', uos.NonPhysicalModel,
     "lower limit 1 > upper limit -1"),
    ('effort="1000.0"', 'effort="-1"', uos.NonPhysicalModel, "effort"),
    ('<joint name="joint1" type="revolute">', '<joint name="joint1" type="hinge">', uos.URDFError, "hinge"),
    ('<cylinder radius="0.05" length="0.04"/>', '<cylinder radius="-0.05" length="0.04"/>', uos.URDFError,
     "negative"),
    ('<color rgba="0.2 0.2 0.25 1.0"/>', '<color rgba="0.2 inf 0.25 1.0"/>', uos.URDFError, "rgba"),
])
def test_corrupted_numbers_refused(tmp_path, old, new, error, match):
    p = urdf_variant(tmp_path, old, new)
    with pytest.raises(error, match=match) as e:
        uos.load_robot(p, passive=["joint2"])
    text = str(e.value)
    assert "Fix" in text or "Give" in text or "Write" in text or "Swap" in text or "Use" in text  # names the fix


def test_massless_passive_link_refused(tmp_path):
    """link2 without inertia: the passive joint moves nothing, M is singular (it used to load)."""
    start = TEXT.index("<inertial>", TEXT.index('<link name="link2">'))
    end = TEXT.index("</inertial>", start) + len("</inertial>")
    p = tmp_path / "massless.urdf"
    p.write_text(TEXT[:start] + TEXT[end:])
    with pytest.raises(uos.NonPhysicalModel, match="joint2") as e:
        uos.load_robot(p, passive=["joint2"])
    assert "moves no mass" in str(e.value) and e.value.link == "joint2"


@pytest.mark.parametrize("make_fixed", [["joint1", "joint2"], ["joint2"]])
def test_too_few_movable_joints(tmp_path, make_fixed):
    """An all-fixed robot or one movable joint: the message says so (it used to be 'Valid joints: .')."""
    text = TEXT
    for j in make_fixed:
        text = text.replace(f'<joint name="{j}" type="revolute">', f'<joint name="{j}" type="fixed">')
    p = tmp_path / "fixed.urdf"
    p.write_text(text)
    with pytest.raises(uos.ActuationError, match="at least two movable joints"):
        uos.load_robot(p, passive=["joint2"])


def test_single_link(tmp_path):
    p = tmp_path / "one.urdf"
    p.write_text('<robot name="one"><link name="base"/></robot>')
    with pytest.raises(uos.ActuationError, match="no movable joint"):
        uos.load_robot(p)


def test_joint_cycle(tmp_path):
    """link1 -> link2 -> link1: a closed chain, named as such (it used to say 'no body named link2')."""
    cyc = TEXT.replace("</robot>", '<joint name="back" type="revolute"><parent link="link2"/><child link="link1"/>'
                                   '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                                   "</robot>")
    p = tmp_path / "cycle.urdf"
    p.write_text(cyc)
    with pytest.raises(uos.URDFError, match="closed chain"):
        uos.load_robot(p, passive=["joint2"])


# ---------------------------------------------------------------------------------------------------- sidecars
def _with_spec(tmp_path, spec: str):
    p = tmp_path / "arm.urdf"
    p.write_text(TEXT)
    (tmp_path / "arm.toml").write_text(spec)
    return p


@pytest.mark.parametrize("spec,match", [
    ("passive = 5", "passive = 5 must be a joint name or a list"),
    ('passive = ["joint2"]\ntip = 3', "tip = 3 must be a string"),
    ('passive = ["joint2"]\nlock = 5', "lock = 5 must be a joint name or a list"),
    ('passive = ["joint2"]\nplane = "diagonal"', "plane = 'diagonal' must be one of"),
    ('passive = ["joint2"]\nlock = {joint1 = nan}', "lock.joint1 = nan must be a finite position"),
    ('passive = ["joint2"]\n[armature]\njoint1 = -0.1', "armature.joint1 = -0.1 must be a finite number >= 0"),
    ('passive = ["joint2"]\n[damping]\njoint1 = inf', "damping.joint1 = inf"),
    ('passive = ["joint2"]\ndescription = 1', "description = 1 must be a string"),
])
def test_bad_sidecar(tmp_path, spec, match):
    p = _with_spec(tmp_path, spec)
    with pytest.raises(uos.SpecError, match=re.escape(match)) as e:
        uos.load_robot(p)
    assert e.value.path.endswith("arm.toml")


def test_dangling_symlink_sidecar(tmp_path):
    """A sidecar that is a broken symbolic link used to be ignored silently."""
    p = tmp_path / "arm.urdf"
    p.write_text(TEXT)
    os.symlink(tmp_path / "gone.toml", tmp_path / "arm.toml")
    with pytest.raises(uos.SpecError, match="symbolic link"):
        uos.load_robot(p, passive=["joint2"])


def test_lock_argument_checked():
    with pytest.raises(uos.InvalidArgument, match=r"lock\['joint1'\]"):
        uos.load_robot("planar3", lock={"joint1": float("nan")})
    with pytest.raises(uos.InvalidArgumentType, match="lock"):
        uos.load_robot("planar3", lock=5)
    with pytest.raises(uos.InvalidArgumentType, match="passive"):
        uos.load_robot("arai2dof", passive=5)


# ---------------------------------------------------------------------------------------------------- properties
_NUMBERS = [(m.start(1), m.end(1)) for m in re.finditer(r'="(-?[0-9][0-9.e+-]*)"', TEXT)]
_NUMBERS += [(m.start(), m.end()) for m in re.finditer(r"-?\d+\.\d+(?:e[+-]?\d+)?", TEXT)
             if not any(a <= m.start() < b for a, b in _NUMBERS)]
_NUMBERS = [(a, b) for a, b in _NUMBERS if a > TEXT.index("<robot")]  # not the <?xml version='1.0'?>


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.sampled_from(sorted(set(_NUMBERS))), bad=st.sampled_from(["nan", "inf", "-inf", "NaN", "abc",
                                                                          "1e999", ""]))
def test_any_number_made_non_finite_is_refused(tmp_path, where, bad):
    """Any number of the URDF (inertials, origins, axes, limits, dynamics, geometry, colours) replaced by a
    non-number is refused with a typed error, never loaded."""
    a, b = where
    p = tmp_path / "h.urdf"
    p.write_text(TEXT[:a] + bad + TEXT[b:])
    with pytest.raises(uos.UnderactuatedError) as e:
        uos.load_robot(p, passive=["joint2"])
    assert isinstance(e.value, ValueError)  # a bad-input error (URDFError, NonPhysicalModel)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mass=st.floats(allow_nan=False, allow_infinity=False), ixx=st.floats(-1.0, 1.0), izz=st.floats(-1.0, 1.0))
def test_random_inertials_are_physical_or_refused(tmp_path, mass, ixx, izz):
    """A random (mass, ixx, izz) for link2 either loads a model whose inertia is physical, or is refused with
    NonPhysicalModel: the loader's verdict agrees with an independent check of the triangle inequality."""
    text = (TEXT.replace('<mass value="1.0"/>', f'<mass value="{mass!r}"/>')
            .replace('ixx="0.0001125"', f'ixx="{ixx!r}"').replace('iyy="0.0075" iyz="0.0" izz="0.0075"',
                                                                  f'iyy="0.0075" iyz="0.0" izz="{izz!r}"'))
    p = tmp_path / "m.urdf"
    p.write_text(text)
    moments = sorted([ixx, 0.0075, izz])
    physical = (0 < mass <= 1e6 and moments[0] >= 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9) - 1e-15)
    if physical:
        r = uos.load_robot(p, passive=["joint2"])
        assert r.model.inertias[2].mass == pytest.approx(mass)
        assert np.all(np.linalg.eigvalsh(r.terms(r.neutral(), np.zeros(2)).M) > 0)
    else:
        with pytest.raises((uos.NonPhysicalModel, uos.URDFError)):
            uos.load_robot(p, passive=["joint2"])


def test_parser_reason_without_cpp_locations(tmp_path):
    """What only Pinocchio's URDF parser catches (a revolute joint without <limit>) comes with its reason, not its
    C++ source locations."""
    p = urdf_variant(tmp_path, '<limit effort="1000.0" velocity="100.0" lower="-6.283185307179586" '
                               'upper="6.283185307179586"/>', "")
    with pytest.raises(uos.URDFError, match="does not specify limits") as e:
        uos.load_robot(p, passive=["joint2"])
    assert "at line" not in str(e.value) and ".cpp" not in str(e.value)
