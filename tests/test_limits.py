"""Joint limits in simulation: URDF effort limits saturate the torque, velocity and position limits are reported."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.controllers.supervisor import TrackingSupervisor
from underactuated_os.simulation.limits import LimitMonitor, effort_limits
from underactuated_os.studies.paper.experiments import ELBOW_GUESS

DT = 0.002


def arai_with_limits(tmp_path, name: str, **limits: dict[str, str]) -> uos.Robot:
    """arai2dof loaded from a copy whose joints' ``<limit>`` attributes are replaced (``joint1={"effort": "3"}``)."""
    src = uos.load_robot("arai2dof")
    root = ET.parse(src.urdf_path).getroot()
    for joint in root.findall("joint"):
        for key, value in limits.get(joint.get("name"), {}).items():
            joint.find("limit").set(key, value)
    path = tmp_path / f"{name}.urdf"
    ET.ElementTree(root).write(path)
    path.with_suffix(".toml").write_text(src.urdf_path.with_suffix(".toml").read_text())
    return uos.load_robot(path)


def controller(robot):
    return uos.OperationalSpaceController(robot, uos.Cartesian(robot), ["y"], uos.PIDGains.triple_pole(10.0))


@pytest.fixture(scope="module")
def q_start():
    return uos.inverse_kinematics(uos.Cartesian(uos.load_robot("arai2dof")), (0.4, 0.0), ELBOW_GUESS)


@pytest.fixture(scope="module")
def free_run(q_start):
    """The y step on the bundled arai2dof, whose URDF effort limit (1000 N m) is far above its torques."""
    r = uos.load_robot("arai2dof")
    return uos.simulate(r, controller(r), q_start, None, 1.5, DT, reference=uos.Step([0.05]))


def test_effort_limits_read_from_urdf(tmp_path):
    r = arai_with_limits(tmp_path, "efforts", joint1={"effort": "3.5"}, joint2={"effort": "7"})
    np.testing.assert_array_equal(effort_limits(r), [3.5])  # the active joint only (joint2 is passive)
    assert effort_limits(arai_with_limits(tmp_path, "zero", joint1={"effort": "0"})) is None  # 0: no limit
    np.testing.assert_array_equal(effort_limits(uos.load_robot("arai2dof")), [1000.0])


def test_bundled_limit_changes_nothing(free_run, q_start):
    """arai2dof's 1000 N m effort limit is never reached: the run is the same as one without any limit."""
    r = uos.load_robot("arai2dof")
    unlimited = uos.simulate(r, controller(r), q_start, None, 1.5, DT, reference=uos.Step([0.05]),
                             torque_limit=np.inf)
    assert free_run.meta["saturated_samples"] == 0 and not free_run.saturated.any()
    assert free_run.meta["torque_limit_source"] == "urdf effort" and free_run.meta["torque_limit_N_m"] == [1000.0]
    np.testing.assert_array_equal(free_run.q, unlimited.q)
    np.testing.assert_array_equal(free_run.tau, unlimited.tau)
    assert unlimited.meta["torque_limit_source"] == "torque_limit" and unlimited.meta["torque_limit_N_m"] == [None]


def test_effort_limit_saturates_like_torque_limit(tmp_path, free_run, q_start):
    """A URDF effort limit below the controller's torque: the logged torque is the clipped one (checked by
    re-running the supervisor on the logged states), and the run equals one with torque_limit= that value."""
    peak = np.abs(free_run.tau).max()
    limit = round(0.4 * peak, 3)
    plant = arai_with_limits(tmp_path, "weak", joint1={"effort": str(limit)})
    log = uos.simulate(plant, controller(plant), q_start, None, 1.5, DT, reference=uos.Step([0.05]))
    assert np.abs(log.tau).max() == pytest.approx(limit, rel=0, abs=1e-15)

    # the hand check: the same supervisor, fed the logged states, commands the unclipped torques
    ctrl = controller(plant)
    ctrl.dt = DT
    sup = TrackingSupervisor(ctrl, uos.Step([0.05]))
    sup.reset()
    raw = np.array([sup.step(t, q, v, False).tau for t, q, v in zip(log.t, log.q, log.v, strict=True)])
    np.testing.assert_allclose(log.tau, np.clip(raw, -limit, limit), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.saturated, np.abs(raw[:, 0]) > limit)
    assert log.meta["saturated_samples"] == int(np.count_nonzero(np.abs(raw) > limit)) > 10
    assert log.meta["torque_limit_source"] == "urdf effort"

    # torque_limit= on the unlimited arm gives the same run
    r = uos.load_robot("arai2dof")
    same = uos.simulate(r, controller(r), q_start, None, 1.5, DT, reference=uos.Step([0.05]), torque_limit=limit)
    np.testing.assert_array_equal(same.tau, log.tau)
    np.testing.assert_array_equal(same.q, log.q)
    np.testing.assert_array_equal(same.saturated, log.saturated)


def test_torque_limit_takes_precedence(tmp_path, free_run, q_start):
    peak = np.abs(free_run.tau).max()
    plant = arai_with_limits(tmp_path, "weak2", joint1={"effort": str(0.2 * peak)})
    log = uos.simulate(plant, controller(plant), q_start, None, 1.5, DT, reference=uos.Step([0.05]),
                       torque_limit=0.5 * peak)
    assert np.abs(log.tau).max() == pytest.approx(0.5 * peak, rel=1e-15)
    assert log.meta["torque_limit_source"] == "torque_limit" and log.meta["saturated_samples"] > 0


