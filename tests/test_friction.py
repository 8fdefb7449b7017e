"""The dry-friction model (model/friction.py): its levels and smooth form, where a robot gets it (URDF
``<dynamics friction>``, the sidecar, load_robot's arguments), the fingerprint and copies, Terms.b, uos info.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.exceptions import InvalidArgument, SpecError
from underactuated_os.model import DryFriction, urdf_dir


def test_bundled_arms_have_no_dry_friction_and_the_same_fingerprint_as_before():
    """Their URDFs say friction="0.0": no DryFriction, so b, the fingerprint and the simulation are unchanged."""
    for name in ("arai2dof", "planar3", "vertical2"):
        robot = uos.load_robot(name)
        assert robot.dry_friction is None
        q, v = robot.neutral(), np.linspace(0.3, -0.2, robot.nv)
        assert np.array_equal(robot.terms(q, v, dry_friction=True).b, robot.terms(q, v).b)
    # the fingerprint of arai2dof as main computed it (a robot without dry friction hashes as before)
    robot = uos.load_robot("arai2dof")
    assert robot.fingerprint() == robot.copy(dry_friction=None).fingerprint()


def test_sliding_level_and_smooth_torque_against_their_formulas():
    f = DryFriction.from_levels(3, coulomb=[0.1, 0.2, 0.0], static=[0.15, 0.2, 0.05], stribeck=[0.05, 0.0, 0.0],
                                smoothing=0.02)
    v = np.array([0.03, -0.5, 1e-3])
    level = np.array([0.1 + 0.05 * np.exp(-(0.03 / 0.05) ** 2), 0.2, 0.0])
    np.testing.assert_allclose(f.sliding_level(v), level, rtol=0, atol=1e-15)
    np.testing.assert_allclose(f.torque(v), level * np.tanh(v / 0.02), rtol=0, atol=1e-15)
    assert f.sliding_level(np.zeros(3))[0] == 0.15  # the breakaway level at rest with a Stribeck velocity
    assert np.all(f.torque(-v) == -f.torque(v))  # odd
    assert list(f.joints) == [0, 1, 2]
    assert DryFriction.from_levels(2).is_zero()


@pytest.mark.parametrize("kwargs", [dict(coulomb=0.2, static=0.1), dict(coulomb=-0.1), dict(coulomb=np.nan),
                                    dict(coulomb=0.1, smoothing=0.0), dict(coulomb=0.1, stribeck=-1.0)])
def test_bad_levels_are_refused_with_a_typed_error(kwargs):
    with pytest.raises(InvalidArgument):
        DryFriction.from_levels(2, **kwargs)


def _arm_copy(tmp_path, urdf_friction: str, sidecar: str):
    shutil.copy(urdf_dir() / "arai2dof.urdf", tmp_path / "arm.urdf")
    elbow = '<origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>'  # joint2's origin: give it a <dynamics friction>
    text = (tmp_path / "arm.urdf").read_text().replace(elbow, f'{elbow}<dynamics friction="{urdf_friction}"/>')
    (tmp_path / "arm.urdf").write_text(text)
    (tmp_path / "arm.toml").write_text('passive = ["joint2"]\ntip = "tip"\n' + sidecar)
    return tmp_path / "arm.urdf"


def test_urdf_friction_is_read_as_the_coulomb_level(tmp_path):
    path = _arm_copy(tmp_path, "0.16", "")
    robot = uos.load_robot(path)
    i = robot.joint_index("joint2")
    assert robot.model.friction[i] == 0.16  # Pinocchio's reading of <dynamics friction>
    assert robot.dry_friction.coulomb_N_m[i] == 0.16 and robot.dry_friction.static_N_m[i] == 0.16
    assert robot.dry_friction.coulomb_N_m[robot.joint_index("joint1")] == 0.0
    assert "dry friction" in robot.summary() and "0.16" in robot.summary()


def test_sidecar_tables_then_arguments_override(tmp_path):
    path = _arm_copy(tmp_path, "0.16", '[friction]\njoint1 = 0.3\n[static_friction]\njoint1 = 0.4\njoint2 = 0.2\n'
                                       '[stribeck_velocity]\njoint1 = 0.05\n[friction_smoothing]\njoint1 = 0.02\n')
    robot = uos.load_robot(path)
    f, i1, i2 = robot.dry_friction, robot.joint_index("joint1"), robot.joint_index("joint2")
    assert (f.coulomb_N_m[i1], f.static_N_m[i1], f.stribeck_rad_s[i1], f.smoothing_rad_s[i1]) == (0.3, 0.4, 0.05, 0.02)
    assert (f.coulomb_N_m[i2], f.static_N_m[i2]) == (0.16, 0.2)
    over = uos.load_robot(path, friction={"joint2": 0.1}, static_friction=0.5, stribeck_velocity={"joint2": 0.1})
    g = over.dry_friction
    assert (g.coulomb_N_m[i1], g.coulomb_N_m[i2]) == (0.3, 0.1)
    assert list(g.static_N_m) == [0.5, 0.5] and g.stribeck_rad_s[i2] == 0.1
    assert uos.load_robot(path, friction=0.0, static_friction=0.0).dry_friction is None  # every joint off
    whole = DryFriction.from_levels(2, coulomb=[0.01, 0.02])
    assert uos.load_robot(path, friction=whole).dry_friction == whole


def test_static_below_coulomb_and_bad_sidecar_values_are_refused(tmp_path):
    path = _arm_copy(tmp_path, "0.16", "")
    with pytest.raises(InvalidArgument, match="static_friction"):
        uos.load_robot(path, static_friction={"joint2": 0.1})
    with pytest.raises(InvalidArgument):
        uos.load_robot(path, friction={"joint2": -1.0})
    bad = _arm_copy(tmp_path, "0.0", '[static_friction]\njoint2 = "high"\n')
    with pytest.raises(SpecError, match="static_friction"):
        uos.load_robot(bad)
    bad = _arm_copy(tmp_path, "0.0", "gravity = [0.0, -9.81]\n")
    with pytest.raises(SpecError, match="gravity"):
        uos.load_robot(bad)


def test_fingerprint_copies_payload_and_perturbed_keep_the_friction(arai):
    f = DryFriction.from_levels(arai.nv, coulomb=[0.1, 0.12], static=[0.15, 0.12])
    robot = arai.copy(dry_friction=f)
    assert robot.fingerprint() != arai.fingerprint()
    assert robot.copy().fingerprint() == robot.fingerprint()
    assert robot.copy(dry_friction=f.with_levels(static_N_m=[0.2, 0.12])).fingerprint() != robot.fingerprint()
    assert robot.with_payload(uos.Payload(mass=0.1, frame="tip")).dry_friction == f
    assert robot.perturbed(mass_scale=1.1).dry_friction == f
    assert robot.perturbed(dry_friction=None).dry_friction is None
    with pytest.raises(InvalidArgument):
        arai.copy(dry_friction=DryFriction.from_levels(3, coulomb=0.1))


def test_terms_b_adds_the_smooth_model_only_when_asked(arai):
    f = DryFriction.from_levels(arai.nv, coulomb=[0.1, 0.12], static=[0.15, 0.12], stribeck=0.05, smoothing=0.01)
    robot = arai.copy(dry_friction=f)
    q, v = robot.configuration(np.array([0.2, 0.7])), np.array([0.004, -0.3])
    plain = robot.terms(q, v).b
    assert np.array_equal(plain, arai.terms(q, v).b)  # default: the rigid body with viscous friction
    np.testing.assert_allclose(robot.terms(q, v, dry_friction=True).b - plain, f.torque(v), rtol=0, atol=1e-12)
    # b is what RNEA at zero acceleration gives, plus the viscous and the smooth dry friction
    ref = robot.inverse_dynamics(q, v, np.zeros(2)) + f.torque(v)
    np.testing.assert_allclose(robot.terms(q, v, dry_friction=True).b, ref, rtol=0, atol=1e-12)


def test_uos_info_shows_dry_friction_and_gravity(tmp_path, capsys):
    path = _arm_copy(tmp_path, "0.16", "gravity = [0.0, -9.81, 0.0]\n")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "dry friction" in out and "0.16" in out and "gravity: [0.000, -9.810, 0.000]" in out
    assert main(["info", "arai2dof"]) == 0
    assert "dry friction: none" in capsys.readouterr().out
