"""Simulator throughput on arai2dof (2 ms hold, RK4 at 0.5 ms): simulated seconds per wall-clock second."""

from underactuated_os.studies.paper.experiments import setup_experiment


def test_simulator_real_time_factor(benchmark, record_ratio):
    """The ``simulate`` call of the Fig. 6(a) step (setup excluded)."""
    s = setup_experiment("fig6a")

    log = benchmark.pedantic(s.simulate, rounds=5, warmup_rounds=1)
    simulated = float(log.t[-1])
    factor = simulated / benchmark.stats.stats.median
    benchmark.extra_info.update({"simulated_s": simulated, "real_time_factor": factor, "target": 50.0})
    record_ratio("simulator", "arai2dof x real time", factor)


def test_simulator_with_compiled_plant_real_time_factor(benchmark, record_ratio):
    """The same call with ``engine="compiled"``: the control loop in Python, the plant's period in C."""
    import pytest

    pytest.importorskip("casadi")
    s = setup_experiment("fig6a")

    log = benchmark.pedantic(lambda: s.simulate(engine="compiled"), rounds=5, warmup_rounds=1)
    factor = float(log.t[-1]) / benchmark.stats.stats.median
    benchmark.extra_info.update({"real_time_factor": factor, "target": 50.0})
    record_ratio("simulator", "compiled plant x real time", factor)


def test_compiled_simulator_real_time_factor(benchmark, record_ratio):
    import pytest

    pytest.importorskip("casadi")
    import numpy as np

    from underactuated_os import Cartesian, OperationalSpaceController, PIDGains, Step, inverse_kinematics, load_robot
    from underactuated_os.engines.compiled import compile_loop

    r = load_robot("arai2dof")
    c = Cartesian(r)
    loop = compile_loop(OperationalSpaceController(r, c, ["y"], PIDGains.triple_pole(10.0)))
    q0 = inverse_kinematics(c, (0.4, 0.0), np.array([-0.84, 1.68]))
    log = benchmark.pedantic(lambda: loop.run(q0, None, 3.0, Step([0.05])), rounds=5, warmup_rounds=1)
    factor = float(log.t[-1]) / benchmark.stats.stats.median
    benchmark.extra_info.update({"real_time_factor": factor})
    record_ratio("compiled simulator", "arai2dof x real time", factor)
