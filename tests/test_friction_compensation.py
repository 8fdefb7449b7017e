"""Dry-friction compensation in the operational-space law (controllers/friction_compensation.py): its torque against
the formula and the model's smooth form, the law with it against the square system on the frictional terms and
against ``pin.aba`` with the plant's sliding friction (the passive rows), the fast path against the general one,
and in closed loop on the stick-slip plant: the paper's Fig. 6(a) step with DFKI's identified Coulomb levels
(0.16 / 0.12 N m), where without compensation the active joint sticks short of the target.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.controllers import law, predicted_accelerations
from underactuated_os.exceptions import InvalidArgument, InvalidArgumentType
from underactuated_os.studies.paper.experiments import setup_experiment

DFKI = {"joint1": 0.16, "joint2": 0.12}
"""DFKI's identified Coulomb friction of its double pendulum [N m] (issue 16), on the paper's arm."""


@pytest.fixture(scope="module")
def arai_dry():
    return uos.load_robot("arai2dof", friction=DFKI, static_friction={"joint1": 0.2, "joint2": 0.15})


def _controller(robot, comp=None, pole=10.0, active="y", general=False):
    """A controller of the tip's y; ``general``: its fast path off, every command on the general path."""
    ctrl = uos.OperationalSpaceController(robot, uos.Cartesian(robot, axes="xy"), [active],
                                          uos.PIDGains.triple_pole(pole), friction_compensation=comp)
    if general:
        ctrl.fast = None
    return ctrl


def _state(robot, rng, speed=1.0):
    """A random state around the paper's start pose (-0.84, 1.68), clear of y's dynamic singularities."""
    probe = _controller(robot)
    while True:
        q = robot.configuration(np.array([rng.uniform(-1.2, -0.4), rng.uniform(1.2, 2.2)]))
        if probe.measure(q) > 0.05:
            return q, rng.uniform(-speed, speed, robot.nv)


