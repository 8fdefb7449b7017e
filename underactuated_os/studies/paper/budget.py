r"""The paper's hardware numbers explained: hardware-like runs of Fig. 6(a), 6(b), the payload cases and Fig. 10(a),
10(b), and their error budget.

Each experiment is run with every effect of :data:`~.hardware_like.EFFECTS` alone and with all of them together,
under the assumptions of :mod:`.hardware_like` (no friction compensation: the controller is the nominal one). Two
numbers per run:

- ``measured_m``: what the arm's own encoders report, the paper's measure: for the steps the steady error of the
  active component computed from the encoder readings (max |x_d - x| over the last
  :data:`HARDWARE_STEADY_WINDOW_S` of the 3 s run), for the
  paths the largest normal deviation after release computed from them;
- ``true_m``: the same from the true joint angles (what an external instrument would see).

The brake is used by the path runs only (released from the start in the steps): its delay is an effect of
Fig. 10's budget, not of Fig. 6's. With it on, the release is commanded the brake's nominal delay
(``brake_release_anticipation_s``) before the planned path start, as an experimenter who knows the brake is slow
would; a path's deviation counts from the planned path start or from the joint coming free, whichever is first.
:func:`run_budget` runs it all; :func:`match_sentence` says what would have to be true of the hardware for an entry
to match the paper.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from ...coordinates import Cartesian
from ...model import Robot, load_robot
from ...simulation import Brakes, SimulationLog
from ...viz.figures.arm import tip_positions
from ...viz.plots import plot_path_run, plot_response
from .hardware_like import ASSUMPTIONS, EFFECTS, HardwareAssumptions
from .paths import LAUNCH_S, PATH_EXPERIMENTS, SPEED_M_S, path_paths, run_path_experiment
from .setups import EXPERIMENTS, setup_experiment

__all__ = ["BUDGET_KEYS", "FACTOR", "FAST_EFFECTS", "kind_of", "match_sentence", "paper_number_m",
           "run_budget", "run_hardware_like", "within_factor"]

BUDGET_KEYS = ("fig6a", "fig6b", "payload6a", "payload6b", "fig10a", "fig10b")
"""The experiments the paper gives hardware numbers for."""

FAST_EFFECTS: dict[str, tuple[str, ...]] = {"step": ("encoders", "friction"),
                                             "path": ("encoders", "friction", "brake_delay")}
"""The effects the fast budget runs alone (the ones that set the level; the full budget runs every effect)."""

HARDWARE_STEADY_WINDOW_S = 1.0
"""Window at the end of a hardware-like step over which its steady error is taken [s]: longer than the nominal
runs' 0.2 s, because with dry friction and quantized readings the arm does not converge but hunts in a slow
stick-slip cycle (stuck for hundreds of ms while the integral winds up): a 0.2 s window samples one stick, a 1 s
window the cycle's amplitude."""
FACTOR = 3.0
"""An entry matches when its error is within this factor of the paper's number (either way)."""
SEEDS = 3
"""Torque-noise seeds of the all-effects run: where a frictional arm stands in its stick-slip hunt in the last
second is a draw (with the first set one run stopped at 0.003 mm where the next stopped at 0.2 mm); the budget
reports the median run and the range."""
PATH_DURATION_S = 6.0
"""Longest path run [s], as the nominal runs': each stops at its path's end (lambda > 1)."""


def within_factor(error_m: float, paper_m: float, factor: float = FACTOR) -> bool:
    """Whether ``error_m`` lies within ``factor`` of ``paper_m`` either way (False for NaN)."""
    return bool(1 / factor <= error_m / paper_m <= factor)


def paper_number_m(key: str) -> float:
    """The paper's hardware number for ``key`` [m]."""
    if key in EXPERIMENTS:
        return float(EXPERIMENTS[key].paper_steady_error_m)
    return float(PATH_EXPERIMENTS[key][3])


def kind_of(key: str) -> str:
    """``"path"`` or ``"step"``."""
    return "path" if key in PATH_EXPERIMENTS else "step"


