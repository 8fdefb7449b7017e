"""Sizes are checked before work starts (issue 15 item 3): estimates against measurements, refusals, overrides.

The estimates are checked against what the work really allocates (a log's arrays byte for byte, Pinocchio's data in
a fresh process, the batched singularity map and the HTML export through tracemalloc); the refusals must come
before the work (fast, nothing written), name the field, the value, the estimate, the limit and the override, and
the override must run what was refused.
"""

from __future__ import annotations

import io
import math
import subprocess
import sys
import time
import tracemalloc
from contextlib import redirect_stderr
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import underactuated_os as uos
from underactuated_os.cli import main
from underactuated_os.exceptions import DurationMismatch, ResourceLimitError, SizeError
from underactuated_os.simulation.log import SimulationLog
from underactuated_os.simulation.run_size import run_periods
from underactuated_os.sizes import (
    DEFAULT_LIMITS,
    UNLIMITED,
    SizeLimits,
    chain_estimate,
    data_bytes,
    frames_estimate,
    grid_estimate,
    log_row_bytes,
    simulation_estimate,
)

ROOT = Path(__file__).resolve().parents[1]


def _setup(robot):
    coords = uos.Cartesian(robot, axes="xy")
    ctrl = uos.OperationalSpaceController(robot, coords, list(coords.names[: robot.n_active]),
                                          uos.PIDGains.triple_pole(10.0))
    q0 = robot.configuration(np.linspace(0.5, 1.2, robot.nv))
    return ctrl, q0, uos.Step(coords.value(q0)[ctrl.active_rows])


def _log_bytes(log: SimulationLog) -> int:
    return sum(getattr(log, a).nbytes for a in ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure",
                                                 "brake", "mode"))


# ============================================================================ a run's duration
@pytest.mark.parametrize("case", ["arai2dof", "planar3", "planar3_two_passive"])
def test_the_log_estimate_is_the_logs_bytes_exactly(case):
    from support.robots import get_robot

    robot = get_robot(case)
    ctrl, q0, ref = _setup(robot)
    log = uos.simulate(robot, ctrl, q0, None, 0.1, reference=ref)
    est = simulation_estimate(len(log) - 1, 4, robot.nq, robot.nv, robot.n_active, len(log.component_names))
    assert est.memory_bytes == _log_bytes(log) == len(log) * log_row_bytes(robot.nq, robot.nv, robot.n_active,
                                                                           len(log.component_names))


def test_the_time_estimate_is_on_the_low_side(arai):
    ctrl, q0, ref = _setup(arai)
    t0 = time.perf_counter()
    log = uos.simulate(arai, ctrl, q0, None, 0.5, reference=ref)
    seconds = time.perf_counter() - t0
    est = simulation_estimate(len(log) - 1, 4, arai.nq, arai.nv, arai.n_active, 2)
    assert 0 < est.seconds < seconds  # never more than measured: nothing that runs in time is refused


def test_a_huge_duration_is_refused_before_the_log_exists(arai):
    ctrl, q0, ref = _setup(arai)
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        uos.simulate(arai, ctrl, q0, None, 1e6, reference=ref)
    assert time.perf_counter() - t0 < 1.0
    e = info.value
    assert e.field == "duration" and e.value == 1e6 and e.limit == "max_memory_gb = 2"
    assert e.memory_bytes == pytest.approx(5e8 * 161, rel=1e-6)
    assert e.seconds > 3600
    msg = str(e)
    for part in ("duration = 1000000.0", "80.5 GB", "max_memory_gb = 2", "UNLIMITED", "--allow-large"):
        assert part in msg
    assert isinstance(e, ValueError) and isinstance(e, uos.UnderactuatedError)


def test_the_limit_is_lifted_by_an_explicit_argument(arai):
    ctrl, q0, ref = _setup(arai)
    tiny = SizeLimits(max_memory_gb=1e-5)  # 10 kB: 0.2 s of arai2dof's log (101 rows of 161 bytes) is more
    with pytest.raises(ResourceLimitError, match="max_memory_gb = 1e-05"):
        uos.simulate(arai, ctrl, q0, None, 0.2, reference=ref, limits=tiny)
    for limits in (UNLIMITED, SizeLimits(max_memory_gb=1e-4), SizeLimits(max_memory_gb=None)):
        assert len(uos.simulate(arai, ctrl, q0, None, 0.2, reference=ref, limits=limits)) == 101
    with pytest.raises(ResourceLimitError, match="max_seconds"):
        uos.simulate(arai, ctrl, q0, None, 0.2, reference=ref, limits=SizeLimits(max_seconds=1e-6))


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "2", True])
def test_a_bad_limit_is_a_typed_error(bad):
    with pytest.raises(SizeError, match="max_memory_gb"):
        SizeLimits(max_memory_gb=bad)
    with pytest.raises(SizeError, match="max_seconds"):
        SizeLimits(max_seconds=bad)


