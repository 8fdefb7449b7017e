"""Stick drawings of an arm from a log (Fig. 8, 10, 11): the forward kinematics of the joints' frames and the tip
at the log's q, drawn in the plane of motion.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...model import Robot
from ...simulation.log import SimulationLog
from .style import ACTIVE, PASSIVE, choose_plane, finish, legend, pyplot

__all__ = ["arm_points", "draw_arm", "plot_stick_diagram", "stick_figure", "tip_positions"]


def arm_points(robot: Robot, q: np.ndarray) -> np.ndarray:
    """World positions of the joints' origins, then the tip, at configuration q [m], shape (njoints, 3)."""
    import pinocchio as pin

    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, np.asarray(q, dtype=float))
    pin.updateFramePlacements(m, d)
    return np.array([d.oMi[j].translation for j in range(1, m.njoints)] + [d.oMf[robot.frame_id()].translation])


def tip_positions(robot: Robot, log: SimulationLog) -> np.ndarray:
    """The tip's world position at every sample of the log [m], shape (N, 3)."""
    import pinocchio as pin

    m, d = robot.model, robot.model.createData()
    tip = robot.frame_id()
    out = np.empty((len(log.t), 3))
    for i, q in enumerate(log.q):
        pin.forwardKinematics(m, d, q)
        out[i] = pin.updateFramePlacement(m, d, tip).translation
    return out


def draw_arm(ax, robot: Robot, q: np.ndarray, plane: tuple[int, int], *, color="0.3", alpha: float = 1.0,
             lw: float = 1.6, label: str | None = None) -> np.ndarray:
    """Draw the arm at q as sticks between its joints (active joints blue dots, passive orange) in ``plane``.

    Returns:
        The points drawn, shape (njoints, 3) [m].
    """
    pts = arm_points(robot, q)
    a, b = plane
    ax.plot(pts[:, a], pts[:, b], "-", color=color, lw=lw, alpha=alpha, label=label, zorder=2)
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    passive = set(robot.passive_joints)
    for k, n in enumerate(names):
        ax.plot(pts[k, a], pts[k, b], "o", ms=4, color=PASSIVE if n in passive else ACTIVE, alpha=alpha, zorder=3)
    ax.plot(pts[-1, a], pts[-1, b], "s", ms=3, color=color, alpha=alpha, zorder=3)
    return pts


def instants(log: SimulationLog, count: int, t_from: float = 0.0) -> list[int]:
    """``count`` sample indices spread evenly in time from ``t_from`` to the end of the log."""
    times = np.linspace(max(t_from, float(log.t[0])), float(log.t[-1]), count)
    return sorted({int(np.argmin(np.abs(log.t - t))) for t in times})


def stick_figure(robot: Robot, log: SimulationLog, *, every_s: float = 0.05, title: str = "",
                 plane: tuple[int, int] | None = None):
    """Fig. 8: the arm drawn every ``every_s`` seconds (dark to light; grey while the brake is on), the tip path,
    and the joints (active blue, passive orange). Returns the matplotlib Figure.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 7), constrained_layout=True)
    tips = tip_positions(robot, log)
    plane = plane if plane is not None else choose_plane(tips)
    dt = log.t[1] - log.t[0] if len(log.t) > 1 else 1.0
    stride = max(1, int(round(every_s / max(dt, 1e-12))))
    idx = list(range(0, len(log.t), stride))
    cmap = plt.get_cmap("viridis")
    for n, i in enumerate(idx):
        color = "0.65" if log.brake[i] else cmap(0.85 * n / max(1, len(idx) - 1))
        draw_arm(ax, robot, log.q[i], plane, color=color, lw=1.1, alpha=0.9)
    a, b = plane
    ax.plot(tips[:, a], tips[:, b], "r-", lw=1.2, label="tip path")
    ax.plot([], [], "-", color="0.65", label="arm, passive brake on")
    ax.plot([], [], "-", color=cmap(0.0), label="arm, brake off (dark to light: time)")
    ax.plot([], [], "o", color=ACTIVE, label="active joint")
    ax.plot([], [], "o", color=PASSIVE, label="passive joint")
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xyz'[a]} [m]")
    ax.set_ylabel(f"{'xyz'[b]} [m]")
    ax.grid(alpha=0.3)
    ax.set_title(title or f"{robot.name}: posture every {every_s:g} s")
    legend(ax, loc="best")
    return fig


def plot_stick_diagram(robot: Robot, log: SimulationLog, path: str | os.PathLike, *, every_s: float = 0.05,
                       title: str = "", plane: tuple[int, int] | None = None) -> Path:
    """Write :func:`stick_figure` to ``path`` (PNG, atomically).

    Args:
        robot: the arm (its joint origins and tip are drawn).
        log: the run.
        path: the PNG to write.
        every_s: time between drawn postures [s].
        title: figure title.
        plane: world axes drawn, as indices into ``"xyz"`` (default: the plane of the tip's largest spread).
    """
    return finish(stick_figure(robot, log, every_s=every_s, title=title, plane=plane), path)
