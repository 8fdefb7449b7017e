"""The hardware-like entries' sensitivity sweeps (studies/paper/sensitivity.py): the factor-3 ranges against power
laws solved in closed form, the seed distribution against a hand count, the assumptions' plumbing (the pole reaches
the path law: a step disturbance's peak against the triple pole's closed form), and the report's text."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from underactuated_os.exceptions import InvalidArgument
from underactuated_os.studies.paper.budget import run_hardware_like
from underactuated_os.studies.paper.budget_report import budget_markdown
from underactuated_os.studies.paper.hardware_like import ASSUMPTIONS, PAPER_FACTS
from underactuated_os.studies.paper.sensitivity import (
    SWEEPS,
    Sweep,
    factor_band,
    run_sensitivity,
    seed_distribution,
    sensitivity_sentence,
    with_value,
)


@pytest.mark.parametrize("c,k", [(1e-4, 1.0), (3e-4, -2.0), (2e-5, 0.5)])
def test_factor_band_of_a_power_law_is_its_closed_form(c, k):
    """For e = c v^k the log-log interpolation is exact: the band's ends solve c v^k = paper x 3^(+-1)."""
    values = np.geomspace(0.1, 100.0, 7)
    paper = c * 3.0**k  # e(3) = paper: v = 3 is inside
    ranges = factor_band(values, c * values**k, paper)
    ends = sorted(((paper * f / c) ** (1 / k)) for f in (3.0, 1 / 3))
    assert len(ranges) == 1
    assert math.isclose(ranges[0]["low"], max(ends[0], 0.1), rel_tol=1e-9)
    assert math.isclose(ranges[0]["high"], min(ends[1], 100.0), rel_tol=1e-9)
    assert ranges[0]["low_is_sample_edge"] == (ends[0] <= 0.1)
    assert ranges[0]["high_is_sample_edge"] == (ends[1] >= 100.0)


def test_factor_band_edges_gaps_and_bad_input():
    assert factor_band([1, 2, 4], [1.0, 1.0, 1.0], 1.0) == [
        {"low": 1.0, "high": 4.0, "low_is_sample_edge": True, "high_is_sample_edge": True}]
    assert factor_band([1, 2, 4], [10.0, 20.0, 40.0], 1.0) == []
    # inside, out (x 9), inside again: two ranges, each ending where the log-log line crosses 3
    two = factor_band([1, 2, 4], [1.0, 9.0, 1.0], 1.0)
    assert len(two) == 2
    assert math.isclose(two[0]["high"], 2 ** 0.5, rel_tol=1e-9) and math.isclose(two[1]["low"], 2 ** 1.5, rel_tol=1e-9)
    with pytest.raises(InvalidArgument, match="ascending"):
        factor_band([2, 1], [1.0, 1.0], 1.0)


def test_seed_distribution_places_the_paper_in_it():
    d = seed_distribution([0.19e-3, 0.003e-3, 0.010e-3, 0.012e-3], 0.14e-3)
    assert d["n"] == 4 and d["min_m"] == 0.003e-3 and d["max_m"] == 0.19e-3
    assert math.isclose(d["median_m"], 0.011e-3, rel_tol=1e-12)
    assert d["runs_at_or_below_paper"] == 3 and d["paper_inside_range"] and not d["median_within_factor_3"]
    assert not seed_distribution([0.3e-3, 0.4e-3], 0.14e-3)["paper_inside_range"]


def test_with_value_changes_one_assumption_only():
    # the sliding level swept with the breakaway kept (raised only where it would fall below), and back
    a = with_value(ASSUMPTIONS, "active_coulomb_N_m", 0.3)
    assert a.active_coulomb_N_m == 0.3 and a.active_static_N_m == ASSUMPTIONS.active_static_N_m
    high = with_value(ASSUMPTIONS, "active_coulomb_N_m", 2.0)
    assert high.active_coulomb_N_m == 2.0 == high.active_static_N_m
    low = with_value(ASSUMPTIONS, "active_static_N_m", 0.2)
    assert low.active_static_N_m == 0.2 == low.active_coulomb_N_m
    assert with_value(ASSUMPTIONS, "active_static_N_m", 1.2).active_coulomb_N_m == ASSUMPTIONS.active_coulomb_N_m
    b = with_value(ASSUMPTIONS, "joint2_encoder_counts_per_rev", 8192.0)
    assert b.joint2_encoder_counts_per_rev == 8192 and isinstance(b.joint2_encoder_counts_per_rev, int)
    back = dataclasses.replace(b, joint2_encoder_counts_per_rev=ASSUMPTIONS.joint2_encoder_counts_per_rev)
    assert back == ASSUMPTIONS
    for sw in SWEEPS:  # each sweep samples its nominal value and ascends
        assert getattr(ASSUMPTIONS, sw.field) in sw.values and list(sw.values) == sorted(sw.values)