def test_limits_must_be_size_limits(arai):
    ctrl, q0, ref = _setup(arai)
    with pytest.raises(SizeError, match="SizeLimits"):
        uos.simulate(arai, ctrl, q0, None, 0.1, reference=ref, limits=8)


# ---------------------------------------------------------------------------- whole control periods
def test_a_duration_off_the_period_grid_is_refused_with_the_two_nearest(arai):
    """The issue's probe: control_dt = 0.3 with duration = 1.0 stopped at 0.9 s while meta said 1.0."""
    ctrl, q0, ref = _setup(arai)
    for duration, shorter, longer in ((1.0, 0.9, 1.2), (2.0, 1.8, 2.1), (0.1, 0.0, 0.3)):
        with pytest.raises(DurationMismatch) as info:
            uos.simulate(arai, ctrl, q0, None, duration, 0.3, reference=ref)
        e = info.value
        assert (e.duration, e.control_dt) == (duration, 0.3)
        assert (e.shorter, e.longer) == (pytest.approx(shorter), pytest.approx(longer))
        assert f"{shorter:g}" in str(e) and f"{longer:g}" in str(e) and "control_dt" in str(e)
        log = uos.simulate(arai, ctrl, q0, None, e.longer, 0.3, reference=ref)  # the suggestion runs ...
        assert log.t[-1] == pytest.approx(log.meta["duration_s"], abs=1e-12)  # ... to the end its meta states
        assert log.t[-1] == pytest.approx(longer)


@given(dt=st.floats(1e-4, 0.5), k=st.integers(0, 10**6))
@settings(max_examples=300, deadline=None)
def test_whole_periods_pass_and_others_do_not(dt, k):
    assert run_periods(k * dt, dt) == k  # float round-off of k * dt passes
    frac = 0.25
    duration = (k + frac) * dt
    with pytest.raises(DurationMismatch) as info:
        run_periods(duration, dt)
    e = info.value
    assert e.shorter <= duration <= e.longer
    assert run_periods(e.shorter, dt) == k and run_periods(e.longer, dt) == k + 1


def test_the_compiled_loop_checks_the_duration_too():
    """``CompiledLoop.run`` shares the check (its compilation is not needed to see it: the check comes first)."""
    from underactuated_os.engines.compiled.loop import CompiledLoop

    class _Stub:  # the attributes run() reads before its C call
        control_dt, substeps = 0.3, 4

    with pytest.raises(DurationMismatch):
        CompiledLoop.run(_Stub(), None, None, 1.0, None)


# ============================================================================ a chain's links
def test_the_chain_estimate_covers_pinocchios_data():
    """createData in a fresh process, its resident memory measured: within the estimate, and not far below it."""
    code = ("import pinocchio as pin, sys\n"
            "from underactuated_os.model.chains import write_planar_chain\n"
            "def rss():\n"
            "    return int(open('/proc/self/statm').read().split()[1]) * 4096\n"
            "m = pin.buildModelFromUrdf(str(write_planar_chain(sys.argv[1] + '/c.urdf', 120)))\n"
            "r0 = rss(); d = m.createData(); print(rss() - r0)\n")
    if not sys.platform.startswith("linux"):
        pytest.skip("reads /proc")
    with __import__("tempfile").TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, "-c", code, tmp], capture_output=True, text=True, check=True,
                             env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    measured = int(out.stdout.split()[-1])
    assert 0.6 * data_bytes(120) < measured <= data_bytes(120)


