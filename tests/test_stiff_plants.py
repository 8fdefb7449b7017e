"""Stiff plants (issue 14, item 3): the integration step chosen from the plant's stiffness, the energy guard, and
errors that name the cause of a divergence.

The physics is checked against independent computations: RK4's amplification polynomial and its stability limit,
finite differences of the state derivative, the eigenvalues of M^-1 D from the joint-space inertia matrix, the
mechanical energy from 1/2 v^T M v and Pinocchio's potential energy, and runs at finer explicit steps.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers.supervisor import StepOutput, Supervisor
from underactuated_os.simulation import MinimumJerk
from underactuated_os.simulation.integrators import FreeRK4
from underactuated_os.simulation.stiffness import (
    H_LAMBDA_MAX,
    RK4_REAL_LIMIT,
    StepControl,
    closed_loop_pole,
    linearized_dynamics,
    rk4_amplification,
    stiffness,
)

_robots: dict[str, uos.Robot] = {}


def robot(name: str) -> uos.Robot:
    """xarm7 (URDF damping 2-10 N m s/rad, no armature) with a passive joint, and generated stiff chains. xarm7's
    URDF dry friction (1 N m per joint, read since issue 16) is left out: these runs are about the viscous stiffness.
    """
    if name not in _robots:
        if name == "xarm7":
            _robots[name] = uos.load_robot("xarm7", passive=["joint4"], friction=0.0)
        elif name == "xarm7_j3":
            _robots[name] = uos.load_robot("xarm7", passive=["joint3"], friction=0.0)
        elif name == "chain4":  # vertical, a light last link (20 g, 5 cm) with a large damping, passive
            _robots[name] = uos.planar_chain(4, masses=[1.0, 1.0, 1.0, 0.02], lengths=[0.3, 0.3, 0.3, 0.05],
                                             plane="vertical", damping={"joint4": 0.2}, passive=["joint4"])
        elif name == "chain3":  # horizontal, a light damped active last link, joint 2 passive
            _robots[name] = uos.planar_chain(3, masses=[1.0, 1.0, 0.05], lengths=[0.3, 0.3, 0.1],
                                             damping={"joint1": 0.5, "joint3": 1.0}, passive=["joint2"])
        else:
            _robots[name] = uos.load_robot(name)
    return _robots[name]


class ZeroTorque(Supervisor):
    """A supervisor that applies no torque: the plant falls and its friction dissipates."""

    def __init__(self, r: uos.Robot):
        self.robot = r
        self.coords = uos.JointCoordinates(r, list(r.active_joints))
        self.active = list(self.coords.names)

    def reset(self) -> None:
        pass

    def step(self, t, q, v, brake_engaged):
        nan = np.full(self.robot.n_active, np.nan)
        return StepOutput(np.zeros(self.robot.n_active), "zero", self.coords.value(q), nan, nan, nan)


def energy(r: uos.Robot, q: np.ndarray, v: np.ndarray) -> float:
    """Mechanical energy [J] from 1/2 v^T M v (M with the rotor inertia) and Pinocchio's potential energy."""
    M = r.terms(q, np.zeros(r.nv)).M
    return 0.5 * v @ M @ v + pin.computePotentialEnergy(r.model, r.model.createData(), q)