def _step_run(key: str, effects, assumptions: HardwareAssumptions, model: Robot) -> tuple[dict, SimulationLog]:
    s = setup_experiment(key, robot=model, pole_rad_s=assumptions.pole_rad_s)
    run = assumptions.effects(model, effects)
    s.plant = run.plant(s.plant)
    log = s.simulate(hardware=run.hardware, duration=assumptions.step_duration_s)
    return steady_errors(log, model, s.experiment.active), log


def steady_errors(log: SimulationLog, model: Robot, active: str) -> dict:
    """A step's steady errors over the last :data:`HARDWARE_STEADY_WINDOW_S` of ``log``: ``measured_m`` (the active
    component's error as the encoders read it, the paper's measure) and ``true_m`` (from the true joint angles) [m];
    ``active`` is ``"x"`` or ``"y"``.
    """
    window = log.t >= log.t[-1] - HARDWARE_STEADY_WINDOW_S - 1e-12
    measured = float(np.abs(log.error[window, 0]).max())
    coords = Cartesian(model, axes="xy")
    i = "xy".index(active)
    x_true = np.array([coords.value(q)[i] for q in log.q[window]])
    true = float(np.abs(log.x_des[window, 0] - x_true).max())
    return {"measured_m": measured, "true_m": true}


def _path_run(key: str, effects, assumptions: HardwareAssumptions, model: Robot) -> tuple[dict, SimulationLog, object]:
    title, which, offset, _ = PATH_EXPERIMENTS[key]
    path = path_paths()[which]
    run = assumptions.effects(model, effects)
    brakes = Brakes(engaged=True, release_at=LAUNCH_S - run.brake_release_anticipation_s,
                    release_delay=run.brake_release_delay_s,
                    engage_delay=run.brake_engage_delay_s)
    entry, log, tracker = run_path_experiment(model, path, speed=SPEED_M_S, offset=offset, predict=False,
                                              pole_rad_s=assumptions.pole_rad_s,
                                              duration=PATH_DURATION_S, plant=run.plant(model),
                                              simulate_kwargs={"hardware": run.hardware, "brakes": brakes})
    # after release: from the planned path start, or from the joint coming free if a brake that is faster than its
    # nominal delay frees it before (the release is commanded early by that nominal delay)
    free = np.flatnonzero(~log.brake)
    start = min(LAUNCH_S, float(log.t[free[0]])) if free.size else LAUNCH_S
    rel = log.t >= start - 1e-12
    measured = max(entry["max_deviation_m"], float(np.nanmax(np.abs(log.p[rel, :-1]))))
    tips = tip_positions(model, log)[rel][:, :2]
    hint = None
    true = 0.0
    for x in tips:
        p = path.from_operational(x, hint)
        hint = float(p[-1])
        if 0.0 <= hint <= path.length:
            true = max(true, float(np.abs(p[:-1]).max()))
    return {"measured_m": measured, "true_m": true}, log, tracker


def run_hardware_like(key: str, effects=EFFECTS, *, assumptions: HardwareAssumptions = ASSUMPTIONS,
                      model: Robot | None = None) -> tuple[dict, SimulationLog]:
    """One hardware-like run of ``key`` (of :data:`BUDGET_KEYS`) with ``effects`` on; returns (numbers, log).

    The numbers: ``measured_m`` (from the encoders) and ``true_m`` (from the true state), see the module doc.
    """
    model = load_robot("arai2dof") if model is None else model
    if kind_of(key) == "step":
        return _step_run(key, effects, assumptions, model)
    numbers, log, _ = _path_run(key, effects, assumptions, model)
    return numbers, log


def _dominant(budget: Mapping[str, dict]) -> str:
    return max(budget, key=lambda e: budget[e]["measured_m"])


