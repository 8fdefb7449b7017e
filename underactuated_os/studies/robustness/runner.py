"""Running a campaign's runs: one run of a scenario, the plan of runs, their generators, chunks and executors.

:func:`run_scenario` simulates a scenario once on a plant while the controller uses the model; :func:`nominal_run`
is its plant = model run. :func:`plan_runs` lists a campaign's :class:`RunSpec` s, :func:`run_generator` gives each
its random numbers (from the seed and the run's stream only, never from the worker), :func:`execute_run` runs one.
Runs travel in chunks: a :class:`ChunkTask` is one task of a :class:`concurrent.futures.Executor`, run by
:func:`run_chunk`; :class:`SerialExecutor` runs tasks in the calling process and :func:`executor_workers` tells how
many workers an executor has.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...controllers.adaptive import PayloadEstimatingController
from ...exceptions import CampaignError, UnderactuatedError
from ...model import Robot
from ...simulation import Hardware, Sensor, SimulationLog, simulate
from .axes import AXES, Perturbation
from .hardware_axes import run_hardware
from .plants import draw_numbers, plant_from_draws
from .scenarios import Nominal, Scenario

__all__ = ["RUN_ERRORS", "ChunkTask", "RunSpec", "SerialExecutor", "execute_run", "executor_workers", "nominal_run",
           "plan_runs", "run_chunk", "run_generator", "run_head", "run_inputs", "run_record", "run_scenario"]

RUN_ERRORS = (UnderactuatedError, np.linalg.LinAlgError, FloatingPointError)


def _clean(x):
    """JSON-safe, NaN-free copy (non-finite floats become None) so that records compare equal after a round trip."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(float(x)) else None
    return x


# ============================================================================ one run
def run_scenario(scenario: Scenario, plant: Robot, model: Robot, *, controller: str = "nominal",
                 sensor: Sensor | None = None, torque_limit: float | None = None, delay: int = 0,
                 nominal: Nominal | None = None, hardware: Hardware | None = None
                 ) -> tuple[dict, SimulationLog | None]:
    """Run ``scenario`` once: ``plant`` is simulated, the controller uses a copy of ``model``.

    Args:
        scenario: the scenario.
        plant: the simulated arm.
        model: the controller's model (copied: the adaptive controller changes its copy).
        controller: ``"nominal"`` or ``"adaptive"``.
        sensor: encoders and noise.
        torque_limit: motor saturation [N m].
        delay: control periods between measurement and applied torque (the hardware's
            ``command_delay_periods``).
        nominal: the nominal run, for the deviation metrics.
        hardware: motors, encoders and delays (:class:`~underactuated_os.simulation.hardware.Hardware`).

    Returns:
        (record, log): the metrics (``success``, ``reason``, ``error`` (the exception's type or None),
        ``final_error_m``, ``max_error_m``, ``deviation_m``, ``passive_deviation_m``, ``peak_torque_Nm``,
        ``estimated_payload_kg``, ...) and the log (None when the run failed before its first step).
    """
    model = model.copy()
    log = None
    error = None
    sup = None
    try:
        sup, q0 = scenario.setup(model, controller)
        if delay:
            hardware = dataclasses.replace(hardware or Hardware(), command_delay_periods=int(delay))
        log = simulate(plant, sup, q0, None, scenario.duration_s, scenario.control_dt_s, sensor=sensor,
                       torque_limit=torque_limit, hardware=hardware)
    except RUN_ERRORS as e:
        error = e
        log = getattr(e, "log", None)
    return run_record(scenario, log, error, sup, nominal), log


def run_record(scenario: Scenario, log: SimulationLog | None, error: Exception | None, sup,
               nominal: Nominal | None) -> dict:
    """The record of one run of ``scenario`` from its log, its error (or None) and its supervisor (JSON types)."""
    if log is not None and len(log) > 0:
        rec = scenario.evaluate(log, nominal)
    else:
        rec = {"success": False, "final_error_m": None, "peak_error_m": None, "max_error_m": None, "deviation_m": None,
               "passive_deviation_m": None, "peak_torque_Nm": None, "min_measure": None, "simulated_s": 0.0}
    if error is not None:
        rec["success"] = False
        rec["reason"] = f"{type(error).__name__}: {str(error).splitlines()[0][:200]}"
    rec["error"] = None if error is None else type(error).__name__
    ctrl = None if sup is None else getattr(sup, "controller", None)
    rec["estimated_payload_kg"] = ctrl.mass if isinstance(ctrl, PayloadEstimatingController) else None
    return _clean(rec)


def nominal_run(robot: Robot, scenario: Scenario) -> Nominal:
    """The scenario's run with plant = model, the reference of the deviation metrics.

    Raises:
        CampaignError: the nominal run fails (a campaign needs a scenario that works on the nominal model).
    """
    rec, log = run_scenario(scenario, robot.copy(), robot)
    if log is None or rec["error"] is not None:
        raise CampaignError(f"the nominal run of scenario {scenario.name!r} on {robot.name} fails: {rec['reason']}; "
                            "a robustness campaign needs a scenario that works on the nominal model")
    passive_rows = [i for i, c in enumerate(log.component_names) if c not in log.active_components]
    return Nominal(log.t.copy(), log.error.copy(), log.p[:, passive_rows].copy(), rec)


