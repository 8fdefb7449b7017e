"""Batched maps on any arm: posture_batch's kinematics, Jacobians and M against Pinocchio, and singularity_map /
SetPool on stacked coordinates equal to the per-point measures (an independent SVD-based evaluation) to 1e-9."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.mixed_arm import mixed_arm

import underactuated_os as uos
from underactuated_os import posture_batch
from underactuated_os.advisor import SetPool
from underactuated_os.singularity import singularity_measures
from underactuated_os.studies.arms import arm_coordinates


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    return mixed_arm(tmp_path_factory.mktemp("urdf"))


def _arms(mixed):
    return [uos.load_robot("ur5", passive=["wrist_3_joint"]), uos.load_robot("panda", passive=["panda_joint2",
                                                                                              "panda_joint5"]),
            uos.load_robot("kinova", passive=["j2s6s200_joint_6"]), uos.load_robot("planar3", passive=["joint2"]),
            mixed]


def test_batch_equals_pinocchio(mixed):
    """Frame positions and world-axes Jacobians (pin.computeFrameJacobian) and M (pin.crba, armature) at random
    configurations, to 1e-12; continuous (unbounded) joints enter by their angle."""
    rng = np.random.default_rng(1)
    for r in _arms(mixed):
        assert posture_batch.supports(r)
        angles = rng.uniform(-1.0, 1.0, (7, r.nv))
        batch = posture_batch.PostureBatch(r, angles)
        pos, J = batch.point_jacobian(r.frame_id(r.tip))
        M = batch.mass_matrix()
        M_p = batch.mass_matrix(r.passive_idx)
        data = r.model.createData()
        for k, a in enumerate(angles):
            q = r.configuration(a)
            J_ref = pin.computeFrameJacobian(r.model, data, q, r.frame_id(r.tip), pin.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(pos[k], r.frame_position(q), rtol=0, atol=1e-12, err_msg=r.name)
            np.testing.assert_allclose(J[k], J_ref, rtol=0, atol=1e-12, err_msg=r.name)
            M_ref = r.terms(q, np.zeros(r.nv)).M
            np.testing.assert_allclose(M[k], M_ref, rtol=0, atol=1e-12 * np.abs(M_ref).max(), err_msg=r.name)
            np.testing.assert_allclose(M_p[k], M_ref[r.passive_idx], rtol=0, atol=1e-12 * np.abs(M_ref).max())


def _per_point(robot, coords, active, grid, q_fixed, signed):
    rows = coords.index(active)
    names = list(grid)
    out = np.empty(tuple(len(v) for v in grid.values()))
    zero = np.zeros(robot.nv)
    for ij in np.ndindex(out.shape):
        a = np.array(q_fixed, dtype=float)
        for n, k in zip(names, ij, strict=True):
            a[robot.joint_index(n)] = grid[n][k]
        q = robot.configuration(a)
        J_x = coords.evaluate(q, zero).jacobian[rows]
        M_p = robot.terms(q, zero).M_p
        mu = singularity_measures(J_x, M_p)[1]
        out[ij] = mu * np.sign(np.linalg.det(np.vstack((J_x / np.linalg.norm(J_x, axis=1)[:, None],
                                                       M_p / np.linalg.norm(M_p, axis=1)[:, None])))) if signed else mu
    return out


@pytest.mark.parametrize("joints", [(1, 2), (0, 3)])
def test_ur5_stacked_map_equals_per_point_measures(joints):
    """ur5, tip x, y, z and two wrist angles (a Stack): the batched map equals the per-point coupling measure
    (SVD of the null-space coupling) to 1e-9, signed and unsigned, on a grid that crosses singular postures."""
    r = uos.load_robot("ur5", passive=["wrist_3_joint"])
    c = arm_coordinates(r)
    active = list(c.names[: r.n_active])
    q_fixed = np.array([0.1, -1.0, 1.2, -0.5, 0.7, 0.3])
    grid = {r.joint_names[joints[0]]: np.linspace(-np.pi, np.pi, 9), r.joint_names[joints[1]]: np.linspace(-3, 3, 7)}
    for signed in (False, True):
        fast = uos.singularity_map(r, c, active, grid, q_fixed=q_fixed, signed=signed)
        ref = _per_point(r, c, active, grid, q_fixed, signed)
        assert fast.shape == (9, 7)
        np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-9)
    assert np.ptp(fast) > 0.01  # the map is not flat


def test_map_with_polar_and_joint_stack_on_mixed_arm(mixed):
    """A stack of polar and Cartesian-free joint coordinates on prismatic / unaligned joints; points with the
    frame on the first axis (polar undefined) give 0 as in the per-point loop."""
    c = uos.Stack(uos.Polar(mixed), uos.JointCoordinates(mixed, ["j2"]))
    active = ["phi", "j2"]
    grid = {"j2": np.linspace(-0.5, 0.5, 5), "j3": np.linspace(-2.5, 2.5, 6)}
    fast = uos.singularity_map(mixed, c, active, grid)
    rows = c.index(active)
    zero = np.zeros(3)
    for i, a2 in enumerate(grid["j2"]):
        for j, a3 in enumerate(grid["j3"]):
            q = np.array([0.0, a2, a3])
            J_x = c.evaluate(q, zero).jacobian[rows]
            assert fast[i, j] == pytest.approx(singularity_measures(J_x, mixed.terms(q, zero).M_p)[1], abs=1e-9)


def test_set_pool_batched_equals_per_posture():
    """SetPool.evaluate's batched rows (tip Jacobian, polar rows, M_p) equal one kinematics pass per posture."""
    r = uos.load_robot("ur5", passive=["wrist_3_joint"])
    pool = SetPool(r)
    angles = np.random.default_rng(2).uniform(-2, 2, (6, r.nv))
    J, Mp = pool.evaluate(angles)
    zero = np.zeros(r.nv)
    for k, a in enumerate(angles):
        q = r.configuration(a)
        data = r.update_kinematics(q, zero)
        np.testing.assert_allclose(J[k, :3], pool.cartesian.read(data, q, zero)[1], rtol=0, atol=1e-12)
        if pool.polar is not None:
            np.testing.assert_allclose(J[k, 3:5], pool.polar.read(data, q, zero)[1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(J[k, 5:], np.eye(r.nv), rtol=0, atol=0)
        np.testing.assert_allclose(Mp[k], r.terms(q, zero).M_p, rtol=0, atol=1e-12)


def test_unsupported_joint_is_refused_by_the_batch():
    """A robot with a free-flyer-like joint is not supported; the check is by joint kind."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")

    class _R:
        name = "ball"

    _R.model = model
    assert not posture_batch.supports(_R)
    with pytest.raises(ValueError, match="one-degree-of-freedom"):
        posture_batch.PostureBatch(_R, np.zeros((1, 3)))
