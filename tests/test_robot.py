"""Robot and Terms (model/robot.py): the dynamics terms of eq. (1) against the paper's closed form, their
partitions, frame kinematics, payloads, configurations and the checks of states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.closed_forms import arai_b, arai_M
from support.robots import random_state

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


def test_bad_payload():
    with pytest.raises(ValueError, match="positive"):
        uos.load_robot("arai2dof", payload=uos.Payload(-0.5))
    with pytest.raises(uos.FrameNotFound):
        uos.load_robot("arai2dof", payload=uos.Payload(0.5, frame="nowhere"))


def test_continuous_joints_configuration():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_3"])
    assert r.nq > r.nv
    ang = np.linspace(-1, 1, r.nv)
    np.testing.assert_allclose(r.angles(r.configuration(ang)), ang, atol=1e-12)


@pytest.mark.parametrize("q,v", [(np.zeros(3), np.zeros(2)), (np.zeros(2), np.zeros(1)),
                                 (np.array([np.nan, 0.0]), np.zeros(2)), (np.zeros(2), np.array([0.0, np.inf]))])
def test_bad_state_shapes(arai, q, v):
    with pytest.raises(ValueError, match="must"):
        arai.terms(q, v)


def test_unnormalized_continuous_configuration_refused():
    r = uos.load_robot("kinova", passive=["j2s6s200_joint_6"])
    with pytest.raises(ValueError, match="unit norm"):
        r.terms(np.zeros(r.nq), np.zeros(r.nv))


def test_fingerprint_tells_apart_what_the_dynamics_depend_on(tmp_path):
    """Copies share a fingerprint; a perturbed inertia, another unaligned joint axis, another tip placement, other
    effort limits or friction each change it (the compiled-plant cache and the campaign store are keyed on it)."""
    import xml.etree.ElementTree as ET

    base = uos.load_robot("arai2dof")
    assert base.copy().fingerprint() == base.fingerprint()
    assert base.perturbed(mass_scale=1.5).fingerprint() != base.fingerprint()
    assert base.copy(damping=base.damping * 2).fingerprint() != base.fingerprint()

    def variant(name, edit):
        root = ET.parse(base.urdf_path).getroot()
        edit(root)
        path = tmp_path / f"{name}.urdf"
        ET.ElementTree(root).write(path)
        return uos.load_robot(path, passive=["joint2"], tip="tip")

    def joint1(root):
        return next(j for j in root.iter("joint") if j.get("name") == "joint1")

    def axis(xyz):
        return lambda root: joint1(root).find("axis").set("xyz", xyz)

    a, b = variant("a", axis("0 0.6 0.8")), variant("b", axis("0 0.8 0.6"))
    assert not np.allclose(a.terms([0.3, 0.4], [0.0, 0.0]).M, b.terms([0.3, 0.4], [0.0, 0.0]).M)
    assert a.fingerprint() != b.fingerprint()

    def tip_at(x):
        def edit(root):
            tip_joint = next(j for j in root.iter("joint") if j.find("child").get("link") == "tip")
            tip_joint.find("origin").set("xyz", f"{x} 0 0")
        return edit

    assert variant("t1", tip_at(0.3)).fingerprint() != variant("t2", tip_at(0.5)).fingerprint()

    def effort(e):
        return lambda root: joint1(root).find("limit").set("effort", str(e))

    assert variant("e1", effort(100)).fingerprint() != variant("e2", effort(200)).fingerprint()
