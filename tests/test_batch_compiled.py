"""simulate_batch(..., jit=True): the whole run compiled with numba. Every plant's log against its own simulate to
1e-9 (arai2dof, planar3 with one and two passive joints, a 6-DOF UR5; differing parameters, references, initial
states, sensor seeds, torque limits, limit events), the reruns the guards decide, the generated module's reuse.
Skipped without numba (the batch-jit extra). The compilation is cached on disk (numba's cache beside the package):
the first run of this file on a machine compiles for some 30 to 60 s, later runs load it.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from support.batch import assert_close_records, assert_same_log, perturbed
from support.robots import edited_robot

import underactuated_os as uos
from underactuated_os.batch import BatchUnsupported, simulate_batch
from underactuated_os.batch.law import BatchLaw
from underactuated_os.batch.symbolic import TapedPlants
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.studies.robustness import Perturbation, SerialExecutor, batched, robustness_campaign
from underactuated_os.studies.robustness.friction_axes import plant_friction
from underactuated_os.studies.robustness.scenarios import SCENARIOS, StepScenario

pytest.importorskip("numba")

from underactuated_os.batch import compiled  # noqa: E402  (numba present)


def _against_simulate(plants, controller, q0s, v0s, duration, **per_plant):
    """The compiled batch and each plant's own simulate; per_plant: keyword -> list of N values."""
    res = simulate_batch(plants, controller, q0s, v0s, duration, 0.002, jit=True,
                         **{k: (list(v) if k != "reference" else v) for k, v in per_plant.items()})
    for k, plant in enumerate(plants):
        kw = {key: vals[k] for key, vals in per_plant.items()}
        try:
            log, err = uos.simulate(plant, controller, q0s[k], None if v0s is None else v0s[k], duration, 0.002,
                                    **kw), None
        except uos.UnderactuatedError as e:
            log, err = e.log, e
        assert type(res.errors[k]) is type(err), k
        assert_same_log(res.logs[k], log)
    return res


def test_arai_sensors_limits_references_initial_states(arai):
    """Perturbed plants, each with its own sensor (noise on positions, velocities, both, an encoder; own seeds),
    torque limit (one that saturates), reference and initial state.
    """
    sc = StepScenario(duration_s=0.2)
    sup, q0 = sc.setup(arai.copy(), "nominal")
    ctrl = sup.controller
    plants = perturbed(arai, np.random.default_rng(0), 6)
    sensors = [None, uos.Sensor(position_noise_std=1e-4, seed=5), uos.Sensor(velocity_noise_std=1e-2, seed=6),
               uos.Sensor(position_noise_std=1e-4, velocity_noise_std=1e-3, seed=7), uos.Sensor(counts_per_rev=1024),
               uos.Sensor(counts_per_rev=4096, position_noise_std=2e-4, seed=8)]
    limits = [None, None, 2.0, None, None, 0.5]
    refs = [uos.Step([0.05 - 0.005 * k], initial=[0.0]) for k in range(6)]
    q0s = np.array([q0 + [0.01 * k, -0.01 * k] for k in range(6)])
    v0s = np.array([[0.05 * k, -0.02 * k] for k in range(6)])
    res = _against_simulate(plants, ctrl, q0s, v0s, sc.duration_s, sensor=sensors, torque_limit=limits,
                            reference=refs)
    assert res.rerun == {} and res.logs[5].saturated.any()


def test_planar3_ramp_with_limit_events(tmp_path):
    """Three joints, the passive one with position and velocity limits it crosses (reported as events)."""
    robot = edited_robot(tmp_path, "planar3", {"joint3": {"type": "revolute", "limits": (0.58, 0.62)}})
    coords = Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y"], uos.PIDGains.triple_pole(10.0), dt=0.002)
    q0 = np.array([0.3, 0.8, 0.6])
    x0 = robot.frame_position(q0)[:2]
    refs = [uos.Ramp(x0, [0.05, -0.05 + 0.02 * k], 0.05) for k in range(4)]
    plants = perturbed(robot, np.random.default_rng(2), 4)
    sensors = [uos.Sensor(position_noise_std=1e-5, seed=k) for k in range(4)]
    res = _against_simulate(plants, ctrl, np.broadcast_to(q0, (4, 3)), None, 0.12, reference=refs, sensor=sensors)
    assert res.rerun == {}
    assert all(res.logs[k].meta["position_limit_samples"] > 0 for k in range(4))


def test_two_passive_joints(planar3_two_passive):
    """One active component, two passive joints: the coupling measure of the batch's SVD branch."""
    robot = planar3_two_passive
    coords = Cartesian(robot, axes="x")
    ctrl = uos.OperationalSpaceController(robot, coords, ["x"], uos.PIDGains.triple_pole(10.0), dt=0.002,
                                          singularity_threshold=1e-3)
    q0 = np.array([0.3, 0.8, 0.6])
    x0 = robot.frame_position(q0)[:1]
    plants = perturbed(robot, np.random.default_rng(3), 3, size=0.1)
    refs = [uos.Step(x0 + 0.002 * (k + 1), initial=x0) for k in range(3)]
    _against_simulate(plants, ctrl, np.broadcast_to(q0, (3, 3)), None, 0.1, reference=refs)


