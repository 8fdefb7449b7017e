"""Plots of simulation logs (matplotlib, headless), written atomically."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..io import save_figure
from ..model import Robot
from ..simulation.log import SimulationLog

__all__ = ["plot_response", "plot_stick_diagram"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade_braked(ax, log: SimulationLog) -> None:
    if log.brake.any():
        t = log.t
        on = log.brake.astype(bool)
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.85", lw=0, label="brake on" if a == edges[0] else None)


def _torque_panel(ax, log: SimulationLog) -> None:
    _shade_braked(ax, log)
    for i, name in enumerate(log.active_joints):
        ax.plot(log.t, log.tau[:, i], lw=1.2, label=f"tau {name}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [N m]")
    ax.legend(fontsize=8)
    ax.set_title("active joint torque")


def _finish(plt, fig, path, title: str = "") -> Path:
    if title:
        fig.suptitle(title)
    out = save_figure(fig, path, dpi=110)
    plt.close(fig)
    return out


def plot_response(log: SimulationLog, path: str | os.PathLike, *, title: str = "", unit_scale: float = 1e3,
                  xy: tuple[str, str] | None = ("x", "y")) -> Path:
    """Four panels: the active components against their reference, the error [mm], the tip path, the torques.

    Args:
        log: the run.
        path: the PNG to write.
        title: figure title.
        unit_scale: factor from the components' unit to the error axis' (1e3: m to mm).
        xy: the two components drawn as the tip path (None: skip that panel).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), constrained_layout=True)
    t = log.t
    ax = axes[0, 0]
    _shade_braked(ax, log)
    for i, name in enumerate(log.active_components):
        ax.plot(t, log.component(name), lw=1.8, label=f"{name} (measured)")
        ax.plot(t, log.x_des[:, i], "k:", lw=1.5, label=f"{name} reference")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("active component [m or rad]")
    passive = [n for n in log.component_names if n not in log.active_components]
    if passive:
        ax2 = ax.twinx()
        for name in passive:
            ax2.plot(t, log.component(name), "--", lw=1.0, color="tab:orange", label=f"{name} (passive component)")
        ax2.set_ylabel("passive component [m or rad]", color="tab:orange")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8)
    else:
        ax.legend(fontsize=8)
    ax.set_title("active component follows its reference")
    ax = axes[0, 1]
    _shade_braked(ax, log)
    err = np.abs(log.error) * unit_scale
    for i, name in enumerate(log.active_components):
        ax.semilogy(t, np.maximum(err[:, i], 1e-12), lw=1.2, label=f"|error {name}|")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|x_d - x| [mm]")
    ax.legend(fontsize=8)
    ax.set_title("tracking error")
    ax = axes[1, 0]
    if xy is not None and all(c in log.component_names for c in xy):
        a, b = log.component(xy[0]), log.component(xy[1])
        ax.plot(a, b, lw=1.5)
        ax.plot(a[0], b[0], "go", label="start")
        ax.plot(a[-1], b[-1], "rs", label="end")
        ax.set_xlabel(f"{xy[0]} [m]")
        ax.set_ylabel(f"{xy[1]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8)
        ax.set_title("tip path")
    else:
        finite = np.isfinite(log.measure)
        ax.plot(t[finite], log.measure[finite])
        ax.set_xlabel("time [s]")
        ax.set_ylabel("singularity measure [-]")
    _torque_panel(axes[1, 1], log)
    return _finish(plt, fig, path, title)


def plot_stick_diagram(robot: Robot, log: SimulationLog, path: str | os.PathLike, *, every_s: float = 0.05,
                       title: str = "", plane: tuple[int, int] = (0, 1)) -> Path:
    """Stick diagram of a planar arm (Fig. 8): the links drawn every ``every_s`` seconds, joints as dots.

    Args:
        robot: the arm (its joint origins and tip are drawn).
        log: the run.
        path: the PNG to write.
        every_s: time between drawn postures [s].
        title: figure title.
        plane: world axes drawn (0, 1) = x-y.
    """
    import pinocchio as pin

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7), constrained_layout=True)
    m, d = robot.model, robot.model.createData()
    tip = robot.frame_id()
    stride = max(1, int(round(every_s / max(log.t[1] - log.t[0], 1e-12)))) if len(log.t) > 1 else 1
    idx = list(range(0, len(log.t), stride))
    cmap = plt.get_cmap("viridis")
    trace = []
    for n, i in enumerate(idx):
        pin.forwardKinematics(m, d, log.q[i])
        pin.updateFramePlacements(m, d)
        pts = np.array([d.oMi[j].translation for j in range(1, m.njoints)] + [d.oMf[tip].translation])
        c = cmap(n / max(1, len(idx) - 1))
        color = "0.6" if log.brake[i] else c
        ax.plot(pts[:, plane[0]], pts[:, plane[1]], "-o", color=color, lw=1.2, ms=3, alpha=0.9)
    for i in range(len(log.t)):
        pin.forwardKinematics(m, d, log.q[i])
        trace.append(pin.updateFramePlacement(m, d, tip).translation.copy())
    trace = np.array(trace)
    ax.plot(trace[:, plane[0]], trace[:, plane[1]], "r-", lw=1, label="tip path")
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[plane[0]] + " [m]")
    ax.set_ylabel("xyz"[plane[1]] + " [m]")
    ax.set_title(title or f"{robot.name}: posture every {every_s:g} s (grey: brake on)")
    ax.legend()
    return _finish(plt, fig, path)


