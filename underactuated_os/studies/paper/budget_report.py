"""The error budget in the main job's report: its run for ``reproduce``, its progress line and its table in
``summary.md`` beside the paper's hardware numbers, with the paper's facts about its arm and (``--budget sweep``)
the sensitivity sweeps.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ...simulation import SimulationLog
from .budget import run_budget
from .hardware_like import (
    ASSUMPTIONS,
    CHOSEN_FOR_THE_MATCH,
    EFFECTS,
    FIRST_ASSUMPTIONS,
    FIRST_SET_OUTSIDE,
    PAPER_FACTS,
)
from .sensitivity import run_sensitivity, sets_markdown

__all__ = ["budget_markdown", "budget_progress_line", "run_main_job_budget"]


def run_main_job_budget(out: Path, *, full: bool, nominal_logs: Mapping[str, SimulationLog] | None,
                        sensitivity: bool = False) -> dict:
    """:func:`~.budget.run_budget` for ``reproduce`` (its per-experiment lines are folded into one); with
    ``sensitivity``, also :func:`~.sensitivity.run_sensitivity` (key ``"sensitivity"``) and its figure
    ``hardware_sensitivity.png``.
    """
    result = run_budget(out, full=full, nominal_logs=nominal_logs, progress=lambda line: None)
    if sensitivity:
        from .sensitivity_figure import plot_sensitivity

        result["sensitivity"] = run_sensitivity(progress=lambda line: None)
        result["sensitivity"]["plot"] = plot_sensitivity(result["sensitivity"], out / "hardware_sensitivity.png").name
    return result


def budget_progress_line(budget: dict) -> str:
    """One line for ``reproduce``'s progress: each entry's hardware-like number against the paper's."""
    parts = [f"{k} {e['all']['measured_m'] * 1e3:.2g} mm (paper {e['paper_m'] * 1e3:.2g})"
             for k, e in budget["experiments"].items()]
    return f"{'hardware':<10} hardware-like runs ({'full' if budget['full_budget'] else 'fast'} budget): " + ", ".join(
        parts)


def _mm(x: float) -> str:
    return f"{x * 1e3:.3g} mm"


def budget_markdown(budget: dict) -> list[str]:
    """The hardware-like section of ``summary.md``: the assumptions, the table (ours beside the paper's, each
    effect alone), and for each entry what would have to be true of the hardware to match.
    """
    a = budget["assumptions"]
    effects = [e for e in EFFECTS if any(e in x["budget"] for x in budget["experiments"].values())]
    lines = [
        "## Hardware-like runs and their error budget (issue 16)", "",
        "The same experiments on a plant with the effects that make hardware differ, under stated assumptions "
        "(`underactuated_os/studies/paper/hardware_like.py`, each with its reason): joint 1's encoder "
        f"{a['motor_encoder_counts_per_rev']} counts/rev on the motor behind a {a['harmonic_drive_ratio']:g}:1 "
        f"harmonic drive, joint 2's {a['joint2_encoder_counts_per_rev']} counts/rev directly on the joint, velocities "
        f"by {a['velocity_estimate']}; Coulomb / static friction {a['active_coulomb_N_m']:g} / "
        f"{a['active_static_N_m']:g} N m on joint 1 (harmonic drive"
        + (f", the level falling from the breakaway to the sliding one over a Stribeck velocity of "
           f"{a['active_stribeck_rad_s'] * 1e3:g} mrad/s" if a.get("active_stribeck_rad_s") else "")
        + f") and {a['passive_coulomb_N_m']:g} / "
        f"{a['passive_static_N_m']:g} N m on joint 2; the brake's release / engage delay "
        f"{a['brake_release_delay_s'] * 1e3:g} / {a['brake_engage_delay_s'] * 1e3:g} ms, the paths' release "
        f"commanded {a['brake_release_anticipation_s'] * 1e3:g} ms before the planned path start (the "
        "brake's nominal delay: an experimenter who knows it is slow anticipates it); torque noise "
        f"{a['torque_noise_std_N_m']:g} N m (std per period) and a {a['torque_time_constant_s'] * 1e3:g} ms torque "
        f"lag on joint 1. {budget['note'].capitalize()}." + _chosen_text(a), "",
        "Errors as the arm's encoders measure them (the paper's measure; the true error, from the true joint angles, "
        f"in brackets). Steps: max |x_d - x| over the last 1 s of the {a.get('step_duration_s', 3.0):g} s run (with "
        "friction and quantized readings the arm hunts in a stick-slip cycle slower than that second, so the number "
        "is where the hunt stands then, and it changes with the run's length: `--budget sweep` sweeps it); paths: "
        "the largest normal deviation after release. A step's "
        f"all-effects run is the median of {max(x['all'].get('seeds', 1) for x in budget['experiments'].values())} "
        "torque-noise seeds (range beside it). "
        + ("Every effect alone." if budget["full_budget"] else
           "Fast budget: the effects that set the level alone (`uos reproduce --budget full` runs every one)."), "",
        "| entry | paper (hardware) | hardware-like, all effects | x paper | "
        + " | ".join(f"{e.replace('_', ' ')} alone" for e in effects) + " | figure |",
        "|---|---|---|---|" + "---|" * len(effects) + "---|",
    ]
    for key, x in budget["experiments"].items():
        al = x["all"]
        rng = al.get("measured_range_m")
        cells = []
        for e in effects:
            b = x["budget"].get(e)
            cells.append("-" if b is None else f"{_mm(b['measured_m'])} ({_mm(b['true_m'])})")
        lines.append(
            f"| `{key}` {x['metric']} | {_mm(x['paper_m'])} | {_mm(al['measured_m'])} ({_mm(al['true_m'])})"
            + (f", range {rng[0] * 1e3:.2g}-{rng[1] * 1e3:.2g} mm" if rng and al.get("seeds", 1) > 1 else "")
            + f" | {x['ratio_to_paper']:.2g} | " + " | ".join(cells)
            + (f" | [{x['plot']}]({x['plot']}) |" if x.get("plot") else " | - |"))
    lines += ["", "What is compared: the paper reports one run per entry. For a step we compare it with the median "
              "of our seeds' runs (their range beside it): where a frictional arm stands in its stick-slip hunt "
              "inside the window is a draw, and a single run of ours could sit anywhere in that range.", ""]
    lines += [f"- `{key}`: {x['match']}" + _draw_text(x)
              + ("" if x.get("within_factor_3", True) else " Outside a factor 3 of the paper.")
              for key, x in budget["experiments"].items()]
    if budget.get("budget_plot"):
        lines += ["", f"The budget as bars: [{budget['budget_plot']}]({budget['budget_plot']})."]
    lines.append("")
    lines += _sensitivity_markdown(budget.get("sensitivity"))
    lines += _facts_markdown()
    return lines


