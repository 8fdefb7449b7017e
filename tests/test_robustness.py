"""Robustness campaigns (studies/robustness, issue 9): perturbed plants, scenarios, the payload estimator's score,
executors, resume, and ``uos robustness``. The estimator itself is tested in test_adaptive.py."""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from support.closed_forms import arai_M

import underactuated_os as uos
from underactuated_os.cli.robustness import add_robustness_command
from underactuated_os.controllers.adaptive import EstimatorError
from underactuated_os.controllers.supervisor import StepOutput, Supervisor
from underactuated_os.studies.robustness import (
    SCENARIOS,
    CampaignError,
    CampaignMismatch,
    DelayedSupervisor,
    Perturbation,
    PerturbationError,
    SerialExecutor,
    copy_robot,
    perturbed_robot,
    robustness_campaign,
    run_scenario,
)

# A shorter Fig. 6(a) step (the nominal run settles in 0.79 s) keeps the executor tests fast.
SHORT_STEP = dataclasses.replace(SCENARIOS["step"], duration_s=1.6, settle_s=1.2)
SMALL = [Perturbation("mass", 0.3), Perturbation("position_noise", 3e-4), Perturbation("payload", 0.5, "adaptive"),
         Perturbation("delay", 3)]
SMALL_N = 2  # -> 2 + 2 + 1 + 1 = 6 runs


def _strip(res):
    return json.dumps(res.records, sort_keys=True)


@pytest.fixture(scope="module")
def serial_small(arai):
    return robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7, SerialExecutor())


# ------------------------------------------------------------------ perturbed plants
def test_perturbed_robot_is_physical_reproducible_and_leaves_the_nominal_alone(arai):
    before = [(Y.mass, Y.lever.copy(), Y.inertia.copy()) for Y in arai.model.inertias]
    axes = {"mass": 0.3, "inertia": 0.3, "com": 0.3, "armature": 0.3, "friction": 0.3, "payload": 0.5}
    a = perturbed_robot(arai, np.random.default_rng(1), axes)
    b = perturbed_robot(arai, np.random.default_rng(1), axes)
    c = perturbed_robot(arai, np.random.default_rng(2), axes)
    for i in range(1, arai.model.njoints):
        assert a.model.inertias[i] == b.model.inertias[i]
        assert a.model.inertias[i].mass != c.model.inertias[i].mass
        ev = np.linalg.eigvalsh(a.model.inertias[i].inertia)
        assert ev.min() >= 0 and ev[0] + ev[1] >= ev[2] * (1 - 1e-9)
    # link 1 carries no payload: its mass is within +/- 30 %, link 2 also has 0.5 kg more
    m1, m2 = a.model.inertias[1].mass, a.model.inertias[2].mass
    assert 0.7 * 2.0 <= m1 <= 1.3 * 2.0 and 0.7 * 1.0 + 0.5 <= m2 <= 1.3 * 1.0 + 0.5
    assert abs(a.armature[0] / arai.armature[0] - 1) <= 0.3 and abs(a.damping[0] / arai.damping[0] - 1) <= 0.3
    assert a.armature[1] == 0 and a.damping[1] == 0  # zero stays zero
    assert a.payloads[-1].mass == 0.5
    # the nominal robot is untouched
    for (m, lever, inertia), Y in zip(before, arai.model.inertias, strict=True):
        assert Y.mass == m and np.array_equal(Y.lever, lever) and np.array_equal(Y.inertia, inertia)
    # the payload alone adds exactly a point mass at the tip (the paper's closed form, support.closed_forms.arai_M)
    p = perturbed_robot(arai, np.random.default_rng(0), {"payload": 0.5})
    q = np.array([0.3, 1.1])
    np.testing.assert_allclose(p.terms(q, np.zeros(2)).M - np.diag([0.24, 0]), arai_M(q, 0.5) - np.diag([0.24, 0]),
                               atol=1e-12)


def test_perturbation_errors(arai):
    with pytest.raises(PerturbationError, match="unknown perturbation axis"):
        Perturbation("gravity", 0.1)
    with pytest.raises(PerturbationError, match=r"\[0, 1\)"):
        Perturbation("mass", 1.0)
    with pytest.raises(PerturbationError, match="whole number"):
        Perturbation("delay", 1.5)
    with pytest.raises(PerturbationError, match="positive"):
        Perturbation("torque_limit", 0)
    with pytest.raises(PerturbationError, match="not the plant"):
        perturbed_robot(arai, np.random.default_rng(0), {"delay": 2})
    with pytest.raises(CampaignError, match="unknown scenario"):
        robustness_campaign(arai, "jump", SMALL, 1, 0, SerialExecutor())
    assert issubclass(PerturbationError, uos.UnderactuatedError)
    assert issubclass(EstimatorError, uos.UnderactuatedError)