def match_sentence(key: str, entry: dict, assumptions: HardwareAssumptions = ASSUMPTIONS) -> str:
    """What would have to be true of the hardware for ``entry`` (of :func:`run_budget`) to match the paper: the
    effect that sets the level, and the level it would need if the error scaled in proportion to it (for a step
    whose level friction sets with a Stribeck drop, the hunting's dependence on the drop instead: it scales with no
    one level).

    The proportional guess scales the effect's level so that its run alone would give the paper's number; it is
    offered only when that moves the all-effects error toward the paper's too (the effect alone and all effects
    together on the same side of it). Otherwise (e.g. all effects below the paper's, the effect alone above it: a
    finer encoder would lower both) the sentence says that no proportional guess applies.
    """
    paper, ours = entry["paper_m"], entry["all"]["measured_m"]
    dom = _dominant(entry["budget"])
    alone = entry["budget"][dom]["measured_m"]
    head = f"{ours * 1e3:.3g} mm against the paper's {paper * 1e3:.3g} mm (x {ours / paper:.2g}); "
    a = assumptions
    drop = a.active_static_N_m - a.active_coulomb_N_m
    if dom == "friction" and kind_of(key) == "step" and a.active_stribeck_rad_s > 0 and drop > 0:
        return (head + f"the level is set by friction ({alone * 1e3:.3g} mm alone): the integral loop hunts in a "
                "stick-slip cycle, slower than the 1 s window, on joint 1's drop from its breakaway to its sliding "
                f"level ({a.active_static_N_m:g} - {a.active_coulomb_N_m:g} = {drop:.3g} N m over a Stribeck "
                f"velocity of {a.active_stribeck_rad_s * 1e3:g} mrad/s), so the error is where the hunt stands in "
                "that window: it scales with no one level, and it changes with the run's length (`uos reproduce "
                "--budget sweep` measures the breakaway, the sliding level, the Stribeck velocity and the run's "
                "length with every effect on).")
    if not alone > 0 or (alone > paper) != (ours > paper):
        side = "below" if ours < paper else "above"
        return (head + f"the largest effect alone is {dom.replace('_', ' ')} ({alone * 1e3:.3g} mm alone), "
                f"{'above' if alone > paper else 'at or below'} the paper's while all effects together are {side} "
                f"it: scaling {dom.replace('_', ' ')} in proportion would move the all-effects error away from the "
                "paper's, so no proportional guess applies (`uos reproduce --budget sweep` measures each assumption "
                "with every effect on).")
    factor = paper / alone
    if dom == "encoders":
        need = (f"joint 2's encoder would need about {a.joint2_encoder_counts_per_rev / factor:.3g} counts/rev "
                f"(we assume {a.joint2_encoder_counts_per_rev}; the error scales with the resolution)")
    elif dom == "friction":
        need = (f"joint 1's sliding (Coulomb) friction would be about {a.active_coulomb_N_m * factor:.3g} N m (we "
                f"assume {a.active_coulomb_N_m:g})")
    elif dom == "brake_delay":
        need = (f"the brake's release delay would be about {a.brake_release_delay_s * factor * 1e3:.3g} ms (we "
                f"assume {a.brake_release_delay_s * 1e3:g} ms; taking it as proportional)")
    elif dom == "torque_noise":
        need = (f"the torque noise would be about {a.torque_noise_std_N_m * factor:.3g} N m (we assume "
                f"{a.torque_noise_std_N_m:g})")
    else:
        need = f"the torque lag would be about {a.torque_time_constant_s * factor * 1e3:.3g} ms"
    return (head + "the level is set "
            f"by {dom.replace('_', ' ')} ({alone * 1e3:.3g} mm alone); to match, if the error scaled in proportion to "
            f"that effect alone, {need} (a first guess: `uos reproduce --budget sweep` measures it with every effect "
            "on).")


