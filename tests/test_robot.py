"""Robot loading, validation and the dynamics terms of eq. (1), checked against the paper's closed form."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import arai_b, arai_M, get_robot, random_state

import underactuated_os as uos


def test_arai_terms_match_closed_form_eq36(arai):
    rng = np.random.default_rng(1)
    for _ in range(200):
        q, v = random_state(arai, rng, speed=5.0)
        t = arai.terms(q, v)
        M, b = arai_M(q), arai_b(q, v)
        assert np.abs(t.M - M).max() <= 1e-10 * np.abs(M).max()
        assert np.abs(t.b - b).max() <= 1e-10 * max(np.abs(b).max(), 1.0)


def test_partitions(arai):
    t = arai.terms(np.array([0.2, 0.9]), np.array([0.3, -0.4]))
    np.testing.assert_array_equal(t.M_a, t.M[[0]])
    np.testing.assert_array_equal(t.M_p, t.M[[1]])
    np.testing.assert_array_equal(t.b_a, t.b[[0]])
    np.testing.assert_array_equal(t.b_p, t.b[[1]])
    assert arai.active_joints == ("joint1",) and arai.passive_joints == ("joint2",)
    np.testing.assert_array_equal(arai.active_idx, [0])
    np.testing.assert_array_equal(arai.passive_idx, [1])
    with pytest.raises(ValueError):
        t.M[0, 0] = 1.0  # read-only results


def test_table1_parameters(arai):
    assert arai.armature[0] == pytest.approx(0.24) and arai.armature[1] == 0.0
    assert arai.damping[0] == pytest.approx(2.2) and arai.damping[1] == 0.0
    assert arai.tip == "tip"
    np.testing.assert_allclose(arai.frame_position(np.zeros(2))[:2], [0.6, 0.0], atol=1e-15)


def test_frame_bias_is_derivative_of_Jv(any_robot):
    """Jdot v equals the central difference of J(q) v along v."""
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(5):
        q, v = random_state(any_robot, rng)
        bias = any_robot.frame_bias(q, v)
        Jp = any_robot.frame_jacobian(pin.integrate(any_robot.model, q, h * v))
        Jm = any_robot.frame_jacobian(pin.integrate(any_robot.model, q, -h * v))
        fd = (Jp - Jm) @ v / (2 * h)
        np.testing.assert_allclose(bias, fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_aba_inverts_terms(any_robot):
    """pin.aba with tau = M qdd + b (friction added as in terms) returns qdd."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v = random_state(any_robot, rng)
        qdd = rng.normal(size=any_robot.nv)
        t = any_robot.terms(q, v)
        tau = t.M @ qdd + t.b
        out = pin.aba(any_robot.model, any_robot.model.createData(), q, v, tau - any_robot.damping * v)
        np.testing.assert_allclose(out, qdd, atol=1e-9 * max(1.0, np.abs(qdd).max()))
        np.testing.assert_allclose(any_robot.forward_dynamics(q, v, tau), qdd, atol=1e-9)
        np.testing.assert_allclose(any_robot.inverse_dynamics(q, v, qdd), tau, atol=1e-9 * np.abs(tau).max())


def test_payload_adds_point_mass_at_tip(arai):
    heavy = uos.load_robot("arai2dof", payload=uos.Payload(0.5, frame="tip"))
    rng = np.random.default_rng(4)
    for _ in range(50):
        q, v = random_state(arai, rng)
        M = heavy.terms(q, v).M
        expected = arai_M(q, payload_kg=0.5)
        assert np.abs(M - expected).max() <= 1e-10 * np.abs(expected).max()
    assert arai.terms(q, v).M[1, 1] == pytest.approx(arai_M(q)[1, 1], rel=1e-12)  # the nominal model is untouched