def state_derivative(r: uos.Robot, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    n = r.nv
    q, v = x[:n], x[n:]
    return np.concatenate([v, pin.aba(r.model, r.model.createData(), q, v, u - r.damping * v)])


# ------------------------------------------------------------------------------------------------- the numerics
def test_rk4_stability_region():
    """The real-axis limit is where |R| = 1; the disc |h lambda| <= 2.0 of the left half-plane is inside the
    region with a margin; R(-2) = 1/3 exactly; the xarm7 step of the issue amplifies 76 times per step."""
    assert rk4_amplification(-RK4_REAL_LIMIT) == pytest.approx(1.0, abs=1e-12)
    assert rk4_amplification(-RK4_REAL_LIMIT * (1 + 1e-6)) > 1.0 > rk4_amplification(-RK4_REAL_LIMIT * (1 - 1e-6))
    assert rk4_amplification(-2.0) == pytest.approx(1.0 / 3.0, abs=1e-15)
    angles = np.linspace(np.pi / 2, 3 * np.pi / 2, 721)
    radii = np.linspace(0.0, H_LAMBDA_MAX * 1.3, 131)  # the worst direction's boundary lies at 2.616
    z = radii[:, None] * np.exp(1j * angles[None, :])
    assert rk4_amplification(z).max() <= 1.0 + 1e-12
    assert rk4_amplification(-7.35) == pytest.approx(76.08, abs=0.01)


@pytest.mark.parametrize("name", ["xarm7", "arai2dof", "vertical2", "chain4"])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_linearization_matches_finite_differences(name, seed):
    """The Jacobian of (v, a(q, v, u)) with viscous friction equals central differences of the state derivative."""
    r = robot(name)
    rng = np.random.default_rng(seed)
    q = r.configuration(rng.uniform(-np.pi, np.pi, r.nv))
    v = rng.normal(0.0, 1.0, r.nv)
    u = rng.normal(0.0, 1.0, r.nv)
    A = linearized_dynamics(r, q, v, u)
    x = np.concatenate([q, v])
    eps = 1e-6
    fd = np.column_stack([(state_derivative(r, x + eps * e, u) - state_derivative(r, x - eps * e, u)) / (2 * eps)
                          for e in np.eye(2 * r.nv)])
    assert np.abs(A - fd).max() <= 1e-5 * max(1.0, np.abs(fd).max())


def test_xarm7_stiffness_and_automatic_substeps():
    """xarm7's fastest mode is the viscous decay of M^-1 D, ~14700 1/s; the automatic step takes 15 substeps."""
    r = robot("xarm7")
    q = r.configuration(np.full(r.nv, 0.4))
    M = r.terms(q, np.zeros(r.nv)).M
    decay = np.linalg.eigvals(np.linalg.solve(M, np.diag(r.damping))).real.max()
    est = stiffness(r, q)
    assert est.damping_rate_1_s == pytest.approx(decay, rel=1e-9)
    assert 14000 < est.rate_1_s < 15000 and est.rate_1_s == pytest.approx(decay, rel=1e-4)
    assert est.h_lambda(0.0005) == pytest.approx(7.35, abs=0.01)
    assert not est.stable_at(0.0005) and est.stable_at(0.002 / 15)
    assert est.substeps_for(0.002) == 15 == math.ceil(0.002 * est.rate_1_s / 2.0)


@pytest.mark.parametrize("name,passive", [("arai2dof", None), ("planar3", None), ("vertical2", None),
                                          ("ur5", ["wrist_3_joint"]), ("panda", ["panda_joint1"]),
                                          ("z1", ["joint6"])])
def test_arms_of_the_package_keep_four_substeps(name, passive):
    """The bundled arms (and example-robot-data arms without stiff damping) keep today's 4 substeps at 2 ms over
    random postures and speeds; z1 (2 N m s/rad on light links) has the thinnest margin, h * rate < 1."""
    r = uos.load_robot(name, passive=passive)
    rng = np.random.default_rng(0)
    for _ in range(20):
        est = stiffness(r, r.configuration(rng.uniform(-np.pi, np.pi, r.nv)), rng.normal(0.0, 2.0, r.nv))
        assert est.substeps_for(0.002) == 4 and est.h_lambda(0.0005) < 1.0


def test_automatic_step_gives_todays_numbers_on_the_paper_arm(arai):
    """substeps=None (the default) gives exactly the numbers of substeps=4 on arai2dof, and logs its choice."""
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"], uos.PIDGains.triple_pole(10.0))
    q0 = np.array([-0.84, 1.68])
    auto = uos.simulate(arai, ctrl, q0, duration=0.5, reference=uos.Step([0.05]))
    fixed = uos.simulate(arai, ctrl, q0, duration=0.5, reference=uos.Step([0.05]), substeps=4)
    assert np.array_equal(auto.q, fixed.q) and np.array_equal(auto.tau, fixed.tau)
    assert auto.meta["substeps"] == 4 and auto.meta["substeps_mode"] == "automatic"
    assert fixed.meta["substeps_mode"] == "explicit" and auto.meta["substeps_history"] == [[0, 4]]
    assert 0 < auto.meta["stiffness_1_s"] < 20 and auto.meta["h_lambda"] < 0.01
    assert auto.meta["closed_loop_pole_rad_s"] == pytest.approx(10.0, rel=1e-4)


def test_closed_loop_pole_is_the_triple_root():
    pid = uos.OperationalSpaceController(robot("arai2dof"), uos.Cartesian(robot("arai2dof")), ["y"],
                                         uos.PIDGains.triple_pole(25.0)).pid
    assert closed_loop_pole(pid) == pytest.approx(25.0, rel=1e-4)


@pytest.mark.parametrize("bad", [0, -1, 2.5, "4", True, float("nan")])
def test_bad_substeps_are_refused(arai, bad):
    ctrl = uos.OperationalSpaceController(arai, uos.Cartesian(arai), ["y"])
    with pytest.raises(ValueError, match=r"substeps = .* is invalid: it must be an integer >= 1.* or None"):
        uos.simulate(arai, ctrl, np.array([-0.84, 1.68]), duration=0.01, reference=uos.Step([0.0]), substeps=bad)


# --------------------------------------------------------------------------------------------------- the guard
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_energy_guard_accepts_accurate_periods(seed):
    """No false alarm: accurate RK4 periods under random states and torques pass, and they satisfy the
    work-energy inequality E1 - E0 <= tau . dq_active computed independently."""
    r = robot("arai2dof")
    rng = np.random.default_rng(seed)
    q = r.configuration(rng.uniform(-np.pi, np.pi, r.nv))
    v = rng.normal(0.0, 3.0, r.nv)
    tau = rng.normal(0.0, 5.0, r.n_active)
    q1, v1 = FreeRK4(r, 0.0005, 4).period(q, v, tau)
    work = tau @ (q1 - q)[r.active_idx]
    assert energy(r, q1, v1) - energy(r, q, v) <= work + 1e-9
    guard = StepControl(r, 0.002, 4)
    guard.start(q, v)
    assert guard.accept(q, v, q1, v1, tau)


def test_energy_guard_catches_the_blow_up_and_the_automatic_step_redoes_it():
    """One xarm7 period at 4 substeps (h lambda = 7.35) from a slow state gains energy no torque gave; the
    automatic mode's refine picks the 15 substeps the stiffness needs, whose period passes."""
    r = robot("xarm7")
    q = r.configuration(np.full(r.nv, 0.4))
    v = np.full(r.nv, 0.1)
    tau = np.zeros(r.n_active)
    guard = StepControl(r, 0.002, None)
    guard.start(q, v)
    assert guard.substeps == 15
    guard.substeps = 4  # as if the stiffness had risen since the last estimate
    q1, v1 = FreeRK4(r, 0.002 / 4, 4).period(q, v, tau)
    assert energy(r, q1, v1) > energy(r, q, v) * 10 + 1.0  # the blow-up is not physics: zero torque, D >= 0
    assert not guard.accept(q, v, q1, v1, tau)
    assert guard.refine(q, v, tau) and guard.substeps == 15
    q1, v1 = FreeRK4(r, 0.002 / 15, 15).period(q, v, tau)
    assert guard.accept(q, v, q1, v1, tau) and energy(r, q1, v1) < energy(r, q, v)
    assert not guard.refine(q, v, tau)  # 15 substeps resolve it: a second failure would not be the step's fault


# ------------------------------------------------------------------------------------------- zero torque, runs
@pytest.mark.parametrize("name,substeps", [("xarm7", 15), ("chain4", None)])
def test_zero_torque_never_diverges_and_energy_decays(name, substeps):
    """A plant stable at zero torque: the automatic step runs it, its energy never increases (D >= 0, no torque),
    and the run equals one at twice as many substeps to integration accuracy."""
    r = robot(name)
    q0 = r.configuration(np.full(r.nv, 0.4))
    est = stiffness(r, q0)
    assert est.h_lambda(0.0005) > RK4_REAL_LIMIT  # today's 4 substeps are unstable on this plant
    log = uos.simulate(r, ZeroTorque(r), q0, duration=0.6)
    chosen = log.meta["substeps"]
    assert chosen == (substeps or est.substeps_for(0.002)) and log.meta["substeps_mode"] == "automatic"
    assert log.meta["stiffness_1_s"] >= est.rate_1_s and log.meta["h_lambda"] <= H_LAMBDA_MAX
    E = np.array([energy(r, q, v) for q, v in zip(log.q, log.v, strict=True)])
    assert np.diff(E).max() <= 1e-9 * (1 + np.abs(E).max()) and E[-1] < E[0] - 1e-4
    fine = uos.simulate(r, ZeroTorque(r), q0, duration=0.6, substeps=2 * chosen)
    assert np.abs(fine.q - log.q).max() < 1e-7 and np.abs(fine.v - log.v).max() < 1e-5


def test_unstable_explicit_step_is_refused_before_it_blows_up():
    """substeps=4 on xarm7 (the issue's run): a StiffnessError at t = 0 that names the stiffness, h*lambda and the
    substeps that would do; no torque reached the log."""
    r = robot("xarm7")
    with pytest.raises(uos.StiffnessError) as info:
        uos.simulate(r, ZeroTorque(r), r.configuration(np.full(r.nv, 0.4)), duration=0.1, substeps=4)
    e = info.value
    assert isinstance(e, uos.SimulationError) and e.predicted and e.substeps_needed == 15 and e.substeps == 4
    assert e.h_lambda == pytest.approx(7.35, abs=0.01) and e.stiffness_1_s == pytest.approx(14706, rel=1e-3)
    msg = str(e)
    for part in ("t = 0.0000 s", "1.471e+04 1/s", "h*lambda = 7.35", "substeps=15", "substeps=None"):
        assert part in msg, (part, msg)


# ---------------------------------------------------------------------------------------------- closed loops
def _closed_loop(name: str, q0, step, duration: float, **kwargs):
    r = robot(name)
    if name == "chain3":
        coords = uos.Cartesian(r, axes="xy")
    else:
        coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, list(r.active_joints[-3:])))
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names[: r.n_active]), uos.PIDGains.triple_pole(10.0))
    q = r.configuration(np.array(q0))
    x0 = coords.value(q)
    return uos.simulate(r, ctrl, q, duration=duration, reference=MinimumJerk(x0, x0 + np.array(step), 0.5), **kwargs)