# ============================================================================ the plan of runs
@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: its index, its perturbation, its replicate and its random stream."""

    index: int
    perturbation_index: int
    replicate: int
    perturbation: Perturbation
    stream: int


def plan_runs(perturbations: Sequence[Perturbation], n: int, *, common_random_numbers: bool = True) -> list[RunSpec]:
    """Every run of a campaign, in index order: ``n`` replicates of each perturbation (one unless it is random).

    The stream (see :func:`run_generator`) is the replicate with ``common_random_numbers``, else the run index.
    """
    runs = []
    for pi, p in enumerate(perturbations):
        for rep in range(n if AXES[p.axis].random else 1):
            i = len(runs)
            runs.append(RunSpec(i, pi, rep, p, rep if common_random_numbers else i))
    return runs


def run_generator(seed: int, stream: int) -> np.random.Generator:
    """The generator of a run: ``default_rng(SeedSequence(seed, spawn_key=(stream,)))``."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(stream),)))


def run_inputs(robot: Robot, spec: RunSpec, seed: int
               ) -> tuple[Robot, Sensor | None, float | None, int, Hardware | None]:
    """(plant, sensor, torque limit [N m] or None, delay [periods], hardware or None) of one :class:`RunSpec`, from
    its generator.
    """
    rng = run_generator(seed, spec.stream)
    draws = draw_numbers(rng, robot)
    sensor_seed = int(rng.integers(2**63 - 1))
    p = spec.perturbation
    axis = AXES[p.axis]
    plant_axes = {p.axis: p.size} if axis.target == "plant" else {}
    plant = plant_from_draws(robot, draws, plant_axes)
    sensor = None
    if p.axis == "position_noise":
        sensor = Sensor(position_noise_std=p.size, seed=sensor_seed)
    elif p.axis == "velocity_noise":
        sensor = Sensor(velocity_noise_std=p.size, seed=sensor_seed)
    hardware = None if p.axis == "delay" else run_hardware(p, robot, sensor_seed)  # delay: run_scenario's
    return (plant, sensor, p.size if p.axis == "torque_limit" else None,
            int(p.size) if p.axis == "delay" else 0, hardware)


def run_head(spec: RunSpec) -> dict:
    """The fields of a run's record that name it."""
    p = spec.perturbation
    return {"index": spec.index, "axis": p.axis, "size": p.size, "controller": p.controller,
            "replicate": spec.replicate}


def execute_run(robot: Robot, scenario: Scenario, spec: RunSpec, seed: int, nominal: Nominal | None) -> dict:
    """Run one :class:`RunSpec`; return its record (JSON types only)."""
    plant, sensor, torque_limit, delay, hardware = run_inputs(robot, spec, seed)
    rec, _ = run_scenario(scenario, plant, robot, controller=spec.perturbation.controller, sensor=sensor,
                          torque_limit=torque_limit, delay=delay, nominal=nominal, hardware=hardware)
    return _clean({**run_head(spec), **rec})


# ============================================================================ chunks and executors
@dataclass(frozen=True)
class ChunkTask:
    """One task of an executor: the runs of a chunk and everything a worker needs to run them (pickled with it)."""

    robot: Robot
    scenario: Scenario
    nominal: Nominal | None
    seed: int
    runs: tuple[RunSpec, ...]


def run_chunk(task: ChunkTask) -> dict:
    """Worker side: run every run of a chunk; the records and the time each took [s]."""
    t0 = time.perf_counter()
    records, seconds = [], []
    for spec in task.runs:
        t1 = time.perf_counter()
        records.append(execute_run(task.robot, task.scenario, spec, task.seed, task.nominal))
        seconds.append(time.perf_counter() - t1)
    return {"records": records, "seconds": seconds, "chunk_seconds": time.perf_counter() - t0}


class SerialExecutor(cf.Executor):
    """An executor that runs each task in the calling process, at submission (for debugging and tests)."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 - handed to the caller through the future
            f.set_exception(e)
        return f


def executor_workers(executor: cf.Executor) -> int | None:
    """How many workers ``executor`` runs tasks on (None when it cannot say).

    The standard library's pool executors (and :class:`SerialExecutor`) hold the number as ``_max_workers``, and
    ``distributed``'s executor reaches its cluster through ``_client``: neither has a public name for it, so both are
    read by name here.
    """
    n = getattr(executor, "_max_workers", None)
    if isinstance(n, int) and n > 0:
        return n
    client = getattr(executor, "_client", None)  # distributed.cfexecutor.ClientExecutor
    if client is not None:
        try:
            return max(1, int(sum(client.nthreads().values())))
        except Exception:  # noqa: BLE001 - a cluster that cannot say: unknown
            return None
    return None
