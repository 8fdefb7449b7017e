"""load_robot (model/loading.py): bundled arms, example-robot-data arms and user URDFs with their sidecars,
the overrides, and the typed errors of bad sources, names and specs."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import random_state, urdf_variant

import underactuated_os as uos


def test_table1_parameters(arai):
    assert arai.armature[0] == pytest.approx(0.24) and arai.armature[1] == 0.0
    assert arai.damping[0] == pytest.approx(2.2) and arai.damping[1] == 0.0
    assert arai.tip == "tip"
    np.testing.assert_allclose(arai.frame_position(np.zeros(2))[:2], [0.6, 0.0], atol=1e-15)


def test_overrides():
    r = uos.load_robot("arai2dof", armature={"joint2": 0.01}, damping={"joint1": 1.0, "joint2": 0.1},
                       passive=["joint1"], tip="link2")
    assert r.passive_joints == ("joint1",)
    np.testing.assert_allclose(r.damping, [1.0, 0.1])
    np.testing.assert_allclose(r.armature, [0.24, 0.01])
    assert r.tip == "link2"
    v = np.array([0.5, -2.0])
    t0 = uos.load_robot("arai2dof", damping={"joint1": 0.0}).terms(np.zeros(2), v)
    t1 = r.terms(np.zeros(2), v)
    np.testing.assert_allclose(t1.b - t0.b, [0.5 * 1.0, -2.0 * 0.1], atol=1e-14)


@pytest.mark.parametrize(
    "source,passive,nv",
    [("ur5", ["elbow_joint"], 6), ("panda", ["panda_joint4"], 7), ("planar3", None, 3), ("vertical2", None, 2),
     ("kinova", ["j2s6s200_joint_3"], 6)],
)
def test_load_and_consistent_terms(source, passive, nv):
    r = uos.load_robot(source, passive=passive)
    assert r.nv == nv
    rng = np.random.default_rng(5)
    q, v = random_state(r, rng)
    t = r.terms(q, v)
    np.testing.assert_allclose(t.M, t.M.T, atol=1e-12)
    assert np.linalg.eigvalsh(t.M).min() > 0
    # b = RNEA at zero acceleration + friction; M = derivative of RNEA in the acceleration
    np.testing.assert_allclose(t.b, r.inverse_dynamics(q, v, np.zeros(nv)), atol=1e-10)
    e = np.eye(nv)[0]
    np.testing.assert_allclose(r.inverse_dynamics(q, v, e) - t.b, t.M[:, 0], atol=1e-9)


def test_panda_fingers_locked(panda):
    r = panda
    assert "panda_finger_joint1" not in r.joint_names and r.nv == 7
    assert set(r.locked) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_vertical2_has_gravity(vertical2, arai):
    r = vertical2
    g = r.terms(np.array([0.3, 0.2]), np.zeros(2)).b
    assert np.abs(g).max() > 0.5  # gravity torque [N m] acts in the vertical plane
    h = arai.terms(np.array([0.3, 0.2]), np.zeros(2)).b
    np.testing.assert_allclose(h, 0.0, atol=1e-12)  # horizontal plane: no gravity torque


def test_unknown_robot_lists_valid_names():
    with pytest.raises(uos.RobotNotFound, match="arai2dof") as e:
        uos.load_robot("no_such_robot")
    assert "ur5" in str(e.value)


def test_unknown_passive_joint_lists_valid():
    with pytest.raises(uos.JointNotFound, match="joint1") as e:
        uos.load_robot("arai2dof", passive=["elbow"])
    assert e.value.valid == ["joint1", "joint2"]


def test_unknown_tip_frame():
    with pytest.raises(uos.FrameNotFound, match="Valid frames"):
        uos.load_robot("arai2dof", tip="hand")


def test_unknown_joint_in_overrides():
    with pytest.raises(uos.JointNotFound):
        uos.load_robot("arai2dof", damping={"jointX": 1.0})
    with pytest.raises(ValueError, match=">= 0"):
        uos.load_robot("arai2dof", armature={"joint1": -1.0})


def test_no_passive_or_no_active():
    with pytest.raises(uos.ActuationError, match="passive=") as e:
        uos.load_robot("ur5")
    assert "elbow_joint" in str(e.value)
    with pytest.raises(uos.ActuationError, match="active"):
        uos.load_robot("arai2dof", passive=["joint1", "joint2"])


def test_urdf_tree_error_reason_from_pinocchio(tmp_path):
    p = urdf_variant(tmp_path, '<child link="link2"/>', '<child link="nolink"/>')
    with pytest.raises(uos.URDFError, match="nolink"):
        uos.load_robot(p, passive=["joint2"])


def test_sidecar_beside_user_urdf(tmp_path):
    p = uos.write_planar_chain(tmp_path / "mine.urdf", 3, passive=["joint2"], armature={"joint1": 0.1},
                               damping={"joint3": 0.4})
    r = uos.load_robot(p)
    assert r.passive_joints == ("joint2",)
    np.testing.assert_allclose(r.armature, [0.1, 0, 0])
    np.testing.assert_allclose(r.damping, [0, 0, 0.4])  # damping read from the URDF's <dynamics>


@pytest.mark.parametrize("text,match", [
    ('passive = ["joint2"', "not valid TOML"),
    ('pasive = ["joint2"]', "unknown key"),
    ('passive = ["joint2"]\n[armature]\njoint1 = "big"', "not a number"),
    ('passive = ["elbow"]', "in 'passive' of"),
])
def test_bad_sidecar_spec_names_the_file(tmp_path, text, match):
    p = uos.write_planar_chain(tmp_path / "arm.urdf", 2)
    p.with_suffix(".toml").write_text(text + "\n")
    with pytest.raises((uos.SpecError, uos.JointNotFound), match=match) as e:
        uos.load_robot(p)
    assert "arm.toml" in str(e.value)


def test_sidecar_passive_as_a_string(tmp_path):
    p = uos.write_planar_chain(tmp_path / "arm.urdf", 2)
    p.with_suffix(".toml").write_text('passive = "joint2"\n')
    assert uos.load_robot(p).passive_joints == ("joint2",)


def test_missing_file_and_floating_base_refused():
    with pytest.raises(uos.RobotNotFound, match="no such file"):
        uos.load_robot("/nonexistent/arm.urdf")
    with pytest.raises(uos.RobotNotFound, match="Did you mean 'ur5'"):
        uos.load_robot("ur6")
    with pytest.raises(uos.UnsupportedJoint, match="floating-base"):
        uos.load_robot("solo12", passive=["FL_HFE"])


def test_a_joint_named_in_the_sidecar_can_still_be_locked():
    """planar3's sidecar gives joint1 a rotor inertia; locking joint1 drops that entry instead of refusing the
    load (the user's own armature/damping arguments stay strict)."""
    r = uos.load_robot("planar3", lock={"joint1": 0.3}, passive=["joint3"])
    assert r.joint_names == ("joint2", "joint3") and r.locked == {"joint1": 0.3}
    with pytest.raises(uos.JointNotFound):
        uos.load_robot("planar3", lock={"joint1": 0.3}, passive=["joint3"], armature={"joint1": 0.1})