@pytest.mark.parametrize("passive, joints, q0, step", [
    ("elbow_joint", ["wrist_2_joint", "wrist_3_joint"], [0.2, -1.0, 1.2, -0.8, 1.0, 0.3], [0.01, 0, -0.01, 0.02, 0]),
    ("wrist_3_joint", ["wrist_1_joint", "wrist_2_joint"], [0.04, 1.35, -1.07, 1.35, -0.56, -0.23], [0.01, 0, 0, 0, 0]),
], ids=["elbow", "wrist_3"])
def test_six_dof_ur5(passive, joints, q0, step):
    """A 6-DOF arm, one passive joint, the tip's xyz and two joint angles active; sensors with their own seeds."""
    robot = uos.load_robot("ur5", passive=[passive])
    coords = Stack(Cartesian(robot, axes="xyz"), JointCoordinates(robot, joints))
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y", "z", *joints], uos.PIDGains.triple_pole(10.0),
                                          dt=0.002)
    q0 = np.array(q0)
    x0 = coords.evaluate(q0, np.zeros(6)).value[list(ctrl.active_rows)]
    plants = perturbed(robot, np.random.default_rng(4), 3, size=0.2)
    refs = [uos.Step(x0 + (1 - 0.2 * k) * np.array(step), initial=x0) for k in range(3)]
    sensors = [None, uos.Sensor(position_noise_std=1e-5, seed=1), uos.Sensor(velocity_noise_std=1e-4, seed=2)]
    res = _against_simulate(plants, ctrl, np.broadcast_to(q0, (3, 6)), None, 0.06, reference=refs, sensor=sensors)
    assert res.rerun == {}


def test_singular_plant_is_rerun_with_its_error(arai):
    """A reference through the dynamic singularity: the compiled run drops that plant at the threshold, simulate
    runs it again and returns its error and log so far; the other plant stays in the batch.
    """
    coords = Cartesian(arai, axes="xy")
    ctrl = uos.OperationalSpaceController(arai, coords, ["y"], uos.PIDGains.triple_pole(10.0), dt=0.002,
                                          singularity_threshold=0.05)
    _, q0 = SCENARIOS["step"].setup(arai.copy(), "nominal")
    refs = [uos.Step([0.05], initial=[0.0]), uos.Step([0.4], initial=[0.0])]
    res = _against_simulate([arai, arai.copy(name="other")], ctrl, np.broadcast_to(q0, (2, 2)), None, 0.4,
                            reference=refs)
    assert res.errors[0] is None and 0 not in res.rerun
    assert isinstance(res.errors[1], uos.DynamicSingularityError)
    assert res.rerun[1] == "the controller meets a singularity threshold"


@pytest.mark.parametrize("constant, reason", [
    ("_ENERGY_REL", "the energy guard would reject a period"),
    ("_SCREEN_MARGIN", "the stiffness re-check would estimate the stiffness again"),
])
def test_guards_send_plants_to_simulate(arai, monkeypatch, constant, reason):
    """With the batch's guard made strict (the energy guard's bound below any period's, the stiffness screen's
    margin the whole bound), every plant leaves the compiled run at that guard and its log is simulate's.
    """
    monkeypatch.setattr(compiled, constant, -1.0 if constant == "_ENERGY_REL" else 1.0)
    sc = StepScenario(duration_s=0.12)
    sup, q0 = sc.setup(arai.copy(), "nominal")
    plants = perturbed(arai, np.random.default_rng(5), 2)
    res = simulate_batch(plants, sup, q0, None, sc.duration_s, sc.control_dt_s, jit=True)
    assert res.rerun == {0: reason, 1: reason}
    for k, plant in enumerate(plants):
        assert_same_log(res.logs[k], uos.simulate(plant, sup, q0, None, sc.duration_s, sc.control_dt_s))


def test_generated_module_is_shared_by_perturbed_plants(arai):
    """The plants' parameters are inputs: other perturbations reuse the arm's generated module (no new compile)."""
    sup, _ = StepScenario(duration_s=0.01).setup(arai.copy(), "nominal")
    law = BatchLaw(sup.controller)
    first = compiled.kernel_module(TapedPlants(perturbed(arai, np.random.default_rng(6), 2)), law)
    again = compiled.kernel_module(TapedPlants(perturbed(arai, np.random.default_rng(7), 3, size=0.1)), law)
    assert again is first and "uos_batch_" in first.__file__
    assert first.plant_stage.address != first.model_terms.address


def test_missing_numba_is_refused(arai, monkeypatch):
    sup, q0 = StepScenario(duration_s=0.01).setup(arai.copy(), "nominal")
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a))
    with pytest.raises(BatchUnsupported, match="batch-jit"):
        simulate_batch([arai], sup, q0, None, 0.01, 0.002, jit=True)


def test_dry_friction_is_refused(arai, monkeypatch):
    """The batch integrates viscous friction only: a plant with dry friction is refused (simulate runs it event-exact),
    and a campaign's chunk runs its dry-friction runs one by one, the others as a batch, with the per-run records.
    """
    sup, q0 = StepScenario(duration_s=0.01).setup(arai.copy(), "nominal")
    rough = arai.perturbed(name="rough", dry_friction=plant_friction(arai, {"passive_coulomb": 0.05}))
    for jit in (False, True):
        with pytest.raises(BatchUnsupported, match="dry friction"):
            simulate_batch([arai, rough], sup, q0, None, 0.01, 0.002, jit=jit)
    sizes = []

    def spy(plants, *args, **kwargs):
        sizes.append(len(plants))
        return simulate_batch(plants, *args, **kwargs)

    monkeypatch.setattr(batched, "simulate_batch", spy)
    scenario = StepScenario(duration_s=0.1, settle_s=0.05, window_s=0.05)
    perts = [Perturbation("mass", 0.3), Perturbation("passive_coulomb", 0.05)]
    runs = {b: robustness_campaign(arai, scenario, perts, 8, seed=3, executor=SerialExecutor(), batch=b,
                                   chunk_size=16) for b in (False, "jit")}
    assert sizes == [8] and len(runs["jit"].records) == 9
    assert_close_records(runs[False].records, runs["jit"].records)