def test_velocity_limit_reported_not_enforced(tmp_path, free_run, q_start):
    """A velocity limit on the passive joint below its speed: one event at the first crossing, a count of the
    samples beyond it, and the same motion as without the limit."""
    v_peak = np.abs(free_run.v[:, 1]).max()
    vmax = 0.5 * v_peak
    plant = arai_with_limits(tmp_path, "slow", joint2={"velocity": str(vmax)})
    log = uos.simulate(plant, controller(plant), q_start, None, 1.5, DT, reference=uos.Step([0.05]))
    np.testing.assert_array_equal(log.q, free_run.q)  # no change of the motion
    over = np.abs(log.v[:, 1]) > vmax
    events = log.events_of("limit")
    assert len(events) >= 1
    first = next(e for e in events if e["joint"] == "joint2" and e["limit_type"] == "velocity")
    k = int(np.flatnonzero(over)[0])
    assert first["t"] == pytest.approx(log.t[k], abs=1e-12)
    assert first["value"] == pytest.approx(log.v[k, 1], abs=1e-12)
    assert abs(first["limit"]) == pytest.approx(vmax) and np.sign(first["limit"]) == np.sign(log.v[k, 1])
    assert log.meta["velocity_limit_samples"] == int(np.count_nonzero(over))
    assert log.meta["position_limit_samples"] == 0
    # at most one event per joint, limit type and side
    keys = [(e["joint"], e["limit_type"], np.sign(e["limit"])) for e in events]
    assert len(keys) == len(set(keys)) == log.meta["limit_events"]
    assert not free_run.events_of("limit") and free_run.meta["limit_events"] == 0


def test_position_limit_reported(tmp_path, free_run, q_start):
    q1 = free_run.q[:, 0]
    upper = float(q_start[0] + 0.5 * (q1.max() - q_start[0]))
    assert q1.max() > upper > q_start[0]
    plant = arai_with_limits(tmp_path, "narrow", joint1={"upper": str(upper)})
    log = uos.simulate(plant, controller(plant), q_start, None, 1.5, DT, reference=uos.Step([0.05]))
    np.testing.assert_array_equal(log.q, free_run.q)
    (event,) = [e for e in log.events_of("limit") if e["joint"] == "joint1"]
    k = int(np.flatnonzero(q1 > upper)[0])
    assert event["limit_type"] == "position" and event["limit"] == pytest.approx(upper)
    assert event["t"] == pytest.approx(log.t[k]) and event["value"] == pytest.approx(q1[k])
    assert log.meta["position_limit_samples"] == int(np.count_nonzero(q1 > upper))


def test_monitor_skips_unset_limits(tmp_path):
    unset = {"velocity": "0", "lower": "0", "upper": "0"}  # what a URDF without limits gives Pinocchio
    r = arai_with_limits(tmp_path, "nolimits", joint1=unset, joint2=unset)
    m = LimitMonitor(r)
    assert not m.active
    assert m.check(0.0, np.array([5.0, -5.0]), np.array([1e3, 1e3])) == []


def test_saturated_saved_and_loaded(tmp_path, q_start):
    r = uos.load_robot("arai2dof")
    log = uos.simulate(r, controller(r), q_start, None, 0.2, DT, reference=uos.Step([0.05]), torque_limit=0.05)
    assert log.saturated.any()
    log.save(tmp_path / "run")
    back = uos.SimulationLog.load(tmp_path / "run.npz")
    np.testing.assert_array_equal(back.saturated, log.saturated)
    assert back.meta["saturated_samples"] == log.meta["saturated_samples"]
    header = (tmp_path / "run.csv").read_text().splitlines()[1].split(",")
    assert "saturated" in header
    # a log written before the column existed loads with no saturated sample
    with np.load(tmp_path / "run.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "saturated"}
    np.savez(tmp_path / "old.npz", **arrays)
    old = uos.SimulationLog.load(tmp_path / "old.npz")
    assert old.saturated.shape == (len(old),) and not old.saturated.any()


def test_mujoco_engine_saturates_too(tmp_path, free_run, q_start):
    pytest.importorskip("mujoco")
    limit = 0.4 * np.abs(free_run.tau).max()
    plant = arai_with_limits(tmp_path, "weak_mj", joint1={"effort": str(limit)})
    log = uos.simulate(plant, controller(plant), q_start, None, 0.5, DT, reference=uos.Step([0.05]),
                       engine="mujoco")
    assert np.abs(log.tau).max() == pytest.approx(limit, rel=1e-15) and log.meta["saturated_samples"] > 0


def test_monitor_skips_position_of_continuous_joints():
    """A continuous joint has no position limit (its q is (cos, sin)); its velocity limit is still watched."""
    r = uos.load_robot("double_pendulum_continuous", passive=["joint2"])
    m = LimitMonitor(r)
    assert len(m.idx_q) == 0
    np.testing.assert_array_equal(m.v_limit, np.where(r.model.velocityLimit > 0, r.model.velocityLimit, np.inf))
