"""A campaign's chunk run as batches: the runs :func:`~underactuated_os.batch.simulate_batch` can run stepped
together, the others one by one, every record the one :func:`~.runner.execute_run` gives.

A run goes to the batch when its controller is the nominal one and its loop has no delay (the adaptive controller
changes its model while it runs, the delayed loop is a supervisor of its own) and the scenario's supervisor is one
the batch runs (the step and the ramp; the path's braked launch is not); the batch itself runs again with
``simulate`` any plant that leaves its exact envelope, so the records do not depend on the route.
"""

from __future__ import annotations

import time

from ...batch import BatchUnsupported, simulate_batch
from .friction_axes import FRICTION_AXES
from .hardware_axes import HARDWARE_AXES
from .runner import RUN_ERRORS, ChunkTask, execute_run, run_head, run_inputs, run_record

__all__ = ["MIN_BATCH", "run_chunk_batched"]


MIN_BATCH = 8
"""Fewer batchable runs than this in a chunk run one by one (a batch's per-period calls cost more than it saves)."""


def _batchable(spec) -> bool:
    # the hardware axes (motors, encoders, delays, perturbations) run through simulate's Hardware, the dry-friction
    # axes through its event-exact stick-slip: one by one
    return (spec.perturbation.controller == "nominal" and spec.perturbation.axis not in HARDWARE_AXES
            and spec.perturbation.axis not in FRICTION_AXES)


def run_chunk_batched(task: ChunkTask, jit: bool = False) -> dict:
    """Worker side: every run of a chunk, the batchable ones as one batch (``jit``: the whole run compiled with numba);
    the records (in the chunk's order) and the time each took [s] (a batch's time shared equally among its runs).
    """
    t0 = time.perf_counter()
    records, seconds = {}, {}
    batch = [s for s in task.runs if _batchable(s)]
    if len(batch) >= MIN_BATCH:
        t1 = time.perf_counter()
        done = _run_batch(task, batch, jit)
        if done is not None:
            share = (time.perf_counter() - t1) / len(batch)
            for spec, rec in zip(batch, done, strict=True):
                records[spec.index], seconds[spec.index] = rec, share
    for spec in task.runs:
        if spec.index not in records:
            t1 = time.perf_counter()
            records[spec.index] = execute_run(task.robot, task.scenario, spec, task.seed, task.nominal)
            seconds[spec.index] = time.perf_counter() - t1
    order = [s.index for s in task.runs]
    return {"records": [records[i] for i in order], "seconds": [seconds[i] for i in order],
            "chunk_seconds": time.perf_counter() - t0}


def _run_batch(task: ChunkTask, specs, jit: bool) -> list[dict] | None:
    """The records of ``specs`` run as one batch, or None when the scenario is not one the batch runs."""
    scenario = task.scenario
    try:
        sup, q0 = scenario.setup(task.robot.copy(), "nominal")
    except RUN_ERRORS:
        return None  # the runs report the setup's error one by one
    inputs = [run_inputs(task.robot, s, task.seed) for s in specs]
    try:
        res = simulate_batch([x[0] for x in inputs], sup, q0, None, scenario.duration_s, scenario.control_dt_s,
                             sensor=[x[1] for x in inputs], torque_limit=[x[2] for x in inputs], jit=jit)
    except BatchUnsupported:
        return None
    return [{**run_head(s), **run_record(scenario, log, err, sup, task.nominal)}
            for s, log, err in zip(specs, res.logs, res.errors, strict=True)]