def test_a_long_chain_is_refused_before_anything_is_written(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        uos.planar_chain(500, directory=tmp_path)
    assert time.perf_counter() - t0 < 0.5
    assert list(tmp_path.iterdir()) == []
    e = info.value
    assert e.field == "n" and e.value == 500 and e.memory_bytes == chain_estimate(500).memory_bytes > 8e9
    assert "planar_chain" in str(e) and "UNLIMITED" in str(e)
    assert max(n for n in range(2, 600) if chain_estimate(n).memory_bytes <= 2e9) == 293
    robot = uos.planar_chain(6, directory=tmp_path)  # today's sizes load as before
    assert robot.nv == 6
    with pytest.raises(ResourceLimitError):  # a lower limit of one's own
        uos.planar_chain(40, directory=tmp_path, limits=SizeLimits(max_memory_gb=1e-3))


# ============================================================================ a singularity map's grid
def test_a_huge_grid_is_refused_before_it_is_evaluated(arai):
    c = uos.Cartesian(arai, axes="xy")
    axes = {"joint1": np.linspace(0, 1, 20000), "joint2": np.linspace(0, 1, 20000)}
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        uos.singularity_map(arai, c, ["x"], axes)
    assert time.perf_counter() - t0 < 0.5
    assert info.value.field == "grid (its shape)" and info.value.value == (20000, 20000)
    # point by point (joint2 first is not the rotation trick's case): refused on time before memory
    with pytest.raises(ResourceLimitError, match="max_seconds"):
        uos.singularity_map(arai, c, ["x"], {"joint2": np.linspace(0, 1, 600), "joint1": np.linspace(0, 1, 600)},
                            limits=SizeLimits(max_seconds=60))


def test_the_grid_estimate_covers_the_batched_map(arai):
    c = uos.Cartesian(arai, axes="xy")
    axes = {"joint1": np.linspace(0, 1, 400), "joint2": np.linspace(0, 1, 500)}
    tracemalloc.start()
    try:
        m = uos.singularity_map(arai, c, ["x"], axes)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert m.shape == (400, 500)
    est = grid_estimate(200_000, arai.nv, 1, arai.n_passive, evaluations=500)
    assert 0.3 * est.memory_bytes < peak <= est.memory_bytes


# ============================================================================ a playback's frames
@pytest.fixture(scope="module")
def step_log(arai):
    ctrl, q0, ref = _setup(arai)
    return uos.simulate(arai, ctrl, q0, None, 1.0, reference=ref)


def test_fps_past_the_limit_is_refused_before_any_frame(arai, step_log, tmp_path):
    pytest.importorskip("meshcat")
    from underactuated_os.viz import play, record_html

    out = tmp_path / "run.html"
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        record_html(arai, step_log, out, fps=1e9)
    assert time.perf_counter() - t0 < 1.0 and not out.exists()
    assert info.value.field == "fps" and info.value.value == 1e9 and "--allow-large" in str(info.value)
    with pytest.raises(ResourceLimitError, match="max_seconds"):  # a day of playback: refused before a server
        play(arai, step_log, rate=1e-6)
    with pytest.raises(ResourceLimitError, match="fps"):
        play(arai, step_log, fps=1e9)


def test_the_html_estimate_covers_the_export(arai, step_log, tmp_path):
    """The memory the export's frames take (the difference between two fps, so the page's fixed script cancels)."""
    pytest.importorskip("meshcat")
    from underactuated_os.viz import record_html

    peaks = {}
    for fps in (100.0, 1000.0):
        tracemalloc.start()
        try:
            record_html(arai, step_log, tmp_path / f"f{fps:g}.html", fps=fps)
            peaks[fps] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    nodes = arai.model.nframes + 2 * arai.n_passive + 1
    est = {fps: frames_estimate(1.0, fps, nodes, html=True).memory_bytes for fps in peaks}
    grown, allowed = peaks[1000.0] - peaks[100.0], est[1000.0] - est[100.0]
    assert 0.2 * allowed < grown <= allowed


# ============================================================================ a campaign's runs
def test_a_huge_campaign_is_refused_before_it_is_planned(arai, tmp_path):
    from underactuated_os.studies.robustness import default_perturbations, robustness_campaign

    perts = default_perturbations(["mass", "payload"])
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        robustness_campaign(arai, "step", perts, 10**6, 0, results_path=tmp_path / "runs")
    assert time.perf_counter() - t0 < 1.0
    assert not (tmp_path / "runs").exists()  # nothing written, nothing run
    e = info.value
    assert e.field == "n" and e.value == 10**6 and "robustness_campaign" in str(e) and "--allow-large" in str(e)
    runs = sum(10**6 if p.axis in ("mass",) else 1 for p in perts)
    assert e.memory_bytes >= runs * 3000


# ============================================================================ the command line
@pytest.mark.parametrize("argv, field", [
    (["simulate", "--duration", "1e9"], "duration"),
    (["robustness", "--n", "1000000", "--axes", "mass"], "n"),
    (["simulate", "--duration", "1.001"], "control periods"),
])
def test_the_cli_refuses_in_one_line_and_names_the_flag(argv, field, tmp_path):
    err = io.StringIO()
    with redirect_stderr(err):
        code = main([*argv, "--out", str(tmp_path / "out")])
    assert code == 2  # bad input (a size past its limit is the caller's to change): exit 2, a failed run is 1
    text = err.getvalue().strip()
    assert text.startswith("uos: error:") and "\n" not in text and field in text
    if "control periods" not in field:
        assert "--allow-large" in text
    assert not (tmp_path / "out" / "simulate.npz").exists()


def test_uos_view_html_with_a_huge_fps(step_log, tmp_path):
    pytest.importorskip("meshcat")
    step_log.save(tmp_path / "run")
    err = io.StringIO()
    with redirect_stderr(err):
        code = main(["view", str(tmp_path / "run.npz"), "--fps", "1e9", "--html", str(tmp_path / "run.html")])
    assert code == 2 and "fps = 1000000000.0" in err.getvalue() and not (tmp_path / "run.html").exists()
    assert main(["view", str(tmp_path / "run.npz"), "--fps", "60", "--html", str(tmp_path / "run.html")]) == 0
    assert (tmp_path / "run.html").stat().st_size > 0


def test_allow_large_lifts_the_limits():
    from underactuated_os.cli.main import build_parser

    args = build_parser().parse_args(["simulate", "--allow-large"])
    from underactuated_os.cli.common import limits_from_args

    assert limits_from_args(args) is UNLIMITED
    assert limits_from_args(build_parser().parse_args(["simulate"])) is DEFAULT_LIMITS


def test_a_long_hand_written_chain_is_refused_before_its_data_is_made(tmp_path):
    """Any URDF, not only planar_chain: load_robot checks the model's size right after parsing it, before the
    Pinocchio data (n^3 memory) is created; a limit of one's own lets it through."""
    from underactuated_os.model.chains import write_planar_chain

    path = write_planar_chain(tmp_path / "long.urdf", 320, passive=["joint320"])  # writing is cheap
    t0 = time.perf_counter()
    with pytest.raises(ResourceLimitError) as info:
        uos.load_robot(path)
    assert time.perf_counter() - t0 < 5.0
    e = info.value
    assert e.field == "joints" and e.value == 320 and "load_robot" in str(e) and "UNLIMITED" in str(e)
    small = write_planar_chain(tmp_path / "short.urdf", 12, passive=["joint12"])
    assert uos.load_robot(small).nv == 12
    with pytest.raises(ResourceLimitError):
        uos.load_robot(small, limits=SizeLimits(max_memory_gb=1e-6))


def test_a_stiff_plants_automatic_substeps_count_in_the_time_estimate():
    """With substeps=None the run is first estimated at 4 substeps; once the plant's stiffness has chosen more (a
    chain with a 20 g link at 0.2 N m s/rad needs more), the time is estimated again with them and refused past the
    limit."""
    from underactuated_os.sizes import simulation_estimate

    r = uos.planar_chain(4, masses=[1.0, 1.0, 1.0, 0.02], lengths=[0.3, 0.3, 0.3, 0.05], plane="vertical",
                         damping={"joint4": 0.2}, passive=["joint4"])
    coords = uos.JointCoordinates(r, ["joint1", "joint2", "joint3"])
    ctrl = uos.OperationalSpaceController(r, coords, list(coords.names))
    q0 = r.configuration(np.array([0.3, 0.8, 0.5, 0.2]))
    ref = uos.Constant(coords.value(q0))
    log = uos.simulate(r, ctrl, q0, None, 0.02, reference=ref)
    chosen = log.meta["substeps"]
    assert chosen > 4
    periods = 1000
    at4 = simulation_estimate(periods, 4, r.nq, r.nv, r.n_active, 3).seconds
    at_chosen = simulation_estimate(periods, chosen, r.nq, r.nv, r.n_active, 3).seconds
    limit = SizeLimits(max_seconds=0.5 * (at4 + at_chosen))  # passes at 4 substeps, not at the chosen ones
    with pytest.raises(ResourceLimitError):
        uos.simulate(r, ctrl, q0, None, periods * 0.002, reference=ref, limits=limit)