CLOSED_LOOPS = {
    "xarm7_j3": ([0.13, 1.48, 1.28, -0.01, 1.4, 0.8, -0.74], [0.01, 0, 0, 0, 0, 0], 15),
    "chain3": ([0.3, 1.2, -0.8], [0.01, 0.0], 7),
}


@pytest.mark.parametrize("name", list(CLOSED_LOOPS))
def test_stiff_closed_loop_never_diverges(name):
    """A 1 cm move on a stiff plant: the automatic step runs it (bounded error and speeds), equal to a run at three
    times the substeps to integration accuracy; the explicit 4 substeps are refused with the fix."""
    q0, step, expected = CLOSED_LOOPS[name]
    log = _closed_loop(name, q0, step, 1.0)
    assert log.meta["substeps"] == expected and len(log) == 501
    assert np.abs(log.error).max() < 0.02 and np.abs(log.v).max() < 5.0 and np.isfinite(log.tau).all()
    fine = _closed_loop(name, q0, step, 1.0, substeps=3 * expected)
    # at h lambda ~ 2 RK4 is stable but resolves the fast viscous transients roughly: 3.3e-5 rad on chain3 (the
    # loop re-excites them every period), 1e-7 at h lambda ~ 1
    assert np.abs(fine.q - log.q).max() < (1e-4 if name == "chain3" else 1e-6)
    with pytest.raises(uos.StiffnessError, match=f"substeps={expected} or more"):
        _closed_loop(name, q0, step, 1.0, substeps=4)


