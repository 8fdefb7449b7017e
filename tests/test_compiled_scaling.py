"""The compiled backend's C kernel (loops over joints, the model as data) against Pinocchio and the Python path,
on planar chains of growing length, spatial arms and a URDF with prismatic and unaligned joints; its generated
source grows linearly with the number of joints."""

from __future__ import annotations

import shutil

import numpy as np
import pinocchio as pin
import pytest
from support.mixed_arm import mixed_arm

import underactuated_os as uos
from underactuated_os.engines.compiled import CompiledBackendError, compile_loop, compile_plant
from underactuated_os.engines.compiled.model_data import loop_source
from underactuated_os.model.chains import planar_chain
from underactuated_os.simulation.integrators import FreeRK4
from underactuated_os.studies.bench import control_step_case

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                reason="the compiled backend needs a C compiler")



@pytest.fixture(scope="module")
def mixed_robot(tmp_path_factory):
    return mixed_arm(tmp_path_factory.mktemp("urdf"))


_ROBOTS = {"chain2": lambda: planar_chain(2), "chain5": lambda: planar_chain(5),
           "chain9": lambda: planar_chain(9, passive=["joint3", "joint9"]),
           "ur5": lambda: uos.load_robot("ur5", passive=["wrist_3_joint"]),
           "panda": lambda: uos.load_robot("panda", passive=["panda_joint1"])}


@pytest.mark.parametrize("name", [*_ROBOTS, "mixed"])
def test_kernel_terms_equal_pinocchio(name, mixed_robot):
    """M (CRBA, armature) and b (RNEA, gravity, friction) of the kernel equal pin.crba / pin.rnea + D v to 1e-12
    on chains, spatial arms and prismatic / unaligned joints, at random states."""
    rng = np.random.default_rng(3)
    r = mixed_robot if name == "mixed" else _ROBOTS[name]()
    cp = compile_plant(r, 0.002, 4)
    data = r.model.createData()
    for _ in range(5):
        q, v = rng.uniform(-1.0, 1.0, r.nv), rng.normal(size=r.nv)
        M, b = cp.terms(q, v)
        M_ref = pin.crba(r.model, data, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        b_ref = pin.rnea(r.model, data, q, v, np.zeros(r.nv)) + r.damping * v
        np.testing.assert_allclose(M, M_ref, rtol=0, atol=1e-12 * np.abs(M_ref).max(), err_msg=r.name)
        np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-12 * max(1.0, np.abs(b_ref).max()), err_msg=r.name)


@pytest.mark.parametrize("n", [2, 6, 12])
def test_compiled_period_equals_python_rk4_on_chains(n):
    """One compiled control period (Cholesky of the kernel's M) equals the Python RK4 (pin.aba) to 1e-11."""
    r = planar_chain(n)
    cp = compile_plant(r, 0.002, 4)
    f = FreeRK4(r, 0.0005, 4)
    rng = np.random.default_rng(n)
    for _ in range(5):
        q, v, tau = rng.uniform(-1.5, 1.5, n), rng.uniform(-1, 1, n), rng.uniform(-2, 2, r.n_active)
        (qc, vc), (qp, vp) = cp.period(q, v, tau), f.period(q, v, tau)
        np.testing.assert_allclose(qc, qp, rtol=0, atol=1e-11)
        np.testing.assert_allclose(vc, vp, rtol=0, atol=1e-11 * max(1.0, np.abs(vp).max()))


