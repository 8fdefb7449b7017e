"""The trimmed per-period path of ``simulate`` (hoisted calls, the supervisor's operational fast path, the energy
guard and limit checks on Python floats, the compiled plant's CPython period) against references computed
without it: the law written out on ``pin.crba`` / ``pin.rnea`` / ``computeFrameJacobian`` and the plant's period as
RK4 on ``pin.aba`` (tests/support/reference_rk4.py), period by period on Fig. 6(a), for both engines; and the two
engines against each other over the whole run."""

import numpy as np
import pinocchio as pin
import pytest
from support.reference_rk4 import aba_rk4_period

from underactuated_os.studies.paper.experiments import setup_experiment

ENGINES = ("pinocchio", "compiled")
LWA = pin.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def setup():
    return setup_experiment("fig6a")


def _law(robot, q, v, x_d, xd_d, xdd_d, integral, kp, kv, ki, dt, axis):
    """Eq. (9) and the square system of eq. (11) for one tip component and one passive joint, from Pinocchio calls
    other than the controller's (crba, rnea, computeFrameJacobian, second-order forward kinematics): (tau, p, e,
    the integral after this period).
    """
    m, d = robot.model, robot.model.createData()
    fid = robot.frame_id(robot.tip)
    M = pin.crba(m, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.rnea(m, d, q, v, np.zeros(robot.nv)) + robot.damping * v
    J = pin.computeFrameJacobian(m, d, q, fid, LWA)[axis]
    pin.forwardKinematics(m, d, q, v, np.zeros(robot.nv))
    pin.updateFramePlacements(m, d)
    p = d.oMf[fid].translation.copy()
    jdotv = pin.getFrameClassicalAcceleration(m, d, fid, LWA).linear[axis]
    e = x_d - p[axis]
    integral = integral + e * dt
    xdd_c = xdd_d + kv * (xd_d - J @ v) + kp * e + ki * integral
    (ia,), (ip,) = robot.active_idx, robot.passive_idx
    A = np.vstack([J, M[ip]])
    qdd = np.linalg.solve(A, np.array([xdd_c - jdotv, -b[ip]]))
    return M[ia] @ qdd + b[ia], p, e, integral


@pytest.mark.parametrize("engine", ENGINES)
def test_periods_against_independent_law_and_rk4(setup, engine):
    """25 periods of Fig. 6(a): each logged torque, tip position and error equal the law written out (1e-12), and
    each next state equals 4 RK4 steps on pin.aba from the logged state under the logged torque (1e-12)."""
    s = setup
    log = s.simulate(engine=engine, duration=0.05)
    assert len(log) == 26 and log.meta["substeps"] == 4
    robot, ctrl, dt = s.plant, s.controller, s.controller.dt
    axis = "xyz".index(ctrl.active[0])
    kp, kv, ki = (float(g[0]) for g in (ctrl.pid.kp, ctrl.pid.kv, ctrl.pid.ki))
    integral = 0.0
    for k in range(len(log)):
        x_d, xd_d, xdd_d = (float(np.ravel(a)[0]) for a in s.reference(log.t[k]))
        tau, p, e, integral = _law(robot, log.q[k], log.v[k], x_d, xd_d, xdd_d, integral, kp, kv, ki, dt, axis)
        np.testing.assert_allclose(log.tau[k, 0], tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(log.p[k], p[:2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(log.error[k, 0], e, rtol=0, atol=1e-12)
        assert log.mode[k] == "operational" and not log.brake[k] and not log.saturated[k]
        if k + 1 < len(log):
            q1, v1 = aba_rk4_period(robot, log.q[k], log.v[k], robot.actuate(log.tau[k]), dt / 4, 4)
            np.testing.assert_allclose(log.q[k + 1], q1, rtol=0, atol=1e-12)
            np.testing.assert_allclose(log.v[k + 1], v1, rtol=0, atol=1e-12)


def test_engines_agree_on_fig6a(setup):
    """The whole 3 s run: the compiled plant and the Python plant give the same log to 1e-9."""
    a, b = setup.simulate(engine="pinocchio"), setup.simulate(engine="compiled")
    assert len(a) == len(b) == 1501
    for name in ("q", "v", "tau", "p", "error", "measure"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-9, err_msg=name)
    assert (a.mode == b.mode).all() and a.events == b.events


def test_repeated_runs_are_bitwise_the_same(setup):
    """Two runs on the same setup (the preallocated buffers and cached plants reused) give the same bits."""
    for engine in ENGINES:
        a, b = setup.simulate(engine=engine, duration=0.2), setup.simulate(engine=engine, duration=0.2)
        for name in ("q", "v", "tau", "p", "error", "measure"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (engine, name)


def test_compiled_period_extension_equals_its_ctypes_path(setup):
    """The compiled plant's CPython ``period`` and its ctypes path (taken for inputs that are not float64 arrays)
    give the same bits, and None for a non-finite torque."""
    from underactuated_os.engines.compiled import compile_plant

    plant = compile_plant(setup.plant, setup.controller.dt, 4)
    if plant.extension is None:
        pytest.skip("no Python headers: the compiled plant runs through ctypes only")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-20, 20, 1)
        fast = plant.period(q, v, tau)
        slow = plant.period(q.tolist(), v.tolist(), tau.tolist())  # lists: not buffers, the ctypes path
        assert all(np.array_equal(x, y) for x, y in zip(fast, slow, strict=True))
        q1, v1 = aba_rk4_period(setup.plant, q, v, setup.plant.actuate(tau), setup.controller.dt / 4, 4)
        np.testing.assert_allclose(fast[0], q1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast[1], v1, rtol=0, atol=1e-12)
    assert plant.period(q, v, np.array([np.nan])) is None
    assert plant.period(q.tolist(), v.tolist(), [np.nan]) is None