def test_physical_divergence_names_the_torque_not_the_step():
    """ur5 with the elbow passive falls (the test of test_mujoco): the torque runs away. The error says the step
    resolves the plant and names the torque against the URDF effort limit, with the fix (the limit lifted for the
    run: applied, it would clip the torque and the run would end at a singularity instead)."""
    r = uos.load_robot("ur5", passive=["elbow_joint"])
    coords = uos.Stack(uos.Cartesian(r, axes="xyz"), uos.JointCoordinates(r, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names), uos.PIDGains.triple_pole(10.0))
    q0 = np.array([0.2, -0.9, 1.3, -1.9, 1.2, 0.3])
    x0 = coords.value(q0)
    ref = uos.MinimumJerk(x0, x0 + np.array([0.003, -0.002, 0.004, 0.0, 0.0]), 0.5)
    with pytest.raises(uos.SimulationError) as info:
        uos.simulate(r, ctrl, q0, duration=0.5, reference=ref, torque_limit=np.inf)
    e = info.value
    assert not isinstance(e, uos.StiffnessError)
    msg = str(e)
    assert "the step is not the cause" in msg and "URDF effort limit 150 N m" in msg and "torque_limit" in msg
    assert np.abs(e.log.tau[-1]).max() > 1e5 and e.log.events_of("error")


# ----------------------------------------------------------------------------------------------------- MuJoCo
def test_mujoco_gets_the_same_automatic_step(tmp_path, monkeypatch):
    """MuJoCo on xarm7 at zero torque: the same 15 substeps, the same motion as the Pinocchio engine, and an
    explicit unstable step refused before MuJoCo warns (no MUJOCO_LOG.TXT)."""
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    r = robot("xarm7")
    q0 = r.configuration(np.full(r.nv, 0.4))
    ours = uos.simulate(r, ZeroTorque(r), q0, duration=0.2)
    theirs = uos.simulate(r, ZeroTorque(r), q0, duration=0.2, engine="mujoco")
    assert theirs.meta["substeps"] == 15 and theirs.meta["timestep_s"] == pytest.approx(0.002 / 15)
    assert np.abs(ours.q - theirs.q).max() < 1e-6
    with pytest.raises(uos.StiffnessError, match="mujoco plant would blow up"):
        uos.simulate(r, ZeroTorque(r), q0, duration=0.2, engine="mujoco", substeps=4)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_cli_simulate_takes_substeps(tmp_path, capsys):
    from underactuated_os.cli.main import main

    assert main(["simulate", "arai2dof", "--duration", "0.05", "--substeps", "8", "--out", str(tmp_path)]) == 0
    assert "8 integration substeps per period, explicit" in capsys.readouterr().out
    log = uos.SimulationLog.load(tmp_path / "simulate.npz")
    assert log.meta["substeps"] == 8
