"""A robustness campaign on any arm: the tip step of ``uos simulate`` (TipStepScenario), chosen once on the nominal
model, its records the same whatever the route (one by one, the numpy batch, the compiled batch; one process or a
pool of two), and the paper's step kept where it fits (arai2dof).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from support.batch import assert_close_records

import underactuated_os as uos
from underactuated_os.cli.main import main
from underactuated_os.studies.arms import ARM_SCENARIOS
from underactuated_os.studies.robustness import (
    SCENARIOS,
    Perturbation,
    SerialExecutor,
    StepScenario,
    TipStepScenario,
    default_scenario,
    process_pool,
    robustness_campaign,
)
from underactuated_os.studies.robustness.runner import nominal_run
from underactuated_os.studies.tip_move import simulate_tip_move

SHORT = {"duration_s": 0.3, "settle_s": 0.2, "window_s": 0.05, "step_m": 0.005}
"""A short tip step (the numpy batch of a 6-DOF arm costs ~1 s per 100 periods whatever the number of plants)."""

PERTS = [Perturbation("mass", 0.3), Perturbation("com", 0.2)]


@pytest.fixture(scope="module")
def ur5_wrist() -> uos.Robot:
    return uos.load_robot("ur5", passive=["wrist_3_joint"])


@pytest.fixture(scope="module")
def ur5_step(ur5_wrist) -> TipStepScenario:
    return TipStepScenario(**SHORT).resolved(ur5_wrist)


def test_default_scenario_is_the_papers_where_it_fits(arai, ur5_wrist, planar3):
    assert default_scenario(arai) is SCENARIOS["step"]
    assert isinstance(default_scenario(ur5_wrist), TipStepScenario)
    assert isinstance(default_scenario(planar3), TipStepScenario)
    assert not StepScenario().fits(ur5_wrist)  # one active component for five motors
    # the paper's scenarios choose nothing on the model: their description (and so the stored campaigns) unchanged
    assert SCENARIOS["step"].resolved(arai) is SCENARIOS["step"]
    assert set(StepScenario().to_json()) == {"type", "name", "duration_s", "control_dt_s", "pole_rad_s", "tolerance_m",
                                             "estimator_forgetting", "estimator_cutoff_hz", "estimator_method",
                                             "active", "start", "target", "q_guess", "settle_s", "window_s"}


def test_choice_and_nominal_run_are_uos_simulates(ur5_wrist):
    """The advisor's choice (components, posture) is uos simulate's, and the nominal run is its log, bit for bit."""
    sc = TipStepScenario(duration_s=0.6, settle_s=0.5, step_m=0.005).resolved(ur5_wrist)
    move = simulate_tip_move(ur5_wrist, scenario=ARM_SCENARIOS["ur5"], step_m=0.005, duration_s=0.6)
    assert move.advised is not None and sc.family == move.advised.choice.set.family
    assert sc.components == move.active and sc.rank == move.advised.rank and sc.settle == move.advised.settle
    np.testing.assert_array_equal(sc.q_start, move.q0)
    nominal = nominal_run(ur5_wrist, sc)
    np.testing.assert_array_equal(nominal.t, move.log.t)
    np.testing.assert_array_equal(nominal.error, move.log.error)
    # success rule: the largest active error from settle_s on, against the tolerance
    after = move.log.t >= 0.5 - 1e-12
    assert nominal.metrics["max_error_m"] == pytest.approx(np.abs(move.log.error[after]).max(), rel=1e-12)
    assert nominal.metrics["success"] is (nominal.metrics["max_error_m"] < sc.tolerance_m)
    strict = TipStepScenario(**{**SHORT, "tolerance_m": 1e-15}).resolved(ur5_wrist)
    rec = nominal_run(ur5_wrist, strict).metrics
    assert rec["success"] is False and "tolerance 1e-15" in rec["reason"]


def test_given_active_and_q0(planar3):
    """--active / --q0 as uos simulate takes them: the given components and posture, the tip's coordinates."""
    q0 = (0.3, -1.2, 0.8)
    sc = TipStepScenario(active=("x", "y"), q0=q0, **SHORT).resolved(planar3)
    assert sc.family == "given" and sc.components == ("x", "y") and sc.q_start == q0 and sc.rank == 0
    move = simulate_tip_move(planar3, active=["x", "y"], q0=list(q0), step_m=SHORT["step_m"],
                             duration_s=SHORT["duration_s"])
    np.testing.assert_array_equal(nominal_run(planar3, sc).error, move.log.error)
    with pytest.raises(uos.CoordinateError):
        TipStepScenario(active=("x",), **SHORT).resolved(planar3)  # one component for two motors


def _batched_seconds(results_dir) -> list[list[float]]:
    """The per-run seconds of each stored chunk (a batch shares its time equally among its runs)."""
    return [json.loads(f.read_text())["seconds"] for f in sorted(results_dir.glob("chunk-*.json"))]


