"""What every figure of a log shares: colours, units read from the component names, the brake shading, the
policy events marked on time axes, the plane of motion chosen from the tip's spread, and the atomic write.

Colours: active quantities blue, passive ones orange, references black dotted, the nominal run (overlaid on
payload and hardware-like runs) grey dashed. Lengths are drawn in mm, angles in rad, torques in N m.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...io import save_figure
from ...simulation.log import SimulationLog

__all__ = ["ACTIVE", "NOMINAL", "PASSIVE", "REFERENCE", "Unit", "choose_plane", "event_marks", "finish",
           "mark_events", "pyplot", "shade_braked", "time_axis", "unit_of"]

ACTIVE = "tab:blue"
"""Colour of the active components and joints."""
PASSIVE = "tab:orange"
"""Colour of the passive components and joints."""
REFERENCE = "k"
"""Colour of the references and desired paths (dotted)."""
NOMINAL = "0.45"
"""Colour of the nominal run overlaid on another (dashed)."""
NOMINAL_STYLE = {"color": NOMINAL, "ls": "--", "lw": 1.2}
BRAKED = "0.88"
"""Shading of the samples with the passive brakes engaged."""

_LENGTH_NAMES = {"x", "y", "z", "r", "h", "d", "d1", "d2", "s"}
_ANGLE_NAMES = {"phi", "theta", "roll", "pitch", "yaw", "rx", "ry", "rz"}

# policy events: kind -> (label, colour, line style); brake events are split into engaged and released
_EVENT_STYLE = {
    "brake_engaged": ("brake engaged", "tab:red", "-"),
    "brake_released": ("brake released", "tab:green", "-"),
    "singularity": ("near a dynamic singularity", "tab:red", ":"),
    "switch": ("switch of the active components", "tab:purple", "-."),
    "switch_back": ("switch back", "tab:purple", ":"),
    "fallback": ("fallback to the brakes", "tab:brown", "-."),
    "settle": ("move done: brakes commanded at a passive turning point", "tab:olive", ":"),
    "stop": ("stop", "k", "--"),
    "error": ("error", "tab:red", "--"),
}


def pyplot():
    """matplotlib.pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def finish(fig, path: str | os.PathLike, title: str = "") -> Path:
    """Give ``fig`` its title, write it atomically to ``path`` and close it."""
    if title:
        fig.suptitle(title)
    out = save_figure(fig, path, dpi=110)
    pyplot().close(fig)
    return out


@dataclass(frozen=True)
class Unit:
    """How a quantity is drawn: its unit's label and the factor from the log's SI value to it."""

    label: str
    scale: float
    kind: str
    """``"length"``, ``"angle"`` or ``"other"`` (dimensionless or unknown)."""


MM = Unit("mm", 1e3, "length")
RAD = Unit("rad", 1.0, "angle")
NONE = Unit("-", 1.0, "other")


def unit_of(name: str, log: SimulationLog | None = None, prismatic: set[str] | None = None) -> Unit:
    """The unit a component or joint named ``name`` is drawn in: lengths in mm, angles in rad.

    Cartesian axes, polar radius and height, normal offsets and the path length are lengths; joint names (revolute
    unless listed in ``prismatic``), Euler angles, polar angles and rotation-vector components are angles; the
    components of a direction (``ux``, ``xaxis_x``) and anything else are dimensionless.
    """
    if name in _LENGTH_NAMES:
        return MM
    if log is not None and name in log.joint_names:
        return MM if prismatic and name in prismatic else RAD
    if name in _ANGLE_NAMES or name.startswith("theta"):
        return RAD
    return NONE


def shade_braked(ax, log: SimulationLog, label: bool = True) -> None:
    """Shade the time spans with the passive brakes engaged (one legend entry)."""
    if not log.brake.any():
        return
    t = log.t
    on = log.brake.astype(bool)
    edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color=BRAKED, lw=0,
                   label="passive brake on" if (label and k == 0) else None)


def event_marks(log: SimulationLog) -> list[tuple[float, str]]:
    """The policy events of a log as (t [s], style key): brakes engaged and released, switches of the active
    components, singularity policy events, fallbacks, the stop and a run-ending error.
    """
    marks = []
    for e in log.events:
        kind = e.get("kind")
        if kind == "brake":
            marks.append((float(e["t"]), "brake_engaged" if e.get("engaged") else "brake_released"))
        elif kind in _EVENT_STYLE:
            marks.append((float(e["t"]), kind))
    return marks


def mark_events(ax, log: SimulationLog, label: bool = True) -> list[str]:
    """Draw each policy event of ``log`` as a vertical line on the time axis ``ax``, one legend entry per kind.

    Returns:
        The legend labels drawn.
    """
    seen: list[str] = []
    for t, key in event_marks(log):
        text, color, ls = _EVENT_STYLE[key]
        ax.axvline(t, color=color, ls=ls, lw=1.0, alpha=0.8, label=text if (label and text not in seen) else None)
        if text not in seen:
            seen.append(text)
    return seen


def time_axis(ax, log: SimulationLog, *others: SimulationLog) -> None:
    """Time axis from t = 0 to the last sample of the longest of the logs (and 2 % more when the log ends with a
    marked event, so that its line shows).
    """
    end = max(float(lg.t[-1]) for lg in (log, *others) if len(lg.t))
    end = end if end > 0 else 1.0
    marks = event_marks(log)
    ax.set_xlim(0.0, end * 1.02 if marks and marks[-1][0] >= end - 1e-9 else end)


def choose_plane(points: np.ndarray) -> tuple[int, int]:
    """The two world axes (indices into ``"xyz"``, in order) along which ``points`` (N, 3) spread the most: the
    plane of motion.
    """
    pts = np.asarray(points, dtype=float)
    spread = np.nanmax(pts, axis=0) - np.nanmin(pts, axis=0) if len(pts) else np.zeros(3)
    spread = np.where(np.isfinite(spread), spread, 0.0)
    a, b = sorted(np.argsort(-spread, kind="stable")[:2])
    return int(a), int(b)


def legend(ax, **kwargs) -> None:
    """A legend when the axis has labelled artists."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=kwargs.pop("fontsize", 8), **kwargs)