def _chosen_text(a: Mapping) -> str:
    """The sentence that says which of the assumptions were picked for the match, when they are the main set's."""
    main = ASSUMPTIONS.to_json()
    if any(a.get(f) != main[f] for f in CHOSEN_FOR_THE_MATCH):
        return ""
    f = FIRST_ASSUMPTIONS
    return (" Four of these, joint 1's breakaway and sliding levels and its Stribeck velocity and joint 2's encoder, "
            "were picked, after a search, inside the region where every entry lands within a factor 3 of the "
            "paper's number: they are informed by the paper's numbers, not predictions of them, and the region is "
            "narrow (`hardware_like.py` says how narrow); the first set, from the physics alone (joint 1's Coulomb "
            f"/ static {f.active_coulomb_N_m:g} / {f.active_static_N_m:g} N m with no Stribeck drop, joint 2's "
            f"{f.joint2_encoder_counts_per_rev} counts/rev), left {', '.join(FIRST_SET_OUTSIDE)} outside (`uos "
            "reproduce --budget sweep` runs the assumption sets and sweeps each assumption).")


def _draw_text(x: dict) -> str:
    rng, paper = x["all"].get("measured_range_m"), x["paper_m"]
    if not rng or x["all"].get("seeds", 1) < 2:
        return ""
    where = "inside" if rng[0] <= paper <= rng[1] else "above" if paper > rng[1] else "below"
    return (f" The paper's one measurement lies {where} the range of our {x['all']['seeds']} seeds' runs "
            f"({rng[0] * 1e3:.2g}-{rng[1] * 1e3:.2g} mm).")


def _sensitivity_markdown(sens: dict | None) -> list[str]:
    if not sens:
        return []
    lines = ["### What would have to be true of the hardware: sensitivity sweeps", "",
             "Each assumption that sets a level swept over its plausible range, every other one as assumed, all "
             f"effects on; a step's sample is the median of {sens['sweep_seeds']} seeds, its distribution at the "
             f"assumed values is over {sens['distribution_seeds']} seeds. The ranges are interpolated log-log between "
             "the samples (linear in the value for the velocity estimate's time constant, which starts at 0: the "
             "plain difference; '>=' or '<=': the range reaches the sampled range's end)."
             + (f" Figure: [{sens['plot']}]({sens['plot']})." if sens.get("plot") else ""), ""]
    lines += [f"- `{key}` (paper {x['paper_m'] * 1e3:.3g} mm): {x['sentence']}"
              for key, x in sens["experiments"].items()]
    lines.append("")
    lines += sets_markdown(sens)
    return lines


def _facts_markdown() -> list[str]:
    lines = ["### What the paper says about its arm and its measurements", "",
             "| topic | the paper | where | our hardware-like runs |", "|---|---|---|---|"]
    lines += [f"| {f.topic} | {f.paper} | {f.where} | {f.ours} |" for f in PAPER_FACTS]
    lines.append("")
    return lines


