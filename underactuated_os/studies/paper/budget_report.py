"""The error budget in the main job's report: its run for ``reproduce``, its progress line and its table in
``summary.md`` beside the paper's hardware numbers.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ...simulation import SimulationLog
from .budget import run_budget
from .hardware_like import EFFECTS

__all__ = ["budget_markdown", "budget_progress_line", "run_main_job_budget"]


def run_main_job_budget(out: Path, *, full: bool, nominal_logs: Mapping[str, SimulationLog] | None) -> dict:
    """:func:`~.budget.run_budget` for ``reproduce`` (its per-experiment lines are folded into one)."""
    return run_budget(out, full=full, nominal_logs=nominal_logs, progress=lambda line: None)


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
        f"{a['active_static_N_m']:g} N m on joint 1 (harmonic drive) and {a['passive_coulomb_N_m']:g} / "
        f"{a['passive_static_N_m']:g} N m on joint 2; the brake's release / engage delay "
        f"{a['brake_release_delay_s'] * 1e3:g} / {a['brake_engage_delay_s'] * 1e3:g} ms; torque noise "
        f"{a['torque_noise_std_N_m']:g} N m (std per period) and a {a['torque_time_constant_s'] * 1e3:g} ms torque "
        f"lag on joint 1. {budget['note'].capitalize()}.", "",
        "Errors as the arm's encoders measure them (the paper's measure; the true error, from the true joint angles, "
        "in brackets). Steps: max |x_d - x| over the last 1 s of the run (with friction and quantized readings the "
        "arm hunts in a slow stick-slip cycle); paths: the largest normal deviation after release. A step's "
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
            + (f", range {rng[0] * 1e3:.2g}-{rng[1] * 1e3:.2g} mm" if rng else "")
            + f" | {x['ratio_to_paper']:.2g} | " + " | ".join(cells)
            + (f" | [{x['plot']}]({x['plot']}) |" if x.get("plot") else " | - |"))
    lines.append("")
    lines += [f"- `{key}`: {x['match']}" + (f" Outside a factor 3 of the paper: {x['why_outside_factor_3']}."
                                           if x.get("why_outside_factor_3") else "")
              for key, x in budget["experiments"].items()]
    if budget.get("budget_plot"):
        lines += ["", f"The budget as bars: [{budget['budget_plot']}]({budget['budget_plot']})."]
    lines.append("")
    return lines