def test_compiled_period_on_prismatic_and_unaligned_joints(mixed_robot):
    r = mixed_robot
    cp, f = compile_plant(r, 0.002, 4), FreeRK4(r, 0.0005, 4)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, v, tau = rng.uniform(-0.4, 0.4, 3), rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 2)
        (qc, vc), (qp, vp) = cp.period(q, v, tau), f.period(q, v, tau)
        np.testing.assert_allclose(qc, qp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(vc, vp, rtol=0, atol=1e-12 * max(1.0, np.abs(vp).max()))


@pytest.mark.parametrize("n", [3, 8])
def test_compiled_step_equals_command_on_chains(n):
    """The compiled law (Cartesian x, y and joint angles stacked) gives the torque and integral of the Python
    controller's command, and the measure is the Hadamard ratio of [J_x; M_p]."""
    r = planar_chain(n)
    case = control_step_case(f"chain{n}", r)
    a = case.controller
    b = control_step_case(f"chain{n}", r).controller
    loop = compile_loop(a)
    rng = np.random.default_rng(7)
    tau = np.zeros(r.n_active)
    zero = np.zeros(r.n_active)
    for _ in range(5):
        q, v = case.q + rng.normal(scale=0.05, size=n), rng.normal(scale=0.5, size=n)
        x = case.x_des + rng.normal(scale=0.01, size=r.n_active)
        measure = loop.step_into(q, v, x, zero, zero, tau)
        ref = b.command(q, v, x)
        np.testing.assert_allclose(tau, ref.tau, rtol=0, atol=1e-10 * max(1.0, np.abs(ref.tau).max()))
        np.testing.assert_allclose(a.pid.integral, b.pid.integral, rtol=0, atol=1e-15)
        rows = a.active_rows
        A = np.vstack((a.coords.evaluate(q, v).jacobian[rows], r.terms(q, v).M_p))
        hadamard = abs(np.linalg.det(A)) / np.prod(np.linalg.norm(A, axis=1))
        assert measure == pytest.approx(hadamard, rel=1e-9)


def test_compiled_step_on_prismatic_and_unaligned_joints(mixed_robot):
    r = mixed_robot
    c = uos.Cartesian(r, axes="xz")
    make = lambda: uos.OperationalSpaceController(r, c, ["x", "z"], uos.PIDGains.triple_pole(10.0),  # noqa: E731
                                                  singularity_threshold=0.0, kinematic_threshold=0.0)
    a, b = make(), make()
    loop = compile_loop(a)
    rng = np.random.default_rng(8)
    for _ in range(5):
        q, v = rng.uniform(-0.4, 0.4, 3), rng.normal(size=3)
        x = c.value(q) + 0.01
        ref = b.command(q, v, x)
        np.testing.assert_allclose(loop.step(q, v, x), ref.tau, rtol=0, atol=1e-10 * max(1.0, np.abs(ref.tau).max()))


def test_generated_source_grows_linearly_with_n():
    """The C source is the fixed kernel plus data: its growth per added joint is the same from 10 to 20 joints as
    from 20 to 30 (an unrolled model grows much faster)."""
    size = {n: len(loop_source(control_step_case(f"c{n}", planar_chain(n)).controller, planar_chain(n), 0.002, 4))
            for n in (10, 20, 30)}
    d1, d2 = size[20] - size[10], size[30] - size[20]
    assert d1 > 0 and abs(d2 - d1) < 0.15 * d1
    assert size[30] < 60_000


def test_refuses_a_plant_of_another_size():
    r = planar_chain(3)
    with pytest.raises(CompiledBackendError, match="same arm"):
        compile_loop(control_step_case("c3", r).controller, planar_chain(4))


@pytest.mark.slow
def test_chain30_builds_fresh_and_runs_like_simulate(tmp_path, monkeypatch):
    """n = 30 from an empty cache: the compiled run of 0.2 s equals ``simulate`` (Python plant) to 1e-9."""
    monkeypatch.setenv("UOS_CACHE_DIR", str(tmp_path))
    r = planar_chain(30)
    case = control_step_case("chain30", r)
    make = lambda: control_step_case("chain30", r).controller  # noqa: E731
    loop = compile_loop(make())
    assert any(tmp_path.rglob("*.so"))
    x0 = case.controller.coords.value(case.q)[case.controller.active_rows]
    ref = uos.MinimumJerk(x0, x0 + 0.002, 0.2)
    log_c = loop.run(case.q, None, 0.2, ref)
    log_p = uos.simulate(r, make(), case.q, None, 0.2, reference=ref)
    n = len(log_p) - 1
    np.testing.assert_allclose(log_c.q[:n], log_p.q[:n], rtol=0, atol=1e-9)
    np.testing.assert_allclose(log_c.tau[:n], log_p.tau[:n], rtol=0, atol=1e-9 * np.abs(log_p.tau).max())


def test_builds_write_only_to_the_cache(tmp_path, monkeypatch):
    """Generating and compiling leaves nothing in the working directory; the libraries go to UOS_CACHE_DIR."""
    work, cache = tmp_path / "work", tmp_path / "cache"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("UOS_CACHE_DIR", str(cache))
    r = planar_chain(4)
    compile_loop(control_step_case("c4", r).controller)
    compile_plant(r, 0.003, 3)
    assert list(work.iterdir()) == []
    assert len(list((cache / "compiled").glob("*.so"))) == 2
