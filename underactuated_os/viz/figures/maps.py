"""Map figures: the dynamic-singular curves of several active choices over a joint grid (Fig. 9)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .style import finish, pyplot

__all__ = ["plot_singularity_curves", "singularity_curves_figure"]


def singularity_curves_figure(theta1: np.ndarray, theta2: np.ndarray, maps: dict[str, np.ndarray], *,
                              title: str = "", labels: tuple[str, str] = ("theta1", "theta2")):
    """Fig. 9: the zero contours of signed singularity measures, one colour per active choice. Returns the Figure.

    Args:
        theta1, theta2: the grid's axes [rad].
        maps: ``{label: signed measure of shape (len(theta1), len(theta2))}``.
        title: the axis title.
        labels: the axes' joint names.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 6.5), constrained_layout=True)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    handles = []
    for (label, m), c in zip(maps.items(), colors, strict=False):
        ax.contour(theta1, theta2, m.T, levels=[0.0], colors=[c], linewidths=1.8)
        handles.append(plt.Line2D([], [], color=c, lw=1.8, label=f"{label}: det(M_p H_p) = 0"))
    ax.set_xlabel(f"{labels[0]} [rad]")
    ax.set_ylabel(f"{labels[1]} [rad]")
    ax.set_aspect("equal")
    ax.legend(handles=handles, loc="upper right", fontsize=9)
    ax.set_title(title or "dynamic singular points: det(M_p H_p) = 0")
    ax.grid(alpha=0.3)
    return fig


def plot_singularity_curves(theta1: np.ndarray, theta2: np.ndarray, maps: dict[str, np.ndarray],
                            path: str | os.PathLike, *, title: str = "",
                            labels: tuple[str, str] = ("theta1", "theta2")) -> Path:
    """Write :func:`singularity_curves_figure` to ``path`` (PNG, atomically)."""
    return finish(singularity_curves_figure(theta1, theta2, maps, title=title, labels=labels), path)
