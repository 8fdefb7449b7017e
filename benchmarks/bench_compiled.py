"""The compiled backend against n: planar_chain(n) for n = 2..30 and the ur5 (one passive joint), in one run.

Per arm, measured interleaved with its baseline (baseline batch, measured batch, alternately; median over rounds):

- ``compiled step / cAT``: the compiled control step (CPython extension) over ``pin.computeAllTerms`` (target <= 1);
- ``compiled / py plant``: one compiled control period (4 RK4 substeps) over the pure-Python period
  (:class:`~underactuated_os.simulation.integrators.FreeRK4`, 16 ``pin.aba`` calls; target < 1);
- ``build [s]``: generating and compiling the law and the plant from an empty cache (target < 30 s at n = 30).

Run: ``PYTHONPATH=$PWD python -m pytest benchmarks/bench_compiled.py -p no:cacheprovider -q``.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from underactuated_os import load_robot
from underactuated_os.engines.compiled import compile_loop, compile_plant
from underactuated_os.model.chains import planar_chain
from underactuated_os.simulation.integrators import FreeRK4
from underactuated_os.studies.bench import control_step_case

NS = (2, 3, 4, 6, 8, 12, 16, 20, 25, 30)


def _arm(label: str):
    if label == "ur5":
        return load_robot("ur5", passive=["wrist_3_joint"])
    return planar_chain(int(label.removeprefix("chain")))


LABELS = [f"chain{n}" for n in NS] + ["ur5"]


def interleaved_ratio(f, base, *, batch: int, rounds: int = 15) -> float:
    """Median over rounds of (time of ``batch`` calls of f) / (time of ``batch`` calls of base), run alternately."""
    f()
    base()
    ratios = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(batch):
            base()
        t1 = time.perf_counter()
        for _ in range(batch):
            f()
        t2 = time.perf_counter()
        ratios.append((t2 - t1) / (t1 - t0))
    return float(np.median(ratios))


@pytest.mark.parametrize("label", LABELS)
def test_compiled_step_vs_compute_all_terms(benchmark, record_ratio, label):
    robot = _arm(label)
    case = control_step_case(label, robot)
    loop = compile_loop(case.controller)
    tau, zero = np.zeros(robot.n_active), np.zeros(robot.n_active)
    x = np.ascontiguousarray(case.x_des, dtype=float)

    def step():
        loop.step_into(case.q, case.v, x, zero, zero, tau)

    ratio = interleaved_ratio(step, case.baseline, batch=500)
    benchmark.pedantic(step, rounds=5, iterations=200)
    record_ratio("compiled step / cAT", label, ratio)


@pytest.mark.parametrize("label", LABELS)
def test_compiled_plant_vs_python_plant(benchmark, record_ratio, label):
    robot = _arm(label)
    cp = compile_plant(robot, 0.002, 4)
    py = FreeRK4(robot, 0.0005, 4)
    rng = np.random.default_rng(0)
    q, v, tau = rng.uniform(-1, 1, robot.nv), rng.uniform(-0.5, 0.5, robot.nv), rng.uniform(-1, 1, robot.n_active)

    def compiled():
        cp.period(q, v, tau)

    def python():
        py.period(q, v, tau)

    ratio = interleaved_ratio(compiled, python, batch=50)
    benchmark.pedantic(compiled, rounds=5, iterations=50)
    record_ratio("compiled / py plant", label, ratio)


@pytest.mark.parametrize("label", ["chain2", "chain12", "chain30", "ur5"])
def test_build_time_from_an_empty_cache(benchmark, record_ratio, label, tmp_path, monkeypatch):
    robot = _arm(label)
    case = control_step_case(label, robot)
    count = iter(range(100))

    def build():  # a fresh cache directory per round: every round generates and compiles
        monkeypatch.setenv("UOS_CACHE_DIR", str(tmp_path / str(next(count))))
        compile_loop(case.controller)

    benchmark.pedantic(build, rounds=3, iterations=1)
    record_ratio("build [s]", label, benchmark.stats.stats.median)
