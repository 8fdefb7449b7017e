"""Path-tracking figures (Fig. 10-12, the minimum initial speed): the arm drawn along the motion with the desired
path and the tip, and on one time axis from t = 0 the deviation from the path [mm], the speed along it and the
torque; the minimum-speed result (a run below and one above the minimum) in one figure.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...model import Robot
from ...simulation.log import SimulationLog
from .arm import draw_arm, instants, tip_positions
from .style import (
    ACTIVE,
    NOMINAL_STYLE,
    PASSIVE,
    REFERENCE,
    choose_plane,
    finish,
    legend,
    mark_events,
    pyplot,
    shade_braked,
    time_axis,
)

__all__ = ["SpeedRun", "minimum_speed_figure", "path_figure", "plot_minimum_speed", "plot_path_run",
           "speed_along_path"]


def speed_along_path(log: SimulationLog, t_release: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int | None]:
    """From release on: (t [s], s [m], sdot [m/s] by central differences, index of the reversal or None), cut at
    the first sample where the speed along the path is no longer positive (the motion reverses there).
    """
    rel = log.t >= t_release - 1e-12
    t, s = log.t[rel], log.p[rel, -1]
    sdot = np.gradient(s, t) if len(t) > 2 else np.zeros_like(s)
    stop = np.flatnonzero(sdot <= 0.0)
    rev = int(stop[0]) if stop.size else None
    end = len(t) if rev is None else rev + 1
    if rev is not None:
        sdot = sdot.copy()
        sdot[rev] = 0.0
    return t[:end], s[:end], sdot[:end], rev


def _predicted_in_time(prediction, t_release: float):
    """A prediction (s, sdot[, t]) as (t [s] or None, s [m], sdot [m/s]), the speed cut at zero."""
    s, sdot = np.asarray(prediction[0]), np.asarray(prediction[1])
    t = None if len(prediction) < 3 else t_release + np.asarray(prediction[2])
    keep = sdot >= 0.0
    return (None if t is None else t[keep]), s[keep], sdot[keep]


def path_figure(log: SimulationLog, path_points: np.ndarray, *, robot: Robot | None = None,
                tip_points: np.ndarray | None = None, plane: tuple[int, int] | None = None,
                prediction=None, t_release: float = 0.0, transient_s: float | None = None, title: str = "",
                arms: int = 6, nominal: SimulationLog | None = None, nominal_label: str = "nominal run"):
    """A path-tracking run as a matplotlib Figure.

    Left: the desired path (dotted), the tip (blue after release, grey during the braked launch) and, with a
    robot, stick drawings of the arm at ``arms`` instants from release to the end (dark to light), framed on the
    path and the drawn arm. Right, on one time axis from t = 0: the normal deviation from the path [mm] from
    release on (its largest value marked: after the start-up transient ``transient_s`` when given), the speed along
    the path [m/s] against eq. (24)'s prediction (until the motion reverses), and the torque [N m]; the braked
    launch shaded, the policy events marked.

    Args:
        log: the run (its components are the path coordinates: normal offsets, then s).
        path_points: points of the desired path [m], shape (M, 2) in ``plane`` or (M, 3).
        robot: the arm (stick drawings; the tip by forward kinematics).
        tip_points: the tip's positions [m], (N, 2) in ``plane`` or (N, 3) (default: from the robot).
        plane: world axes drawn, as indices into ``"xyz"`` (default: the plane of the tip's largest spread).
        prediction: predicted (s [m], sdot [m/s]) of eq. (24), and optionally t from release [s] as a third array.
        t_release: when the brakes were released [s].
        transient_s: length of the start-up transient after release [s] (the deviation's maximum is taken after it).
        title: the figure's title.
        arms: how many postures are drawn.
        nominal: a run of the same path to overlay (grey dashed: its tip, deviation, speed and torque), e.g. the
            simulated run under a hardware-like or payload run.
        nominal_label: its legend entry.
    """
    plt = pyplot()
    fig = plt.figure(figsize=(14, 8.5), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25))
    tips3 = tip_positions(robot, log) if robot is not None else None
    if tip_points is None and tips3 is not None:
        tip_points = tips3
    if plane is None:
        plane = choose_plane(tips3 if tips3 is not None else _as3(tip_points if tip_points is not None
                                                                  else path_points, (0, 1)))
    _path_panel(fig.add_subplot(grid[:, 0]), log, path_points, robot, tip_points, plane, t_release, arms)
    axes = [fig.add_subplot(grid[0, 1])]
    axes += [fig.add_subplot(grid[k, 1], sharex=axes[0]) for k in (1, 2)]
    for k, ax in enumerate(axes):
        shade_braked(ax, log, label=k == 0)
        mark_events(ax, log, label=k == 0)
        ax.grid(alpha=0.3)
        time_axis(ax, log)
    _deviation_panel(axes[0], log, t_release, transient_s)
    _speed_panel(axes[1], log, t_release, prediction)
    for k, n in enumerate(log.active_joints):
        axes[2].plot(log.t, log.tau[:, k], color=ACTIVE, lw=1.3, label=f"tau {n}")
    if nominal is not None:
        _overlay_nominal(fig.axes[0], axes, nominal, nominal_label, robot, plane, t_release)
    axes[2].set_ylabel("active joint torque\n[N m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes[:2]:
        ax.tick_params(labelbottom=False)
    for ax in axes:
        legend(ax, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def _overlay_nominal(path_ax, axes, nominal: SimulationLog, label: str, robot, plane, t_release: float) -> None:
    """The nominal run in grey dashed on every panel of a path figure (its tip needs the robot)."""
    if robot is not None:
        tips = tip_positions(robot, nominal)
        path_ax.plot(tips[:, plane[0]], tips[:, plane[1]], **NOMINAL_STYLE, label=label, zorder=5)
    rel = nominal.t >= t_release - 1e-12
    for k in range(len(nominal.component_names) - 1):
        axes[0].plot(nominal.t, np.where(rel, nominal.p[:, k] * 1e3, np.nan), **NOMINAL_STYLE,
                     label=label if k == 0 else None)
    t, _s, sdot, _rev = speed_along_path(nominal, t_release)
    axes[1].plot(t, sdot, **NOMINAL_STYLE, label=label)
    for k in range(nominal.tau.shape[1]):
        axes[2].plot(nominal.t, nominal.tau[:, k], **NOMINAL_STYLE, label=label if k == 0 else None)


def _as3(points: np.ndarray, plane: tuple[int, int]) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.shape[1] == 3:
        return pts
    out = np.zeros((len(pts), 3))
    out[:, plane[0]], out[:, plane[1]] = pts[:, 0], pts[:, 1]
    return out


def _path_panel(ax, log, path_points, robot, tip_points, plane, t_release, arms) -> None:
    a, b = plane
    pp = _as3(path_points, plane)
    drawn = [pp]
    if robot is not None:
        cmap = pyplot().get_cmap("viridis")
        drawn.append(draw_arm(ax, robot, log.q[0], plane, color="0.7", lw=1.2,
                              label="arm at the launch start (brake on)"))
        idx = instants(log, arms, t_release)
        for n, i in enumerate(idx):
            pts = draw_arm(ax, robot, log.q[i], plane, color=cmap(0.85 * n / max(1, len(idx) - 1)), lw=1.4,
                           label=(f"arm from release (t = {log.t[idx[0]]:.2f} s, dark) to t = {log.t[idx[-1]]:.2f} s"
                                  if n == 0 else None))
            drawn.append(pts)
        ax.plot([], [], "o", color=ACTIVE, label="active joint")
        ax.plot([], [], "o", color=PASSIVE, label="passive joint")
    ax.plot(pp[:, a], pp[:, b], ":", color=REFERENCE, lw=2.4, label="desired path", zorder=6)
    if tip_points is not None:
        tp = _as3(tip_points, plane)
        on = ~log.brake.astype(bool)
        ax.plot(np.where(on, tp[:, a], np.nan), np.where(on, tp[:, b], np.nan), color="tab:red", lw=1.3,
                label="tip, brake off", zorder=5)
        ax.plot(np.where(~on, tp[:, a], np.nan), np.where(~on, tp[:, b], np.nan), color="0.5", lw=1.3,
                label="tip, braked launch", zorder=5)
        drawn.append(tp)
    pts = np.vstack(drawn)
    lo, hi = np.nanmin(pts[:, [a, b]], axis=0), np.nanmax(pts[:, [a, b]], axis=0)
    pad = 0.06 * max(float(np.max(hi - lo)), 1e-3)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{'xyz'[a]} [m]")
    ax.set_ylabel(f"{'xyz'[b]} [m]")
    ax.grid(alpha=0.3)
    ax.set_title("the arm along the motion, the desired path and the tip", fontsize=10)
    legend(ax, loc="best", fontsize=7)


def _deviation_panel(ax, log, t_release, transient_s) -> None:
    rel = log.t >= t_release - 1e-12
    names = log.component_names[:-1]
    for k, n in enumerate(names):
        d = np.where(rel, log.p[:, k] * 1e3, np.nan)
        ax.plot(log.t, d, color=PASSIVE if k else ACTIVE, lw=1.4, label=f"{n} (normal offset from the path)")
    ax.axhline(0.0, color="k", lw=0.8)
    after = rel & (log.t >= t_release + (transient_s or 0.0) - 1e-12)
    if after.any() and names:
        dev = np.abs(log.p[:, : len(names)]).max(axis=1)
        i = int(np.flatnonzero(after)[np.argmax(dev[after])])
        k = int(np.argmax(np.abs(log.p[i, : len(names)])))
        what = (f"after the {transient_s:g} s start-up transient" if transient_s else "after release")
        ax.plot(log.t[i], log.p[i, k] * 1e3, "v", color="tab:red", ms=7,
                label=f"max |deviation| {what}: {dev[i] * 1e3:.3g} mm")
        if transient_s:
            ax.axvline(t_release + transient_s, color="0.3", ls=(0, (1, 3)), lw=1.2,
                       label="end of the start-up transient")
    ax.set_ylabel("deviation from the path\n[mm]")
    ax.set_title("deviation from the path (from release)", fontsize=10)


def _speed_panel(ax, log, t_release, prediction) -> None:
    t, s, sdot, rev = speed_along_path(log, t_release)
    ax.plot(t, sdot, color=ACTIVE, lw=1.6, label="simulated")
    if prediction is not None:
        tp, _sp, vp = _predicted_in_time(prediction, t_release)
        if tp is not None:
            ax.plot(tp, vp, "--", color=REFERENCE, lw=1.2, label="predicted, eq. (24)")
    if rev is not None:
        ax.plot(t[-1], 0.0, "x", color="tab:red", ms=9, mew=2, clip_on=False, zorder=6,
                label=f"motion reverses: t = {t[-1]:.3f} s, s = {s[-1] * 1e3:.1f} mm")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("speed along the path\n[m/s]")


def plot_path_run(log: SimulationLog, path_points: np.ndarray, path: str | os.PathLike, **kwargs) -> Path:
    """Write :func:`path_figure` (same keyword arguments) to ``path`` (PNG, atomically); returns the path."""
    return finish(path_figure(log, path_points, **kwargs), path)


@dataclass(frozen=True)
class SpeedRun:
    """One run of the minimum-speed figure."""

    label: str
    """What the run is, e.g. ``"0.95 x minimum"``."""
    log: SimulationLog
    t_release: float
    """When the brakes were released [s]."""
    prediction: tuple | None = None
    """Predicted (s [m], sdot [m/s]) of eq. (24), and optionally t from release [s] as a third array."""
    predicted_reversal_m: float | None = None
    """Where eq. (24) predicts the speed to vanish [m]."""


def minimum_speed_figure(runs: list[SpeedRun], *, path_length_m: float, minimum_speed_m_s: float, title: str = ""):
    """The minimum initial speed (eq. (28)) in one figure: the speed along the path against s (until the motion
    reverses: never negative) with eq. (24)'s prediction, s against time, and the deviation [mm] against time,
    every run in its own colour and every mark in the legend. Returns the Figure.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.4), constrained_layout=True)
    colors = ["tab:orange", "tab:blue", "tab:green", "tab:purple"]
    end_mm = path_length_m * 1e3
    for run, c in zip(runs, colors, strict=False):
        t, s, sdot, rev = speed_along_path(run.log, run.t_release)
        arrived = bool(np.nanmax(run.log.p[:, -1]) >= path_length_m)
        fate = "reaches the end" if arrived else "does not arrive: reverses"
        axes[0].plot(s * 1e3, sdot, color=c, lw=1.8, label=f"{run.label}: {fate}")
        if run.prediction is not None:
            _tp, sp, vp = _predicted_in_time(run.prediction, run.t_release)
            axes[0].plot(sp * 1e3, vp, "--", color="k", lw=1.0,
                         label="predicted, eq. (24)" if run is runs[0] else None)
        if rev is not None:
            pred = (f" (predicted {run.predicted_reversal_m * 1e3:.1f} mm)" if run.predicted_reversal_m is not None
                    else "")
            axes[0].plot(s[-1] * 1e3, 0.0, "x", color=c, ms=10, mew=2.2, clip_on=False, zorder=6,
                         label=f"reverses at s = {s[-1] * 1e3:.1f} mm{pred}")
        rel = run.log.t >= run.t_release - 1e-12
        axes[1].plot(run.log.t[rel], run.log.p[rel, -1] * 1e3, color=c, lw=1.6, label=f"{run.label}: {fate}")
        for k, n in enumerate(run.log.component_names[:-1]):
            axes[2].plot(run.log.t[rel], run.log.p[rel, k] * 1e3, color=c, lw=1.4,
                         ls="-" if k == 0 else "--", label=f"{run.label}: {n}")
    axes[0].axvline(end_mm, color="0.3", ls="-.", lw=1.2, label=f"end of the path (s = {end_mm:.0f} mm)")
    axes[0].set_ylim(bottom=0.0)
    axes[0].set_xlabel("s, distance along the path [mm]")
    axes[0].set_ylabel("speed along the path [m/s]")
    axes[0].set_title(f"speed along the path (minimum initial speed {minimum_speed_m_s:.3f} m/s)", fontsize=10)
    axes[1].axhline(end_mm, color="0.3", ls="-.", lw=1.2, label=f"end of the path ({end_mm:.0f} mm)")
    axes[1].set_ylabel("s, distance along the path [mm]")
    axes[1].set_title("progress along the path", fontsize=10)
    axes[2].axhline(0.0, color="k", lw=0.8)
    axes[2].set_ylabel("deviation from the path [mm]")
    axes[2].set_title("deviation from the path", fontsize=10)
    for ax in axes[1:]:
        ax.set_xlabel("time [s]")
        ax.set_xlim(0.0, max(float(r.log.t[-1]) for r in runs))
        shade_braked(ax, runs[0].log)
    for ax, where in zip(axes, ("lower left", "center left", "lower left"), strict=True):
        ax.grid(alpha=0.3)
        legend(ax, loc=where, fontsize=7.5)
    if title:
        fig.suptitle(title)
    return fig


def plot_minimum_speed(runs: list[SpeedRun], path: str | os.PathLike, **kwargs) -> Path:
    """Write :func:`minimum_speed_figure` (same keyword arguments) to ``path`` (PNG, atomically)."""
    return finish(minimum_speed_figure(runs, **kwargs), path)
