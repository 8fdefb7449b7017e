"""The control step (dynamics terms, coordinates, torque) against pin.computeAllTerms on the same robot."""

import pytest

from underactuated_os import load_robot, planar_chain
from underactuated_os.studies.bench import BENCH_ROBOTS, CONTROL_STEP_TARGET, control_step_case, median_time

CASES = {label: spec for label, spec in BENCH_ROBOTS.items()}
CASES.update({f"chain{n}": ("chain", n) for n in range(2, 13)})


def _case(label):
    src, p = CASES[label]
    robot = planar_chain(p, passive=[f"joint{p}"]) if src == "chain" else load_robot(src, passive=p)
    return control_step_case(label, robot)


@pytest.mark.parametrize("label", list(CASES))
def test_control_step(benchmark, record_ratio, label):
    case = _case(label)
    base = median_time(case.baseline)
    benchmark(case.step)
    ratio = benchmark.stats.stats.median / base
    benchmark.extra_info.update({"computeAllTerms_s": base, "ratio": ratio, "target_ratio": CONTROL_STEP_TARGET})
    record_ratio("control step", label, ratio)


@pytest.mark.parametrize("label", list(CASES))
def test_call_floor(benchmark, record_ratio, label):
    """The calls any Python evaluation of the law must make (dynamics terms, tip Jacobian, Jdot v and position, one
    LAPACK solve), and nothing else: what is left of the 3.5x budget for the rest of the law."""
    case = _case(label)
    base = median_time(case.baseline)
    benchmark(case.floor)
    ratio = benchmark.stats.stats.median / base
    benchmark.extra_info.update({"computeAllTerms_s": base, "ratio": ratio})
    record_ratio("call floor", label, ratio)


@pytest.mark.parametrize("label", ["arai2dof", "planar3 (2 passive)", "ur5 (1 passive)"])
def test_compiled_control_step(benchmark, record_ratio, label):
    pytest.importorskip("casadi")
    import numpy as np

    from underactuated_os.engines.compiled import compile_loop

    case = _case(label)
    loop = compile_loop(case.controller)
    base = median_time(case.baseline)
    tau, zero = np.zeros(case.robot.n_active), np.zeros(case.robot.n_active)
    benchmark(loop.step_into, case.q, case.v, np.ascontiguousarray(case.x_des, dtype=float), zero, zero, tau)
    ratio = benchmark.stats.stats.median / base
    benchmark.extra_info.update({"computeAllTerms_s": base, "ratio": ratio})
    record_ratio("compiled control step", label, ratio)
