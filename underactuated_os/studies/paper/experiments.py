r"""The paper's experiments (Sec. V-B, Fig. 6-8 and the modeling-error test) reproduced on the bundled ``arai2dof``.

Each experiment is a closed-loop simulation; :func:`reproduce` runs them all, writes a PNG plot, the log
(``.npz`` + ``.csv``) of each, and ``summary.json`` / ``summary.md`` with our numbers beside the paper's hardware
numbers. The paper does not give its pole: we place the triple pole of every active component at
``POLE_RAD_S`` (10 rad/s: a 5 cm step settles in about 1 s with a peak torque of about 30 N m).

Metrics (the active components' error e = x_d - x):

- ``steady_error_m``: max |e| over the last ``STEADY_WINDOW_S`` seconds of the run;
- ``max_error_m``: for steps, max |e| after the settling time; for trajectories, max |e| over the released phase;
- ``settling_time_s``: time after the step (after the ramp's last corner, after release) from which |e| stays
  below 2 % of the step (trajectories: below 0.5 mm);
- ``peak_torque_Nm``: max |tau| over the run.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...controllers import PIDGains
from ...coordinates import Cartesian
from ...io import atomic_write_text, remove_stale_temporaries
from ...kinematics import inverse_kinematics
from ...model import Robot, load_robot
from ...simulation import SimulationLog, simulate
from ...viz.plots import plot_response, plot_stick_diagram
from .common import CONTROL_DT_S, ELBOW_GUESS, PAYLOAD_KG, POLE_RAD_S, START_XY_M, write_html
from .setups import EXPERIMENTS, RAMP_RISE_S, Experiment, ExperimentSetup, setup_experiment

__all__ = [
    "EXPERIMENTS",
    "POLE_RAD_S",
    "ExperimentSetup",
    "all_keys",
    "reproduce",
    "run_experiment",
    "setup_experiment",
]

STEADY_WINDOW_S = 0.2
"""Window at the end of a run over which the steady error is taken [s]."""


def _metrics(log: SimulationLog, exp: Experiment, t_start: float, band_m: float, t_settle_from: float) -> dict:
    released = log.t >= t_start - 1e-12
    after = log.t >= t_settle_from - 1e-12
    e = np.abs(log.error[:, 0])
    t = log.t
    steady = float(e[t >= t[-1] - STEADY_WINDOW_S - 1e-12].max())
    outside = np.flatnonzero(after & (e > band_m))
    settle_idx = outside[-1] + 1 if outside.size else int(np.argmax(after))
    settle_idx = min(settle_idx, len(t) - 1)
    settling = float(t[settle_idx] - t_settle_from)
    if exp.kind == "step":
        max_err = float(e[settle_idx:].max())
    else:
        max_err = float(e[released].max())
    return {
        "steady_error_m": steady,
        "max_error_m": max_err,
        "settling_time_s": settling,
        "settling_band_m": band_m,
        "settling_measured_from_s": t_settle_from,
        "peak_torque_Nm": float(np.abs(log.tau).max()),
        "min_singularity_measure": float(np.nanmin(log.measure)),
    }


def run_experiment(
    key: str, *, pole_rad_s: float = POLE_RAD_S, robot: Robot | None = None
) -> tuple[dict, SimulationLog, Robot]:
    """Run one experiment of :data:`EXPERIMENTS`; return (metrics, log, plant)."""
    s = setup_experiment(key, pole_rad_s=pole_rad_s, robot=robot)
    exp = s.experiment
    log = s.simulate()
    log.meta.update({"experiment": key, "title": exp.title, "pole_rad_s": pole_rad_s})
    t_settle_from = 2 * RAMP_RISE_S if exp.kind == "ramp" else s.t_start_s
    return _metrics(log, exp, s.t_start_s, s.band_m, t_settle_from), log, s.plant


def _plot_experiment(exp: Experiment, log: SimulationLog, plant: Robot, out: Path,
                     nominal: SimulationLog | None) -> None:
    """The experiment's figure: Fig. 8's stick diagram (and its time response), else the time response, with the
    nominal run overlaid on a payload run.
    """
    if exp.kind == "launch":
        plot_stick_diagram(plant, log, out / f"{exp.key}.png", every_s=0.05,
                           title=f"{exp.title}\n(posture every 50 ms, dark to light; grey: brake on)")
        plot_response(log, out / f"{exp.key}_response.png", title=exp.title, robot=plant)
    else:
        plot_response(log, out / f"{exp.key}.png", title=exp.title, robot=plant, nominal=nominal,
                      nominal_label="nominal run (no payload)")


def all_keys() -> list[str]:
    """Every experiment key that ``reproduce(keys=...)`` and ``uos reproduce --only`` accept."""
    from .paths import PATH_EXPERIMENTS

    return [*EXPERIMENTS, "fig9", "p2p", *PATH_EXPERIMENTS, "planar3_line", "planar3_arc", "vertical2",
            "hardware_like"]


FIG9_GRID = 200
"""Points per axis of the Fig. 9 singularity map."""
P2P_TARGETS_M = ((0.2, 0.35), (0.4, 0.0))
"""Point-to-point targets of the tip (Sec. II-C): out and back [m]."""


def fig9_singularity_map(out: Path, model: Robot) -> dict:
    """Fig. 9: the dynamic-singular curves for y active and for x active, on one plot."""
    from ...singularity import singularity_map
    from ...viz.plots import plot_singularity_curves

    coords = Cartesian(model, axes="xy")
    th = np.linspace(-np.pi, np.pi, FIG9_GRID)
    grid = {"joint1": th, "joint2": th}
    t0 = time.perf_counter()
    maps = {f"{a} active": singularity_map(model, coords, [a], grid, signed=True) for a in ("y", "x")}
    elapsed = time.perf_counter() - t0
    plot_singularity_curves(th, th, maps, out / "fig9.png",
                            title="Fig. 9: dynamic singular points of arai2dof (y active vs x active)")
    both = {k: (np.diff(np.sign(m), axis=0) != 0) for k, m in maps.items()}
    overlap = float(np.mean(both["y active"] & both["x active"]) / max(np.mean(both["y active"]), 1e-300))
    return {"title": "Fig. 9: dynamic singular points, y active vs x active", "plot": "fig9.png",
            "grid": f"{FIG9_GRID} x {FIG9_GRID} over (theta1, theta2) in [-pi, pi]^2",
            "map_time_s": elapsed, "shared_fraction_of_singular_cells": overlap, "paper_steady_error_m": None}


def point_to_point(out: Path, model: Robot) -> tuple[dict, SimulationLog]:
    """Sec. II-C: point-to-point positioning out to (0.2, 0.35) m and back with one motor and the brake."""
    from ...controllers.point_to_point import PointToPointSupervisor
    from ...coordinates import Polar
    from ...simulation import Brakes
    from ...viz.plots import plot_modes

    coords = Cartesian(model, axes="xy")
    q0 = inverse_kinematics(coords, START_XY_M, ELBOW_GUESS)
    sup = PointToPointSupervisor(model, P2P_TARGETS_M, operational_coords=Polar(model), active=["r"],
                                 gains=PIDGains.triple_pole(POLE_RAD_S))
    log = simulate(model, sup, q0, None, 8.0, CONTROL_DT_S,
                   brakes=Brakes(engaged=True, release_delay=0.02, engage_delay=0.02))
    plot_modes(log, out / "p2p.png", title="Sec. II-C: point-to-point (0.4, 0) -> (0.2, 0.35) -> (0.4, 0) m")
    log.save(out / "p2p")
    html = write_html(model, log, out / "p2p.html", title="Sec. II-C: point-to-point positioning")
    tip = coords.value(log.q[-1])
    mid = int(np.argmin(np.abs(log.t - 3.5)))
    entry = {
        "title": "Sec. II-C: point-to-point out to (0.2, 0.35) m and back, one motor, brake on joint 2",
        "plot": "p2p.png", "log": "p2p.npz", "html": html,
        "final_tip_error_m": float(np.linalg.norm(tip - np.asarray(P2P_TARGETS_M[-1]))),
        "first_target_tip_error_m": float(np.linalg.norm(coords.value(log.q[mid]) - np.asarray(P2P_TARGETS_M[0]))),
        "final_max_speed_rad_s": float(np.abs(log.v[-1]).max()),
        "modes": list(dict.fromkeys(log.mode.tolist())),
        "peak_torque_Nm": float(np.abs(log.tau).max()),
        "paper_steady_error_m": None,
    }
    return entry, log


def _fmt_mm(x: float | None) -> str:
    return "-" if x is None else f"{x * 1e3:.3g} mm"


def reproduce(out: str | os.PathLike, *, pole_rad_s: float = POLE_RAD_S, progress: Callable[[str], None] = print,
              keys: list[str] | None = None, budget: str = "fast") -> dict:
    """Run the experiments, write their plots, logs and ``summary.json`` / ``summary.md`` into ``out``.

    The temporaries that killed runs left in ``out`` are removed first
    (:func:`~underactuated_os.io.remove_stale_temporaries`).

    ``budget`` is the hardware-like runs' error budget (key ``"hardware_like"``, :mod:`.budget`): ``"fast"`` (the
    effects that set the level alone, and all together), ``"full"`` (every effect alone), ``"sweep"`` (full, and
    the sensitivity sweeps of :mod:`.sensitivity`: about 20 min on 2 cores) or ``"off"``; it is written to
    ``summary.json``'s ``"hardware_like"`` and a table of ``summary.md``.

    Returns:
        The summary as a dict.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out)
    model = load_robot("arai2dof")
    summary: dict = {
        "robot": "arai2dof",
        "pole_rad_s": pole_rad_s,
        "gains": {"kp": 3 * pole_rad_s**2, "kv": 3 * pole_rad_s, "ki": pole_rad_s**3},
        "control_dt_s": CONTROL_DT_S,
        "pole_note": "the paper gives no pole: triple pole at -pole_rad_s for every active component",
        "experiments": {},
    }
    t_all = time.perf_counter()
    logs: dict[str, SimulationLog] = {}
    for key in [k for k in (keys or list(EXPERIMENTS)) if k in EXPERIMENTS]:
        exp = EXPERIMENTS[key]
        t0 = time.perf_counter()
        metrics, log, plant = run_experiment(key, pole_rad_s=pole_rad_s, robot=model)
        plot = f"{key}.png"
        nominal = None
        if exp.payload:
            nominal = logs.get(key.replace("payload", "fig"))
            if nominal is None:  # the nominal run was not asked for: run it for the overlay and the comparison
                nominal = run_experiment(key.replace("payload", "fig"), pole_rad_s=pole_rad_s, robot=model)[1]
            if len(nominal) == len(log):
                passive_rows = [i for i, n in enumerate(log.component_names) if n != exp.active]
                metrics["passive_deviation_from_nominal_m"] = float(
                    np.abs(log.p[:, passive_rows] - nominal.p[:, passive_rows]).max())
        _plot_experiment(exp, log, plant, out, nominal)
        log.save(out / key)
        html = write_html(plant, log, out / f"{key}.html", title=exp.title)
        logs[key] = log
        entry = {
            "title": exp.title,
            "active": exp.active,
            **metrics,
            "plot": plot,
            "html": html,
            "log": f"{key}.npz",
            "paper_steady_error_m": exp.paper_steady_error_m,
            "payload_kg": PAYLOAD_KG if exp.payload else 0.0,
        }
        summary["experiments"][key] = entry
        progress(
            f"{key:<10} {exp.active} active: steady error {_fmt_mm(metrics['steady_error_m'])} "
            f"(paper {_fmt_mm(exp.paper_steady_error_m)}), settling {metrics['settling_time_s']:.3f} s, "
            f"peak torque {metrics['peak_torque_Nm']:.1f} N m  [{time.perf_counter() - t0:.2f} s]"
        )
    if keys is None or "fig9" in keys:
        t0 = time.perf_counter()
        entry = fig9_singularity_map(out, model)
        summary["experiments"]["fig9"] = entry
        progress(f"{'fig9':<10} singular curves of y and x active on a {FIG9_GRID}^2 grid in "
                 f"{entry['map_time_s']:.3f} s; they share {entry['shared_fraction_of_singular_cells']:.1%} of "
                 f"their cells  [{time.perf_counter() - t0:.2f} s]")
    if keys is None or "p2p" in keys:
        t0 = time.perf_counter()
        entry, _ = point_to_point(out, model)
        summary["experiments"]["p2p"] = entry
        progress(f"{'p2p':<10} out and back: final tip error {_fmt_mm(entry['final_tip_error_m'])}, at the first "
                 f"target {_fmt_mm(entry['first_target_tip_error_m'])}, final speed "
                 f"{entry['final_max_speed_rad_s']:.1e} rad/s  [{time.perf_counter() - t0:.2f} s]")
    from .paths import PATH_EXPERIMENTS, run_path_experiments

    path_keys = None if keys is None else [k for k in keys if k in PATH_EXPERIMENTS or k in (
        "vertical2", "planar3_line", "planar3_arc")]
    if path_keys is None or path_keys:
        summary["experiments"].update(run_path_experiments(out, pole_rad_s=pole_rad_s, progress=progress,
                                                           keys=path_keys))
    if budget != "off" and (keys is None or "hardware_like" in keys):
        from .budget_report import budget_progress_line, run_main_job_budget

        t0 = time.perf_counter()
        summary["hardware_like"] = run_main_job_budget(out, full=budget in ("full", "sweep"), nominal_logs=logs,
                                                       sensitivity=budget == "sweep")
        progress(f"{budget_progress_line(summary['hardware_like'])}  [{time.perf_counter() - t0:.2f} s]")
    summary["wall_time_s"] = time.perf_counter() - t_all
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write_text(out / "summary.md", _markdown(summary))
    return summary


