"""``simulate`` on the Fig. 6(a) step, Python plant and compiled plant, against its peers in the same run (issue 17,
items 4 to 6): the same controller on a bare MuJoCo loop (target: simulate >= 1.2x faster) and as a Drake
LeafSystem on a MultibodyPlant (>= 2x; skipped without Drake, the ``peers`` extra), the MuJoCo engine with and
without its checks (<= 10 %), and the calls of 1500 periods alone; interleaved rounds, medians of per-round ratios
(studies/baselines.py)."""

from underactuated_os.studies.bench import MUJOCO_CHECKS_TARGET, SIM_PEER_TARGETS, simulator_peers


def test_simulate_against_peers(benchmark, record_ratio):
    out = benchmark.pedantic(simulator_peers, kwargs={"rounds": 5}, rounds=1, iterations=1)
    benchmark.extra_info.update({**out, "targets": SIM_PEER_TARGETS, "mujoco_checks_target": MUJOCO_CHECKS_TARGET})
    for name, factor in out["real_time_factor"].items():
        record_ratio("x real time", name, factor)
    for peer, ratio in out["faster_than"].items():
        record_ratio("simulate faster than", peer, ratio)
    for peer, ratio in out["faster_than_compiled"].items():
        record_ratio("simulate (compiled plant) faster than", peer, ratio)
    record_ratio("mujoco engine", "checks' share", out["mujoco_checks_fraction"])
    record_ratio("simulate", "call floor's share", out["floor_share"])
