"""The fast paths of the simulator's period (issue 17, item 4) against the general ones they shortcut: the torque
clip and the limit monitor's float checks against their array paths, the RK4 period's bound products against
``np.dot``, the paper's closure of the fast law against the controller's general path (1e-12), the tight rewrite
(bitwise) and the scalar path (1e-12); the peers of the benchmark against ``simulate``; the timing helpers."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.robots import get_robot

import underactuated_os as uos
from underactuated_os.simulation import limits
from underactuated_os.simulation.integrators import FreeRK4
from underactuated_os.simulation.limits import LimitMonitor, TorqueLimit
from underactuated_os.studies.baselines import ScalarLaw, TightLaw, ratio
from underactuated_os.studies.paper.experiments import setup_experiment

FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)


# ------------------------------------------------------------------ the torque clip
@settings(max_examples=150, deadline=None)
@given(tau=st.lists(FLOATS, min_size=2, max_size=2), limit=st.lists(st.floats(0.0, 1e3), min_size=2, max_size=2),
       inf_first=st.booleans())
def test_torque_limit_is_np_clip(tau, limit, inf_first):
    lim = np.array(limit)
    if inf_first:
        lim[0] = np.inf
    tau = np.array(tau)
    clipped, saturated = TorqueLimit(lim).apply(tau)
    ref = np.clip(tau, -lim, lim)
    assert np.array_equal(clipped, ref, equal_nan=True)
    assert np.array_equal(np.signbit(clipped), np.signbit(ref))
    assert saturated == bool(np.any(ref != tau))


def test_torque_limit_edges():
    lim = TorqueLimit(np.array([2.0]))
    inside = np.array([2.0])
    out, sat = lim.apply(inside)
    assert out is inside and not sat  # on the bound: not clipped, the same array
    out, sat = lim.apply(np.array([np.nan]))
    assert sat and np.isnan(out[0])  # as np.clip: NaN counts as changed
    out, sat = lim.apply(np.array([-3.0]))
    assert sat and out[0] == -2.0
    out, sat = lim.apply(np.array([1.0, 5.0]))  # a shape the limit does not have: np.clip broadcasts
    assert np.array_equal(out, [1.0, 2.0]) and sat


# ------------------------------------------------------------------ the limit monitor
def _walk(rng, n, nv, scale):
    return [(0.002 * i, rng.normal(0.0, scale, nv), rng.normal(0.0, 60.0, nv)) for i in range(n)]


@pytest.mark.parametrize("case", ["arai2dof", "planar3", "panda"])
def test_limit_monitor_floats_equal_the_array_path(case, monkeypatch):
    robot = get_robot(case)
    fast = LimitMonitor(robot)
    monkeypatch.setattr(limits, "SCALAR_JOINTS", 0)  # the same monitor with the array path only
    slow = LimitMonitor(robot)
    rng = np.random.default_rng(7)
    samples = _walk(rng, 400, robot.nv, 4.0)
    samples.insert(50, (0.1, np.full(robot.nq, np.nan), np.full(robot.nv, np.nan)))
    for t, q, v in samples:
        q = robot.configuration(q[: robot.nv]) if robot.nq != robot.nv else q
        assert fast.check(t, q, v) == slow.check(t, q, v)
    assert fast.events == slow.events and fast.samples == slow.samples
    assert fast.meta() == slow.meta()
    assert fast.meta()["limit_events"] > 0  # the walk crossed limits: the array path ran from the fast one


def test_limit_monitor_on_the_bound_is_inside():
    robot = get_robot("arai2dof")
    mon = LimitMonitor(robot)
    vmax = float(robot.model.velocityLimit[0])
    hi = float(robot.model.upperPositionLimit[0])
    assert mon.check(0.0, np.array([hi, 0.0]), np.array([vmax, -vmax])) == []
    events = mon.check(0.1, np.array([0.0, 0.0]), np.array([np.nextafter(vmax, np.inf), 0.0]))
    assert [e["limit_type"] for e in events] == ["velocity"]


# ------------------------------------------------------------------ the RK4 period
def _period_with_np_dot(rk: FreeRK4, q, v, tau):
    """The period as it was written with ``np.dot(W, S, out=Y)``, on a copy of the integrator's buffers."""
    S, Y, out = rk.S.copy(), np.zeros_like(rk.Y), np.zeros_like(rk.out)
    n = rk.n
    S[:n], S[n:2 * n], S[6 * n:] = q, v, tau
    yq, yv, yu = Y[:n], Y[n:2 * n], Y[2 * n:]
    for _ in range(rk.substeps):
        for k, W in enumerate(rk.stages):
            np.dot(W, S, out=Y)
            S[(2 + k) * n:(3 + k) * n] = pin.aba(rk.model, rk.data, yq, yv, yu)
        np.dot(rk.final, S, out=out)
        S[:2 * n] = out
    return out[:n].copy(), out[n:].copy()