def _links(e: dict) -> str:
    out = f"[{e['plot']}]({e['plot']})"
    if e.get("html"):
        out += f", [3-D playback]({e['html']})"
    return out


def travel_time_text(t_s: float) -> str:
    """A travel time for the tables: "did not arrive" for a run that never reaches the path's end (inf)."""
    return f"{t_s:.4g} s" if np.isfinite(t_s) else "did not arrive"


def _end_speed_md(v_m_s: float, t_s: float | None) -> str:
    return f"{v_m_s:.4g} m/s" if t_s is None or np.isfinite(t_s) else "-"


def max_deviation_text(v: dict) -> str:
    """The largest deviation after release; for a run that starts off the path (Fig. 11), after its start-up
    transient, with the starting offset beside it.
    """
    offset = v.get("initial_offset_m") or 0.0
    after = v.get("max_deviation_after_0.5s_m")
    if offset and after is not None and np.isfinite(after):
        return (f"{after * 1e3:.3g} mm after the {v.get('transient_s', 0.5):g} s start-up transient "
                f"(starts {offset * 1e3:.3g} mm off the path)")
    return f"{v['max_deviation_m'] * 1e3:.3g} mm"


def _extras_markdown(summary: dict) -> list[str]:
    e = summary["experiments"]
    lines = []
    if "fig9" in e:
        f = e["fig9"]
        lines += [f"**Fig. 9** ([fig9.png](fig9.png)): the dynamic-singular curves det(M_p H_p) = 0 for y active and "
                  f"for x active on a grid of {f['grid']}, computed in {f['map_time_s']:.3f} s. They do not coincide: "
                  "only "
                  f"{f['shared_fraction_of_singular_cells']:.1%} of the singular grid cells of y active are also "
                  "singular for x active, so where one component is not controllable the other is (Sec. V-C).", ""]
    paths = {k: v for k, v in e.items() if "max_deviation_m" in v}
    if paths:
        lines += ["## Path tracking (Sec. IV, V-E)", "",
                  "Launched with the brake on to the path start at the given speed, then released; the run stops "
                  "when lambda > 1 (eq. (29)). Predicted = integration of eq. (24) on the model.", "",
                  "| entry | experiment | max deviation (ours) | paper (hardware) | final deviation | travel time "
                  "(sim / predicted) | end speed (sim / predicted) | plot |", "|---|---|---|---|---|---|---|---|"]
        for k, v in paths.items():
            pt = v.get("predicted_travel_time_s")
            pe = v.get("predicted_end_speed_m_s")
            lines.append(
                f"| `{k}` | {v['title']} | {max_deviation_text(v)} "
                f"| {_fmt_mm(v.get('paper_max_deviation_m'))} "
                f"| {v['final_deviation_m'] * 1e3:.3g} mm | {travel_time_text(v['travel_time_s'])} / "
                f"{'-' if pt is None else travel_time_text(pt)} | "
                f"{_end_speed_md(v['end_speed_m_s'], v['travel_time_s'])} / "
                f"{'-' if pe is None else _end_speed_md(pe, pt)} | {_links(v)} |")
        if "vertical2_above" in e:
            lo, hi = e["vertical2_below"], e["vertical2_above"]
            lines += ["", f"**Minimum initial speed** (eq. (28)) on `vertical2`, a line straight up against gravity: "
                          f"{hi['predicted_minimum_speed_m_s']:.4g} m/s. At 5 % below it the motion reverses at "
                          f"s = {lo['max_s_m'] * 1e3:.4g} mm (predicted {lo['predicted_reversal_s_m'] * 1e3:.4g} mm) "
                          f"and the run stops ({lo['stop']}); at 5 % above it the tip reaches the end "
                          f"({hi['stop']})."
                          + (f" Both runs in one figure: [{hi['min_speed_plot']}]({hi['min_speed_plot']})."
                             if hi.get("min_speed_plot") else "")]
        lines.append("")
    if "p2p" in e:
        p = e["p2p"]
        lines += [f"**Point-to-point** ([p2p.png](p2p.png)): out to (0.2, 0.35) m and back to (0.4, 0) m with one "
                  f"motor, through the modes {', '.join(p['modes'])}; tip error at the first target "
                  f"{p['first_target_tip_error_m'] * 1e3:.3g} mm, final tip error "
                  f"{p['final_tip_error_m'] * 1e3:.3g} mm, final joint speeds below "
                  f"{p['final_max_speed_rad_s']:.1e} rad/s.", ""]
    return lines