def test_the_pole_reaches_the_path_law(arai):
    """Joint 1's Coulomb friction appears as a step disturbance d at release (the path law starts with a cleared
    integrator): on a triple pole p the deviation is d t^2/2 e^(-p t), peak 2 d e^-2 / p^2 at t = 2/p. Doubling the
    pole quarters the peak and halves its time (within 15 %: the disturbance moves with the arm's posture and the
    2 ms loop lags)."""
    out = {}
    for p in (10.0, 20.0):
        a = dataclasses.replace(ASSUMPTIONS, pole_rad_s=p, passive_coulomb_N_m=0.0, passive_static_N_m=0.0)
        numbers, log = run_hardware_like("fig10a", ("friction",), assumptions=a, model=arai)
        rel = log.t >= 0.3 - 1e-12
        dev = np.abs(log.p[rel, 0])
        out[p] = (numbers["measured_m"], float(log.t[rel][np.argmax(dev)] - 0.3))
        assert math.isclose(out[p][1], 2 / p, rel_tol=0.15), (p, out[p])
    assert 4 / 1.15 <= out[10.0][0] / out[20.0][0] <= 4 * 1.15, out


def _synthetic_budget(sensitivity: dict | None) -> dict:
    entry = {"paper_m": 0.14e-3, "metric": "steady error", "ratio_to_paper": 0.1, "match": "m.",
             "all": {"measured_m": 0.014e-3, "true_m": 0.02e-3, "seeds": 3, "measured_range_m": [3e-6, 0.19e-3]},
             "budget": {"encoders": {"measured_m": 0.2e-3, "true_m": 0.1e-3}}}
    out = {"assumptions": ASSUMPTIONS.to_json(), "full_budget": False, "note": "n", "experiments": {"fig6a": entry}}
    if sensitivity:
        out["sensitivity"] = sensitivity
    return out


def test_report_states_what_is_compared_and_the_sweeps():
    sw = {"label": "joint 2's encoder", "unit": "counts/rev", "scale": 1.0, "nominal": 4000, "values": [1000, 16384],
          "measured_m": [0.9e-3, 0.05e-3], "ranges_m": factor_band([1000, 16384], [0.9e-3, 0.05e-3], 0.14e-3)}
    sens_entry = {"paper_m": 0.14e-3, "sweeps": {"joint2_encoder_counts_per_rev": sw},
                  "distribution": seed_distribution([3e-6, 1e-5, 0.19e-3], 0.14e-3)}
    sentence = sensitivity_sentence("fig6a", sens_entry)
    lo = sw["ranges_m"][0]["low"]  # from the interpolated crossing to the sampled range's end
    assert sw["ranges_m"][0]["high_is_sample_edge"] and f">= {lo:.0f} counts/rev" in sentence
    assert "inside its range, 2 of 3 runs" in sentence
    sens = {"sweep_seeds": 3, "distribution_seeds": 3, "experiments": {"fig6a": {**sens_entry, "sentence": sentence}}}
    md = "\n".join(budget_markdown(_synthetic_budget(sens)))
    assert "What is compared" in md and "lies inside the range of our 3 seeds' runs" in md
    assert "What would have to be true of the hardware" in md and sentence in md
    assert sum(line.startswith("| ") for line in md.splitlines()) >= len(PAPER_FACTS) + 2
    assert "sensitivity sweeps" not in "\n".join(budget_markdown(_synthetic_budget(None))).split("### What the")[0]


@pytest.mark.slow
def test_sensitivity_of_fig6b_to_joint2s_encoder():
    """A coarser passive-joint encoder leaves a larger measured steady error (fig6b hunts across its cells)."""
    sweep = Sweep("joint2_encoder_counts_per_rev", "joint 2's encoder", "counts/rev", 1.0, (1000, 16384))
    r = run_sensitivity(["fig6b"], sweeps=[sweep], sweep_seeds=1, distribution_seeds=2, sets={}, workers=2,
                        progress=lambda s: None)
    e = r["experiments"]["fig6b"]
    coarse, fine = e["sweeps"]["joint2_encoder_counts_per_rev"]["measured_m"]
    assert coarse > 2 * fine > 0
    assert e["distribution"]["n"] == 2 and e["sentence"].startswith("over 2 torque-noise seeds")


def test_cli_offers_the_sweep_budget():
    from underactuated_os.cli.main import build_parser

    assert build_parser().parse_args(["reproduce", "--budget", "sweep"]).budget == "sweep"
    assert build_parser().parse_args(["reproduce"]).budget == "fast"  # the default job stays the fast budget


def test_factor_band_leaves_out_failed_samples():
    """A sample whose runs all failed (NaN) is left out: the band is that of the others."""
    with_gap = factor_band([1, 2, 4, 8], [1.0, float("nan"), 1.0, 30.0], 1.0)
    assert with_gap == factor_band([1, 4, 8], [1.0, 1.0, 30.0], 1.0) and len(with_gap) == 1
    assert factor_band([1, 2], [float("nan")] * 2, 1.0) == []