def plot_singularity_curves(theta1: np.ndarray, theta2: np.ndarray, maps: dict[str, np.ndarray],
                            path: str | os.PathLike, *, title: str = "", labels: tuple[str, str] = ("theta1",
                                                                                                   "theta2")) -> Path:
    """Fig. 9: the dynamic-singular curves (zero contours of signed measures) of several active choices on one plot.

    Args:
        theta1, theta2: the grid's axes [rad].
        maps: ``{label: signed measure of shape (len(theta1), len(theta2))}``.
        path: the PNG to write.
        title: figure title.
        labels: axis names.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 6.5), constrained_layout=True)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    handles = []
    for (label, m), c in zip(maps.items(), colors, strict=False):
        cs = ax.contour(theta1, theta2, m.T, levels=[0.0], colors=[c], linewidths=1.8)
        handles.append(plt.Line2D([], [], color=c, lw=1.8, label=label))
        del cs
    ax.set_xlabel(f"{labels[0]} [rad]")
    ax.set_ylabel(f"{labels[1]} [rad]")
    ax.set_aspect("equal")
    ax.legend(handles=handles, loc="upper right", fontsize=9)
    ax.set_title(title or "dynamic singular points: det(M_p H_p) = 0")
    ax.grid(alpha=0.3)
    return _finish(plt, fig, path)


def plot_modes(log: SimulationLog, path: str | os.PathLike, *, title: str = "") -> Path:
    """Point-to-point run: the supervisor's mode over time, the joint angles and velocities, the torque.

    Args:
        log: the run.
        path: the PNG to write.
        title: figure title.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True, constrained_layout=True)
    t = log.t
    modes = list(dict.fromkeys(log.mode.tolist()))
    code = np.array([modes.index(m) for m in log.mode])
    ax = axes[0]
    ax.step(t, code, where="post", color="k")
    ax.set_yticks(range(len(modes)), modes)
    ax.set_title("supervisor mode (grey: passive brake engaged)")
    _shade_braked(ax, log)
    ax = axes[1]
    for i, n in enumerate(log.joint_names):
        ax.plot(t, log.q[:, i], label=f"{n}{' (passive)' if n not in log.active_joints else ''}")
    ax.set_ylabel("joint angle [rad]")
    ax.legend(fontsize=8)
    _shade_braked(ax, log)
    ax = axes[2]
    for i, n in enumerate(log.joint_names):
        ax.plot(t, log.v[:, i], label=n)
    ax.set_ylabel("joint velocity [rad/s]")
    _shade_braked(ax, log)
    _torque_panel(axes[3], log)
    return _finish(plt, fig, path, title)


def plot_path_run(log: SimulationLog, path_points: np.ndarray, path: str | os.PathLike, *, title: str = "",
                  plane: tuple[int, int] = (0, 1), tip_points: np.ndarray | None = None,
                  prediction: tuple[np.ndarray, np.ndarray] | None = None, t_release: float = 0.0) -> Path:
    """Path tracking: the desired path and the tip's path, the deviation [mm], the speed along the path against
    its prediction, and the torque.

    Args:
        log: the run (its components are the path coordinates: normal offsets, then s).
        path_points: points of the desired path, shape (M, 2) in the plotted plane [m].
        path: the PNG to write.
        title: figure title.
        plane: names of the plotted axes as indices into "xyz".
        tip_points: the tip's positions, shape (N, 2) [m].
        prediction: predicted (s [m], sdot [m/s]) from the velocity-along-path integration.
        t_release: when the brakes were released [s].
    """
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    ax = axes[0, 0]
    ax.plot(path_points[:, 0], path_points[:, 1], "k:", lw=2, label="desired path")
    if tip_points is not None:
        on = ~log.brake
        ax.plot(tip_points[on, 0], tip_points[on, 1], lw=1.5, label="tip (brakes off)")
        ax.plot(tip_points[log.brake, 0], tip_points[log.brake, 1], color="0.6", lw=1.5, label="tip (braked launch)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("xyz"[plane[0]] + " [m]")
    ax.set_ylabel("xyz"[plane[1]] + " [m]")
    ax.legend(fontsize=8)
    ax.set_title("path and tip")
    rel = log.t >= t_release - 1e-12
    ax = axes[0, 1]
    nn = len(log.component_names) - 1
    for i in range(nn):
        ax.plot(log.t[rel], log.p[rel, i] * 1e3, lw=1.2, label=f"{log.component_names[i]} (normal offset)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("deviation from the path [mm]")
    ax.legend(fontsize=8)
    ax.set_title("deviation")
    ax = axes[1, 0]
    s = log.p[rel, -1]
    sdot = np.gradient(s, log.t[rel]) if rel.sum() > 2 else np.zeros_like(s)
    ax.plot(s, sdot, lw=1.5, label="simulated")
    if prediction is not None:
        ax.plot(prediction[0], prediction[1], "k--", lw=1.2, label="predicted, eq. (24)")
    ax.set_xlabel("s [m]")
    ax.set_ylabel("speed along the path [m/s]")
    ax.legend(fontsize=8)
    ax.set_title("velocity along the path")
    _torque_panel(axes[1, 1], log)
    return _finish(plt, fig, path, title)