# ---------------------------------------------------------------------------------------------------- the torque
@settings(max_examples=60, deadline=None)
@given(v=st.lists(st.floats(-0.5, 0.5), min_size=2, max_size=2), db=st.floats(0.0, 0.05), ve=st.floats(1e-4, 0.1))
def test_compensation_torque_is_the_formula(arai_dry, v, db, ve):
    """F(v) sign(v) tanh(max(|v| - v_d, 0) / v_eps), computed here from the levels; odd in v; zero in the band."""
    v = np.array(v)
    comp = uos.FrictionCompensation(arai_dry, dead_band_rad_s=db, smoothing_rad_s=ve)
    fc = np.array([0.16, 0.12])  # no Stribeck velocity: the sliding level is the Coulomb level
    expected = fc * np.sign(v) * np.tanh(np.maximum(np.abs(v) - db, 0.0) / ve)
    np.testing.assert_allclose(comp.torque(v), expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(comp.torque(-v), -comp.torque(v))
    assert np.all(comp.torque(v)[np.abs(v) <= db] == 0.0)


def test_default_form_is_the_models_smooth_friction_and_the_masks(arai_dry):
    """Without a dead band it is exactly what Robot.terms(dry_friction=True) adds; active=/passive= pick rows."""
    rng = np.random.default_rng(1)
    both = uos.FrictionCompensation(arai_dry)
    only_a = uos.FrictionCompensation(arai_dry, passive=False)
    only_p = uos.FrictionCompensation(arai_dry, active=False)
    for _ in range(5):
        q, v = _state(arai_dry, rng, 0.05)
        added = arai_dry.terms(q, v, dry_friction=True).b - arai_dry.terms(q, v).b
        np.testing.assert_allclose(both.torque(v), added, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(only_a.torque(v), [both.torque(v)[0], 0.0])
        np.testing.assert_array_equal(only_p.torque(v), [0.0, both.torque(v)[1]])
    # with a Stribeck rise the level is the model's sliding level at v
    stribeck = arai_dry.copy(dry_friction=arai_dry.dry_friction.with_levels(stribeck_rad_s=[0.05, 0.02]))
    comp = uos.FrictionCompensation(stribeck, active=False)
    for _ in range(5):
        _, v = _state(arai_dry, rng, 0.1)
        np.testing.assert_allclose(comp.torque(v), [0.0, stribeck.dry_friction.torque(v)[1]], rtol=0, atol=1e-15)
        fs, fc, vs = 0.15, 0.12, 0.02
        level = fc + (fs - fc) * np.exp(-(v[1] / vs) ** 2)
        np.testing.assert_allclose(comp.torque(v)[1], level * np.tanh(v[1] / 0.01), rtol=1e-12)
    # far beyond the dead band and the smoothing it is the whole level
    db = uos.FrictionCompensation(arai_dry, dead_band_rad_s=0.01, smoothing_rad_s=1e-3)
    np.testing.assert_allclose(db.torque(np.array([0.2, -0.2])), [0.16, -0.12], rtol=1e-15)
    assert np.all(db.torque(np.array([0.01, -0.01])) == 0.0)
    # continuous at the band's edge: 1e-9 beyond it, the torque is F * 1e-9 / v_eps
    np.testing.assert_allclose(db.torque(np.array([0.01 + 1e-9, 0.0]))[0], 0.16 * 1e-6, rtol=1e-6)


def test_bad_settings_are_refused(arai, arai_dry, planar3):
    with pytest.raises(InvalidArgument, match="friction"):
        uos.FrictionCompensation(arai)  # no dry friction on the bundled arm
    with pytest.raises(InvalidArgument, match="active"):
        uos.FrictionCompensation(arai_dry, active=False, passive=False)
    with pytest.raises(InvalidArgument, match="dead_band_rad_s"):
        uos.FrictionCompensation(arai_dry, dead_band_rad_s=-1.0)
    with pytest.raises(InvalidArgument, match="smoothing_rad_s"):
        uos.FrictionCompensation(arai_dry, smoothing_rad_s=0.0)
    with pytest.raises(InvalidArgument, match="friction"):
        uos.FrictionCompensation(arai_dry, friction=uos.DryFriction.from_levels(3, coulomb=0.1))
    with pytest.raises(InvalidArgumentType, match="friction_compensation"):
        _controller(arai_dry, comp="yes")
    other = uos.load_robot("planar3", friction=0.1)
    with pytest.raises(InvalidArgumentType, match="friction_compensation"):
        _controller(arai_dry, comp=uos.FrictionCompensation(other))
    assert _controller(arai_dry, comp=False).friction_compensation is None
    assert isinstance(_controller(arai_dry, comp=True).friction_compensation, uos.FrictionCompensation)


# ---------------------------------------------------------------------------------------------------- the law
def test_off_by_default_the_law_ignores_the_models_dry_friction(arai_dry):
    """A controller on a frictional model without compensation computes the law of the rigid body (as before)."""
    ctrl = _controller(arai_dry, general=True)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, v = _state(arai_dry, rng)
        cmd = ctrl.command(q, v, np.array([0.02]))
        ctrl.reset()
        s = ctrl.coords.evaluate(q, v)
        t = arai_dry.terms(q, v)
        tau, qdd = law.square_system(s.jacobian[[1]], s.bias[[1]], t.M_a, t.b_a, t.M_p, t.b_p, cmd.xdd_cmd)
        np.testing.assert_array_equal(cmd.tau, tau)
        np.testing.assert_array_equal(cmd.qdd, qdd)


def test_law_with_compensation_against_the_frictional_terms_and_aba(arai_dry):
    """With compensation the torque is the square system on b + tau_f(v), and its accelerations are the forward
    dynamics (pin.aba) of the model under [tau; 0] against the smooth friction.
    """
    ctrl = _controller(arai_dry, comp=True, general=True)
    m, d = arai_dry.model, arai_dry.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(8):
        q, v = _state(arai_dry, rng, 0.05)
        cmd = ctrl.command(q, v, np.array([0.02]))
        ctrl.reset()
        s = ctrl.coords.evaluate(q, v)
        t = arai_dry.terms(q, v, dry_friction=True)
        tau, _ = law.square_system(s.jacobian[[1]], s.bias[[1]], t.M_a, t.b_a, t.M_p, t.b_p, cmd.xdd_cmd)
        np.testing.assert_allclose(cmd.tau, tau, rtol=1e-12, atol=1e-12)
        u = np.array([cmd.tau[0], 0.0]) - arai_dry.damping * v - arai_dry.dry_friction.torque(v)
        np.testing.assert_allclose(cmd.qdd, pin.aba(m, d, q, v, u), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(predicted_accelerations(ctrl, q, v, cmd.tau), cmd.qdd, rtol=1e-9, atol=1e-9)
        # eq. (11) with H = J^-1 on the same compensated terms
        np.testing.assert_allclose(ctrl.eq11(q, v, cmd.xdd_cmd), cmd.tau, rtol=1e-9, atol=1e-9)


def test_passive_rows_hold_for_a_sliding_passive_joint(arai_dry):
    """With the passive joint sliding (|v| >> v_eps), the law's accelerations are the plant's: pin.aba with the
    stick-slip plant's sliding friction -F_c sign(v) on both joints; without the passive term they are not.
    """
    with_p = _controller(arai_dry, comp=True)
    without_p = _controller(arai_dry, comp=uos.FrictionCompensation(arai_dry, passive=False))
    m, d = arai_dry.model, arai_dry.model.createData()
    fc = arai_dry.dry_friction.coulomb_N_m
    rng = np.random.default_rng(4)
    for _ in range(6):
        q, _ = _state(arai_dry, rng)
        v = rng.choice([-1.0, 1.0], 2) * rng.uniform(0.5, 1.0, 2)  # tanh(50) == 1 in floating point
        for ctrl, holds in ((with_p, True), (without_p, False)):
            cmd = ctrl.command(q, v, np.array([0.02]))
            ctrl.reset()
            plant = pin.aba(m, d, q, v, np.array([cmd.tau[0], 0.0]) - arai_dry.damping * v - fc * np.sign(v))
            gap = np.abs(cmd.qdd - plant).max()
            assert (gap < 1e-9) if holds else (gap > 1e-2), gap


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), db=st.sampled_from([0.0, 0.02]))
def test_fast_path_includes_the_compensation(arai_dry, seed, db):
    """The lean path decides (it is not switched off) and returns the general path's command to 1e-12."""
    comp = uos.FrictionCompensation(arai_dry, dead_band_rad_s=db)
    fast, general = _controller(arai_dry, comp=comp), _controller(arai_dry, comp=comp, general=True)
    assert fast.fast is not None
    rng = np.random.default_rng(seed)
    q, v = _state(arai_dry, rng, 0.1)
    x = np.array([rng.uniform(-0.05, 0.05)])
    lean = fast.fast(fast, q, v, x, None, None)
    assert lean is not None
    ref = general.command(q, v, x)
    for a, b in zip(lean, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_the_compiled_law_refuses_a_compensating_controller(arai_dry):
    from underactuated_os.engines.compiled.model_data import law_data
    from underactuated_os.exceptions import CompiledBackendError
    assert "UOS_KP" in law_data(_controller(arai_dry), 0.002)  # the same controller without compensation is fine
    with pytest.raises(CompiledBackendError, match="compensation"):
        law_data(_controller(arai_dry, comp=True), 0.002)


# ---------------------------------------------------------------------------------------------------- closed loop
def _fig6a(comp, pole: float, duration: float, substeps: int | None = None):
    """The Fig. 6(a) step (y active, 0 -> 0.05 m) on arai2dof with DFKI's Coulomb friction, plant = model."""
    robot = uos.load_robot("arai2dof", friction=DFKI)
    s = setup_experiment("fig6a", robot=robot, pole_rad_s=pole)
    ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], uos.PIDGains.triple_pole(pole),
                                          friction_compensation=comp and uos.FrictionCompensation(robot))
    return uos.simulate(robot, ctrl, s.q0, reference=s.reference, duration=duration, substeps=substeps)


