"""The compiled backend (CasADi -> C -> ctypes) equals the Python path to 1e-12."""

from __future__ import annotations

import numpy as np
import pytest

import underactuated_os as uos

casadi = pytest.importorskip("casadi", reason="the compiled backend needs CasADi (a dev dependency)")

from underactuated_os.engines.compiled import CompiledBackendError, compile_loop, symbolic_terms  # noqa: E402
from underactuated_os.studies.arms import ARM_SCENARIOS, arm_coordinates  # noqa: E402


@pytest.mark.parametrize("name,passive", [("arai2dof", None), ("vertical2", None), ("planar3", ["joint2", "joint3"]),
                                          ("ur5", ["wrist_3_joint"]), ("panda", ["panda_joint1"])])
def test_symbolic_terms_match_pinocchio(name, passive):
    r = uos.load_robot(name, passive=passive)
    f = symbolic_terms(r)
    rng = np.random.default_rng(50)
    for _ in range(10):
        q, v = rng.uniform(-2, 2, r.nv), rng.normal(size=r.nv)
        M, b = (np.array(x) for x in f(q, v))
        t = r.terms(q, v)
        np.testing.assert_allclose(M, t.M, rtol=0, atol=1e-12 * np.abs(t.M).max())
        np.testing.assert_allclose(b.ravel(), t.b, rtol=0, atol=1e-12 * max(1.0, np.abs(t.b).max()))


def _cases():
    r = uos.load_robot("arai2dof")
    yield "arai2dof", r, uos.Cartesian(r), ["y"], uos.inverse_kinematics(uos.Cartesian(r), (0.4, 0.0),
                                                                       np.array([-0.84, 1.68])), None
    r = uos.load_robot("planar3", passive=["joint2", "joint3"])
    yield "planar3", r, uos.Cartesian(r, axes="x"), ["x"], np.array([-0.4, 1.8, 0.7]), None
    r = uos.load_robot("ur5", passive=["wrist_3_joint"])
    c = arm_coordinates(r)
    yield "ur5", r, c, list(c.names[:5]), np.array(ARM_SCENARIOS["ur5"].q0), None
    r = uos.load_robot("arai2dof")
    plant = uos.load_robot("arai2dof", payload=uos.Payload(0.5))
    yield "arai2dof_payload", r, uos.Cartesian(r), ["x"], uos.inverse_kinematics(
        uos.Cartesian(r), (0.4, 0.0), np.array([-0.84, 1.68])), plant


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_compiled_run_equals_python(case):
    _, robot, coords, active, q0, plant = case

    def make():
        return uos.OperationalSpaceController(robot, coords, active, uos.PIDGains.triple_pole(10.0))

    loop = compile_loop(make(), plant)
    x0 = coords.value(q0)[make().active_rows]
    goal = x0.copy()
    goal[0] += 0.01
    ref = uos.MinimumJerk(x0, goal, 0.5)
    log_c = loop.run(q0, None, 1.0, ref)
    log_p = uos.simulate(plant or robot, make(), q0, None, 1.0, reference=ref)
    n = len(log_p) - 1  # the last row of the Python log is an extra evaluation at the final state
    for field in ("q", "v", "tau", "p", "error"):
        a, b = getattr(log_c, field)[:n], getattr(log_p, field)[:n]
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()), err_msg=field)
    np.testing.assert_allclose(log_c.q[-1], log_p.q[-1], atol=1e-12)
    assert log_c.meta["engine"] == "compiled"


def test_compiled_step_equals_command():
    r = uos.load_robot("arai2dof")
    c = uos.Cartesian(r)
    a = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    b = uos.OperationalSpaceController(r, c, ["y"], uos.PIDGains.triple_pole(10.0))
    loop = compile_loop(a)
    rng = np.random.default_rng(51)
    for _ in range(20):
        q, v = rng.uniform(-2, 2, 2), rng.normal(size=2)
        x = rng.normal(size=1)
        np.testing.assert_allclose(loop.step(q, v, x), b.command(q, v, x).tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.integral, b.integral, atol=1e-15)


@pytest.mark.parametrize("name,passive,axes,active", [("arai2dof", None, "xy", ["y"]),
                                                     ("planar3", ["joint2", "joint3"], "x", ["x"])])
def test_compiled_step_is_the_law_module(name, passive, axes, active):
    """The generated law is controllers.law: pid_acceleration then square_system on the same terms, Jacobian and
    integral (advanced by e dt before use), over a sequence of 20 random states and references."""
    from underactuated_os.controllers.law import pid_acceleration, square_system

    r = uos.load_robot(name, passive=passive)
    c = uos.Cartesian(r, axes=axes)
    ctrl = uos.OperationalSpaceController(r, c, active, uos.PIDGains.triple_pole(10.0))
    loop = compile_loop(ctrl)
    pid, rows, dt = ctrl.pid, ctrl.active_rows, loop.control_dt
    integral = np.zeros(r.n_active)
    rng = np.random.default_rng(52)
    for _ in range(20):
        q, v = rng.uniform(-2, 2, r.nv), rng.normal(size=r.nv)
        x, xd, xdd = (rng.normal(size=r.n_active) for _ in range(3))
        tau = loop.step(q, v, x, xd, xdd)
        state, terms = c.evaluate(q, v), r.terms(q, v)
        e = x - state.value[rows]
        integral = integral + e * dt
        xdd_c = pid_acceleration(xdd, e, xd - state.velocity[rows], integral, pid.kp, pid.kv, pid.ki)
        ref, _ = square_system(state.jacobian[rows], state.bias[rows], terms.M_a, terms.b_a, terms.M_p, terms.b_p,
                               xdd_c)
        np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-10 * max(1.0, np.abs(ref).max()))
        np.testing.assert_allclose(pid.integral, integral, rtol=0, atol=1e-15)