def test_payload_full_inertia():
    inertia = np.diag([1e-3, 2e-3, 3e-3])
    r = uos.load_robot("arai2dof", payload=uos.Payload(0.2, frame="link2", com=(0.3, 0, 0), inertia=inertia))
    base = uos.load_robot("arai2dof")
    q = np.array([0.1, 0.5])
    dM = r.terms(q, np.zeros(2)).M - base.terms(q, np.zeros(2)).M
    # about z only Izz matters: a rigid body at the tip adds m J^T J + Izz [[1, 1], [1, 1]]
    c = np.cos(q[1])
    expected = 0.2 * 0.09 * np.array([[2 + 2 * c, 1 + c], [1 + c, 1]]) + 3e-3 * np.ones((2, 2))
    np.testing.assert_allclose(dM, expected, atol=1e-14)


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


def test_panda_fingers_locked():
    r = get_robot("panda")
    assert "panda_finger_joint1" not in r.joint_names and r.nv == 7
    assert set(r.locked) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_vertical2_has_gravity():
    r = get_robot("vertical2")
    g = r.terms(np.array([0.3, 0.2]), np.zeros(2)).b
    assert np.abs(g).max() > 0.5  # gravity torque [N m] acts in the vertical plane
    h = get_robot("arai2dof").terms(np.array([0.3, 0.2]), np.zeros(2)).b
    np.testing.assert_allclose(h, 0.0, atol=1e-12)  # horizontal plane: no gravity torque


def test_generated_chain(tmp_path):
    r = uos.planar_chain(8, passive=["joint4"], directory=tmp_path, lengths=0.1, masses=0.3)
    assert r.nv == 8 and r.passive_joints == ("joint4",)
    q = np.zeros(8)
    np.testing.assert_allclose(r.frame_position(q), [0.8, 0, 0], atol=1e-14)
    t = r.terms(q, np.zeros(8))
    # a stretched chain of uniform rods about joint 1: sum over rods of m (L^2/12 + d^2)
    d = 0.1 * (np.arange(8) + 0.5)
    assert t.M[0, 0] == pytest.approx(np.sum(0.3 * (0.01 / 12 + d**2)), rel=1e-12)


def test_continuous_joints_configuration():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_3"])
    assert r.nq > r.nv
    ang = np.linspace(-1, 1, r.nv)
    np.testing.assert_allclose(r.angles(r.configuration(ang)), ang, atol=1e-12)


# ----------------------------------------------------------------------------- bad input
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


def _write_variant(tmp_path, old, new, name="bad.urdf"):
    text = (uos.model.urdf_dir() / "arai2dof.urdf").read_text()
    assert old in text
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


def test_malformed_xml_reason(tmp_path):
    p = _write_variant(tmp_path, "</robot>", "")
    with pytest.raises(uos.URDFError, match="XML error"):
        uos.load_robot(p, passive=["joint2"])


def test_urdf_tree_error_reason_from_pinocchio(tmp_path):
    p = _write_variant(tmp_path, '<child link="link2"/>', '<child link="nolink"/>')
    with pytest.raises(uos.URDFError, match="nolink"):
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
    p = _write_variant(tmp_path, old, new)
    with pytest.raises(uos.NonPhysicalModel, match=match) as e:
        uos.load_robot(p, passive=["joint2"])
    assert e.value.link == "link2"


def test_floating_joint_refused(tmp_path):
    p = _write_variant(tmp_path, 'type="revolute"', 'type="floating"')
    with pytest.raises(uos.UnsupportedJoint, match="floating"):
        uos.load_robot(p, passive=["joint2"])


def test_bad_payload():
    with pytest.raises(ValueError, match="positive"):
        uos.load_robot("arai2dof", payload=uos.Payload(-0.5))
    with pytest.raises(uos.FrameNotFound):
        uos.load_robot("arai2dof", payload=uos.Payload(0.5, frame="nowhere"))


@pytest.mark.parametrize("q,v", [(np.zeros(3), np.zeros(2)), (np.zeros(2), np.zeros(1)),
                                 (np.array([np.nan, 0.0]), np.zeros(2)), (np.zeros(2), np.array([0.0, np.inf]))])
def test_bad_state_shapes(arai, q, v):
    with pytest.raises(ValueError, match="must"):
        arai.terms(q, v)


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