class _Counter(Supervisor):
    def __init__(self, robot):
        self.robot, self.coords, self.active = robot, None, ("y",)
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, t, q, v, brake_engaged):
        self.k += 1
        z = np.zeros(1)
        return StepOutput(np.array([float(self.k)]), "operational", np.zeros(2), z, z, z)


def test_delayed_supervisor_applies_the_torque_of_k_periods_earlier(arai):
    sup = DelayedSupervisor(_Counter(arai), 3)
    sup.reset()
    taus = [sup.step(0.0, None, None, False).tau[0] for _ in range(7)]
    assert taus == [0, 0, 0, 1, 2, 3, 4]
    sup.reset()
    assert sup.step(0.0, None, None, False).tau[0] == 0
    assert [DelayedSupervisor(_Counter(arai), 0).step(0, None, None, False).tau[0]] == [1]


@pytest.mark.parametrize("name", ["step", "ramp", "path"])
def test_scenarios_succeed_on_the_nominal_plant(arai, name):
    rec, log = run_scenario(SCENARIOS[name], copy_robot(arai), arai)
    assert rec["success"], rec["reason"]
    assert rec["error"] is None and rec["peak_torque_Nm"] > 1.0
    assert rec["max_error_m"] < SCENARIOS[name].tolerance_m
    if name == "path":
        assert log.events_of("stop")[-1]["reason"].startswith("lambda > 1")


# ------------------------------------------------------------------ the payload estimator in a campaign
def test_estimator_removes_most_of_the_payload_error(arai):
    res = robustness_campaign(arai, "step", [Perturbation("payload", 0.5), Perturbation("payload", 0.5, "adaptive")],
                              1, 0, SerialExecutor())
    row = res.scores()["payload_estimator"]["rows"][0]
    # max |e(t) - e_nominal(t)|: about 1.1 mm without the estimator, under 0.1 mm with it
    assert row["deviation_nominal_m"] > 5e-4
    assert row["error_removed"] > 0.8
    assert abs(row["estimated_payload_kg"] - 0.5) < 0.025


# ------------------------------------------------------------------ executors and determinism
def test_same_seed_same_records_serial_and_process_pool(arai, serial_small):
    assert len(serial_small.records) == 6
    assert [r["index"] for r in serial_small.records] == list(range(6))
    with cf.ProcessPoolExecutor(max_workers=2) as pool:
        par = robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7, pool, chunk_size=1)
    assert _strip(par) == _strip(serial_small)
    default = robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7)  # its own ProcessPoolExecutor
    assert _strip(default) == _strip(serial_small)
    # the replicates differ, and another seed gives other draws
    mass = [r for r in serial_small.records if r["axis"] == "mass"]
    assert mass[0]["deviation_m"] != mass[1]["deviation_m"]
    other = robustness_campaign(arai, SHORT_STEP, SMALL[:1], 1, 8, SerialExecutor())
    assert other.records[0]["deviation_m"] != mass[0]["deviation_m"]
    # common random numbers: replicate k draws the same factors at every size (twice the size, ~twice the error);
    # without them every run draws its own
    crn = robustness_campaign(arai, SHORT_STEP, {"mass": [0.1, 0.2]}, 2, 7, SerialExecutor())
    ind = robustness_campaign(arai, SHORT_STEP, {"mass": [0.1, 0.2]}, 2, 7, SerialExecutor(),
                              common_random_numbers=False)
    ratio = [crn.records[k + 2]["deviation_m"] / crn.records[k]["deviation_m"] for k in range(2)]
    assert ratio == pytest.approx([2.0, 2.0], rel=0.1)
    assert ind.records[:2] == crn.records[:2] and ind.records[2:] != crn.records[2:]


def test_same_seed_same_records_on_a_dask_cluster(arai, serial_small):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed (pip install dask "
                                                            "distributed): the Dask executor cannot be tested")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        res = robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7, client.get_executor(pure=False),
                                  chunk_size=2)
        assert res.timing["workers"] == 2
    assert _strip(res) == _strip(serial_small)


# ------------------------------------------------------------------ resume
def _chunk_indices(path: Path) -> list[int]:
    return [r["index"] for f in sorted(path.glob("chunk-*.json")) for r in json.loads(f.read_text())["records"]]


_KILLED = textwrap.dedent("""
    import dataclasses, sys
    from underactuated_os.studies.robustness import SCENARIOS, Perturbation, robustness_campaign
    scenario = dataclasses.replace(SCENARIOS["step"], duration_s=1.6, settle_s=1.2)
    perts = [Perturbation("mass", s) for s in (0.1, 0.2, 0.3)]
    robustness_campaign("arai2dof", scenario, perts, 4, 11, results_path=sys.argv[1], chunk_size=1)
    print("finished")
""")