def _steady_and_sticks(log, window_s=0.2):
    e = np.abs(log.error[:, 0])
    steady = float(e[log.t >= log.t[-1] - window_s - 1e-12].max())
    stuck = log.v[:, 0] == 0.0  # the stick-slip plant holds a stuck joint at exactly zero
    return steady, int(np.count_nonzero(np.diff(stuck.astype(int)) == 1)), bool(stuck[-1])


def test_compensation_removes_the_active_joints_friction_error_fast():
    """Triple pole 20 rad/s, 1.5 s: without compensation the active joint sticks short of the target (the plant
    holds it at v = 0 exactly to the end) with some 7 um left; with it the error keeps decaying, to < 1 um.
    """
    steady0, sticks0, stuck0 = _steady_and_sticks(_fig6a(False, 20.0, 1.5, substeps=2))
    steady1, sticks1, stuck1 = _steady_and_sticks(_fig6a(True, 20.0, 1.5, substeps=2))
    assert stuck0 and sticks0 >= 1 and steady0 > 3e-6, (steady0, sticks0)
    assert not stuck1 and sticks1 == 0 and steady1 < 1e-6 and steady1 < steady0 / 20, (steady1, sticks1)


@pytest.mark.slow
def test_compensation_removes_the_active_joints_friction_error_on_the_papers_step():
    """The paper's gains (triple pole 10 rad/s), 4 s: 10 um left without compensation (stuck since ~2 s), < 0.1 um
    with it (the paper measured 0.14 mm on hardware).
    """
    steady0, _, stuck0 = _steady_and_sticks(_fig6a(False, 10.0, 4.0))
    steady1, sticks1, stuck1 = _steady_and_sticks(_fig6a(True, 10.0, 4.0))
    assert stuck0 and steady0 > 5e-6
    assert not stuck1 and sticks1 == 0 and steady1 < 1e-7


