"""simulate(..., disturbance=Wrench(frame, force_N, torque_N_m, t_start_s, t_end_s)): a wrench at a frame, against
an independent RK4 on pin.aba with J^T w added to the torque, against MuJoCo's own wrench mappings (mj_applyFT and
xfrc_applied), and its typed errors.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.controllers import cartesian_controller
from support.reference_rk4 import aba_rk4_period

import underactuated_os as uos
from underactuated_os.exceptions import FrameNotFound, InvalidArgument, InvalidArgumentType


def _jacobian(robot, q, frame):
    """The frame's Jacobian at its origin in world-aligned axes, from a fresh Pinocchio data (not the robot's)."""
    data = robot.model.createData()
    return pin.computeFrameJacobian(robot.model, data, q, robot.model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED)


def test_a_windowed_wrench_is_j_transpose_w_on_pin_aba(vertical2):
    """Each period equals RK4 on ABA with u = [tau; 0] + J(q_k)^T w while the period starts in the window."""
    push = uos.Wrench("tip", force_N=[1.5, 0.0, -2.0], torque_N_m=[0.0, 0.3, 0.0], t_start_s=0.02, t_end_s=0.06)
    dt, m = 0.002, 4
    log = uos.simulate(vertical2, cartesian_controller(vertical2, ["x"]), vertical2.configuration(np.array([0.3, 0.8])),
                       None, 0.1, dt, reference=uos.Step([0.32]), substeps=m, disturbance=push)
    pushed = 0
    for k in range(len(log.t) - 1):
        on = 0.02 <= log.t[k] < 0.06
        pushed += on
        w = np.array([1.5, 0.0, -2.0, 0.0, 0.3, 0.0]) if on else np.zeros(6)
        u = vertical2.actuate(log.tau[k]) + _jacobian(vertical2, log.q[k], vertical2.tip).T @ w
        q1, v1 = aba_rk4_period(vertical2, log.q[k], log.v[k], u, dt / m, m)
        np.testing.assert_allclose(log.q[k + 1], q1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(log.v[k + 1], v1, rtol=0, atol=1e-11)
    assert pushed == 20  # the periods starting at 0.020, 0.022, ..., 0.058 s


def test_wrench_forms_agree_and_the_push_moves_the_arm(arai, q_start):
    ctrl = cartesian_controller(arai, ["y"])
    ref = uos.Step([0.05])

    def run(d):
        return uos.simulate(arai, ctrl, q_start, None, 0.1, reference=ref, disturbance=d)
    base = run(None)
    w = uos.Wrench("tip", force_N=[0.0, 2.0, 0.0], torque_N_m=[0.0, 0.0, 0.1], t_start_s=0.01, t_end_s=0.05)
    fixed = run(w)
    assert np.abs(fixed.q - base.q).max() > 1e-4
    # a callable returning the wrench (None outside its window), the wrench split in two, and wrench_at in its window
    by_f = run(lambda t, q, v: w if 0.01 <= t < 0.05 else None)
    split = run([uos.Wrench("tip", force_N=[0.0, 2.0, 0.0], t_start_s=0.01, t_end_s=0.05),
                 uos.Wrench("tip", torque_N_m=[0.0, 0.0, 0.1], t_start_s=0.01, t_end_s=0.05)])
    at = uos.wrench_at(arai, "tip", [0.0, 2.0, 0.0, 0.0, 0.0, 0.1])
    windowed = run(lambda t, q, v: at(t, q, v) if 0.01 <= t < 0.05 else np.zeros(2))
    for other in (by_f, split, windowed):
        np.testing.assert_allclose(other.q, fixed.q, rtol=0, atol=1e-13)
    # a wrench whose window starts after the run is no disturbance at all
    late = run(uos.Wrench("tip", force_N=[0.0, 50.0, 0.0], t_start_s=1.0))
    np.testing.assert_allclose(late.q, base.q, rtol=0, atol=1e-13)


@pytest.fixture(scope="module")
def mj():
    return pytest.importorskip("mujoco")


def test_mujoco_maps_the_same_wrench(mj, ur5):
    """At random states of a 6-joint arm: J^T w equals MuJoCo's mj_applyFT at the frame's origin, and the
    acceleration with it as qfrc_applied equals MuJoCo's with the wrench as xfrc_applied (moved to the body's COM).
    """
    from underactuated_os.engines.mujoco import build_mujoco_model

    model, jmap = build_mujoco_model(ur5)
    data = mj.MjData(model)
    frame = "forearm_link"  # its COM is off the link origin: the move of the moment to the COM matters
    body = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, frame)
    assert body >= 0
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = ur5.configuration(rng.uniform(-2.0, 2.0, ur5.nv))
        v = rng.uniform(-1.0, 1.0, ur5.nv)
        w = uos.Wrench(frame, force_N=rng.normal(size=3) * 5, torque_N_m=rng.normal(size=3))
        ours = w.generalized(ur5, q, 0.0)
        np.testing.assert_allclose(ours, _jacobian(ur5, q, frame).T @ w.vector, rtol=0, atol=1e-12)
        data.qpos[:], data.qvel[:] = jmap.to_mujoco(q, v)
        mj.mj_forward(model, data)
        point = data.xpos[body].copy()  # the body's frame origin = the URDF link's origin
        np.testing.assert_allclose(point, ur5.frame_placement(q, frame).translation, rtol=0, atol=1e-9)
        qfrc = np.zeros(model.nv)
        mj.mj_applyFT(model, data, np.array(w.force_N), np.array(w.torque_N_m), point, body, qfrc)
        np.testing.assert_allclose(jmap.generalized(qfrc), ours, rtol=0, atol=1e-9)
        # the same wrench as xfrc_applied, at the body's COM: the same acceleration as J^T w in qfrc_applied
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[jmap.dof_idx] = ours
        mj.mj_forward(model, data)
        acc_qfrc = jmap.generalized(data.qacc)
        data.qfrc_applied[:] = 0.0
        data.xfrc_applied[body, :3] = w.force_N
        data.xfrc_applied[body, 3:] = np.array(w.torque_N_m) + np.cross(point - data.xipos[body], w.force_N)
        mj.mj_forward(model, data)
        data.xfrc_applied[:] = 0.0
        np.testing.assert_allclose(jmap.generalized(data.qacc), acc_qfrc, rtol=1e-9, atol=1e-9)


def test_mujoco_engine_takes_the_wrench(mj, vertical2):
    ctrl = cartesian_controller(vertical2, ["x"])
    q0 = vertical2.configuration(np.array([0.3, 0.8]))
    push = uos.Wrench("tip", force_N=[0.5, 0.0, 1.0], t_start_s=0.05, t_end_s=0.1)
    runs = [uos.simulate(vertical2, ctrl, q0, None, 0.2, reference=uos.Step([0.32]), engine=e, disturbance=push)
            for e in ("pinocchio", "mujoco")]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-6)
    base = uos.simulate(vertical2, ctrl, q0, None, 0.2, reference=uos.Step([0.32]), engine="mujoco")
    assert np.abs(runs[1].q - base.q).max() > 1e-4


@pytest.mark.parametrize("make, error, match", [
    (lambda: uos.Wrench("tip", force_N=[0.0, np.nan, 0.0]), InvalidArgument, "Wrench.force_N"),
    (lambda: uos.Wrench("tip", torque_N_m=[0.0, 1.0]), InvalidArgument, "Wrench.torque_N_m"),
    (lambda: uos.Wrench("tip", t_start_s=0.5, t_end_s=0.5), InvalidArgument, "Wrench.t_end_s"),
    (lambda: uos.Wrench("tip", t_start_s=np.inf), InvalidArgument, "Wrench.t_start_s"),
    (lambda: uos.Wrench(3), InvalidArgumentType, "Wrench.frame"),
])
def test_bad_wrenches_are_typed_errors(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_unknown_frame_is_refused_before_the_run(arai, q_start):
    with pytest.raises(FrameNotFound, match="no_such_frame"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.02, reference=uos.Step([0.05]),
                     disturbance=uos.Wrench("no_such_frame", force_N=[1.0, 0.0, 0.0]))
    with pytest.raises(InvalidArgumentType, match="disturbance"):
        uos.simulate(arai, cartesian_controller(arai, ["y"]), q_start, None, 0.02, reference=uos.Step([0.05]),
                     disturbance=[uos.Wrench("tip"), "push"])
