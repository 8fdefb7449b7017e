"""The robustness campaign's dry-friction axes (studies/robustness/friction_axes.py): the levels they give the plant's
DryFriction, per joint kind; the other axes leave the plant's friction alone; a breakaway level beyond any torque
holds its joints exactly still in a closed-loop run, and the simulator's stick-slip sees the axis' joints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from underactuated_os.studies.robustness import (
    AXES,
    DEFAULT_SIZES,
    FRICTION_AXES,
    PLANT_AXES,
    SCENARIOS,
    Perturbation,
    PerturbationError,
    default_perturbations,
    perturbed_robot,
    plant_friction,
    run_scenario,
)
from underactuated_os.studies.robustness.friction_axes import SLIDING_FRACTION
from underactuated_os.studies.robustness.plants import draw_numbers, plant_from_draws

SHORT_STEP = dataclasses.replace(SCENARIOS["step"], duration_s=0.6, settle_s=0.4)


def test_friction_axes_are_plant_axes_with_sizes():
    for a in FRICTION_AXES:
        assert a in PLANT_AXES and AXES[a].unit == "N m" and not AXES[a].random
        sizes = DEFAULT_SIZES[a]
        assert len(sizes) == 5 and list(sizes) == sorted(sizes) and sizes[0] > 0
        assert [p.size for p in default_perturbations([a])] == list(sizes)
    with pytest.raises(PerturbationError):
        Perturbation("active_coulomb", -0.1)


@pytest.mark.parametrize(("axis", "size", "coulomb", "static"), [
    ("active_coulomb", 0.3, [0.3, 0.0], [0.3, 0.0]),
    ("passive_coulomb", 0.02, [0.0, 0.02], [0.0, 0.02]),
    ("active_static", 0.4, [0.4 * SLIDING_FRACTION, 0.0], [0.4, 0.0]),
    ("passive_static", 0.1, [0.0, 0.1 * SLIDING_FRACTION], [0.0, 0.1]),
])
def test_axis_levels_per_joint(arai, axis, size, coulomb, static):
    plant = perturbed_robot(arai, np.random.default_rng(0), {axis: size})
    f = plant.dry_friction
    assert f is not None
    np.testing.assert_allclose(f.coulomb_N_m, coulomb, rtol=0, atol=1e-15)
    np.testing.assert_allclose(f.static_N_m, static, rtol=0, atol=1e-15)
    assert arai.dry_friction is None  # the nominal model is not touched


def test_axes_add_to_the_arms_own_friction(arai):
    own = arai.copy(dry_friction=plant_friction(arai, {"active_coulomb": 0.1, "passive_static": 0.2}))
    f = plant_friction(own, {"active_coulomb": 0.05, "passive_coulomb": 0.01})
    np.testing.assert_allclose(f.coulomb_N_m, [0.15, 0.1 + 0.01], atol=1e-15)
    np.testing.assert_allclose(f.static_N_m, [0.15, 0.2 + 0.01], atol=1e-15)


def test_other_axes_leave_no_dry_friction(arai):
    draws = draw_numbers(np.random.default_rng(3), arai)
    for axis in ("mass", "friction", "payload", "passive_friction"):
        assert plant_from_draws(arai, draws, {axis: 0.2}).dry_friction is None
    assert plant_friction(arai, {"mass": 0.3}) is None


@pytest.mark.parametrize(("axis", "held"), [("passive_static", 1), ("active_static", 0)])
def test_breakaway_beyond_every_torque_holds_the_joint_exactly(arai, axis, held):
    """A breakaway level of 1e4 N m is beyond any torque of the run: the joint never leaves its initial angle (the
    event-exact stick keeps v = 0 exactly). With the passive joint stuck the motor still turns joint 1; with the
    motor's joint stuck nothing moves (no gravity in the plane, the passive joint starts at rest and nothing
    accelerates it).
    """
    plant = plant_from_draws(arai, draw_numbers(np.random.default_rng(0), arai), {axis: 1e4})
    rec, log = run_scenario(SHORT_STEP, plant, arai)
    assert log is not None and len(log) > 10
    assert np.all(log.q[:, held] == log.q[0, held]) and np.all(log.v[:, held] == 0.0)
    if held == 1:
        assert np.ptp(log.q[:, 0]) > 1e-3
    else:
        assert np.all(log.q[:, 1] == log.q[0, 1])
    assert log.meta["dry_friction_joints"] == [arai.joint_names[held]]