@pytest.mark.parametrize("arm, batch", [
    ("ur5", "jit"),
    ("planar3_xy", True),
    pytest.param("ur5", True, marks=pytest.mark.slow),  # ~7 s: the numpy batch of a 6-DOF arm is slow at small N
], ids=["ur5-jit", "planar3_xy-numpy", "ur5-numpy"])
def test_batched_campaign_equals_one_by_one(arm, batch, ur5_wrist, ur5_step, planar3, tmp_path):
    """The batch's records (numpy, or compiled by numba: ~60 s once per machine, then cached) equal the one-by-one
    records (to 1e-9), in this process and on a pool of two workers.
    """
    if batch == "jit":
        pytest.importorskip("numba")
    if arm == "ur5":
        robot, scenario = ur5_wrist, ur5_step
    else:
        robot, scenario = planar3, TipStepScenario(active=("x", "y"), q0=(0.3, -1.2, 0.8), **SHORT).resolved(planar3)
    ref = robustness_campaign(robot, scenario, PERTS, 8, seed=5, executor=SerialExecutor())
    assert len(ref.records) == 16 and ref.baseline["success"]
    for workers in (1, 2):
        executor = SerialExecutor() if workers == 1 else process_pool(2)
        out = tmp_path / f"w{workers}"
        try:
            res = robustness_campaign(robot, scenario, PERTS, 8, seed=5, executor=executor, batch=batch,
                                      results_path=out, chunk_size=8)
        finally:
            executor.shutdown(wait=True)
        assert_close_records(ref.records, res.records)
        assert_close_records(ref.scores(), res.scores())
        assert res.timing["batch"] == batch
        seconds = _batched_seconds(out)
        assert len(seconds) == 2 and all(len(set(s)) == 1 for s in seconds)  # both chunks went as batches


def test_default_planar3_polar_choice_runs_one_by_one_in_a_batched_campaign(planar3):
    """The advisor picks polar r, phi on planar3, which the batch does not take: the runs go one by one, the same."""
    sc = TipStepScenario(**SHORT).resolved(planar3)
    assert sc.family == "polar"
    a = robustness_campaign(planar3, sc, PERTS[:1], 8, seed=2, executor=SerialExecutor())
    b = robustness_campaign(planar3, sc, PERTS[:1], 8, seed=2, executor=SerialExecutor(), batch=True)
    assert_close_records(a.records, b.records)


def test_stored_scenario_resumes(ur5_wrist, ur5_step, tmp_path):
    """The choice is stored in the campaign's description: a campaign started again resumes every run, and an
    unresolved scenario given again resolves to the same description.
    """
    first = robustness_campaign(ur5_wrist, ur5_step, PERTS[:1], 2, seed=1, executor=SerialExecutor(),
                                results_path=tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())["campaign"]["scenario"]
    assert manifest == json.loads(json.dumps(ur5_step.to_json()))
    assert manifest["components"] == list(ur5_step.components)
    assert TipStepScenario(**{k: tuple(v) if isinstance(v, list) else v for k, v in manifest.items()
                              if k != "type"}) == ur5_step
    again = robustness_campaign(ur5_wrist, TipStepScenario(**SHORT), PERTS[:1], 2, seed=1,
                                executor=SerialExecutor(), results_path=tmp_path)
    assert again.timing["runs_resumed"] == 2 and again.timing["runs_executed"] == 0
    assert_close_records(first.records, again.records)


def test_cli_runs_any_arm(tmp_path, capsys):
    assert main(["robustness", "ur5", "--passive", "wrist_3_joint", "--axes", "mass", "--size", "mass=0.2",
                 "--n", "1", "--workers", "1", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "robustness of 'tip_step' on ur5" in out and "advisor's choice #" in out
    scores = json.loads((tmp_path / "scores.json").read_text())
    assert scores["scenario"] == "tip_step" and scores["baseline"]["success"]
    manifest = json.loads((tmp_path / "runs" / "manifest.json").read_text())["campaign"]["scenario"]
    assert manifest["type"] == "TipStepScenario" and len(manifest["components"]) == 5


def test_cli_given_components_and_refusals(tmp_path, capsys):
    assert main(["robustness", "planar3", "--active", "x", "y", "--q0", "0.3", "-1.2", "0.8", "--step", "0.005",
                 "--axes", "mass", "--size", "mass=0.1", "--n", "1", "--workers", "1", "--quiet",
                 "--out", str(tmp_path)]) == 0
    assert "tip step (given): active ['x', 'y'] moves 0.005" in capsys.readouterr().out
    # the paper's step does not take --active; a component the arm does not have is a usage error too
    assert main(["robustness", "planar3", "--scenario", "step", "--active", "x", "y", "--out", str(tmp_path)]) == 2
    assert "--scenario tip_step" in capsys.readouterr().err
    assert main(["robustness", "planar3", "--active", "x", "w", "--out", str(tmp_path)]) == 2


def test_a_long_campaign_run_one_by_one_is_told_of_the_batch():
    from underactuated_os.cli.robustness import HINT_RUNS, HINT_WALL_S, batch_hint

    hint = batch_hint("off", HINT_RUNS, HINT_WALL_S, have_numba=True)
    assert hint.startswith(f"hint: {HINT_RUNS} runs one by one took") and "--batch jit runs" in hint
    assert "pip install 'underactuated_os[batch-jit]'" in batch_hint("off", 500, 60.0, have_numba=False)
    assert batch_hint("jit", 500, 60.0, have_numba=True) is None  # already batched
    assert batch_hint("numpy", 500, 60.0, have_numba=True) is None
    assert batch_hint("off", HINT_RUNS - 1, 60.0, have_numba=True) is None  # a short campaign: no hint
    assert batch_hint("off", 500, HINT_WALL_S - 1, have_numba=True) is None
