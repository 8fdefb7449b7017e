"""The control step (dynamics terms, coordinates, torque) against pin.computeAllTerms on the same robot."""

import pytest

from underactuated_os import load_robot, planar_chain
from underactuated_os.studies.baselines import interleaved, ratio
from underactuated_os.studies.bench import (
    BENCH_ROBOTS,
    TIGHT_TARGET,
    control_step_case,
    control_step_tight,
    median_time,
)

CASES = {label: spec for label, spec in BENCH_ROBOTS.items()}
CASES.update({f"chain{n}": ("chain", n) for n in range(2, 13)})


def _case(label):
    src, p = CASES[label]
    robot = planar_chain(p, passive=[f"joint{p}"]) if src == "chain" else load_robot(src, passive=p)
    return control_step_case(label, robot)


def _interleaved_ratio(case, name):
    """``name`` against computeAllTerms, interleaved round by round (CPU time, the median of per-round ratios)."""
    t = interleaved({"base": case.baseline, name: getattr(case, name)}, rounds=15)
    return ratio(t, name, "base"), t["base"]["median_s"]


@pytest.mark.parametrize("label", list(CASES))
def test_control_step(benchmark, record_ratio, label):
    case = _case(label)
    benchmark(case.step)
    r, base = _interleaved_ratio(case, "step")
    benchmark.extra_info.update({"computeAllTerms_s": base, "ratio": r})
    record_ratio("control step", label, r)


@pytest.mark.parametrize("label", list(CASES))
def test_call_floor(benchmark, record_ratio, label):
    """The calls any Python evaluation of the law must make (dynamics terms, tip Jacobian, Jdot v and position, one
    LAPACK solve), and nothing else."""
    case = _case(label)
    benchmark(case.floor)
    r, base = _interleaved_ratio(case, "floor")
    benchmark.extra_info.update({"computeAllTerms_s": base, "ratio": r})
    record_ratio("call floor", label, r)


def test_control_step_against_a_tight_rewrite(benchmark, record_ratio):
    """arai2dof's control step against the same law written tight (same checks, same calls: the same bits; target
    <= 1.1x) and on Python floats (not the same bits), interleaved."""
    out = benchmark.pedantic(control_step_tight, rounds=1, iterations=1)
    benchmark.extra_info.update({**out, "target": TIGHT_TARGET})
    record_ratio("control step", "arai2dof / tight", out["command_over_tight"])
    record_ratio("control step", "arai2dof / scalar", out["command_over_scalar"])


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
