"""Time responses of a log (Fig. 6, 7 and ``uos simulate``'s standard plot): the active components against their
reference, the passive components and joints, the error on a log scale, the torque, all on one time axis from
t = 0, with the nominal run overlaid when given, and the tip path in the plane of motion beside them.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ...model import Robot
from ...simulation.log import SimulationLog
from .arm import tip_positions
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
    unit_of,
)

__all__ = ["plot_modes", "plot_response", "prismatic_joints", "response_figure"]

_STYLES = ("-", "--", "-.", ":")


def prismatic_joints(robot: Robot | None) -> set[str]:
    """The names of the prismatic joints of ``robot`` (none without a robot)."""
    if robot is None:
        return set()
    m = robot.model
    return {m.names[j] for j in range(1, m.njoints) if "P" in m.joints[j].shortname().replace("JointModel", "")}


def _groups(names, log, prismatic) -> OrderedDict:
    """Names grouped by the unit they are drawn in, in order of first appearance."""
    out: OrderedDict = OrderedDict()
    for n in names:
        out.setdefault(unit_of(n, log, prismatic), []).append(n)
    return out


def _time_row(ax, log: SimulationLog, *, events: bool = True, labels: bool = True) -> None:
    shade_braked(ax, log, label=labels)
    if events:
        mark_events(ax, log, label=labels)
    ax.grid(alpha=0.3)


def _tip_points(log: SimulationLog, robot: Robot | None) -> np.ndarray | None:
    """The tip's positions (N, 3) [m]: by forward kinematics with a robot, else from the log's Cartesian
    components (missing axes held at 0); None when neither gives two axes.
    """
    if robot is not None:
        return tip_positions(robot, log)
    axes = [a for a in "xyz" if a in log.component_names]
    if len(axes) < 2:
        return None
    pts = np.zeros((len(log.t), 3))
    for a in axes:
        pts[:, "xyz".index(a)] = log.component(a)
    return pts


def response_figure(log: SimulationLog, *, title: str = "", nominal: SimulationLog | None = None,
                    nominal_label: str = "nominal run", robot: Robot | None = None,
                    plane: tuple[int, int] | None = None):
    """The time response of a run, one quantity and unit per axis, as a matplotlib Figure.

    Left, on one time axis from t = 0: the active components and their reference; the passive components; the
    joint angles (active blue, passive orange); |x_d - x| on a log scale (exact zeros are not drawn); the active
    joints' torques. The braked spans are shaded and the policy events (brakes, switches, stop) marked. Right: the
    tip path in its plane of motion (the plane of the tip's largest spread) [mm].

    Args:
        log: the run.
        title: the figure's title.
        nominal: a run to overlay (grey dashed), e.g. the same run without the payload.
        nominal_label: its legend entry.
        robot: the plant (its forward kinematics gives the tip path and which joints are prismatic); default: the
            tip path from the log's Cartesian components, if it has two.
        plane: the world axes of the tip path, as indices into ``"xyz"`` (default: its plane of motion).
    """
    plt = pyplot()
    prismatic = prismatic_joints(robot)
    active = list(log.active_components)
    passive_c = [n for n in log.component_names if n not in active]
    rows: list[tuple[str, object]] = [("active", (u, ns)) for u, ns in _groups(active, log, prismatic).items()]
    rows += [("passive", (u, ns)) for u, ns in _groups(passive_c, log, prismatic).items()]
    if log.q.shape[1] == len(log.joint_names):
        rows += [("joints", (u, ns)) for u, ns in _groups(log.joint_names, log, prismatic).items()]
    rows += [("error", (u, ns)) for u, ns in _groups(active, log, prismatic).items()]
    rows.append(("torque", None))
    tips = _tip_points(log, robot)
    fig = plt.figure(figsize=(13, 2.1 * len(rows) + 1.0), constrained_layout=True)
    grid = fig.add_gridspec(len(rows), 2, width_ratios=(1.9, 1.0))
    first = None
    for r, (kind, spec) in enumerate(rows):
        ax = fig.add_subplot(grid[r, 0], sharex=first)
        first = first or ax
        _time_row(ax, log, labels=r == 0)
        if kind == "torque":
            _torque_row(ax, log, nominal, nominal_label)
        else:
            _quantity_row(ax, kind, spec, log, nominal, nominal_label)
        time_axis(ax, log)
        if r < len(rows) - 1:
            ax.tick_params(labelbottom=False)
        legend(ax, loc="best", ncol=2 if r == 0 else 1)
        last = ax
    last.set_xlabel("time [s]")
    if tips is not None:
        _tip_path_panel(fig.add_subplot(grid[: min(3, len(rows)), 1]), log, tips, nominal, nominal_label, robot,
                        plane)
    if title:
        fig.suptitle(title)
    return fig


def _quantity_row(ax, kind: str, spec, log: SimulationLog, nominal, nominal_label: str) -> None:
    unit, names = spec
    t = log.t
    relative = kind != "error" and _offsets_hide_motion(_values(kind, names, log))
    for k, n in enumerate(names):
        ls = _STYLES[k % len(_STYLES)]
        # several series whose offsets would hide their motion: each drawn as its change since t = 0
        base = (lambda y: y - y[0]) if relative else (lambda y: y)
        if kind == "active":
            ax.plot(t, base(log.component(n)) * unit.scale, ls, color=ACTIVE, lw=1.8, label=f"{n} (active)")
            ref = log.x_des[:, log.active_components.index(n)]
            ax.plot(t, (ref - (log.component(n)[0] if relative else 0.0)) * unit.scale, ":", color=REFERENCE,
                    lw=1.5, label=f"{n} reference")
            _overlay(ax, nominal, nominal_label if k == 0 else None,
                     lambda lg, n=n, base=base: base(lg.component(n)) * unit.scale, n)
        elif kind == "passive":
            ax.plot(t, base(log.component(n)) * unit.scale, ls, color=PASSIVE, lw=1.6, label=f"{n} (passive)")
            _overlay(ax, nominal, nominal_label if k == 0 else None,
                     lambda lg, n=n, base=base: base(lg.component(n)) * unit.scale, n)
            if nominal is not None and n in nominal.component_names and len(nominal) == len(log):
                gap = np.abs(log.component(n) - nominal.component(n)) * unit.scale
                i = int(np.nanargmax(gap))
                ax.plot([t[i], t[i]], [base(nominal.component(n))[i] * unit.scale,
                                       base(log.component(n))[i] * unit.scale],
                        color="tab:red", lw=3, clip_on=False, solid_capstyle="butt",
                        label=f"{n} leaves the nominal run by up to {gap[i]:.3g} {unit.label}")
        elif kind == "joints":
            is_active = n in log.active_joints
            j = log.joint_names.index(n)
            ax.plot(t, base(log.q[:, j]) * unit.scale, ls, color=ACTIVE if is_active else PASSIVE, lw=1.4,
                    label=f"{n} ({'active' if is_active else 'passive'} joint)")
            _overlay(ax, nominal, nominal_label if k == 0 else None,
                     lambda lg, j=j, base=base: base(lg.q[:, j]) * unit.scale if lg.q.shape[1] > j else None, n)
        else:  # |error| on a log scale; exact zeros (and their neighbours' 1e-16) are not drawn
            i = log.active_components.index(n)
            err = np.abs(log.error[:, i]) * unit.scale
            shown = np.where(err > 0, err, np.nan)
            ax.plot(t, shown, ls, color=ACTIVE, lw=1.3, label=f"|{n}_d - {n}|")
            if nominal is not None and n in nominal.active_components:
                ne = np.abs(nominal.error[:, nominal.active_components.index(n)]) * unit.scale
                ax.plot(nominal.t, np.where(ne > 0, ne, np.nan), **NOMINAL_STYLE,
                        label=nominal_label if k == 0 else None)
            if np.isfinite(shown).any():
                ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "zero error at every sample", transform=ax.transAxes, ha="center", va="center")
    what = {"active": "active component", "passive": "passive component", "joints": "joint angle" if
            unit.kind == "angle" else "joint position", "error": "error |x_d - x|"}[kind]
    ax.set_ylabel(f"{what}{' change' if relative else ''}\n{'since t = 0 ' if relative else ''}[{unit.label}]")


def _values(kind: str, names, log: SimulationLog) -> list[np.ndarray]:
    if kind == "joints":
        return [log.q[:, log.joint_names.index(n)] for n in names]
    return [log.component(n) for n in names]


def _offsets_hide_motion(series: list[np.ndarray]) -> bool:
    """Whether several series on one axis move by less than 5 % of the axis' span (their offsets would hide the
    motion): they are then drawn as their change since t = 0.
    """
    if len(series) < 2:
        return False
    finite = [y[np.isfinite(y)] for y in series if np.isfinite(y).any()]
    if len(finite) < 2:
        return False
    motion = max(float(np.ptp(y)) for y in finite)
    span = max(float(y.max()) for y in finite) - min(float(y.min()) for y in finite)
    return motion < 0.05 * span


def _overlay(ax, nominal, label, values, name) -> None:
    if nominal is None:
        return
    try:
        y = values(nominal)
    except Exception:  # noqa: BLE001 - the nominal run lacks this quantity: nothing to overlay
        return
    if y is not None:
        ax.plot(nominal.t, y, **NOMINAL_STYLE, label=label)


def _torque_row(ax, log: SimulationLog, nominal, nominal_label: str) -> None:
    for k, n in enumerate(log.active_joints):
        ax.plot(log.t, log.tau[:, k], _STYLES[k % len(_STYLES)], color=ACTIVE, lw=1.3, label=f"tau {n}")
        if nominal is not None and nominal.tau.shape[1] > k:
            ax.plot(nominal.t, nominal.tau[:, k], **NOMINAL_STYLE, label=nominal_label if k == 0 else None)
    ax.set_ylabel("active joint torque\n[N m]")


def _tip_path_panel(ax, log, tips, nominal, nominal_label, robot, plane) -> None:
    a, b = plane if plane is not None else choose_plane(tips)
    ax.plot(tips[:, a] * 1e3, tips[:, b] * 1e3, color=ACTIVE, lw=1.6, label="tip")
    if nominal is not None:
        nt = _tip_points(nominal, robot)
        if nt is not None:
            ax.plot(nt[:, a] * 1e3, nt[:, b] * 1e3, **NOMINAL_STYLE, label=nominal_label)
    ax.plot(tips[0, a] * 1e3, tips[0, b] * 1e3, "o", color="tab:green", label="start")
    ax.plot(tips[-1, a] * 1e3, tips[-1, b] * 1e3, "s", color="tab:red", label="end")
    ax.set_xlabel(f"tip {'xyz'[a]} [mm]")
    ax.set_ylabel(f"tip {'xyz'[b]} [mm]")
    _square_window(ax, tips[:, [a, b]] * 1e3)
    ax.grid(alpha=0.3)
    ax.set_title(f"tip path in the {'xyz'[a]}-{'xyz'[b]} plane (its plane of motion)", fontsize=10)
    legend(ax, loc="best")


def _square_window(ax, pts: np.ndarray) -> None:
    """Frame the points in a square window (equal scales) around their centre, 10 % margin, no tick offset."""
    from matplotlib.ticker import ScalarFormatter

    lo, hi = np.nanmin(pts, axis=0), np.nanmax(pts, axis=0)
    half = 0.55 * max(float(np.max(hi - lo)), 1e-3)
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_aspect("equal", adjustable="box")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(ScalarFormatter(useOffset=False))


def plot_response(log: SimulationLog, path: str | os.PathLike, **kwargs) -> Path:
    """Write :func:`response_figure` (same keyword arguments: ``title``, ``nominal``, ``nominal_label``, ``robot``,
    ``plane``) to ``path`` (PNG, atomically); returns the path.

    The options of the four-panel figure it replaced are gone: ``unit_scale=`` (each axis now has its own unit,
    mm for lengths, rad for angles, chosen from the quantity) and ``xy=("x", "y")`` (now ``plane=(0, 1)``,
    world axes as indices into ``"xyz"``; default the tip's plane of motion). Passing one raises
    :class:`~underactuated_os.exceptions.InvalidArgument` with its replacement.
    """
    _refuse_old_options(kwargs)
    return finish(response_figure(log, **kwargs), path)


def _refuse_old_options(kwargs: dict) -> None:
    from ...exceptions import InvalidArgument

    if "unit_scale" in kwargs:
        raise InvalidArgument("plot_response(unit_scale=...)", kwargs["unit_scale"], "the option is gone: every axis "
                              "has its own unit (mm for lengths, rad for angles), chosen from the quantity",
                              "Drop unit_scale=.")
    if "xy" in kwargs:
        xy = kwargs["xy"]
        hint = ("Drop xy= (the tip path is drawn in its plane of motion), or pass plane=(i, j), world axes as "
                "indices into 'xyz'")
        if isinstance(xy, tuple | list) and len(xy) == 2 and all(c in ("x", "y", "z") for c in xy):
            hint += f": here plane={tuple('xyz'.index(c) for c in xy)}"
        raise InvalidArgument("plot_response(xy=...)", xy, "the option is gone: the tip path is in world axes",
                              hint + ".")


def modes_figure(log: SimulationLog, *, title: str = ""):
    """Point-to-point run: the supervisor's mode, the joint angles and velocities (active blue, passive orange) and
    the torque on one time axis from t = 0, with the braked spans and the policy events. Returns the Figure.
    """
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True, constrained_layout=True)
    t = log.t
    modes = list(dict.fromkeys(log.mode.tolist()))
    code = np.array([modes.index(m) for m in log.mode])
    for r, ax in enumerate(axes):
        _time_row(ax, log, labels=r == 0)
    axes[0].step(t, code, where="post", color="k", label="mode")
    axes[0].set_yticks(range(len(modes)), modes)
    axes[0].set_ylabel("supervisor mode")
    for row, (data, unit) in enumerate(((log.q, "joint angle\n[rad]"), (log.v, "joint velocity\n[rad/s]")), 1):
        if data.shape[1] != len(log.joint_names):
            continue
        for k, n in enumerate(log.joint_names):
            is_active = n in log.active_joints
            axes[row].plot(t, data[:, k], _STYLES[k % len(_STYLES)], color=ACTIVE if is_active else PASSIVE,
                           label=f"{n} ({'active' if is_active else 'passive'})")
        axes[row].set_ylabel(unit)
    _torque_row(axes[3], log, None, "")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        time_axis(ax, log)
        legend(ax, loc="best", ncol=2)
    if title:
        fig.suptitle(title)
    return fig


def plot_modes(log: SimulationLog, path: str | os.PathLike, *, title: str = "") -> Path:
    """Write :func:`modes_figure` to ``path`` (PNG, atomically); returns the path."""
    return finish(modes_figure(log, title=title), path)
