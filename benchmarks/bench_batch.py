"""Batched simulation: runs per second of ``simulate_batch`` against the per-run ``simulate`` of the same plants,
interleaved round by round in the same run (the ratio is what the README reports; the machine's load cancels).

A run is the robustness campaign's step (Fig. 6(a)) shortened to ``DURATION_S`` on perturbed plants; the 6-DOF case
is the UR5 with a passive elbow, the tip's xyz and two wrist angles active.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import underactuated_os as uos
from underactuated_os.batch import simulate_batch
from underactuated_os.coordinates import Cartesian, JointCoordinates, Stack
from underactuated_os.studies.robustness.plants import draw_numbers, plant_from_draws
from underactuated_os.studies.robustness.scenarios import StepScenario

DURATION_S = {"arai2dof": 0.2, "ur5": 0.1}  # the UR5's step meets a singularity at 0.18 s
ROUNDS = 3


def _arai(n):
    robot = uos.load_robot("arai2dof")
    sc = StepScenario(duration_s=DURATION_S["arai2dof"])
    sup, q0 = sc.setup(robot.copy(), "nominal")
    rng = np.random.default_rng(0)
    plants = [plant_from_draws(robot, draw_numbers(rng, robot), {"mass": 0.3}) for _ in range(n)]
    return plants, sup, q0, {}


def _ur5(n):
    robot = uos.load_robot("ur5", passive=["elbow_joint"])
    coords = Stack(Cartesian(robot, axes="xyz"), JointCoordinates(robot, ["wrist_2_joint", "wrist_3_joint"]))
    ctrl = uos.OperationalSpaceController(robot, coords, ["x", "y", "z", "wrist_2_joint", "wrist_3_joint"],
                                          uos.PIDGains.triple_pole(10.0))
    q0 = np.array([0.2, -1.0, 1.2, -0.8, 1.0, 0.3])
    x0 = coords.evaluate(q0, np.zeros(6)).value[list(ctrl.active_rows)]
    ref = uos.Step(x0 + [0.01, 0.0, -0.01, 0.02, 0.0], initial=x0)
    rng = np.random.default_rng(0)
    plants = [plant_from_draws(robot, draw_numbers(rng, robot), {"mass": 0.2}) for _ in range(n)]
    return plants, ctrl, q0, {"reference": ref}


@pytest.mark.parametrize("jit", [False, True], ids=["numpy", "jit"])
@pytest.mark.parametrize("arm, n_batch, n_single", [("arai2dof", 512, 4), ("ur5", 256, 2)])
def test_batch_runs_per_second(benchmark, record_ratio, arm, n_batch, n_single, jit):
    """CPU time per run (``time.process_time``: the machine's other load does not count) of a batch of ``n_batch``
    perturbed plants against ``n_single`` per-run ``simulate`` calls, alternated round by round.
    """
    if jit:
        pytest.importorskip("numba")
    plants, sup, q0, kw = (_arai if arm == "arai2dof" else _ur5)(n_batch)
    if jit:  # the compilation, once per process, is not timed
        simulate_batch(plants[:2], sup, q0, None, 0.01, 0.002, jit=True, **kw)
    batch_s, single_s = [], []

    def batch():
        t0 = time.process_time()
        simulate_batch(plants, sup, q0, None, DURATION_S[arm], 0.002, jit=jit, **kw)
        batch_s.append((time.process_time() - t0) / n_batch)

    def single():
        t0 = time.process_time()
        for plant in plants[:n_single]:
            uos.simulate(plant, sup, q0, None, DURATION_S[arm], 0.002, **kw)
        single_s.append((time.process_time() - t0) / n_single)

    def both():
        single()
        batch()

    benchmark.pedantic(both, rounds=ROUNDS, warmup_rounds=0)
    per_run_batch, per_run_single = float(np.median(batch_s)), float(np.median(single_s))
    benchmark.extra_info.update({"batch_runs_per_cpu_s": 1 / per_run_batch, "single_runs_per_cpu_s": 1 / per_run_single,
                                 "speedup": per_run_single / per_run_batch, "n_batch": n_batch,
                                 "duration_s": DURATION_S[arm], "jit": jit})
    record_ratio("batch", f"{arm} {'jit' if jit else 'numpy'} / per-run", per_run_single / per_run_batch)
