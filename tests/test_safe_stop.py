"""Every fault ends in the safe state (zero torque, brakes engaged, the reason logged, the log written, a non-zero
exit) with no process left: a controller raising, a singularity, a sensor that stops updating, a frozen or
non-monotonic timestamp, the torque and speed limits, too many overruns, SIGINT in-process, SIGTERM mid-run of
``uos loop`` against the virtual arm.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from support.realtime import (
    FaultySupervisor,
    RecordingArm,
    arm_status,
    assert_safe,
    children,
    fig6a,
    note_children,
    wait_gone,
)

from underactuated_os.controllers import OperationalSpaceController
from underactuated_os.controllers.supervisor import TrackingSupervisor
from underactuated_os.realtime import ControlLoop
from underactuated_os.realtime.process import VirtualArmProcess
from underactuated_os.realtime.udp_client import VirtualArmClient
from underactuated_os.simulation import SimulationLog

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _other_processes():
    """The processes other tests left running (a viewer server, a process pool) are not this test's orphans."""
    note_children()



def _run(arm, controller, reference=None, **kwargs):
    kwargs.setdefault("duration_s", 0.2)
    return ControlLoop(arm, controller, reference=reference, **kwargs).run()


def test_controller_exception(tmp_path):
    s, inner = fig6a()
    arm = RecordingArm(inner)
    sup = FaultySupervisor(TrackingSupervisor(s.controller, s.reference), raise_at_s=0.05)
    result = _run(arm, sup, log_path=tmp_path / "crash")
    assert_safe(result, arm, "controller exception: RuntimeError: injected controller bug")
    assert len(result.log) == 25  # rows 0..24 ran (t < 0.05 s); the torque of row 24 was the last non-zero one
    assert np.any(arm.torques[-2] != 0)
    saved = SimulationLog.load(tmp_path / "crash.npz")
    assert "injected controller bug" in saved.meta["stop_reason"] and len(saved) == 25


def test_dynamic_singularity_under_the_raise_policy():
    s, inner = fig6a()
    arm = RecordingArm(inner)
    c = s.controller
    strict = OperationalSpaceController(c.robot, c.coords, list(c.active), c.gains, dt=c.dt,
                                        singularity_threshold=0.999)
    result = _run(arm, strict, s.reference)
    assert_safe(result, arm, "dynamic singularity")
    assert len(result.log) == 0 and len(arm.torques) == 1  # not one torque before the stop's zero


def test_sensor_that_stops_updating():
    s, inner = fig6a()
    arm = RecordingArm(inner, freeze_after=20)
    result = _run(arm, s.controller, s.reference, watchdog_s=0.01)
    assert_safe(result, arm, "stale sensor data")
    # the same sample from read 20 (period 18) on: the watchdog lets 5 periods (10 ms) pass, stops at the 6th
    assert len(result.log) == 24
    assert result.log.meta["stale_reads"] >= 5


def test_non_monotonic_timestamp():
    s, inner = fig6a()
    arm = RecordingArm(inner, rewind_at=10)
    result = _run(arm, s.controller, s.reference)
    assert_safe(result, arm, "non-monotonic sensor data")
    assert len(result.log) == 8


def test_torque_limit_hit():
    s, inner = fig6a()
    arm = RecordingArm(inner)
    result = _run(arm, s.controller, s.reference, torque_limit=1.0)
    assert_safe(result, arm, "torque limit crossed")
    assert result.log.saturated[-1] and np.all(np.abs(np.concatenate(arm.torques)) <= 1.0)


def test_torque_limit_saturates_when_asked():
    s, inner = fig6a()
    arm = RecordingArm(inner)
    result = _run(arm, s.controller, s.reference, torque_limit=1.0, saturate=True)
    assert result.reason == "completed" and result.log.meta["saturated_samples"] > 0
    assert np.max(np.abs(np.concatenate(arm.torques))) == 1.0


def test_speed_limit_crossed():
    s, inner = fig6a()
    limit = float(s.plant.model.velocityLimit[0])
    arm = RecordingArm(inner, speed_at=(6, 1.5 * limit))
    result = _run(arm, s.controller, s.reference)
    assert_safe(result, arm, "velocity limit crossed: joint joint1")
    assert result.log.events_of("limit")[0]["limit_type"] == "velocity"


def test_too_many_overruns():
    s, inner = fig6a(timing="realtime")
    arm = RecordingArm(inner)
    sup = FaultySupervisor(TrackingSupervisor(s.controller, s.reference), stall_s=0.005)  # 2.5 periods
    result = _run(arm, sup, max_overruns=2)
    assert_safe(result, arm, "too many overruns: 3 periods in a row")
    assert result.log.meta["timing"]["overruns"] == 3 and result.log.meta["timing"]["skipped_deadlines"] >= 3


