"""The real-time loop against the in-process simulated arm: ideal timing reproduces ``simulate``; absolute
deadlines (no drift), overruns skipped and counted; the timing statistics; the log written atomically; the
compiled law; ``uos loop``.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.realtime import RecordingArm, children, fig6a, note_children

from underactuated_os.cli.main import main
from underactuated_os.realtime import COMPLETED, ControlLoop, IdealClock, SimulatedArm, TimingStats
from underactuated_os.simulation import SimulationLog, simulate

ARRAYS = ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure", "brake", "mode", "saturated")


@pytest.fixture(autouse=True)
def _other_processes():
    """The processes other tests left running (a viewer server, a process pool) are not this test's orphans."""
    note_children()



def test_ideal_timing_reproduces_simulate_on_fig6a():
    s, arm = fig6a()
    ref = s.simulate()
    s2, arm = fig6a()
    result = ControlLoop(arm, s2.controller, reference=s2.reference, duration_s=s2.experiment.duration_s).run()
    assert result.reason == COMPLETED and not result.fault and result.exit_code == 0 and result.safe
    log = result.log
    assert len(log) == len(ref) == 1501
    for name in ARRAYS:
        a, b = getattr(log, name), getattr(ref, name)
        if a.dtype.kind in "fc":
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=name)
        else:
            assert np.array_equal(a, b), name
    assert abs(log.error[-1, 0]) < 1e-6  # the step has settled (independent of the match above)
    assert log.events_of("safe_stop")[0]["reason"] == COMPLETED


def test_ideal_timing_reproduces_simulate_on_mujoco():
    pytest.importorskip("mujoco")
    s, _ = fig6a()
    ref = simulate(s.plant, s.controller, s.q0, None, 0.4, reference=s.reference, engine="mujoco")
    s2, arm = fig6a(engine="mujoco")
    result = ControlLoop(arm, s2.controller, reference=s2.reference, duration_s=0.4).run()
    assert result.reason == COMPLETED and not arm.has_brakes
    for name in ("q", "v", "tau", "error"):
        np.testing.assert_allclose(getattr(result.log, name), getattr(ref, name), rtol=0, atol=1e-12)
    assert result.log.events_of("safe_stop")[0]["brakes"] == "not modeled"


class WorkClock(IdealClock):
    """An ideal clock on which each read of the arm costs ``work_s`` (and one read costs ``stall_s`` more)."""

    def __init__(self, work_s, stall_at=None, stall_s=0.0):
        super().__init__()
        self.work_s, self.stall_at, self.stall_s, self.reads = work_s, stall_at, stall_s, 0
        self.ideal = False


class SlowArm(RecordingArm):
    def read(self):
        m = super().read()
        c = self.clock
        c.reads += 1
        c.t_s += c.work_s + (c.stall_s if c.reads == c.stall_at else 0.0)
        return m


def test_deadlines_are_absolute_and_overruns_skip_missed_periods():
    s, inner = fig6a()
    dt = s.controller.dt
    clock = WorkClock(0.3 * dt, stall_at=12, stall_s=2.2 * dt)  # period 10 (read 12) ends at 12.5 dt
    inner.clock = clock
    arm = SlowArm(inner)
    result = ControlLoop(arm, s.controller, reference=s.reference, duration_s=0.1, clock=clock).run()
    assert result.reason == COMPLETED
    timing = result.log.meta["timing"]
    assert timing["overruns"] == 1 and timing["skipped_deadlines"] == 2
    t = result.log.t
    # rows at k * dt: 0..10, then 13.. (the deadlines 11 and 12 were missed), no drift from the work per period
    np.testing.assert_allclose(t[:11], np.arange(11) * dt, rtol=0, atol=1e-15)
    np.testing.assert_allclose(t[11:], np.arange(13, 51) * dt, rtol=0, atol=1e-15)
    assert len(result.log.events_of("overrun")) == 1
    np.testing.assert_allclose(timing["latency_s"]["p50"], 0.0, atol=1e-15)  # read -> write costs nothing here
    assert timing["jitter_s"]["max"] == 0.0  # every period started on its deadline, the one after the stall too
    assert timing["periods"] == 48 and len(t) == 49  # the last row is evaluated, its torque not written


