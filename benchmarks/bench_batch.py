"""Batched simulation: runs per CPU-second of ``simulate_batch`` (numpy, and the whole run compiled with numba)
against the per-run ``simulate`` of the same plants, interleaved round by round in the same run (the ratios are
what the README reports; the machine's load mostly cancels), medians over the rounds; and numba's compile cost,
cold (empty caches, in a fresh process) against warm (the caches filled).

A run is the robustness campaign's: the step of Fig. 6(a) for 3 s on perturbed plants (mass axis, 30 %). The
6-DOF case is the UR5 with its passive ``wrist_3_joint`` (the arm scenario's, from its start posture), the tip's
xyz and the angles of wrist_1 and wrist_2 active, a 1 cm step in x, 3 s: a regular set along the whole run (the
passive-elbow step of the tests meets a dynamic singularity at 0.17 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.batch import simulate_batch
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.studies.robustness.plants import draw_numbers, plant_from_draws
from underactuated_os.studies.robustness.scenarios import StepScenario

DURATION_S = 3.0
ROUNDS = 3
UR5_Q0 = (0.04, 1.35, -1.07, 1.35, -0.56, -0.23)
UR5_ACTIVE_JOINTS = ["wrist_1_joint", "wrist_2_joint"]


def _arai(n):
    robot = uos.load_robot("arai2dof")
    sup, q0 = StepScenario(duration_s=DURATION_S).setup(robot.copy(), "nominal")
    rng = np.random.default_rng(0)
    return [plant_from_draws(robot, draw_numbers(rng, robot), {"mass": 0.3}) for _ in range(n)], sup, q0, {}


def _ur5(n):
    robot = uos.load_robot("ur5", passive=["wrist_3_joint"])
    coords = Stack(Cartesian(robot, axes="xyz"), JointCoordinates(robot, UR5_ACTIVE_JOINTS))
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y", "z", *UR5_ACTIVE_JOINTS],
                                          uos.PIDGains.triple_pole(10.0))
    q0 = np.array(UR5_Q0)
    x0 = coords.evaluate(q0, np.zeros(6)).value[list(ctrl.active_rows)]
    ref = uos.Step(x0 + [0.01, 0.0, 0.0, 0.0, 0.0], initial=x0)
    rng = np.random.default_rng(0)
    plants = [plant_from_draws(robot, draw_numbers(rng, robot), {"mass": 0.3}) for _ in range(n)]
    return plants, ctrl, q0, {"reference": ref}


CASES = {"arai2dof": (_arai, {"single": 3, "numpy": 128, "jit": 512}),
         "ur5": (_ur5, {"single": 1, "numpy": 16, "jit": 128})}


@pytest.mark.parametrize("arm", list(CASES))
def test_batch_runs_per_cpu_second(benchmark, record_ratio, arm):
    """CPU time per run (``time.process_time``) of one-by-one ``simulate``, the numpy batch and the compiled batch,
    alternated round by round; the compilation (once per machine: cached) is done before the rounds.
    """
    pytest.importorskip("numba")
    make, sizes = CASES[arm]
    plants, sup, q0, kw = make(max(sizes.values()))
    warm = simulate_batch(plants[:2], sup, q0, None, 0.01, 0.002, jit=True, **kw)
    assert all(e is None for e in warm.errors)
    per_run: dict[str, list[float]] = {k: [] for k in sizes}
    reruns: list[int] = []

    def one(kind: str):
        group = plants[:sizes[kind]]
        t0 = time.process_time()
        if kind == "single":
            for plant in group:
                uos.simulate(plant, sup, q0, None, DURATION_S, 0.002, **kw)
        else:
            res = simulate_batch(group, sup, q0, None, DURATION_S, 0.002, jit=kind == "jit", **kw)
            reruns.append(len(res.rerun))
        per_run[kind].append((time.process_time() - t0) / len(group))

    def rounds():
        for kind in ("single", "numpy", "jit"):
            one(kind)

    load0 = os.getloadavg()[0]
    benchmark.pedantic(rounds, rounds=ROUNDS, warmup_rounds=0)
    med = {k: float(np.median(v)) for k, v in per_run.items()}
    benchmark.extra_info.update({
        **{f"{k}_runs_per_cpu_s": 1 / s for k, s in med.items()}, **{f"n_{k}": n for k, n in sizes.items()},
        "jit_over_single": med["single"] / med["jit"], "numpy_over_single": med["single"] / med["numpy"],
        "jit_over_numpy": med["numpy"] / med["jit"], "duration_s": DURATION_S, "reruns": reruns,
        "load_1min": [load0, os.getloadavg()[0]]})
    record_ratio("batch", f"{arm} jit / per-run", med["single"] / med["jit"])
    record_ratio("batch", f"{arm} numpy / per-run", med["single"] / med["numpy"])
    record_ratio("batch", f"{arm} jit runs/cpu-s", 1 / med["jit"])


_COLD = textwrap.dedent("""
    import sys, time
    import numpy as np
    sys.path.insert(0, {bench!r})
    from bench_batch import CASES
    from underactuated_os.batch import simulate_batch
    plants, sup, q0, kw = CASES[{arm!r}][0](2)
    t0 = time.process_time()
    simulate_batch(plants, sup, q0, None, 0.01, 0.002, jit=True, **kw)
    print(time.process_time() - t0)
""")


@pytest.mark.parametrize("arm", list(CASES))
def test_compile_cost_cold_and_warm(benchmark, arm):
    """CPU seconds of the first compiled batch in a fresh process: with empty caches (numba's and the generated
    modules', in a temporary directory: the loop and the arm compiled), then again (both loaded from the caches).
    """
    pytest.importorskip("numba")
    bench_dir = os.path.dirname(os.path.abspath(__file__))
    code = _COLD.format(bench=bench_dir, arm=arm)
    out: dict[str, float] = {}

    def run():
        with tempfile.TemporaryDirectory() as tmp:
            env = {**os.environ, "NUMBA_CACHE_DIR": tmp, "XDG_CACHE_HOME": tmp}
            for kind in ("cold", "warm"):
                done = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                                      text=True)
                out[kind] = float(done.stdout.strip().splitlines()[-1])

    benchmark.pedantic(run, rounds=1, warmup_rounds=0)
    benchmark.extra_info.update({"first_call_cold_cpu_s": out["cold"], "first_call_warm_cpu_s": out["warm"]})