def test_sigint_in_process():
    handler = signal.getsignal(signal.SIGINT)  # the default, or SIG_IGN when the suite runs in the background
    s, inner = fig6a(timing="realtime")
    arm = RecordingArm(inner)
    timer = threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        result = _run(arm, s.controller, s.reference, duration_s=2.0, max_overruns=10_000)
    finally:
        timer.cancel()
    assert_safe(result, arm, "signal SIGINT received")
    assert 0.05 < result.log.t[-1] < 1.9
    assert signal.getsignal(signal.SIGINT) is handler  # the handler was put back


@pytest.fixture(scope="module")
def virtual_arm():
    """One virtual arm process for this module's UDP tests (each sets its own faults); none left after."""
    with VirtualArmProcess("arai2dof") as child:
        yield child
    assert wait_gone(child.pid)


def _udp_run(port, faults: dict, **kwargs):
    kwargs.setdefault("watchdog_s", 0.1)
    s, _ = fig6a()
    client = VirtualArmClient(s.plant, port, q0=s.q0)
    client.inject_faults(**faults)
    arm = RecordingArm(client)
    return arm, _run(arm, s.controller, s.reference, duration_s=2.0, max_overruns=10_000, **kwargs)


def test_stale_sample_over_udp_ends_safe(virtual_arm):
    arm, result = _udp_run(virtual_arm.port, {"stop_after_s": 0.2})
    assert_safe(result, arm, "stale sensor data")
    assert 0.2 < result.log.t[-1] < 1.5
    assert result.log.meta["arm_counters"]["arm_received"] > 0


def test_frozen_timestamp_over_udp_ends_safe(virtual_arm):
    arm, result = _udp_run(virtual_arm.port, {"freeze_after_s": 0.2})
    assert_safe(result, arm, "stale sensor data")
    assert "the timestamp stayed at" in result.reason
    assert result.log.meta["stale_reads"] > 0


def test_controller_exception_over_udp_ends_safe(virtual_arm):
    s, _ = fig6a()
    arm = RecordingArm(VirtualArmClient(s.plant, virtual_arm.port, q0=s.q0))
    arm.inner.inject_faults()
    sup = FaultySupervisor(TrackingSupervisor(s.controller, s.reference), raise_at_s=0.1)
    result = _run(arm, sup, duration_s=1.0, max_overruns=10_000, watchdog_s=0.5)
    assert_safe(result, arm, "controller exception")
    assert result.log.t[-1] == pytest.approx(0.1 - 0.002, abs=0.02)  # the last row before t = 0.1 s


def test_sigterm_mid_run_of_uos_loop(tmp_path, virtual_arm):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "underactuated_os", "loop", "--arm", "virtual", "--port",
                             str(virtual_arm.port), "--duration", "30", "--max-overruns", "100000", "--watchdog",
                             "0.5", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    try:
        line = proc.stdout.readline()
        assert "running the loop" in line, (line, proc.stderr.read() if proc.poll() is not None else "")
        before = arm_status(virtual_arm.port)["received"]
        deadline = time.monotonic() + 30
        while arm_status(virtual_arm.port)["received"] < before + 100 and time.monotonic() < deadline:
            time.sleep(0.05)  # mid-run: the loop's torques arrive
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, (out, err)
    assert "stopped: signal SIGTERM received" in out
    log = SimulationLog.load(tmp_path / "loop.npz")
    assert "SIGTERM" in log.meta["stop_reason"] and log.meta["safe_state"]
    assert log.events_of("safe_stop")[0]["brakes"] == "engaged"
    assert log.meta["arm_counters"]["arm_brakes_engaged"] == 1
    assert 0 < len(log) < 15_000  # stopped mid-run
    assert children(ignore={virtual_arm.pid}) == []


def test_virtual_arm_dies_with_a_killed_parent():
    code = ("import os, subprocess, sys; p = subprocess.Popen([sys.executable, '-m', 'underactuated_os', "
            "'virtual-arm', '--port', '0', '--parent-pid', str(os.getpid())], stdout=subprocess.PIPE); "
            "print(p.pid, flush=True); p.stdout.readline(); print('ready', flush=True); sys.stdin.read()")
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stdin=subprocess.PIPE,
                              env=env, text=True)
    try:
        pid = int(parent.stdout.readline())
        assert parent.stdout.readline().strip() == "ready"  # the virtual arm listens
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        assert wait_gone(pid, 5.0)  # the parent-death signal (or the watchdog thread) ended it
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_singularity_under_the_brake_policy_engages_the_brakes_and_carries_on():
    s, inner = fig6a()
    arm = RecordingArm(inner)
    c = s.controller
    strict = OperationalSpaceController(c.robot, c.coords, list(c.active), c.gains, dt=c.dt,
                                        singularity_threshold=0.999)
    result = _run(arm, strict, s.reference, policy="brake")
    assert result.reason == "completed" and not result.fault and result.safe
    assert result.log.events_of("singularity")[0]["policy"] == "brake"
    assert arm.brakes == [True, True]  # the supervisor's command at once, then the safe state's
    assert np.all(result.log.mode[1:] == "braked") and np.all(result.log.brake[1:])
    _, v = inner.true_state()
    assert v[inner.robot.passive_idx][0] == 0.0  # the passive joint held by its brake