def test_timing_stats_percentiles_and_histogram():
    dt = 0.002
    stats = TimingStats(200, dt)
    lat = np.linspace(0.0, 1.5 * dt, 200)
    for k, x in enumerate(lat):
        stats.record(k * dt + 1e-5, k * dt, k * dt + 2e-5, k * dt + 2e-5 + x)
    meta = stats.meta()
    assert meta["periods"] == 200
    assert meta["latency_s"]["p50"] == pytest.approx(np.median(lat), rel=1e-12)
    assert meta["latency_s"]["max"] == pytest.approx(1.5 * dt, rel=1e-12)
    assert meta["jitter_s"]["max"] == pytest.approx(1e-5, rel=1e-9)
    hist = meta["latency_histogram"]
    assert sum(hist["counts"]) + hist["beyond_period"] == 200
    assert hist["beyond_period"] == int(np.count_nonzero(lat > dt))
    assert meta["period_kept_s"]["p50"] == pytest.approx(dt, rel=1e-9)


def test_monotonic_clock_run_keeps_its_deadlines_and_writes_the_log(tmp_path):
    s, arm = fig6a(timing="realtime")
    loop = ControlLoop(arm, s.controller, reference=s.reference, duration_s=0.1, log_path=tmp_path / "run",
                       max_overruns=10_000)
    result = loop.run()
    assert result.reason == COMPLETED and result.safe
    timing = result.log.meta["timing"]
    # every executed period started at or after its own deadline, on the grid t0 + k dt
    assert timing["periods"] + timing["skipped_deadlines"] == 50
    assert timing["jitter_s"]["p50"] >= 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz"]  # no temporaries left
    loaded = SimulationLog.load(result.path)
    assert loaded.meta["stop_reason"] == COMPLETED and loaded.meta["timing"]["periods"] == timing["periods"]
    assert loaded.events_of("safe_stop")
    assert arm.periods >= 50  # the plant followed the wall clock


def test_compiled_law_matches_the_python_law():
    logs = {}
    for law in ("python", "compiled"):
        s, arm = fig6a()
        logs[law] = ControlLoop(arm, s.controller, reference=s.reference, duration_s=0.5, law=law).run().log
    assert logs["compiled"].meta["law"] == "compiled"
    for name in ("q", "v", "p", "error"):
        np.testing.assert_allclose(logs["compiled"].__dict__[name], logs["python"].__dict__[name], rtol=0,
                                   atol=1e-10)
    np.testing.assert_allclose(logs["compiled"].tau, logs["python"].tau, rtol=0, atol=1e-9)


def test_compiled_law_refuses_a_policy_it_does_not_cover():
    s, arm = fig6a()
    with pytest.raises(ValueError, match="law"):
        ControlLoop(arm, s.controller, reference=s.reference, duration_s=0.1, law="compiled", policy="brake",
                    ).run()


def test_bad_settings_are_refused_before_any_torque():
    s, arm = fig6a()
    rec = RecordingArm(arm)
    with pytest.raises(ValueError, match="period_s"):
        ControlLoop(rec, s.controller, reference=s.reference, duration_s=0.1, period_s=-1.0)
    with pytest.raises(ValueError, match="duration"):
        ControlLoop(rec, s.controller, reference=s.reference, duration_s=0.1003).run()
    assert rec.torques == [] and rec.closed


def test_uos_loop_on_the_simulated_arm(tmp_path, capsys):
    code = main(["loop", "--arm", "sim", "--ideal", "--duration", "0.2", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "stopped: completed" in out and "latency p50" in out
    assert SimulationLog.load(tmp_path / "loop.npz").meta["stop_reason"] == COMPLETED
    assert children() == []


def test_uos_loop_exits_one_on_a_fault(tmp_path, capsys):
    code = main(["loop", "--arm", "sim", "--ideal", "--duration", "0.2", "--torque-limit", "0.5",
                 "--out", str(tmp_path)])
    assert code == 1
    assert "torque limit crossed" in capsys.readouterr().out
    assert "torque limit" in SimulationLog.load(tmp_path / "loop.npz").meta["stop_reason"]


def test_simulated_arm_brakes_lock_the_passive_joint():
    s, arm = fig6a(brakes_engaged=True)
    arm.open()
    assert arm.read().brakes_engaged and np.all(arm.read().v == 0)
    arm.command_brakes(False)
    assert not arm.brakes_engaged()
    arm.clock.sleep_until(0.01)
    arm.command_brakes(True)
    _, v = arm.true_state()
    assert v[arm.robot.passive_idx][0] == 0.0  # the lock's impact stopped it
    assert isinstance(SimulatedArm, type)