def test_sensitivity_figure_is_written(tmp_path):
    from underactuated_os.studies.paper.sensitivity_figure import plot_sensitivity

    sw = {"label": "joint 2's encoder", "unit": "counts/rev", "scale": 1.0, "nominal": 4000, "values": [1000, 16384],
          "measured_m": [0.9e-3, 0.05e-3], "spread_m": [[0.5e-3, 1e-3], [0.01e-3, 0.1e-3]], "seeds": 3}
    sens = {"factor": 3.0, "experiments": {"fig6a": {"paper_m": 0.14e-3, "sweeps": {"j2": sw}},
                                           "fig10a": {"paper_m": 0.29e-3, "sweeps": {"j2": {**sw, "seeds": 1}}}}}
    path = plot_sensitivity(sens, tmp_path / "s.png")
    assert path.stat().st_size > 10_000 and not list(tmp_path.glob("*.tmp*"))


def test_velocity_estimate_axis_sets_both_encoders(arai):
    """The velocity estimate is a swept axis (0 = the assumed difference, ascending, linear scale), and with_value
    puts the estimate and its time constant on both joints' encoders, nothing else."""
    from underactuated_os.studies.paper.sensitivity import VELOCITY_FIELDS

    axes = {sw.field: sw for sw in SWEEPS if sw.field in VELOCITY_FIELDS}
    assert set(axes) == set(VELOCITY_FIELDS) and ASSUMPTIONS.velocity_estimate == "difference"
    for field, estimate in VELOCITY_FIELDS.items():
        sw = axes[field]
        assert sw.values[0] == 0.0 == getattr(ASSUMPTIONS, field) and not sw.log_scale
        assert with_value(ASSUMPTIONS, field, 0.0) == ASSUMPTIONS  # the nominal sample is the assumed run
        a = with_value(ASSUMPTIONS, field, 0.005)
        assert a.velocity_estimate == estimate and a.velocity_time_constant_s() == 0.005
        assert dataclasses.replace(a, velocity_estimate="difference", **{field: 0.0}) == ASSUMPTIONS
        encoders = a.effects(arai, ("encoders",)).hardware.encoders_for(arai)
        assert [(e.velocity_estimate, e.filter_time_constant_s) for e in encoders] == [(estimate, 0.005)] * 2
        counts = [4000 * 100.0, float(ASSUMPTIONS.joint2_encoder_counts_per_rev)]
        assert [e.counts_per_joint_rev() for e in encoders] == counts
    # switching from one estimate to the other clears the first one's time constant
    b = with_value(with_value(ASSUMPTIONS, "velocity_filter_time_constant_s", 0.01),
                   "velocity_observer_time_constant_s", 0.002)
    assert (b.velocity_estimate, b.velocity_filter_time_constant_s) == ("observer", 0.0)
    assert b.velocity_time_constant_s() == 0.002
    nominal = ASSUMPTIONS.effects(arai, ("encoders",)).hardware.encoders_for(arai)
    assert [(e.velocity_estimate, e.filter_time_constant_s) for e in nominal] == [("difference", 0.0)] * 2


@pytest.mark.parametrize("c,k", [(1e-4, 50.0), (3e-4, -80.0)])
def test_factor_band_on_a_linear_axis_is_its_closed_form(c, k):
    """With log_scale=False the interpolation is linear in (value, log error): exact for e = c exp(k v), whose band
    ends solve c exp(k v) = paper x 3^(+-1); a value of 0 is allowed there, not on a log axis."""
    values = np.array([0.0, 0.002, 0.005, 0.01, 0.02])
    paper = c * math.exp(k * 0.004)
    ranges = factor_band(values, c * np.exp(k * values), paper, log_scale=False)
    ends = sorted(math.log(paper * f / c) / k for f in (3.0, 1 / 3))
    assert len(ranges) == 1
    assert math.isclose(ranges[0]["low"], max(ends[0], 0.0), rel_tol=1e-9, abs_tol=1e-15)
    assert math.isclose(ranges[0]["high"], min(ends[1], 0.02), rel_tol=1e-9)
    assert ranges[0]["low_is_sample_edge"] == (ends[0] <= 0.0)
    with pytest.raises(InvalidArgument, match="positive"):
        factor_band(values, c * np.exp(k * values), paper)
    with pytest.raises(InvalidArgument, match=">= 0"):
        factor_band([-1.0, 0.0], [1.0, 1.0], 1.0, log_scale=False)


def test_a_one_run_entry_shows_no_range():
    """A path's all-effects number is one run: its table row gives no 'range a-a mm' (a step's 3 seeds do)."""
    budget = _synthetic_budget(None)
    path = {**budget["experiments"]["fig6a"], "metric": "max deviation after release", "paper_m": 0.29e-3,
            "all": {"measured_m": 1.3e-3, "true_m": 1.2e-3, "seeds": 1, "measured_range_m": [1.3e-3, 1.3e-3]}}
    budget["experiments"]["fig10a"] = path
    rows = {line.split("`")[1]: line for line in budget_markdown(budget) if line.startswith("| `")}
    assert "range 0.003-0.19 mm" in rows["fig6a"]
    assert "range" not in rows["fig10a"]