@pytest.mark.parametrize("case", ["arai2dof", "planar3", "panda"])
def test_free_rk4_bound_products_are_np_dot(case):
    robot = get_robot(case)
    rk = FreeRK4(robot, 0.0005, 4)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v = rng.uniform(-2, 2, robot.nv), rng.uniform(-1, 1, robot.nv)
        tau = rng.uniform(-5, 5, robot.n_active)
        ref = _period_with_np_dot(rk, q, v, tau)
        got = rk.period(q, v, tau)
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_free_rk4_finiteness():
    robot = get_robot("arai2dof")
    rk = FreeRK4(robot, 0.0005, 4)
    assert rk.period(np.array([0.1, np.nan]), np.zeros(2), np.zeros(1)) is None
    assert rk.period(np.zeros(2), np.array([np.inf, 0.0]), np.zeros(1)) is None
    q1, v1 = rk.period(np.array([0.3, 0.2]), np.zeros(2), np.array([1.0]))  # a failed period leaves no NaN
    ref = _period_with_np_dot(FreeRK4(robot, 0.0005, 4), np.array([0.3, 0.2]), np.zeros(2), np.array([1.0]))
    assert np.array_equal(q1, ref[0]) and np.array_equal(v1, ref[1])
    q1[0] = 99.0  # the state returned is the caller's own, not a view of the integrator's buffer
    q2, _ = rk.period(np.array([0.3, 0.2]), np.zeros(2), np.array([1.0]))
    assert q2[0] != 99.0


# ------------------------------------------------------------------ the fast law of the paper's arm
_CONTROLLERS: dict = {}


def _arai(active):
    """arai2dof with one tip component active (a controller per component, shared: the tests reset its integral)."""
    robot = get_robot("arai2dof")
    if active not in _CONTROLLERS:
        _CONTROLLERS[active] = uos.OperationalSpaceController(robot, uos.Cartesian(robot), [active],
                                                              uos.PIDGains.triple_pole(10.0))
    ctrl = _CONTROLLERS[active]
    ctrl.reset()
    return robot, ctrl


def _general(ctrl, q, v, x, xd, xdd):
    """The general path's command and integral (None, None where it raises), the integral restored."""
    saved = ctrl.integral
    fast, ctrl.fast = ctrl.fast, None
    try:
        out = ctrl.command(q, v, x, xd, xdd)
    except (uos.DynamicSingularityError, uos.KinematicSingularityError):
        return None, None
    finally:
        ctrl.fast = fast
    integral = ctrl.integral
    ctrl.pid.integral[:] = saved
    return out, integral


STATE = st.tuples(st.floats(-2.5, 2.5), st.floats(0.3, 2.8), st.floats(-2, 2), st.floats(-2, 2),
                  st.floats(-0.3, 0.3), st.floats(-1, 1), st.floats(-5, 5), st.floats(-1e-3, 1e-3))


