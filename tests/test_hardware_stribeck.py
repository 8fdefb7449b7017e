"""Joint 1's Stribeck friction in the hardware-like runs (studies/paper/hardware_like.py, sensitivity.py): the
plant's Stribeck sliding against an independent integration of the same one-dimensional law, the assumption sets
that separate the two added features, the sweeps' runner (parallel runs equal to sequential ones, asked-for runs
deduplicated) and the sets' table.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from support.robots import BLOCK_URDF, SLIDING_MASS

import underactuated_os as uos
from underactuated_os.engines.pinocchio import PinocchioPlant
from underactuated_os.studies.paper.hardware_like import ASSUMPTION_SETS, ASSUMPTIONS, FIRST_ASSUMPTIONS
from underactuated_os.studies.paper.sensitivity import SWEEPS, measure_runs, sets_markdown, with_value

G = 9.81


def test_stribeck_sliding_follows_the_one_dimensional_law(tmp_path):
    """A block pushed up a 20 degree slope at 0.3 m/s with a Stribeck drop (breakaway 12 N, sliding 5 N, v_s =
    0.05 m/s): m x'' = -pull - F(x'), F(v) = F_c + (F_s - F_c) exp(-(v/v_s)^2), until it stops; it stops where and
    when the law says (scipy's RK45 at rtol 1e-12 with the stop as an event), then stays (breakaway above the pull).
    """
    path = tmp_path / "block.urdf"
    path.write_text(BLOCK_URDF)
    alpha = np.deg2rad(20.0)
    pull = SLIDING_MASS * G * np.sin(alpha)
    fc, fs, vs, v0 = 5.0, 12.0, 0.05, 0.3
    robot = uos.load_robot(path, passive=["slide"], gravity=[-G * np.sin(alpha), 0.0, -G * np.cos(alpha)],
                           friction={"slide": fc}, static_friction={"slide": fs}, stribeck_velocity={"slide": vs},
                           tip="tip")
    plant = PinocchioPlant(robot, 0.002, 4)
    plant.reset(robot.configuration(np.zeros(2)), np.array([v0, 0.0]))
    t, x, v = [0.0], [0.0], [v0]
    for k in range(1, 40):
        plant.advance(np.zeros(robot.n_active), False)
        q, qd = plant.state()
        t.append(0.002 * k)
        x.append(float(q[0]))
        v.append(float(qd[0]))

    def law(_, y):
        return [y[1], -(pull + fc + (fs - fc) * math.exp(-(y[1] / vs) ** 2)) / SLIDING_MASS]

    def stops(_, y):
        return y[1]

    stops.terminal, stops.direction = True, -1
    ref = solve_ivp(law, (0.0, 1.0), [0.0, v0], rtol=1e-12, atol=1e-14, events=stops, dense_output=True)
    t_stop, x_stop = float(ref.t_events[0][0]), float(ref.y_events[0][0][0])
    moving = np.array(t) < t_stop
    np.testing.assert_allclose(np.array(x)[moving], ref.sol(np.array(t)[moving])[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(v)[moving], ref.sol(np.array(t)[moving])[1], rtol=0, atol=1e-8)
    at_rest = ~moving
    assert at_rest.sum() >= 10 and not np.any(np.array(v)[at_rest])  # stopped exactly, and stays
    assert np.ptp(np.array(x)[at_rest]) == 0.0 and abs(x[-1] - x_stop) < 1e-9
    assert plant.meta["stop_events"] == 1 and plant.meta["breakaway_events"] == 0


def test_the_assumption_sets_separate_the_two_added_features(arai):
    first, stribeck, encoder, both = (ASSUMPTION_SETS[k] for k in ASSUMPTION_SETS)
    assert first == FIRST_ASSUMPTIONS and both == ASSUMPTIONS
    friction = ("active_coulomb_N_m", "active_static_N_m", "active_stribeck_rad_s")
    changed = {name: {f for f, val in a.to_json().items() if val != getattr(first, f)}
               for name, a in ASSUMPTION_SETS.items()}
    assert list(changed.values()) == [set(), set(friction), {"joint2_encoder_counts_per_rev"},
                                      {*friction, "joint2_encoder_counts_per_rev"}]
    assert FIRST_ASSUMPTIONS.active_stribeck_rad_s == 0.0 < ASSUMPTIONS.active_stribeck_rad_s
    run = FIRST_ASSUMPTIONS.effects(arai, ("friction",))
    assert not run.friction.stribeck_rad_s.any()  # the first set: the level drops at breakaway
    # the main set's sliding level at joint 1: the breakaway at rest, falling to the Coulomb level at speed
    level = ASSUMPTIONS.effects(arai, ("friction",)).friction.sliding_level(np.array([0.0, 0.0]))
    assert level[0] == ASSUMPTIONS.active_static_N_m
    fast = ASSUMPTIONS.effects(arai, ("friction",)).friction.sliding_level(np.array([0.1, 0.0]))
    assert fast[0] == pytest.approx(ASSUMPTIONS.active_coulomb_N_m, abs=1e-150)
    for sw in SWEEPS:  # each sweep samples its nominal value and ascends
        assert getattr(ASSUMPTIONS, sw.field) in sw.values and list(sw.values) == sorted(sw.values)


def test_measure_runs_asks_each_run_once_and_a_path_once(monkeypatch):
    """Runs asked for twice (or for fewer seeds) run once; a path runs one seed whatever is asked; every request
    gets its seeds' values in seed order."""
    from underactuated_os.studies.paper import sensitivity

    calls = []

    def fake(job):
        calls.append(job)
        return 1e-3 * job[1].seed + (0.5 if job[0] == "fig10a" else 0.0)

    monkeypatch.setattr(sensitivity, "_one_run", fake)
    b = with_value(ASSUMPTIONS, "active_stribeck_rad_s", 0.003)
    out = measure_runs([("fig6b", ASSUMPTIONS, 3), ("fig6b", ASSUMPTIONS, 1), ("fig6b", b, 2),
                        ("fig10a", ASSUMPTIONS, 5)], workers=1)
    assert len(calls) == 3 + 2 + 1 and len(set(calls)) == len(calls)
    assert out[("fig6b", ASSUMPTIONS)] == [0.0, 1e-3, 2e-3] and out[("fig6b", b)] == [0.0, 1e-3]
    assert out[("fig10a", ASSUMPTIONS)] == [0.5]
    assert calls[0][0] == "fig10a"  # the long path runs first


def test_measure_runs_in_processes_equals_here():
    a = dataclasses.replace(ASSUMPTIONS, torque_noise_std_N_m=0.0)
    b = with_value(a, "active_stribeck_rad_s", 0.003)
    requests = [("fig6b", a, 1), ("fig6b", b, 1)]
    here = measure_runs(requests, workers=1)
    assert measure_runs(requests, workers=2) == here
    assert here[("fig6b", a)][0] != here[("fig6b", b)][0] > 0


def test_sets_table_marks_entries_outside_the_factor():
    sens = {"factor": 3.0, "set_seeds": 6, "sets": {
        "first set": {"measured_m": {"fig6a": 0.031e-3, "fig10a": 1.34e-3},
                      "within_factor_3": {"fig6a": False, "fig10a": False}, "n_within": 0},
        "both": {"measured_m": {"fig6a": 0.27e-3, "fig10a": float("nan")},
                 "within_factor_3": {"fig6a": True, "fig10a": False}, "n_within": 1}}}
    lines = sets_markdown(sens)
    assert "| first set | **0.031 mm (x 0.22)** | **1.34 mm (x 4.6)** | 0 of 2 |" in lines
    assert "| both | 0.27 mm (x 1.9) | **failed** | 1 of 2 |" in lines
    assert sets_markdown({"sets": {}}) == []


def test_match_sentence_of_a_hunting_step_names_the_drop_not_a_proportional_level():
    """With a Stribeck drop, friction sets a step's level by hunting: the sentence names the drop and the Stribeck
    velocity and proposes no proportional level; a path's (sliding at speed) keeps its proportional guess."""
    from underactuated_os.studies.paper.budget import match_sentence

    entry = {"paper_m": 0.14e-3, "all": {"measured_m": 0.28e-3, "true_m": 0.26e-3},
             "budget": {"encoders": {"measured_m": 0.04e-3}, "friction": {"measured_m": 0.32e-3}}}
    s = match_sentence("fig6a", entry)
    assert "hunts" in s and "(1 - 0.5 = 0.5 N m over a Stribeck velocity of 5 mrad/s)" in s
    assert "would be about" not in s and "run's length" in s
    first = match_sentence("fig6a", entry, FIRST_ASSUMPTIONS)  # no Stribeck drop: the proportional guess
    assert "hunts" not in first and "would be about 0.437 N m (we assume 1)" in first
    # a Stribeck velocity with no drop (breakaway = sliding) is no hunt on a drop either
    flat = dataclasses.replace(ASSUMPTIONS, active_coulomb_N_m=1.0, active_static_N_m=1.0)
    assert "hunts" not in match_sentence("fig6a", entry, flat)
    path = {**entry, "paper_m": 0.29e-3, "all": {"measured_m": 0.7e-3, "true_m": 0.66e-3},
            "budget": {"friction": {"measured_m": 0.75e-3}}}
    assert "sliding (Coulomb) friction would be about 0.193 N m (we assume 0.5)" in match_sentence("fig10a", path)


def test_sensitivity_figure_labels_no_two_ticks_too_close():
    from underactuated_os.studies.paper.sensitivity_figure import spaced_ticks

    assert spaced_ticks([0.1, 0.3, 0.4, 0.5, 0.6, 1.0]) == [0.1, 0.3, 0.5, 1.0]  # 0.4 / 0.6 overlapped 0.5
    assert spaced_ticks([1, 2, 3, 5, 8, 20]) == [1.0, 2.0, 5.0, 8.0, 20.0]
    assert spaced_ticks([7, 10, 20, 30]) == [7.0, 10.0, 20.0, 30.0]  # already apart: all kept
    assert spaced_ticks([5.0, 2.0]) == [2.0, 5.0]


def test_summary_says_which_assumptions_were_picked_for_the_match():
    from underactuated_os.studies.paper.budget_report import budget_markdown

    def md(assumptions):
        entry = {"paper_m": 0.14e-3, "metric": "steady error", "ratio_to_paper": 2.0, "match": "m.",
                 "all": {"measured_m": 0.28e-3, "true_m": 0.26e-3}, "budget": {"friction": {"measured_m": 0.3e-3,
                                                                                         "true_m": 0.3e-3}}}
        budget = {"assumptions": assumptions.to_json(), "full_budget": False, "note": "n",
                  "experiments": {"fig6a": entry}}
        return "\n".join(budget_markdown(budget)).split("### What the paper says")[0]  # the facts: the main set

    assert "were picked, after a search, inside the region where every entry lands within a factor 3" in md(ASSUMPTIONS)
    assert "Stribeck velocity of 5 mrad/s" in md(ASSUMPTIONS)
    first = md(FIRST_ASSUMPTIONS)  # a set whose values were not picked for the match says nothing of the kind
    assert "were picked" not in first and "Stribeck velocity of" not in first


def test_the_step_run_length_is_an_assumption(arai):
    """A step's run lasts ``step_duration_s`` and its error is taken over that run's last second."""
    from underactuated_os.studies.paper.budget import run_hardware_like

    a = dataclasses.replace(ASSUMPTIONS, step_duration_s=1.2)
    numbers, log = run_hardware_like("fig6b", ("friction",), assumptions=a, model=arai)
    assert log.t[-1] == pytest.approx(1.2, abs=1e-12) and len(log.t) == 601  # 0 to 1.2 s at 2 ms
    window = log.t >= log.t[-1] - 1.0 - 1e-12
    assert numbers["measured_m"] == float(np.abs(log.error[window, 0]).max())
    assert any(sw.field == "step_duration_s" and sw.kinds == ("step",) and 3.0 in sw.values for sw in SWEEPS)


def test_measure_runs_reports_its_progress(monkeypatch):
    from underactuated_os.studies.paper import sensitivity

    monkeypatch.setattr(sensitivity, "_one_run", lambda job: 1.0)
    lines: list[str] = []
    measure_runs([("fig6b", ASSUMPTIONS, 20)], workers=1, progress=lines.append)
    assert len(lines) == 10 and lines[0].startswith("sensitivity: 2 of 20 runs") and "20 of 20" in lines[-1]