def test_extension_step_equals_command():
    """The CPython-extension step (no ctypes) gives the same torque and integrator as the Python command."""
    r = uos.load_robot("ur5", passive=["wrist_3_joint"])
    c = arm_coordinates(r)
    a = uos.OperationalSpaceController(r, c, list(c.names[:5]), uos.PIDGains.triple_pole(10.0))
    b = uos.OperationalSpaceController(r, c, list(c.names[:5]), uos.PIDGains.triple_pole(10.0))
    loop = compile_loop(a)
    assert loop.extension is not None  # the Python headers are there in the dev setup
    q = np.array(ARM_SCENARIOS["ur5"].q0)
    v = np.linspace(-0.5, 0.5, 6)
    x = c.value(q)[a.active_rows] + 0.01
    tau, zero = np.zeros(5), np.zeros(5)
    for _ in range(5):
        measure = loop.step_into(q, v, x, zero, zero, tau)
        ref = b.command(q, v, x)
        np.testing.assert_allclose(tau, ref.tau, rtol=0, atol=1e-12 * np.abs(ref.tau).max())
        np.testing.assert_allclose(a.integral, b.integral, atol=1e-15)
        assert 0.0 < measure <= 1.0
    with pytest.raises(uos.InvalidArgument, match="float64"):  # typed, naming the arrays and their shapes
        loop.step_into(q[:3], v, x, zero, zero, tau)
    with pytest.raises(uos.InvalidArgument, match="shape"):
        loop.step_into(q.astype(np.float32), v, x, zero, zero, tau)


def test_unsupported_coordinates_refused():
    r = uos.load_robot("arai2dof")
    with pytest.raises(CompiledBackendError, match="Cartesian and joint"):
        compile_loop(uos.OperationalSpaceController(r, uos.Polar(r), ["r"]))
    k = uos.load_robot("kinova", passive=["j2s6s200_joint_6"])
    with pytest.raises(CompiledBackendError, match="continuous"):
        compile_loop(uos.OperationalSpaceController(k, arm_coordinates(k), list(arm_coordinates(k).names[:5])))


@pytest.mark.parametrize("name,passive", [("arai2dof", None), ("planar3", ["joint2", "joint3"]),
                                          ("ur5", ["wrist_3_joint"])])
def test_compiled_plant_period_equals_python_rk4(name, passive):
    """One compiled control period (4 RK4 substeps, friction included) equals the Python integrator to 1e-12."""
    from underactuated_os.engines.compiled import compile_plant
    from underactuated_os.simulation.integrators import FreeRK4

    r = uos.load_robot(name, passive=passive)
    cp = compile_plant(r, 0.002, 4)
    f = FreeRK4(r, 0.0005, 4)
    rng = np.random.default_rng(11)
    for _ in range(10):
        q, v, tau = rng.uniform(-2, 2, r.nv), rng.uniform(-2, 2, r.nv), rng.uniform(-5, 5, r.n_active)
        qc, vc = cp.period(q, v, tau)
        qp, vp = f.period(q, v, tau)
        np.testing.assert_allclose(qc, qp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(vc, vp, rtol=0, atol=1e-12 * max(1.0, np.abs(vp).max()))
    assert cp.period(np.full(r.nv, np.nan), np.zeros(r.nv), np.zeros(r.n_active)) is None


@pytest.mark.parametrize("key", ["fig6a", "fig8"])
def test_simulate_with_the_compiled_plant_equals_python(key):
    """simulate(engine="compiled") keeps brakes and launches (braked periods in Python) and equals the
    default run to round-off."""
    from underactuated_os.studies.paper.experiments import setup_experiment

    s = setup_experiment(key)
    logs = [s.simulate(duration=1.0, engine=b) for b in ("pinocchio", "compiled")]
    assert logs[0].meta["engine"] == "pinocchio" and logs[1].meta["engine"] == "pinocchio, compiled plant"
    assert [e["kind"] for e in logs[0].events] == [e["kind"] for e in logs[1].events]
    np.testing.assert_allclose(logs[1].q, logs[0].q, rtol=0, atol=1e-11)
    np.testing.assert_allclose(logs[1].tau, logs[0].tau, rtol=0, atol=1e-9)
    with pytest.raises(uos.EngineError, match="unknown engine 'gpu'"):
        s.simulate(duration=0.1, engine="gpu")