def test_campaign_killed_midway_resumes_with_every_run_once(arai, tmp_path):
    results = tmp_path / "runs"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED, str(results)], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while len(list(results.glob("chunk-*.json"))) < 3 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.01)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its worker processes, mid-run
        proc.wait(10)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()[-2000:]
    before = _chunk_indices(results)
    assert 3 <= len(before) < 12 and len(set(before)) == len(before)
    perts = [Perturbation("mass", s) for s in (0.1, 0.2, 0.3)]
    res = robustness_campaign(arai, SHORT_STEP, perts, 4, 11, SerialExecutor(), results_path=results)
    assert res.timing["runs_resumed"] == len(before)
    assert res.timing["runs_executed"] == 12 - len(before)
    after = _chunk_indices(results)
    assert sorted(after) == list(range(12))  # every run exactly once on disk
    assert [r["index"] for r in res.records] == list(range(12))
    fresh = robustness_campaign(arai, SHORT_STEP, perts, 4, 11, SerialExecutor())
    assert _strip(res) == _strip(fresh)
    again = robustness_campaign(arai, SHORT_STEP, perts, 4, 11, SerialExecutor(), results_path=results)
    assert again.timing["runs_executed"] == 0 and _strip(again) == _strip(fresh)
    with pytest.raises(CampaignMismatch):
        robustness_campaign(arai, SHORT_STEP, perts, 4, 12, SerialExecutor(), results_path=results)


class _CrashAfter(SerialExecutor):
    """Runs k tasks, then every task fails (a worker lost)."""

    def __init__(self, k):
        self.k = k

    def submit(self, fn, /, *args, **kwargs):
        if self.k <= 0:
            f = cf.Future()
            f.set_exception(cf.process.BrokenProcessPool("worker died"))
            return f
        self.k -= 1
        return super().submit(fn, *args, **kwargs)


def test_injected_failure_after_k_chunks_then_resume(arai, tmp_path, serial_small):
    with pytest.raises(CampaignError, match="worker died"):
        robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7, _CrashAfter(2), results_path=tmp_path,
                            chunk_size=1)
    assert sorted(_chunk_indices(tmp_path)) == [0, 1]
    res = robustness_campaign(arai, SHORT_STEP, SMALL, SMALL_N, 7, SerialExecutor(), results_path=tmp_path,
                              chunk_size=4)
    assert res.timing["runs_resumed"] == 2 and res.timing["runs_executed"] == 4
    assert sorted(_chunk_indices(tmp_path)) == list(range(6))
    assert _strip(res) == _strip(serial_small)


# ------------------------------------------------------------------ command line
def test_uos_robustness_writes_scores_and_plot(tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="uos")
    add_robustness_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["robustness", "arai2dof", "--n", "1", "--seed", "3", "--out", str(tmp_path),
                              "--workers", "2", "--quiet"])
    assert args.func(args) == 0  # (its time is benchmarks' business, not a test's)
    out = capsys.readouterr().out
    assert "payload 0.5 kg" in out and "tolerated" in out
    scores = json.loads((tmp_path / "scores.json").read_text())
    curves = scores["curves"]
    assert set(curves) >= {"mass", "inertia", "com", "armature", "friction", "payload", "payload+adaptive",
                           "quantization", "position_noise", "velocity_noise", "torque_limit", "delay"}
    for c in curves.values():
        assert len(c["success_rate"]) == len(c["sizes"]) and all(0 <= r <= 1 for r in c["success_rate"])
    assert scores["baseline"]["success"]
    assert curves["mass"]["success_rate"][0] == 1.0  # 10 % mass error: the integral action copes
    assert curves["quantization"]["success_rate"][-1] == 0.0  # 64 counts per revolution: it does not
    rows = {r["payload_kg"]: r for r in scores["payload_estimator"]["rows"]}
    assert rows[0.5]["error_removed"] > 0.8
    png = tmp_path / "robustness.png"
    assert png.stat().st_size > 20_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "scores.md").read_text().startswith("# Robustness")
    n_records = len((tmp_path / "records.jsonl").read_text().splitlines())
    assert n_records == scores["runs"] == len(_chunk_indices(tmp_path / "runs"))
    # run again: everything is resumed from OUT/runs
    assert args.func(args) == 0
    assert "0 runs executed" in capsys.readouterr().out


def test_copy_robot_owns_its_model(arai):
    c = copy_robot(arai)
    c.model.inertias[2] = pin.Inertia(5.0, np.zeros(3), np.eye(3) * 0.1)
    assert arai.model.inertias[2].mass == 1.0 and c.joint_names == arai.joint_names and c.tip == arai.tip
