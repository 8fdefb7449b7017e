"""Stick-slip's cost: the Fig. 6(a) step with dry friction on both joints, as a ratio to the same run without."""

from underactuated_os.model import DryFriction
from underactuated_os.studies.paper.setups import setup_experiment


def test_stick_slip_cost_ratio(benchmark, record_ratio):
    """The hardware-like levels (1 / 1.3 N m on joint 1, 0.01 / 0.015 N m on joint 2): sliding, then stuck."""
    import time

    ideal = setup_experiment("fig6a")
    frictional = setup_experiment("fig6a")
    frictional.plant = frictional.plant.copy(
        dry_friction=DryFriction.from_levels(2, coulomb=[1.0, 0.01], static=[1.3, 0.015]))
    t0 = time.perf_counter()
    ideal.simulate()
    t_ideal = time.perf_counter() - t0
    benchmark.pedantic(frictional.simulate, rounds=3, warmup_rounds=0)
    ratio = benchmark.stats.stats.median / t_ideal
    benchmark.extra_info.update({"ratio_to_ideal": ratio})
    record_ratio("stick-slip", "fig6a x the ideal run", ratio)
