"""A robustness campaign run as batches gives the records of the per-run path (to 1e-9), whatever the route of
each run (batched, per run for the delay and adaptive ones).
"""

from __future__ import annotations

from support.batch import assert_close_records

from underactuated_os.studies.robustness import Perturbation, SerialExecutor, StepScenario, batched, robustness_campaign


def test_batched_campaign_equals_per_run(arai, monkeypatch):
    scenario = StepScenario(duration_s=0.2, settle_s=0.1, window_s=0.05)
    perts = [Perturbation("mass", 0.3), Perturbation("position_noise", 1e-4), Perturbation("quantization", 1024),
             Perturbation("torque_limit", 1.0), Perturbation("payload", 0.5), Perturbation("delay", 4),
             Perturbation("payload", 0.5, "adaptive")]
    sizes = []

    def spy(plants, *args, **kwargs):
        sizes.append(len(plants))
        return simulate_batch(plants, *args, **kwargs)

    simulate_batch = batched.simulate_batch
    monkeypatch.setattr(batched, "simulate_batch", spy)
    runs = {}
    for batch in (False, True):
        runs[batch] = robustness_campaign(arai, scenario, perts, 3, seed=11, executor=SerialExecutor(), batch=batch,
                                          chunk_size=16)
    a, b = runs[False], runs[True]
    assert len(a.records) == len(b.records) == 11
    # the 8 nominal runs without hardware went as one batch; the delay, quantization (Hardware encoders) and adaptive
    # ones one by one
    assert sizes == [8]
    assert_close_records(a.records, b.records)
    assert_close_records(a.scores(), b.scores())
    assert b.timing["batch"] is True