def _budget_markdown(summary: dict) -> list[str]:
    if "hardware_like" not in summary:
        return []
    from .budget_report import budget_markdown

    return budget_markdown(summary["hardware_like"])


def _markdown(summary: dict) -> str:
    lines = [
        "# Arai, Tanie & Tachi (1993): reproduction on `arai2dof` (with `planar3` and `vertical2` runs)",
        "",
        f"Simulated with a {summary['control_dt_s'] * 1e3:g} ms sampling interval, RK4 at a quarter of it, and the "
        f"triple pole at -{summary['pole_rad_s']:g} rad/s (Kp = {summary['gains']['kp']:g} 1/s^2, "
        f"Kv = {summary['gains']['kv']:g} 1/s, Ki = {summary['gains']['ki']:g} 1/s^3). The paper gives no pole.",
        "",
        "| entry | experiment | steady error (ours) | paper (hardware) | max error | settling time | peak torque "
        "| plot |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, e in summary["experiments"].items():
        if "steady_error_m" not in e:
            continue
        lines.append(
            f"| `{key}` | {e['title']} | {e['steady_error_m'] * 1e3:.3g} mm | {_fmt_mm(e['paper_steady_error_m'])} | "
            f"{e['max_error_m'] * 1e3:.3g} mm | {e['settling_time_s']:.3f} s | {e['peak_torque_Nm']:.1f} N m | "
            f"{_links(e)} |"
        )
    lines += [
        "",
        "Our simulation has an exact model, exact sensors and no friction uncertainty, so the error of the nominal "
        "runs decays exponentially (as the triple pole dictates) to far below the hardware's; the paper's numbers "
        "include encoder resolution, friction and model error. The `payload` runs show what an unmodeled 0.5 kg "
        "tip weight does to the same "
        "controller: the integral action still removes the active component's error, and the passive component "
        "absorbs the modeling error (it leaves the nominal run's course by "
        + ", ".join(f"{e['passive_deviation_from_nominal_m'] * 1e3:.3g} mm in `{k}`"
                    for k, e in summary["experiments"].items() if "passive_deviation_from_nominal_m" in e)
        + ").",
        "",
        *_extras_markdown(summary),
        *_budget_markdown(summary),
        "Definitions: steady error = max |x_d - x| over the last "
        f"{STEADY_WINDOW_S:g} s; max error = max |x_d - x| after settling (steps) or after release (trajectories); "
        "settling time = from the step (the ramp's last corner, the release) until |x_d - x| stays within the band "
        "(2 % of the step, 0.5 mm for trajectories; 0 when it never leaves the band, as after Fig. 8's braked "
        "launch). Fig. 8's time responses: [fig8_response.png](fig8_response.png).",
        "",
    ]
    return "\n".join(lines)