def test_compensation_on_mujocos_frictionloss():
    """The same fast case on an independent friction model, MuJoCo's frictionloss (a soft constraint: a joint at
    rest creeps at ~1e-6 rad/s instead of sticking): some 8 um left without compensation, over 20 times less with.
    """
    pytest.importorskip("mujoco")
    robot = uos.load_robot("arai2dof", friction=DFKI)
    s = setup_experiment("fig6a", robot=robot, pole_rad_s=20.0)
    steady = []
    for comp in (None, True):
        ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], uos.PIDGains.triple_pole(20.0),
                                              friction_compensation=comp)
        log = uos.simulate(robot, ctrl, s.q0, reference=s.reference, duration=1.5, engine="mujoco")
        steady.append(_steady_and_sticks(log)[0])
    assert steady[0] > 3e-6 and steady[1] < steady[0] / 20, steady


def test_passive_rows_in_closed_loop_on_the_papers_ramp():
    """Fig. 7(a)'s ramp of y with 0.02 N m of Coulomb friction on the passive elbow only (it slides most of the
    run): the friction's effect on the error, its deviation from the frictionless run's, is 0.5 mm when the law
    ignores it and over 5 times less with the passive joint's friction in the passive rows.
    """
    ideal = uos.load_robot("arai2dof")
    s0 = setup_experiment("fig7a", robot=ideal)
    reference = uos.simulate(ideal, s0.controller, s0.q0, reference=s0.reference, duration=1.0)
    robot = uos.load_robot("arai2dof", friction={"joint1": 0.0, "joint2": 0.02})
    s = setup_experiment("fig7a", robot=robot)
    effect = []
    for comp in (None, uos.FrictionCompensation(robot, active=False)):
        ctrl = uos.OperationalSpaceController(robot, s.controller.coords, ["y"], s.controller.gains,
                                              friction_compensation=comp)
        log = uos.simulate(robot, ctrl, s.q0, reference=s.reference, duration=1.0)
        assert np.mean(log.v[1:, 1] != 0.0) > 0.5  # the passive joint slides most of the time
        effect.append(float(np.abs(log.error[:, 0] - reference.error[:, 0]).max()))
    assert effect[0] > 2e-4 and effect[1] < effect[0] / 5, effect
