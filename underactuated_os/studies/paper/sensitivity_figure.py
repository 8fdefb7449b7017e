"""The sensitivity sweeps' figure: per swept assumption, each entry's measured error over the paper's number against
the assumption's value, with the factor-3 band and our nominal value marked (log-log; linear in the value for an
axis that starts at 0).
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import numpy as np

from ...viz.figures.style import finish, pyplot

__all__ = ["BAND_COLOUR", "PANELS_PER_ROW", "plot_sensitivity", "sensitivity_figure", "spaced_ticks"]

PANELS_PER_ROW = 4
"""Panels per row of the figure (one per swept assumption)."""
BAND_COLOUR = "0.55"
"""The factor-3 band's colour: a grey (the entries' lines take matplotlib's C0, C1, ..., C2 being green)."""


def spaced_ticks(values, *, min_gap: float = 0.15) -> list[float]:
    """The sampled values (> 0) to label on a log axis, ascending: the first, then each one at least ``min_gap`` of
    the axis's span in log10 past the last one kept and as far from the last sample, which is always kept; so no
    two labels overlap (0.4, 0.5, 0.6 on one decade did).
    """
    xs = sorted(float(v) for v in values)
    if len(xs) < 3:
        return xs
    pos = np.log10(xs)
    gap = min_gap * (pos[-1] - pos[0])
    kept = [0]
    for i in range(1, len(xs) - 1):
        if pos[i] - pos[kept[-1]] >= gap and pos[-1] - pos[i] >= gap:
            kept.append(i)
    return [xs[i] for i in kept] + [xs[-1]]


def sensitivity_figure(sensitivity: dict, *, title: str = ""):
    """The figure of :func:`~.sensitivity.run_sensitivity`'s result as a matplotlib Figure: one panel per swept
    assumption, one line per entry (median error / paper's number; the seeds' range shaded around it), the band
    [1/3, 3] shaded grey (:data:`BAND_COLOUR`).
    """
    plt = pyplot()
    exps = sensitivity["experiments"]
    fields: dict[str, dict] = {}
    for x in exps.values():
        for f, sw in x["sweeps"].items():
            fields.setdefault(f, sw)
    factor = sensitivity["factor"]
    from matplotlib.ticker import FuncFormatter, NullFormatter

    colours = {key: f"C{i}" for i, key in enumerate(exps)}  # one colour per entry in every panel
    ncols = min(PANELS_PER_ROW, len(fields))
    nrows = -(-len(fields) // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(3.4 * ncols, 3.6 * nrows), squeeze=False, sharey=True)
    axes = grid.ravel()[:len(fields)]
    for ax in grid.ravel()[len(fields):]:
        ax.set_visible(False)
    for ax, (field, ref) in zip(axes, fields.items(), strict=True):
        # the band in grey: no entry's colour (C0, C1, ... in order) can be mistaken for it
        ax.axhspan(1 / factor, factor, color=BAND_COLOUR, alpha=0.18, label=f"within {factor:g}x of the paper")
        ax.axhline(1.0, color="k", lw=0.6)
        for key, x in exps.items():
            sw = x["sweeps"].get(field)
            if sw is None:
                continue
            xs = [v * sw["scale"] for v in sw["values"]]
            ratio = np.array([max(e, 1e-15) / x["paper_m"] for e in sw["measured_m"]])
            ax.plot(xs, ratio, marker="o", ms=3, label=key, color=colours[key])
            if sw.get("seeds", 1) > 1:  # the seeds' range around the median
                lo, hi = (np.maximum(np.array(sw["spread_m"])[:, j], 1e-15) / x["paper_m"] for j in (0, 1))
                ax.fill_between(xs, lo, hi, color=colours[key], alpha=0.12, lw=0)
        ax.axvline(ref["nominal"] * ref["scale"], color="grey", ls="--", lw=0.8, label="our assumption")
        ax.set_xscale("log" if ref.get("log_scale", True) else "linear")  # a velocity time constant starts at 0
        ax.set_yscale("log")
        ticks = [v * ref["scale"] for v in ref["values"]]
        ax.set_xticks(spaced_ticks(ticks) if ref.get("log_scale", True) else ticks)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(textwrap.fill(f"{ref['label']} [{ref['unit']}]", 34), fontsize=8)  # fits its panel
        ax.grid(True, which="major", alpha=0.3)
    for row in grid:
        row[0].set_ylabel("measured error / paper's number", fontsize=8)
    handles: dict = {}
    for ax in axes:  # every entry once, whichever panels it is in
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    grid[0][-1].legend(handles.values(), handles.keys(), fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                       borderaxespad=0.0)
    fig.tight_layout()
    if title:
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
    return fig


def plot_sensitivity(sensitivity: dict, path: str | os.PathLike, **kwargs) -> Path:
    """Write :func:`sensitivity_figure` to ``path`` (PNG, atomically); returns the path."""
    kwargs.setdefault("title", "Hardware-like entries against each assumption that sets their level (others nominal)")
    return finish(sensitivity_figure(sensitivity, **kwargs), path)
