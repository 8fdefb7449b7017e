"""Reports of a campaign's scores: the Markdown table (:func:`scores_markdown`) and the figure (:func:`plot_scores`)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ...io import save_figure
from .axes import AXES

__all__ = ["format_number", "plot_scores", "scores_markdown"]


def format_number(x, unit_scale=1.0, fmt=".3g") -> str:
    """``x * unit_scale`` formatted with ``fmt``, or ``"-"`` when ``x`` is None (a missing score)."""
    return "-" if x is None else format(x * unit_scale, fmt)


def scores_markdown(scores: dict) -> str:
    """A Markdown report of :meth:`CampaignResult.scores`."""
    lines = [f"# Robustness of `{scores['scenario']}` on `{scores['robot']}`", "",
             f"{scores['runs']} runs, n = {scores['n']} per random perturbation, seed {scores['seed']}. "
             f"Success: the scenario's target within tolerance and no singularity or simulation error. "
             f"Tolerated size: the most severe size up to which the success rate is at least "
             f"{scores['threshold']:.0%}.", "",
             "| curve | unit | sizes | success rate | tolerated size | score | max deviation [mm] |",
             "|---|---|---|---|---|---|---|"]
    for name, c in scores["curves"].items():
        rates = ", ".join(format_number(r, 100, ".0f") + "%" if r is not None else "-" for r in c["success_rate"])
        devs = ", ".join(format_number(d, 1e3) for d in c["max_deviation_m"])
        lines.append(f"| `{name}` | {c['unit']} | {', '.join(format(s, 'g') for s in c['sizes'])} | {rates} | "
                     f"{format_number(c['tolerated_size'], fmt='g')} | {format_number(c['score'], fmt='.2f')} | "
                     f"{devs} |")
    pe = scores.get("payload_estimator")
    if pe:
        lines += ["", "## Unknown payload: nominal controller vs on-line payload identification", "",
                  f"Metric: {pe['metric']}.", "",
                  "| payload [kg] | nominal [mm] | with estimator [mm] | error removed | estimate [kg] |",
                  "|---|---|---|---|---|"]
        for r in pe["rows"]:
            lines.append(f"| {r['payload_kg']:g} | {format_number(r['deviation_nominal_m'], 1e3)} | "
                         f"{format_number(r['deviation_adaptive_m'], 1e3)} | "
                         f"{format_number(r['error_removed'], 100, '.1f')}% | "
                         f"{format_number(r['estimated_payload_kg'], fmt='.4g')} |")
    return "\n".join(lines) + "\n"


def plot_scores(scores: dict, path: str | os.PathLike) -> Path:
    """Success rate against perturbation size, written atomically.

    An overview (every axis, size relative to the largest of its axis) and one panel per axis in its own unit.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    curves = scores["curves"]
    axes_names = list(dict.fromkeys(c["axis"] for c in curves.values()))
    ncols = 4
    nrows = 1 + math.ceil(len(axes_names) / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.2 * nrows), constrained_layout=True)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(nrows, ncols)
    over = fig.add_subplot(gs[0, : ncols // 2])
    dev = fig.add_subplot(gs[0, ncols // 2:])
    import matplotlib as mpl

    cmap = mpl.colormaps["tab20"]  # eighteen axes: ten colours would repeat
    colors = {a: cmap(i % 20) for i, a in enumerate(axes_names)}
    markers = "osD^v<>ph*XP"
    for name, c in curves.items():
        ax = AXES[c["axis"]]
        sev = np.array([ax.severity(s) for s in c["sizes"]])
        rel = sev / sev.max() if sev.max() > 0 else sev
        rel = np.where(rel > 0, rel, np.nan)  # a size of 0 (the nominal) has no place on the log axis
        ok = [r if r is not None else np.nan for r in c["success_rate"]]
        d = [x * 1e3 if x is not None and x > 0 else np.nan for x in c["median_deviation_m"]]
        style = "-" if c["controller"] == "nominal" else "--"
        mk = markers[axes_names.index(c["axis"]) % len(markers)]
        kw = {"color": colors[c["axis"]], "lw": 1.6, "ms": 4, "marker": mk, "linestyle": style}
        over.plot(rel, ok, label=f"{name} ({c['unit']})", **kw)
        dev.plot(rel, d, **kw)
    any_positive = any(np.isfinite(line.get_xdata()).any() for line in over.get_lines())
    for a in (over, dev):
        a.set_xscale("log" if any_positive else "linear")  # every size 0: nothing to place on a log axis
        a.set_xlabel("size relative to the largest of its axis (1 / size for counts and torque limit)", fontsize=8)
        a.grid(alpha=0.3)
    over.set_ylabel("success rate")
    over.set_ylim(-0.05, 1.05)
    handles, labels = over.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(7, len(labels)), fontsize=7)
    over.set_title(f"success of '{scores['scenario']}' on {scores['robot']}: {scores['runs']} runs, "
                   f"n = {scores['n']}, seed {scores['seed']}", fontsize=9)
    dev.set_yscale("log")
    dev.set_ylabel("median max |e - e_nominal| [mm]")
    dev.set_title("error added by the perturbation (active components, vs the nominal run)", fontsize=9)
    for k, a in enumerate(axes_names):
        pane = fig.add_subplot(gs[1 + k // ncols, k % ncols])
        for c in curves.values():
            if c["axis"] != a:
                continue
            ok = [r if r is not None else np.nan for r in c["success_rate"]]
            style = "-o" if c["controller"] == "nominal" else "--s"
            pane.plot(c["sizes"], ok, style, color=colors[a], lw=1.6, ms=4, label=c["controller"])
        sizes = sorted({s for c in curves.values() if c["axis"] == a for s in c["sizes"]})
        if AXES[a].worse_when == "smaller" or a in ("position_noise", "velocity_noise", "passive_friction"):
            positive = [x for x in sizes if x > 0]
            if len(positive) == len(sizes):
                pane.set_xscale("log")
            elif positive:  # a size of 0 among them: linear up to the smallest positive one
                pane.set_xscale("symlog", linthresh=min(positive))
            pane.minorticks_off()
        pane.set_xticks(sizes, [format(s, "g") for s in sizes])
        if AXES[a].worse_when == "smaller":
            pane.invert_xaxis()
        pane.set_ylim(-0.05, 1.05)
        pane.set_title(a, fontsize=9)
        pane.set_xlabel(AXES[a].unit, fontsize=8)
        pane.grid(alpha=0.3)
        pane.tick_params(labelsize=7)
        if len([c for c in curves.values() if c["axis"] == a]) > 1:
            pane.legend(fontsize=7)
    return save_figure(fig, path, dpi=100)