def run_budget(out: str | Path | None = None, *, keys=BUDGET_KEYS, full: bool = False,
               assumptions: HardwareAssumptions = ASSUMPTIONS, nominal_logs: Mapping[str, SimulationLog] | None = None,
               seeds: int = SEEDS, progress: Callable[[str], None] = print) -> dict:
    """The hardware-like runs and their error budget; with ``out``, their figures (hardware-like run over the nominal
    one, ``<key>_hardware.png``) and the budget's bar chart (``hardware_budget.png``).

    Args:
        out: directory for the figures (None: none).
        keys: experiments of :data:`BUDGET_KEYS`.
        full: every effect alone (else :data:`FAST_EFFECTS`, the effects that set the level; all together either
            way).
        assumptions: the assumed hardware.
        nominal_logs: the nominal runs by key, for the overlays (the missing ones are run here).
        seeds: the all-effects run of a step is repeated with this many torque-noise seeds; its numbers are the run
            of median measured error's (with the range beside them). A path's runs once (its largest deviation is
            met in motion, not drawn at rest).

    Returns:
        ``{"assumptions", "friction_compensation", "full_budget", "experiments": {key: {"paper_m", "metric",
        "all": {"measured_m", "true_m"}, "budget": {effect: {...}}, "ratio_to_paper", "dominant_effect",
        "match", "plot"}}, "budget_plot", "wall_time_s"}``.
    """
    t_all = time.perf_counter()
    model = load_robot("arai2dof")
    out = None if out is None else Path(out)
    result: dict = {"assumptions": assumptions.to_json(), "friction_compensation": None, "full_budget": bool(full),
                    "note": "no friction compensation (the paper reports none): the nominal controller on the "
                            "hardware-like plant", "experiments": {}}
    for key in keys:
        t0 = time.perf_counter()
        kind = kind_of(key)
        effects = [e for e in (EFFECTS if full else FAST_EFFECTS[kind]) if kind == "path" or e != "brake_delay"]
        n_seeds = seeds if kind == "step" else 1  # a path's largest deviation is met in motion, not a draw at rest
        runs = [run_hardware_like(key, EFFECTS, model=model,
                                  assumptions=dataclasses.replace(assumptions, seed=assumptions.seed + k))
                for k in range(n_seeds)]
        measured = [r[0]["measured_m"] for r in runs]
        true = [r[0]["true_m"] for r in runs]
        all_numbers, log = runs[int(np.argsort(measured, kind="stable")[len(runs) // 2])]
        all_numbers = {**all_numbers, "seeds": n_seeds, "measured_range_m": [min(measured), max(measured)],
                       "true_range_m": [min(true), max(true)]}
        budget = {e: run_hardware_like(key, (e,), assumptions=assumptions, model=model)[0] for e in effects}
        entry = {"paper_m": paper_number_m(key),
                 "metric": "steady error" if kind == "step" else "max deviation after release",
                 "all": all_numbers, "budget": budget,
                 "not_in_budget": [e for e in EFFECTS if e not in budget],
                 "ratio_to_paper": all_numbers["measured_m"] / paper_number_m(key)}
        entry["dominant_effect"] = _dominant(budget)
        entry["match"] = match_sentence(key, entry, assumptions)
        entry["within_factor_3"] = within_factor(all_numbers["measured_m"], paper_number_m(key))
        if out is not None:
            entry["plot"] = _plot(out, key, log, model, (nominal_logs or {}).get(key))
        result["experiments"][key] = entry
        progress(f"{key:<10} hardware-like: {all_numbers['measured_m'] * 1e3:.3g} mm measured, "
                 f"{all_numbers['true_m'] * 1e3:.3g} mm true (paper {entry['paper_m'] * 1e3:.3g} mm); set by "
                 f"{entry['dominant_effect']}  [{time.perf_counter() - t0:.2f} s]")
    if out is not None and result["experiments"]:
        from .budget_figure import plot_budget

        result["budget_plot"] = plot_budget(result, out / "hardware_budget.png").name
    result["wall_time_s"] = time.perf_counter() - t_all
    return result


def _plot(out: Path, key: str, log: SimulationLog, model: Robot, nominal: SimulationLog | None) -> str:
    name = f"{key}_hardware.png"
    label = "nominal run (ideal hardware)"
    if kind_of(key) == "step":
        if nominal is None:
            nominal = run_hardware_like(key, (), model=model)[1]
        exp = EXPERIMENTS[key]
        plot_response(log, out / name, title=f"{exp.title}: hardware-like run (encoders, friction, torque noise "
                      "and lag; no friction compensation)", robot=setup_experiment(key, robot=model).plant,
                      nominal=nominal, nominal_label=label)
    else:
        title, which, _, _ = PATH_EXPERIMENTS[key]
        path = path_paths()[which]
        if nominal is None:
            nominal = run_hardware_like(key, (), model=model)[1]
        plot_path_run(log, path.sample(300), out / name, title=f"{title}: hardware-like run (encoders, friction, "
                      "brake delay, torque noise and lag)", robot=model, t_release=LAUNCH_S, plane=(0, 1),
                      nominal=nominal, nominal_label=label)
    return name
