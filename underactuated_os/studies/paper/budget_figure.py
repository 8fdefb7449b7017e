"""The error budget's bar chart: per experiment, the error of each hardware-like effect alone, of all together and
the paper's hardware number, on a log scale [mm].
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...viz.figures.style import finish, pyplot

__all__ = ["budget_figure", "plot_budget"]

_COLOURS = {"encoders": "tab:blue", "friction": "tab:orange", "brake_delay": "tab:purple",
            "torque_noise": "tab:green", "torque_lag": "tab:olive", "all": "tab:red", "paper": "k"}
FLOOR_MM = 1e-5
"""Errors below this [mm] are drawn at it (the nominal runs' 1e-7 mm would flatten the scale)."""


def budget_figure(budget: dict, *, title: str = ""):
    """The bar chart of :func:`~.budget.run_budget`'s result as a matplotlib Figure: one row of bars per experiment
    (the measured error of each effect alone, of all together, the paper's number), mm on a log axis.
    """
    plt = pyplot()
    exps = budget["experiments"]
    effects = sorted({e for x in exps.values() for e in x["budget"]}, key=list(_COLOURS).index)
    bars = [*effects, "all", "paper"]
    fig, ax = plt.subplots(figsize=(9.5, 1.1 + 0.95 * len(exps)))
    height = 0.8 / len(bars)
    labelled: set[str] = set()
    for row, x in enumerate(exps.values()):
        for k, name in enumerate(bars):
            if name == "paper":
                value = x["paper_m"]
            elif name == "all":
                value = x["all"]["measured_m"]
            elif name in x["budget"]:
                value = x["budget"][name]["measured_m"]
            else:
                continue
            y = row + (k - (len(bars) - 1) / 2) * height
            mm = max(value * 1e3, FLOOR_MM)
            label = None if name in labelled else name.replace("_", " ") + (" alone" if name in effects else "")
            labelled.add(name)
            ax.barh(y, mm, height=height * 0.9, color=_COLOURS[name], left=FLOOR_MM / 2,
                    hatch="//" if name == "paper" else None, alpha=0.5 if name == "paper" else 1.0, label=label)
            ax.text(mm * 1.1, y, f"{value * 1e3:.2g}", va="center", fontsize=7)
    ax.set_xscale("log")
    ax.set_yticks(np.arange(len(exps)), [f"{k}\n({x['metric']})" for k, x in exps.items()], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("error measured by the arm's encoders [mm] (log scale)")
    ax.grid(True, axis="x", which="major", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    if title:
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
    return fig


def plot_budget(budget: dict, path: str | os.PathLike, **kwargs) -> Path:
    """Write :func:`budget_figure` to ``path`` (PNG, atomically); returns the path."""
    kwargs.setdefault("title", "Error budget of the hardware-like runs: each effect alone, all together, the paper")
    return finish(budget_figure(budget, **kwargs), path)
