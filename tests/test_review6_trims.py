"""The loop's per-period trims (simulator, supervisor, Pinocchio plant, limits, sensors, stiffness) kept every
behaviour, on arms other than the paper's (the scenarios of tests/support/trim_scenarios.py): the 'brake' and
'switch' policies, brakes with delays and a torque limit under a quantized, noisy sensor on ur5, a position limit on
panda, checked against what they must do (independent of the code's paths); and, with ``UOS_BASELINE_TREE`` set to a
checkout of the code before the trims (e.g. ``git worktree add /tmp/old9b 9b3f494``), every scenario's log bit for bit
against that checkout's (slow: about a minute; the NaN torque's outcome changed on purpose: a SimulationError
with its log, numpy's LinAlgError before)."""

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from support.trim_scenarios import outcome, scenarios


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("trims"))


@pytest.fixture(scope="module")
def runs(workdir):
    return scenarios(workdir)


def test_brake_policy_locks_the_passive_joints_after_the_engage_delay(runs):
    """planar3, joints 2 and 3 passive, singular at t = 0 under the 'brake' policy with a 10 ms engage delay: the
    singularity, the controller's brake command at 0, the brake engaged at 0.01 s; braked throughout, and from the
    lock on both passive joints exactly still."""
    log = runs["p3_brake"]()
    assert [(e["t"], e["kind"]) for e in log.events] == [(0.0, "singularity"), (0.0, "brake_command"), (0.01, "brake")]
    assert log.events[0]["policy"] == "brake" and log.events[1]["source"] == "controller"
    assert set(log.mode) == {"braked"} and log.t[log.brake][0] == pytest.approx(0.01, abs=1e-12)
    assert np.abs(log.v[log.brake][:, [1, 2]]).max() == 0.0


def test_switch_policy_holds_the_switched_component(runs):
    """The same start under 'switch': the singularity and the switch at t = 0, every period switched, the arm at
    rest held at rest (the switch_to component's reference is its value and rate at the switch, here zero)."""
    log = runs["p3_switch_pinocchio"]()
    assert [e["kind"] for e in log.events] == ["singularity", "switch"] and set(log.mode) == {"switched"}
    assert np.abs(log.p - log.p[0]).max() < 1e-12 and np.isfinite(log.tau).all()


def test_delayed_brakes_torque_limit_and_velocity_limits_on_ur5(runs):
    """ur5 (wrist 3 passive) under a quantized noisy sensor: released at 0.05 s + 13 ms and engaged at 0.2 s + 21 ms,
    each taking effect at the first period at or after it; wrist 3 still while braked; every torque within the 3 N m
    limit and flagged saturated; each velocity-limit event beyond the URDF's limit of its joint."""
    import underactuated_os as uos

    log = runs["ur5_sensor_brakes_limit"]()
    brakes = [(e["t"], e["engaged"]) for e in log.events if e["kind"] == "brake"]
    assert brakes == [(pytest.approx(0.064, abs=1e-12), False), (pytest.approx(0.222, abs=1e-12), True)]
    t_free = log.t[~log.brake]
    assert t_free[0] == pytest.approx(0.064, abs=1e-12) and t_free[-1] == pytest.approx(0.220, abs=1e-12)
    robot = uos.load_robot("ur5", passive=["wrist_3_joint"])
    assert np.abs(log.v[log.brake][:, robot.passive_idx]).max() == 0.0
    assert np.abs(log.tau).max() <= 3.0 and log.saturated.all()
    limits = [e for e in log.events if e["kind"] == "limit"]
    assert limits
    for e in limits:
        iv = robot.joint_names.index(e["joint"])
        assert abs(e["limit"]) == robot.model.velocityLimit[iv] and abs(e["value"]) > abs(e["limit"])


def test_position_limit_reported_on_panda(runs):
    """panda's joint 4 starts at 1.41 rad, beyond its URDF upper limit: one event at t = 0 with that bound, and
    every sample counted while it stays beyond."""
    import underactuated_os as uos

    log = runs["panda_limits"]()
    robot = uos.load_robot("panda", passive=["panda_joint1"])
    j = robot.model.joints[robot.model.getJointId("panda_joint4")]
    upper = float(robot.model.upperPositionLimit[j.idx_q])
    (event,) = log.events
    assert event["t"] == 0.0 and event["joint"] == "panda_joint4" and event["limit"] == upper
    assert log.meta["position_limit_samples"] == int(np.count_nonzero(log.q[:, j.idx_q] > upper))


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("UOS_BASELINE_TREE"), reason="set UOS_BASELINE_TREE to a checkout to compare")
def test_every_scenario_is_bitwise_the_baselines(runs, workdir, tmp_path):
    """Every scenario's outcome (log arrays, events, meta; or its error and attached log) equals, bit for bit, the
    same scenario run by the checkout at UOS_BASELINE_TREE in a child process."""
    base = Path(os.environ["UOS_BASELINE_TREE"])
    out = tmp_path / "base.pkl"
    script = Path(__file__).parent / "support" / "trim_scenarios.py"
    env = {**os.environ, "PYTHONPATH": f"{base}{os.pathsep}{Path(__file__).parent}"}
    subprocess.run([sys.executable, str(script), str(out), workdir], env=env, check=True, capture_output=True)
    with open(out, "rb") as f:
        baseline = pickle.load(f)
    assert set(baseline) == set(runs)
    for name, fn in runs.items():
        new, old = outcome(fn), baseline[name]
        if name.startswith("p3_nan_torque"):  # changed on purpose (review 6): numpy's LinAlgError before
            assert (old[0], old[1], new[0], new[1]) == ("err", "LinAlgError", "err", "SimulationError"), name
            continue
        assert new[0] == old[0] and new[1:3 if new[0] == "err" else 1] == old[1:3 if old[0] == "err" else 1], name
        a, b = (new[1], old[1]) if new[0] == "ok" else (new[3], old[3])
        assert (a is None) == (b is None), name
        for key in a or {}:
            x, y = a[key], b[key]
            same = x.shape == y.shape and x.tobytes() == y.tobytes() if isinstance(x, np.ndarray) else x == y
            assert same, (name, key)