@settings(max_examples=60, deadline=None)
@given(s=STATE, active=st.sampled_from(["x", "y"]))
def test_tip_closure_equals_the_general_path(s, active):
    robot, ctrl = _arai(active)
    assert ctrl.fast.tip_step is not None
    q, v = np.array(s[:2]), np.array(s[2:4])
    x = uos.Cartesian(robot).value(q)[ctrl.active_rows] + s[4]
    xd, xdd = np.array([s[5]]), np.array([s[6]])
    ctrl.pid.integral[:] = s[7]
    ref, ref_integral = _general(ctrl, q, v, x, xd, xdd)
    out = ctrl.fast.tip_step(ctrl, q, v, x, xd, xdd)
    if ref is None:  # the general path raised: the closure must not have decided
        assert out is None
        return
    if out is None:  # near a singularity the general path decides (below the fast path's floor)
        assert ref.measure < 1e-5
        return
    for a, b in zip(out[:5], ref[:5], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert abs(out[5] - ref.measure) < 1e-12
    np.testing.assert_allclose(ctrl.integral, ref_integral, rtol=1e-12, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(s=STATE)
def test_tight_rewrite_is_bitwise_and_scalar_path_close(s):
    robot, ctrl = _arai("y")
    q, v = np.array(s[:2]), np.array(s[2:4])
    x = uos.Cartesian(robot).value(q)[ctrl.active_rows] + s[4]
    xd, xdd = np.array([s[5]]), np.array([s[6]])
    tight, scalar = TightLaw(ctrl).step, ScalarLaw(ctrl).step
    ctrl.pid.integral[:] = s[7]
    try:
        a = ctrl.command(q, v, x, xd, xdd)
    except (uos.DynamicSingularityError, uos.KinematicSingularityError):  # the baselines must not decide there
        assert tight(q, v, x, xd, xdd) is None and scalar(q, v, x, xd, xdd) is None
        return
    ia = ctrl.integral
    ctrl.pid.integral[:] = s[7]
    b = tight(q, v, x, xd, xdd)
    ib = ctrl.integral
    ctrl.pid.integral[:] = s[7]
    c = scalar(q, v, x, xd, xdd)
    if b is None:
        assert c is None or a.measure < 2e-6
        return
    for u, w in zip(b[:5], a[:5], strict=True):
        assert np.array_equal(u, w)  # the same operations in the same order: the same bits
    assert b[5] == a.measure and np.array_equal(ia, ib)
    assert abs(c - a.tau[0]) <= 1e-12 * max(1.0, abs(a.tau[0]))


@pytest.mark.parametrize("bad", ["nan_q", "inf_x", "huge_v", "float32", "list", "shape"])
def test_tip_closure_leaves_odd_inputs_to_the_general_path(bad):
    robot, ctrl = _arai("y")
    q, v, x, xd = np.array([-0.8, 1.7]), np.array([0.1, 0.2]), np.array([0.05]), np.zeros(1)
    if bad == "nan_q":
        q[0] = np.nan
    elif bad == "inf_x":
        x[0] = np.inf
    elif bad == "huge_v":
        v[0] = 1e200  # finite, but its square overflows
    elif bad == "float32":
        q = q.astype(np.float32)
    elif bad == "list":
        x = [0.05]
    else:
        xd = np.zeros((1, 1))
    before = ctrl.integral
    assert ctrl.fast.tip_step(ctrl, q, v, x, xd, None) is None
    assert np.array_equal(ctrl.integral, before)  # nothing changed


def test_simulate_with_and_without_the_fast_law():
    s = setup_experiment("fig6a")
    fast = s.simulate(duration=0.2)
    s.controller.fast = None  # every command through the general path
    general = s.simulate(duration=0.2)
    for name in ("q", "v", "tau", "p", "error", "measure"):
        np.testing.assert_allclose(getattr(fast, name), getattr(general, name), rtol=1e-9, atol=1e-12)
    assert fast.meta["saturated_samples"] == general.meta["saturated_samples"]


def test_step_reference_after_its_target_changed():
    ref = uos.Step([0.05])
    x, xd, xdd = ref(1.0)
    xd[0] = 7.0  # the caller's own arrays
    assert ref(1.0)[1][0] == 0.0
    ref.target = np.array([0.1, 0.2])
    ref.initial = np.array([0.0, 0.0])
    x, xd, xdd = ref(1.0)
    assert xd.shape == (2,) and xdd.shape == (2,) and not xd.any()


# ------------------------------------------------------------------ the peers and the timing helpers
def test_mujoco_peer_runs_the_same_loop():
    from underactuated_os.studies.peers import MujocoLoop

    s = setup_experiment("fig6a")
    log = s.simulate(duration=0.2)
    out = MujocoLoop(s).run(duration=0.2)
    np.testing.assert_allclose(out["q"], log.q, atol=1e-9)
    np.testing.assert_allclose(out["tau"][:-1], log.tau[:-1], rtol=1e-7, atol=1e-9)


def test_drake_peer_follows_the_same_trajectory():
    pytest.importorskip("pydrake")
    from underactuated_os.studies.peers import DrakeLoop

    s = setup_experiment("fig6a")
    log = s.simulate(duration=0.2)
    out = DrakeLoop(s).run(duration=0.2)
    assert out["q"].shape == (100, 2)
    np.testing.assert_allclose(out["q"], log.q[:100], atol=1e-6)  # RK3 against RK4 at 0.5 ms


def test_peers_refuse_a_launch():
    from underactuated_os.studies.peers import MujocoLoop

    with pytest.raises(uos.InvalidArgument, match="launch"):
        MujocoLoop(setup_experiment("fig8"))


def test_ratio_is_the_median_of_per_round_ratios():
    timings = {"a": {"times_s": [1.0, 4.0, 30.0]}, "b": {"times_s": [1.0, 2.0, 3.0]}}
    assert ratio(timings, "a", "b") == 2.0  # per round 1, 2, 10; the median of the timings would give 4 / 2
