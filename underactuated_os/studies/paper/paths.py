r"""The paper's path-tracking experiments (Sec. V-E, Fig. 10-12) on ``arai2dof``, and the minimum initial speed on
``vertical2``.

Every run starts with the passive brake on: the active joint accelerates for ``LAUNCH_S`` until the tip reaches the
path start with ``SPEED_M_S`` along the tangent (Sec. IV-B), then the brake is released and the path-tracking law
of eq. (22)-(23) keeps the tip on the path until lambda > 1 (eq. (29)). Each entry reports the largest deviation
from the path after release, ``max_deviation_m`` (the paper's hardware: 0.29 mm for the line, 0.72 mm for the arc),
and the predicted end speed and travel time of eq. (24) beside the simulated ones.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...controllers.gains import PIDGains
from ...controllers.path_tracking import (
    PathTrackingController,
    minimum_initial_speed,
    velocity_along_path,
)
from ...model import Robot, load_robot
from ...paths import ArcPath, CompositePath, LinePath
from ...simulation import SimulationLog, simulate
from ...viz.plots import SpeedRun, plot_minimum_speed, plot_path_run
from .common import ELBOW_GUESS, LAUNCH_S, PATH_SPEED_M_S, write_html

__all__ = ["PATH_EXPERIMENTS", "path_paths", "run_path_experiment", "run_path_experiments"]

SPEED_M_S = PATH_SPEED_M_S
OFFSET_M = 0.01
"""Initial normal offset of Fig. 11 [m]."""
TRANSIENT_S = 0.5
"""Start-up transient after release of a run that starts off the path (Fig. 11): its maximum deviation is also
reported after it, ``max_deviation_after_0.5s_m`` [s]."""
ELBOW = ELBOW_GUESS
VERTICAL_ELBOW = np.array([0.84, -1.68])
PLANAR3_GUESS = np.array([-0.9, 1.4, 0.4])
"""Initial guess of the planar3 release configuration (picks the redundant arm's posture) [rad]."""


def path_paths() -> dict[str, object]:
    """The desired paths of Fig. 10-12 and of the vertical2 runs."""
    line = LinePath((0.4, 0.0), (0.4, 0.3))
    arc = ArcPath((0.0, 0.0), 0.4, 0.0, np.pi / 3)
    composite = CompositePath([
        LinePath((0.4, 0.0), (0.4, 0.1)),
        ArcPath((0.3, 0.1), 0.1, 0.0, np.pi / 2),
        LinePath((0.3, 0.2), (0.15, 0.2)),
    ])
    return {"line": line, "arc": arc, "composite": composite, "vertical_line": LinePath((0.4, 0.0), (0.4, 0.15)),
            "planar3_line": LinePath((0.5, 0.0), (0.5, 0.3)), "planar3_arc": ArcPath((0.0, 0.0), 0.5, 0.0, np.pi / 3)}


PATH_EXPERIMENTS = {
    "fig10a": ("Fig. 10(a): straight line x = 0.4 m from y0 = 0, y0' = 0.7 m/s", "line", 0.0, 0.29e-3),
    "fig10b": ("Fig. 10(b): arc r = 0.4 m about the first axis from y0 = 0, y0' = 0.7 m/s", "arc", 0.0, 0.72e-3),
    "fig11a": ("Fig. 11(a): the line, starting 10 mm off the path", "line", OFFSET_M, None),
    "fig11b": ("Fig. 11(b): the arc, starting 10 mm off the path", "arc", OFFSET_M, None),
    "fig12": ("Fig. 12: composite path, line - arc - line", "composite", 0.0, None),
}


def _travel(log: SimulationLog, tracker: PathTrackingController, t_release: float) -> tuple[float, float]:
    """Simulated (travel time from release to s = length [s], speed along the path there [m/s]), by linear
    interpolation between the two samples around the end.
    """
    length = tracker.path.length
    rel = np.flatnonzero(log.t >= t_release - 1e-12)
    s = log.p[rel, -1]
    i = np.flatnonzero(s >= length)
    if not i.size:
        return float("inf"), 0.0
    a_idx, b_idx = rel[int(i[0]) - 1], rel[int(i[0])]
    a = (length - log.p[a_idx, -1]) / (log.p[b_idx, -1] - log.p[a_idx, -1])
    tracker.coords.hint = float(log.p[a_idx, -1])
    va = tracker.coords.evaluate(log.q[a_idx], log.v[a_idx]).velocity[-1]
    vb = tracker.coords.evaluate(log.q[b_idx], log.v[b_idx]).velocity[-1]
    t = log.t[a_idx] + a * (log.t[b_idx] - log.t[a_idx])
    return float(t - t_release), float(va + a * (vb - va))


def run_path_experiment(robot: Robot, path, *, speed: float, offset: float = 0.0, q_guess=ELBOW,
                        axes: str = "xy", pole_rad_s: float = 10.0, duration: float = 6.0,
                        predict: bool = True, plant: Robot | None = None, simulate_kwargs: dict | None = None,
                        ) -> tuple[dict, SimulationLog, PathTrackingController]:
    """Launch onto ``path`` with ``speed`` [m/s] (``offset`` [m] off it), track it, and compare with eq. (24).

    ``plant`` is the simulated arm (default ``robot``, the controller's model); ``simulate_kwargs`` go to
    :func:`simulate` (the hardware-like runs' ``hardware`` and ``brakes``).
    """
    tracker = PathTrackingController(robot, path, gains=PIDGains.triple_pole(pole_rad_s), axes=axes)
    launch = tracker.plan_launch(speed, LAUNCH_S, offset=[offset] if offset else None, q_guess=q_guess)
    log = simulate(robot if plant is None else plant, tracker.supervisor(launch), launch.q_start, None, duration,
                   **(simulate_kwargs or {}))
    rel = log.t >= LAUNCH_S - 1e-12
    dev = np.abs(log.p[rel, :-1])
    t_sim, v_sim = _travel(log, tracker, LAUNCH_S)
    stops = log.events_of("stop")
    entry = {
        "max_deviation_m": float(dev.max()),
        "max_deviation_after_0.5s_m": float(dev[log.t[rel] >= LAUNCH_S + TRANSIENT_S].max()) if np.any(
            log.t[rel] >= LAUNCH_S + TRANSIENT_S) else float("nan"),
        "initial_offset_m": offset,
        "transient_s": TRANSIENT_S,
        "final_deviation_m": float(dev[-1].max()),
        "path_length_m": path.length,
        "initial_speed_m_s": speed,
        "travel_time_s": t_sim,
        "end_speed_m_s": v_sim,
        "stop": stops[-1]["reason"] if stops else "duration elapsed",
        "peak_torque_Nm": float(np.abs(log.tau).max()),
        "min_singularity_measure": float(np.nanmin(log.measure)),
    }
    prediction = None
    if predict:
        prof = velocity_along_path(tracker, speed, q_guess=launch.q_release)
        entry.update({"predicted_travel_time_s": prof.travel_time, "predicted_end_speed_m_s": prof.end_speed,
                      "predicted_reversal_s_m": prof.s_reversal})
        prediction = (prof.s, prof.sdot, prof.t)
        entry["_reversal"] = prof.s_reversal
    entry["_prediction"] = prediction
    return entry, log, tracker


def _plot(entry, log, tracker, path_points, out_png, title, plane):
    """The run's path figure: the arm along the motion, the deviation [mm] (after the start-up transient when it
    starts off the path), the speed against eq. (24), the torque.
    """
    entry.pop("_reversal", None)
    plot_path_run(log, path_points, out_png, title=title, robot=tracker.robot, prediction=entry.pop("_prediction"),
                  t_release=LAUNCH_S, plane=plane, transient_s=TRANSIENT_S if entry["initial_offset_m"] else None)


def run_path_experiments(out: Path, *, pole_rad_s: float = 10.0, progress: Callable[[str], None] = print,
                         keys: list[str] | None = None) -> dict[str, dict]:
    """Fig. 10-12 on arai2dof and the minimum-initial-speed runs on vertical2; plots and logs into ``out``."""
    entries: dict[str, dict] = {}
    paths = path_paths()
    robot = load_robot("arai2dof")
    for key, (title, which, offset, paper) in PATH_EXPERIMENTS.items():
        if keys is not None and key not in keys:
            continue
        t0 = time.perf_counter()
        path = paths[which]
        entry, log, tracker = run_path_experiment(robot, path, speed=SPEED_M_S, offset=offset,
                                                  pole_rad_s=pole_rad_s, predict=(offset == 0.0))
        _plot(entry, log, tracker, path.sample(300), out / f"{key}.png", title, (0, 1))
        log.save(out / key)
        html = write_html(robot, log, out / f"{key}.html", title=title, path_points=path.sample(300))
        entries[key] = {"title": title, **entry, "plot": f"{key}.png", "log": f"{key}.npz", "html": html,
                        "paper_max_deviation_m": paper, "paper_steady_error_m": None}
        pred = (f", predicted travel {entry['predicted_travel_time_s']:.3f} s vs {entry['travel_time_s']:.3f} s"
                if "predicted_travel_time_s" in entry else "")
        dev = (f"max deviation {entry['max_deviation_after_0.5s_m'] * 1e3:.3g} mm after the {TRANSIENT_S:g} s "
               f"start-up transient (starts {offset * 1e3:.3g} mm off the path)" if offset else
               f"max deviation {entry['max_deviation_m'] * 1e3:.3g} mm")
        progress(f"{key:<10} {dev}"
                 f"{' (paper ' + format(paper * 1e3, '.2g') + ' mm)' if paper else ''}{pred}  "
                 f"[{time.perf_counter() - t0:.2f} s]")
    for key, which in (("planar3_line", "planar3_line"), ("planar3_arc", "planar3_arc")):
        if keys is not None and key not in keys:
            continue
        t0 = time.perf_counter()
        r3 = load_robot("planar3", passive=["joint2", "joint3"])
        path = paths[which]
        shape = "line x = 0.5 m" if "line" in key else "arc r = 0.5 m"
        title = f"planar3 with two passive joints (joint2, joint3): {shape}, one motor, z-free square-system law"
        entry, log, tracker = run_path_experiment(r3, path, speed=0.5, q_guess=PLANAR3_GUESS, pole_rad_s=pole_rad_s,
                                                  predict=False, duration=4.0)
        _plot(entry, log, tracker, path.sample(300), out / f"{key}.png", title, (0, 1))
        log.save(out / key)
        html = write_html(r3, log, out / f"{key}.html", title=title, path_points=path.sample(300))
        entries[key] = {"title": title, **entry, "plot": f"{key}.png", "log": f"{key}.npz", "html": html,
                        "paper_max_deviation_m": None, "paper_steady_error_m": None}
        progress(f"{key:<10} two passive joints: max deviation {entry['max_deviation_m'] * 1e3:.3g} mm, "
                 f"{entry['stop']}  [{time.perf_counter() - t0:.2f} s]")
    if keys is None or "vertical2" in keys:
        t0 = time.perf_counter()
        entries.update(_vertical(out, paths["vertical_line"], pole_rad_s))
        e = entries["vertical2_above"]
        progress(f"{'vertical2':<10} minimum initial speed {e['predicted_minimum_speed_m_s']:.3f} m/s: at -5 % the "
                 f"motion reverses at s = {entries['vertical2_below']['max_s_m'] * 1e3:.1f} mm (predicted "
                 f"{entries['vertical2_below']['predicted_reversal_s_m'] * 1e3:.1f} mm), at +5 % it reaches the end  "
                 f"[{time.perf_counter() - t0:.2f} s]")
    return entries


def _vertical(out: Path, path, pole_rad_s: float) -> dict[str, dict]:
    robot = load_robot("vertical2")
    tracker = PathTrackingController(robot, path, axes="xz")
    q_rel = tracker.release_configuration(None, VERTICAL_ELBOW)
    vmin = minimum_initial_speed(tracker, q_guess=q_rel)
    entries, runs = {}, []
    for name, factor in (("vertical2_below", 0.95), ("vertical2_above", 1.05)):
        entry, log, tr = run_path_experiment(robot, path, speed=factor * vmin, q_guess=VERTICAL_ELBOW, axes="xz",
                                             pole_rad_s=pole_rad_s, duration=3.0)
        runs.append(SpeedRun(f"{factor:.2f} x minimum = {factor * vmin:.3f} m/s", log, LAUNCH_S,
                             entry["_prediction"], entry["_reversal"]))
        rel = log.t >= LAUNCH_S - 1e-12
        title = (f"vertical2: straight line up against gravity at {factor:.2f} x the minimum initial speed "
                 f"{vmin:.3f} m/s")
        _plot(entry, log, tr, path.sample(100), out / f"{name}.png", title, (0, 2))
        log.save(out / name)
        pts = path.sample(100)
        html = write_html(robot, log, out / f"{name}.html", title=title,
                          path_points=np.column_stack((pts[:, 0], np.zeros(len(pts)), pts[:, 1])))
        entries[name] = {"title": title, **entry, "predicted_minimum_speed_m_s": vmin, "speed_factor": factor,
                         "max_s_m": float(np.nanmax(log.p[rel, -1])), "reached_end": bool(
                             np.nanmax(log.p[rel, -1]) >= path.length), "plot": f"{name}.png", "html": html,
                         "log": f"{name}.npz", "min_speed_plot": "vertical2.png", "paper_steady_error_m": None}
    plot_minimum_speed(runs, out / "vertical2.png", path_length_m=path.length, minimum_speed_m_s=vmin,
                       title=f"vertical2: minimum initial speed {vmin:.3f} m/s (eq. (28)) for the line straight up "
                             "against gravity, 5 % below and 5 % above it")
    return entries
