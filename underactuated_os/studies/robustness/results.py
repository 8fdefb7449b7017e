"""A campaign and its result: :func:`robustness_campaign` runs it, :class:`CampaignResult` holds and scores its records.

The campaign plans its runs, resumes the finished ones from its :class:`~.store.ResultStore`, runs the nominal
reference, then keeps a window of chunks in flight on the executor, saving each chunk as it arrives.
:meth:`CampaignResult.scores` reduces the records to success rates per curve and size, and
:meth:`CampaignResult.write` writes the scores, the Markdown report, the records and the figure.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...exceptions import CampaignError
from ...io import atomic_write_text
from ...model import Robot, load_robot
from ...sizes import Estimate, SizeLimits, campaign_estimate, resolve_limits, simulation_estimate
from .axes import AXES, Perturbation, perturbation_list
from .batched import run_chunk_batched
from .report import plot_scores, scores_markdown
from .runner import ChunkTask, executor_workers, nominal_run, plan_runs, run_chunk
from .scenarios import Scenario, default_scenario, get_scenario
from .store import FORMAT_VERSION, ResultStore
from .workers import process_pool

__all__ = ["CampaignResult", "campaign_size", "robustness_campaign"]


@dataclass
class CampaignResult:
    """The records of a campaign and what to make of them.

    Attributes:
        robot: the nominal robot's name.
        scenario: the scenario.
        perturbations: the perturbations, in order.
        n: replicates per random perturbation.
        seed: the campaign's seed.
        records: one dict per run, sorted by index (JSON types only; equal whatever executed the runs).
        baseline: the nominal run's record.
        timing: ``wall_s`` (this call), ``compute_s`` (sum of the runs' times in the workers, this call),
            ``workers``, ``overhead_fraction`` (1 - compute / (wall x workers): everything that is not simulating,
            process start-up and the tail included), ``runs_executed``, ``runs_resumed``, ``chunks``.
    """

    robot: str
    scenario: Scenario
    perturbations: list[Perturbation]
    n: int
    seed: int
    records: list[dict]
    baseline: dict
    timing: dict = field(default_factory=dict)

    def scores(self, threshold: float = 0.9) -> dict:
        """Success rate per curve (axis, or axis+controller) and size, with summary statistics.

        Args:
            threshold: success rate that counts as "tolerated".

        Returns:
            ``{"curves": {curve: {...}}, "payload_estimator": {...} (when both controllers faced payloads),
            "baseline": ..., ...}``. Per curve: ``axis``, ``controller``, ``unit``, ``sizes``, ``runs``,
            ``success_rate``, ``median_final_error_m``, ``max_deviation_m`` (the largest over the runs of the
            deviation from the nominal run's active error), ``median_deviation_m``, ``max_peak_torque_Nm``,
            ``score`` (mean success rate over the sizes) and ``tolerated_size`` (the most severe size up to which
            every size succeeds at ``threshold`` or more; None when the mildest already fails).
        """
        curves: dict[str, dict] = {}
        groups: dict[tuple[str, str, float], list[dict]] = {}
        for r in self.records:
            groups.setdefault((r["axis"], r["controller"], r["size"]), []).append(r)
        for p in self.perturbations:
            key = p.curve
            c = curves.setdefault(key, {"axis": p.axis, "controller": p.controller, "unit": AXES[p.axis].unit,
                                        "sizes": []})
            if p.size not in c["sizes"]:
                c["sizes"].append(p.size)
        for c in curves.values():
            ax = AXES[c["axis"]]
            c["sizes"].sort(key=ax.severity)
            cols: dict[str, list] = {k: [] for k in ("runs", "success_rate", "median_final_error_m",
                                                     "max_deviation_m", "median_deviation_m", "max_peak_torque_Nm")}
            for s in c["sizes"]:
                rs = groups.get((c["axis"], c["controller"], s), [])
                cols["runs"].append(len(rs))
                cols["success_rate"].append(float(np.mean([r["success"] for r in rs])) if rs else None)
                for name, key, fn in (("median_final_error_m", "final_error_m", np.median),
                                      ("max_deviation_m", "deviation_m", np.max),
                                      ("median_deviation_m", "deviation_m", np.median),
                                      ("max_peak_torque_Nm", "peak_torque_Nm", np.max)):
                    vals = [r[key] for r in rs if r.get(key) is not None]
                    cols[name].append(float(fn(vals)) if vals else None)
            c.update(cols)
            rates = [x for x in c["success_rate"] if x is not None]
            c["score"] = float(np.mean(rates)) if rates else None
            tolerated = None
            for s, rate in zip(c["sizes"], c["success_rate"], strict=True):
                if rate is None or rate < threshold:
                    break
                tolerated = s
            c["tolerated_size"] = tolerated
        out = {"robot": self.robot, "scenario": self.scenario.name, "n": self.n, "seed": self.seed,
               "runs": len(self.records), "threshold": threshold, "baseline": self.baseline, "curves": curves}
        if "payload" in curves and "payload+adaptive" in curves:
            a, b = curves["payload"], curves["payload+adaptive"]
            sizes = [s for s in a["sizes"] if s in b["sizes"]]
            rows = []
            for s in sizes:
                da = a["max_deviation_m"][a["sizes"].index(s)]
                db = b["max_deviation_m"][b["sizes"].index(s)]
                est = [r["estimated_payload_kg"] for r in groups.get(("payload", "adaptive", s), [])
                       if r.get("estimated_payload_kg") is not None]
                rows.append({"payload_kg": s, "deviation_nominal_m": da, "deviation_adaptive_m": db,
                             "error_removed": None if not da or db is None else 1.0 - db / da,
                             "estimated_payload_kg": est[0] if est else None})
            out["payload_estimator"] = {
                "metric": "max |e(t) - e_nominal(t)| of the active components [m] (over the run; after release for "
                          "a path): the error the unknown payload adds to the designed error dynamics",
                "rows": rows}
        return out

    def plot(self, path: str | os.PathLike, scores: dict | None = None) -> Path:
        """Success rate against perturbation size, one curve per axis; written atomically (PNG or by suffix)."""
        return plot_scores(self.scores() if scores is None else scores, path)

    def write(self, out: str | os.PathLike) -> dict[str, Path]:
        """Write ``scores.json``, ``scores.md``, ``records.jsonl`` and ``robustness.png`` into ``out``."""
        out = Path(out)
        scores = self.scores()
        paths = {
            "scores": atomic_write_text(out / "scores.json", json.dumps({**scores, "timing": self.timing},
                                                                        indent=1) + "\n"),
            "markdown": atomic_write_text(out / "scores.md", scores_markdown(scores)),
            "records": atomic_write_text(out / "records.jsonl",
                                         "".join(json.dumps(r) + "\n" for r in self.records)),
        }
        paths["plot"] = self.plot(out / "robustness.png", scores)
        return paths


def campaign_size(robot: Robot, scenario: Scenario, perturbations: Sequence[Perturbation], n: int, workers: int,
                  limits: SizeLimits | None = None) -> Estimate:
    """Estimate a campaign's memory (every run's record is kept) and time, and refuse it past ``limits``.

    The runs are counted without planning them (``n`` per random perturbation, one per other); each run's time is
    that of a simulation of the scenario (:func:`underactuated_os.sizes.simulation_estimate`), shared among
    ``workers``; each worker holds one run's log.

    Raises:
        ResourceLimitError: the campaign would need more memory or time than ``limits`` allow.
    """
    runs = sum(n if AXES[p.axis].random else 1 for p in perturbations)
    periods = max(1, round(scenario.duration_s / scenario.control_dt_s))
    run = simulation_estimate(periods, 4, robot.nq, robot.nv, robot.n_active, robot.nv)
    estimate = campaign_estimate(runs, run.seconds, workers, run.memory_bytes)
    return resolve_limits(limits).check(
        "n", n, estimate, override="pass limits=SizeLimits(max_memory_gb=..., max_seconds=...) or limits=UNLIMITED "
                                   "(from underactuated_os.sizes) to robustness_campaign, or --allow-large to uos "
                                   "robustness")


def robustness_campaign(
    robot: Robot | str,
    scenario: Scenario | str | None,
    perturbations: Sequence[Perturbation] | Mapping[str, Sequence[float]],
    n: int,
    seed: int,
    executor: cf.Executor | None = None,
    *,
    results_path: str | os.PathLike | None = None,
    chunk_size: int | None = None,
    max_in_flight: int | None = None,
    progress: Callable[[str], None] | None = None,
    common_random_numbers: bool = True,
    limits: SizeLimits | None = None,
    batch: bool | str = False,
) -> CampaignResult:
    """Run a scenario on perturbed plants, the controller keeping the nominal model.

    Args:
        robot: the nominal arm (or a name for :func:`~underactuated_os.model.robot.load_robot`).
        scenario: a :class:`Scenario` or a name of :data:`SCENARIOS`; None: :func:`~.scenarios.default_scenario`
            (the paper's step where it fits the arm, else :class:`~.scenarios.TipStepScenario`). What it chooses on
            the nominal model (:meth:`Scenario.resolved`: the tip step's components and posture) is chosen once,
            here, and stored in the campaign's description.
        perturbations: :class:`Perturbation` s (or ``(axis, size[, controller])`` tuples), or ``{axis: sizes}``.
        n: replicates of each perturbation whose axis is random (>= 1).
        seed: the campaign's seed (each run's generator derives from it and the run's index, see
            ``common_random_numbers``).
        executor: where the chunks run (default: a new process pool with one worker per CPU whose workers die
            with this process (:func:`~.workers.process_pool`), shut down at the end; an executor passed in is left
            running).
        results_path: a directory where every finished chunk is saved at once; a campaign restarted on it runs only
            the runs it does not hold. None: nothing is saved.
        chunk_size: runs per task (default: about 32 tasks per worker, at most 8 runs each).
        max_in_flight: tasks submitted ahead (default: twice the workers, one for a single worker); results are
            saved as they come.
        progress: called with a line of text after each chunk.
        common_random_numbers: the replicate k of every perturbation draws the same random numbers (paired
            comparisons between sizes and axes); False: every run draws its own (stream = run index).
        limits: the most memory and time the campaign may need (:class:`~underactuated_os.sizes.SizeLimits`;
            default 2 GB and a day; ``UNLIMITED`` lifts them), checked on the number of runs before they are
            planned (:func:`campaign_size`).
        batch: run each chunk's nominal-controller, undelayed runs of a step or ramp scenario together with
            :func:`underactuated_os.batch.simulate_batch` (the records are the same; default one chunk per worker,
            at most 1024 runs), the others one by one (also the dry-friction axes); ``"jit"``: the same with the
            batch's whole run compiled by numba (the ``batch-jit`` extra; compiled once per machine and cached,
            some 0.5 s per worker afterwards).

    Returns:
        The :class:`CampaignResult` of every run (the resumed ones included).

    Raises:
        CampaignError: bad arguments, a nominal run that fails, a task that raises.
        CampaignMismatch: ``results_path`` holds another campaign.
        PerturbationError: an unknown axis or a size out of range.
        ResourceLimitError: the campaign would need more memory or time than ``limits`` allow.
    """
    t_start = time.perf_counter()
    if isinstance(robot, str):
        robot = load_robot(robot)
    scenario = (default_scenario(robot) if scenario is None else get_scenario(scenario)).resolved(robot)
    perts = perturbation_list(perturbations)
    if int(n) != n or n < 1:
        raise CampaignError(f"n must be a whole number of runs >= 1, got {n}")
    n = int(n)
    seed = int(seed)
    if chunk_size is not None and (int(chunk_size) != chunk_size or chunk_size < 1):
        raise CampaignError(f"chunk_size must be a whole number >= 1, got {chunk_size}")
    workers_hint = (executor_workers(executor) if executor is not None else None) or os.cpu_count() or 1
    campaign_size(robot, scenario, perts, n, workers_hint, limits)
    plan = plan_runs(perts, n, common_random_numbers=common_random_numbers)
    spec = {"format": FORMAT_VERSION, "robot": {"name": robot.name, "fingerprint": robot.fingerprint()},
            "scenario": scenario.to_json(), "perturbations": [p.to_json() for p in perts], "n": n, "seed": seed,
            "common_random_numbers": bool(common_random_numbers)}
    store = ResultStore(results_path, spec) if results_path is not None else None
    done, seconds = store.load() if store is not None else ({}, {})
    unknown = set(done) - {s.index for s in plan}
    if unknown:
        raise CampaignError(f"{results_path} holds runs {sorted(unknown)[:5]} that this campaign does not have")
    resumed = len(done)
    pending = [s for s in plan if s.index not in done]
    nominal = nominal_run(robot, scenario)

    own = executor is None and bool(pending)
    if own:
        executor = process_pool(max(1, min(os.cpu_count() or 1, len(pending))))
    workers = executor_workers(executor) if executor is not None else None
    w = workers or (os.cpu_count() or 1)
    # ~32 tasks per worker keeps the idle tail short; a task's round trip (a few ms: the robot and the nominal trace
    # are pickled with it) stays under 2 % of even a one-run chunk, and 8 runs at most keep the resume granularity
    most, per_worker = (1024, 1) if batch else (8, 32)  # a batch gains with its size (one per worker); a run does not
    cs = int(chunk_size) if chunk_size is not None else max(1, min(most, math.ceil(len(pending) / (per_worker * w))))
    run = functools.partial(run_chunk_batched, jit=batch == "jit") if batch else run_chunk
    chunks = [tuple(pending[i:i + cs]) for i in range(0, len(pending), cs)]
    window = max(1, int(max_in_flight) if max_in_flight is not None else (2 * w if w > 1 else 1))
    compute = 0.0
    t_exec = time.perf_counter()
    queue = list(chunks)
    running: set[cf.Future] = set()
    finished = 0
    try:
        while queue or running:
            while queue and len(running) < window:
                running.add(executor.submit(run, ChunkTask(robot, scenario, nominal, seed, queue.pop(0))))
            ready, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in ready:
                try:
                    res = fut.result()
                except Exception as e:
                    raise CampaignError(f"a chunk of the campaign failed: {type(e).__name__}: {e}") from e
                if store is not None:
                    store.save(res)
                for rec, s in zip(res["records"], res["seconds"], strict=True):
                    done[rec["index"]] = rec
                    seconds[rec["index"]] = s
                compute += float(sum(res["seconds"]))
                finished += 1
                if progress is not None:
                    ok = sum(r["success"] for r in res["records"])
                    progress(f"chunk {finished}/{len(chunks)}: runs {res['records'][0]['index']}-"
                             f"{res['records'][-1]['index']}, {ok}/{len(res['records'])} succeeded "
                             f"[{len(done)}/{len(plan)} runs done]")
    except BaseException:
        for fut in running:
            fut.cancel()
        raise
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    t_end = time.perf_counter()
    records = [done[s.index] for s in plan]
    exec_wall = t_end - t_exec
    timing = {
        "wall_s": t_end - t_start, "execution_wall_s": exec_wall, "compute_s": compute, "workers": workers,
        "chunk_size": cs, "chunks": len(chunks), "batch": batch if batch == "jit" else bool(batch),
        "runs_executed": len(pending),
        "runs_resumed": resumed,
        "overhead_fraction": (max(0.0, 1.0 - compute / (exec_wall * workers))
                              if workers and pending and exec_wall > 0 else None),
        "mean_run_s": float(np.mean(list(seconds.values()))) if seconds else None,
    }
    return CampaignResult(robot.name, scenario, perts, n, seed, records, nominal.metrics, timing)
