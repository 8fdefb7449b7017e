r"""What would have to be true of the hardware for each hardware-like entry to match the paper, as numbers.

For every entry of :data:`~.budget.BUDGET_KEYS`, each assumption that sets its level (:data:`SWEEPS`: joint 1's
sliding and breakaway friction and its Stribeck velocity, joint 2's encoder resolution, a step's run length, the
brake's true release delay (against the fixed anticipation of its nominal one), the pole the paper does not give,
and the velocity estimate, which the paper does not give either: a low-pass on the differences or an observer, by
their time constant, 0 being the plain difference) is swept over its plausible range with every other assumption
at :data:`~.hardware_like.ASSUMPTIONS`, all effects on: one-dimensional slices through that set, not a map of
where the assumptions could lie together.
Each sweep gives the measured error at each sampled value and the range of the assumption for which the entry lands
within a factor 3 of the paper's number (:func:`factor_band`, interpolated log-log between samples; linear in
the value for an axis that starts at 0, :attr:`Sweep.log_scale`).

Where the measured error is a draw (a frictional arm stops at a random point of joint 2's encoder cell, set by the
torque noise's seed), a step's error at each sampled value is the median over :data:`SWEEP_SEEDS` seeds, and at the
nominal assumptions its distribution over :data:`DISTRIBUTION_SEEDS` seeds is reported (:func:`seed_distribution`):
the paper's single measurement is compared with that distribution (where it falls in it), not with one run.

The named assumption sets of :data:`~.hardware_like.ASSUMPTION_SETS` (the first set, each feature added later
alone, both) run too, for :func:`sets_markdown`'s table of which feature moves which entry.

:func:`run_sensitivity` runs it all, in one process per CPU (``uos reproduce --budget sweep``: about 20 min on 2
cores, not the default job).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...exceptions import UnderactuatedError
from ...model import Robot, load_robot
from .budget import BUDGET_KEYS, FACTOR, kind_of, paper_number_m, run_hardware_like, within_factor
from .hardware_like import ASSUMPTION_SETS, ASSUMPTIONS, EFFECTS, HardwareAssumptions

__all__ = ["DISTRIBUTION_SEEDS", "FACTOR", "SET_SEEDS", "SWEEPS", "SWEEP_SEEDS", "VELOCITY_FIELDS", "Sweep",
           "factor_band", "measure_runs", "run_sensitivity", "seed_distribution", "sensitivity_sentence",
           "sets_markdown", "with_value"]

SWEEP_SEEDS = 3
"""Torque-noise seeds per sampled value of a step's sweep (their median is the sample)."""
DISTRIBUTION_SEEDS = 12
"""Torque-noise seeds of a step's error distribution at the nominal assumptions."""
WIDE_DRAW = 10.0
"""A seed distribution whose max / min exceeds this is called wide in the report (its sweeps' bands are noise)."""


@dataclass(frozen=True)
class Sweep:
    """One assumption's sweep.

    Attributes:
        field: the :class:`~.hardware_like.HardwareAssumptions` field.
        label: what it is, for the report.
        unit: the unit shown [after ``scale``].
        scale: shown value = field value x scale (1e3 for a delay in ms).
        values: the sampled values of the field, ascending (its plausible range; the nominal value among them).
        kinds: the entry kinds it is swept for (``"step"``, ``"path"``).
        log_scale: whether the values are interpolated (and plotted) on a log scale; False for an axis whose
            samples start at 0 (the velocity estimate's time constant, 0 being the plain difference).
    """

    field: str
    label: str
    unit: str
    scale: float
    values: tuple[float, ...]
    kinds: tuple[str, ...] = ("step", "path")
    log_scale: bool = True


VELOCITY_FIELDS = {"velocity_filter_time_constant_s": "filtered", "velocity_observer_time_constant_s": "observer"}
"""The velocity estimate's sweep fields and the estimate each selects when its value is > 0 (0: the difference)."""
SWEEPS: tuple[Sweep, ...] = (
    Sweep("active_coulomb_N_m", "joint 1's sliding (Coulomb) friction, its breakaway kept", "N m", 1.0,
          (0.1, 0.3, 0.4, 0.5, 0.6, 1.0)),
    Sweep("active_static_N_m", "joint 1's breakaway friction", "N m", 1.0, (0.6, 0.8, 1.0, 1.2, 1.5), ("step",)),
    Sweep("active_stribeck_rad_s", "joint 1's Stribeck velocity", "mrad/s", 1e3,
          (0.001, 0.002, 0.003, 0.005, 0.008, 0.02), ("step",)),
    Sweep("joint2_encoder_counts_per_rev", "joint 2's encoder", "counts/rev", 1.0, (2000, 4000, 8192, 16384, 32768)),
    Sweep("step_duration_s", "the step's run length (its error over the last second)", "s", 1.0,
          (3.0, 4.0, 6.0, 10.0), ("step",)),
    Sweep("brake_release_delay_s", "the brake's true release delay (the release commanded its nominal delay early)",
          "ms", 1e3, (0.005, 0.01, 0.02, 0.04), ("path",)),
    Sweep("pole_rad_s", "the triple pole", "rad/s", 1.0, (7.0, 10.0, 20.0, 30.0)),
    Sweep("velocity_filter_time_constant_s", "the velocity low-pass (0: the difference)", "ms", 1e3,
          (0.0, 0.002, 0.005, 0.01, 0.02), log_scale=False),
    Sweep("velocity_observer_time_constant_s", "the velocity observer (0: the difference)", "ms", 1e3,
          (0.0, 0.002, 0.005, 0.01, 0.02), log_scale=False),
)
"""The assumptions that set the entries' levels and their plausible ranges: joint 1's harmonic drive, its sliding
friction at speed (0.1-1 N m at the output) with its breakaway kept, its breakaway (0.6-1.5 N m) and the speed over
which the one falls to the other (the Stribeck velocity, 1-20 mrad/s at the joint; these two only for the steps: a
path's joint 1 turns far faster), a 500- to 8192-line quadrature encoder on the passive joint (2000-32768 counts),
the step's run length, over whose last second its error is taken (3-10 s: the paper gives no instant),
an electromagnetic brake's release (5-40 ms), a triple pole from slow (7 rad/s) to as fast as a 2 ms loop
with differentiated encoder counts allows (30 rad/s), and the velocity estimate of both joints: the backward
difference (0), a first-order low-pass on it or an alpha-beta observer of the readings, each with a time constant of
1 to 10 periods (2-20 ms; at 20 ms the 10 rad/s loop's own time constant of 100 ms is 5 x slower still)."""
SET_SEEDS = 6
"""Torque-noise seeds per step entry of each :data:`~.hardware_like.ASSUMPTION_SETS` run (their median is shown)."""


def with_value(assumptions: HardwareAssumptions, field: str, value: float) -> HardwareAssumptions:
    """``assumptions`` with ``field`` set to ``value`` (joint 1's breakaway stays when its sliding level is set, and
    the sliding level when the breakaway is, each moved only as far as breakaway >= sliding needs; counts are whole
    numbers; a velocity field of :data:`VELOCITY_FIELDS` selects its estimate when
    ``value`` > 0 and the difference at 0, with the other velocity field at 0).
    """
    if field in VELOCITY_FIELDS:
        estimate = VELOCITY_FIELDS[field] if value > 0 else "difference"
        zeros = dict.fromkeys(VELOCITY_FIELDS, 0.0)
        return dataclasses.replace(assumptions, velocity_estimate=estimate, **{**zeros, field: float(value)})
    if field == "active_coulomb_N_m":  # the breakaway kept, raised to the sliding level where that is above it
        return dataclasses.replace(assumptions, active_coulomb_N_m=float(value),
                                   active_static_N_m=max(assumptions.active_static_N_m, float(value)))
    if field == "active_static_N_m":  # the sliding level kept, lowered to the breakaway where that is below it
        return dataclasses.replace(assumptions, active_static_N_m=float(value),
                                   active_coulomb_N_m=min(assumptions.active_coulomb_N_m, float(value)))
    if field.endswith("counts_per_rev"):
        return dataclasses.replace(assumptions, **{field: int(round(value))})
    return dataclasses.replace(assumptions, **{field: float(value)})


@functools.cache
def _arm() -> Robot:
    """The arai2dof model, loaded once per process."""
    return load_robot("arai2dof")


def _one_run(job: tuple[str, HardwareAssumptions]) -> float:
    """One all-effects run's measured error (a worker's task); NaN for a run the law cannot finish (it met a
    dynamic singularity: a slow pole lets the arm wander far from the step's posture).
    """
    key, assumptions = job
    try:
        return float(run_hardware_like(key, EFFECTS, model=_arm(), assumptions=assumptions)[0]["measured_m"])
    except UnderactuatedError:
        return float("nan")


def measure_runs(requests: Sequence[tuple[str, HardwareAssumptions, int]], workers: int | None = None,
                 progress: Callable[[str], None] | None = None) -> dict[tuple[str, HardwareAssumptions], list[float]]:
    """The measured error of each request's seeds' runs: ``(key, assumptions, n)`` asks for the seeds
    ``assumptions.seed`` to ``+ n - 1`` (a path runs once: its largest deviation is met in motion, not drawn at
    rest). Runs asked for twice run once; ``workers`` > 1 runs them in that many processes (each dies with this one);
    ``progress`` gets a line at every tenth of the runs done.

    Returns:
        ``{(key, assumptions): [measured_m per seed]}``, in seed order.
    """
    want: dict[tuple[str, HardwareAssumptions], int] = {}
    for key, a, n in requests:
        want[(key, a)] = max(want.get((key, a), 0), n if kind_of(key) == "step" else 1)
    jobs = sorted({(key, dataclasses.replace(a, seed=a.seed + k)) for (key, a), n in want.items() for k in range(n)},
                  key=lambda j: (kind_of(j[0]) != "path", repr(j)))  # the long path runs first
    t0, step = time.perf_counter(), max(1, len(jobs) // 10)

    def told(k: int, value: float) -> float:
        if progress is not None and (k + 1) % step == 0:
            progress(f"sensitivity: {k + 1} of {len(jobs)} runs  [{time.perf_counter() - t0:.0f} s]")
        return value

    if workers is not None and workers > 1 and len(jobs) > 1:
        from ..robustness.workers import process_pool

        with process_pool(min(workers, len(jobs))) as pool:
            values = [told(k, v) for k, v in enumerate(pool.map(_one_run, jobs))]
    else:
        values = [told(k, _one_run(j)) for k, j in enumerate(jobs)]
    done = dict(zip(jobs, values, strict=True))
    return {(key, a): [done[(key, dataclasses.replace(a, seed=a.seed + k))] for k in range(n)]
            for (key, a), n in want.items()}


def _median(runs: Sequence[float]) -> float:
    finite = [r for r in runs if math.isfinite(r)]
    return float(np.median(finite)) if finite else float("nan")


def seed_distribution(values_m: Sequence[float], paper_m: float) -> dict:
    """The distribution of one entry's measured error over seeds, and where the paper's single number falls in it.

    Returns:
        ``{"n", "median_m", "min_m", "max_m", "mean_m", "values_m", "paper_m", "runs_at_or_below_paper",
        "paper_inside_range", "median_within_factor_3"}``.
    """
    v = np.sort(np.asarray(values_m, dtype=float))
    median = float(np.median(v))
    return {"n": int(v.size), "median_m": median, "min_m": float(v[0]), "max_m": float(v[-1]),
            "mean_m": float(v.mean()), "values_m": v.tolist(), "paper_m": float(paper_m),
            "runs_at_or_below_paper": int(np.count_nonzero(v <= paper_m)),
            "paper_inside_range": bool(v[0] <= paper_m <= v[-1]),
            "median_within_factor_3": within_factor(median, paper_m)}


def factor_band(values: Sequence[float], errors_m: Sequence[float], paper_m: float,
                factor: float = FACTOR, *, log_scale: bool = True) -> list[dict]:
    """The ranges of an assumption over which the error lies within ``factor`` of ``paper_m``.

    Between two samples the error is interpolated linearly in (log value, log error) (in (value, log error) with
    ``log_scale=False``, for values that start at 0); a sample without a finite
    error (every run failed) is left out. Each range is
    ``{"low", "high", "low_is_sample_edge", "high_is_sample_edge"}`` in the field's units; an edge flag says the
    range reaches the sampled range's end (it may go on beyond it). Empty: no sampled or interpolated value matches.
    """
    keep = np.isfinite(np.asarray(errors_m, dtype=float))
    raw = np.asarray(values, dtype=float)
    if np.any(np.diff(raw) <= 0) or (np.any(raw <= 0) if log_scale else np.any(raw < 0)):
        from ...exceptions import InvalidArgument

        raise InvalidArgument("values", list(values), f"they must be {'positive' if log_scale else '>= 0'} and "
                              "strictly ascending", "Sample the assumption in ascending order.")
    x = np.log(raw) if log_scale else raw
    x, g = x[keep], np.log(np.maximum(np.asarray(errors_m, dtype=float)[keep], 1e-15) / paper_m)
    if not x.size:
        return []
    lim = math.log(factor)
    pieces: list[tuple[float, float]] = [(x[0], x[0])] if abs(g[0]) <= lim else []
    for i in range(len(x) - 1):
        g0, g1 = g[i], g[i + 1]
        if g0 == g1:
            t0, t1 = (0.0, 1.0) if abs(g0) <= lim else (1.0, 0.0)
        else:  # g(t) = g0 + t (g1 - g0) within [-lim, lim]
            ta, tb = sorted(((-lim - g0) / (g1 - g0), (lim - g0) / (g1 - g0)))
            t0, t1 = max(ta, 0.0), min(tb, 1.0)
        if t0 <= t1:
            pieces.append((x[i] + t0 * (x[i + 1] - x[i]), x[i] + t1 * (x[i + 1] - x[i])))
    merged: list[list[float]] = []
    for a, b in pieces:
        if merged and a <= merged[-1][1] + 1e-12:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    back = math.exp if log_scale else float
    return [{"low": float(back(a)), "high": float(back(b)), "low_is_sample_edge": bool(a <= x[0] + 1e-12),
             "high_is_sample_edge": bool(b >= x[-1] - 1e-12)} for a, b in merged]


def run_sensitivity(keys: Sequence[str] = BUDGET_KEYS, *, assumptions: HardwareAssumptions = ASSUMPTIONS,
                    sweeps: Sequence[Sweep] = SWEEPS, sweep_seeds: int = SWEEP_SEEDS,
                    distribution_seeds: int = DISTRIBUTION_SEEDS,
                    sets: Mapping[str, HardwareAssumptions] | None = None, set_seeds: int = SET_SEEDS,
                    workers: int | None = None, progress: Callable[[str], None] = print) -> dict:
    """Every entry's sweeps, (steps) its error's seed distribution at the nominal assumptions, and each named
    assumption set's run (default :data:`~.hardware_like.ASSUMPTION_SETS`; ``{}`` for none).

    ``workers``: processes for the runs (default: one per CPU; 1 runs them here).

    Returns:
        ``{"factor", "sweep_seeds", "distribution_seeds", "set_seeds", "experiments": {key: {"paper_m",
        "distribution" (steps), "sweeps": {field: {"label", "unit", "scale", "nominal", "values", "measured_m" (the
        median over the seeds), "spread_m" ([min, max] over them), "seeds", "ranges_m", "within_factor_3"}},
        "sentence"}}, "sets": {name: {"assumptions", "measured_m": {key: median}, "within_factor_3": {key: bool},
        "n_within"}}, "wall_time_s"}``.
    """
    t_all = time.perf_counter()
    sets = ASSUMPTION_SETS if sets is None else sets
    if workers is None:  # the CPUs this process may run on
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    result: dict = {"factor": FACTOR, "sweep_seeds": sweep_seeds, "distribution_seeds": distribution_seeds,
                    "set_seeds": set_seeds, "experiments": {}, "sets": {}}
    requests: list[tuple[str, HardwareAssumptions, int]] = []
    for key in keys:
        kind = kind_of(key)
        if kind == "step":
            requests.append((key, assumptions, distribution_seeds))
        requests += [(key, with_value(assumptions, sw.field, v), sweep_seeds)
                     for sw in sweeps if kind in sw.kinds for v in sw.values]
        requests += [(key, a, set_seeds) for a in sets.values()]
    runs = measure_runs(requests, workers, progress)

    def measured(key: str, a: HardwareAssumptions, n: int) -> list[float]:
        return runs[(key, a)][:n if kind_of(key) == "step" else 1]

    for key in keys:
        kind, paper = kind_of(key), paper_number_m(key)
        entry: dict = {"paper_m": paper, "kind": kind, "sweeps": {}}
        if kind == "step":
            entry["distribution"] = seed_distribution(measured(key, assumptions, distribution_seeds), paper)
        for sw in sweeps:
            if kind not in sw.kinds:
                continue
            samples = [measured(key, with_value(assumptions, sw.field, v), sweep_seeds) for v in sw.values]
            errors = [_median(r) for r in samples]
            entry["sweeps"][sw.field] = {
                "label": sw.label, "unit": sw.unit, "scale": sw.scale, "nominal": getattr(assumptions, sw.field),
                "values": list(sw.values), "measured_m": errors, "seeds": len(samples[0]),
                "spread_m": [[float(np.nanmin(r)), float(np.nanmax(r))] if np.isfinite(r).any() else [math.nan] * 2
                             for r in map(np.asarray, samples)],
                "failed_runs": [int(np.count_nonzero(~np.isfinite(r))) for r in map(np.asarray, samples)],
                "log_scale": sw.log_scale, "ranges_m": factor_band(sw.values, errors, paper, log_scale=sw.log_scale),
                "within_factor_3": [within_factor(e, paper) for e in errors]}
        entry["sentence"] = sensitivity_sentence(key, entry)
        result["experiments"][key] = entry
    for name, a in sets.items():
        med = {key: _median(measured(key, a, set_seeds)) for key in keys}
        inside = {key: within_factor(m, paper_number_m(key)) for key, m in med.items()}
        result["sets"][name] = {"assumptions": a.to_json(), "measured_m": med, "within_factor_3": inside,
                                "n_within": sum(inside.values())}
    result["wall_time_s"] = time.perf_counter() - t_all
    return result


def sets_markdown(sens: Mapping) -> list[str]:
    """The assumption sets' table (``sens["sets"]`` of :func:`run_sensitivity`): each entry's median measured
    error and its ratio to the paper's, and how many of the entries land within the factor.
    """
    if not sens.get("sets"):
        return []
    keys = list(next(iter(sens["sets"].values()))["measured_m"])
    lines = [f"Which added feature moves which entry: the first set, each feature alone, and both (steps: median of "
             f"{sens['set_seeds']} seeds; 'x': the ratio to the paper's number; bold: outside a factor "
             f"{sens['factor']:g}).", "",
             "| assumption set | " + " | ".join(f"`{k}`" for k in keys) + " | within |",
             "|---|" + "---|" * len(keys) + "---|"]
    for name, st in sens["sets"].items():
        cells = []
        for k in keys:
            m = st["measured_m"][k]
            text = f"{m * 1e3:.3g} mm (x {m / paper_number_m(k):.2g})" if math.isfinite(m) else "failed"
            cells.append(text if st["within_factor_3"][k] else f"**{text}**")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {st['n_within']} of {len(keys)} |")
    lines.append("")
    return lines


def _num(x: float) -> str:
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _ranges_text(sw: dict) -> str:
    if not sw["ranges_m"]:
        lo, hi = sw["values"][0] * sw["scale"], sw["values"][-1] * sw["scale"]
        return f"nowhere in {_num(lo)}-{_num(hi)} {sw['unit']}"
    parts = []
    for r in sw["ranges_m"]:
        lo, hi = r["low"] * sw["scale"], r["high"] * sw["scale"]
        left = f"<= {_num(hi)}" if r["low_is_sample_edge"] else None
        right = f">= {_num(lo)}" if r["high_is_sample_edge"] else None
        if left and right:
            parts.append(f"all of {_num(lo)}-{_num(hi)}")
        else:
            parts.append(left or right or f"{_num(lo)}-{_num(hi)}")
    return " or ".join(parts) + f" {sw['unit']}"


def sensitivity_sentence(key: str, entry: dict) -> str:
    """One entry's result in words: its seed distribution against the paper's one measurement (steps), and for
    each swept assumption the range for which it lands within a factor 3 of the paper.
    """
    paper = entry["paper_m"]
    out = []
    d = entry.get("distribution")
    if d:
        where = ("inside" if d["paper_inside_range"] else "above" if paper > d["max_m"] else "below")
        out.append(f"over {d['n']} torque-noise seeds the measured error has median {d['median_m'] * 1e3:.3g} mm "
                   f"(range {d['min_m'] * 1e3:.2g}-{d['max_m'] * 1e3:.2g} mm, mean {d['mean_m'] * 1e3:.2g} mm); the "
                   f"paper's single measurement {paper * 1e3:.3g} mm is compared with that distribution: it lies "
                   f"{where} its range, {d['runs_at_or_below_paper']} of {d['n']} runs at or below it, and the median "
                   f"is {'within' if d['median_within_factor_3'] else 'outside'} a factor 3 of it")
        if d["min_m"] > 0 and d["max_m"] / d["min_m"] > WIDE_DRAW:
            out.append(f"the draw spans x {d['max_m'] / d['min_m']:.2g}, more than any sweep's trend: a band from "
                       "a sweep's median of a few seeds is within that noise here")
    for sw in entry["sweeps"].values():
        spread = sw.get("spread_m") if sw.get("seeds", 1) > 1 else None
        failed = sw.get("failed_runs") or [0] * len(sw["values"])
        samples = [f"{_num(v * sw['scale'])}: {e * 1e3:.2g} mm"
                   + (f" [{spread[i][0] * 1e3:.2g}-{spread[i][1] * 1e3:.2g}]" if spread else "")
                   + (f" ({failed[i]} run(s) met a dynamic singularity)" if failed[i] else "")
                   for i, (v, e) in enumerate(zip(sw["values"], sw["measured_m"], strict=True))]
        head = f"median of {sw['seeds']} seeds [their range]: " if spread else ""
        out.append(f"within 3x for {sw['label']} {_ranges_text(sw)} (we assume {_num(sw['nominal'] * sw['scale'])}; "
                   f"sampled, {head}" + ", ".join(samples) + ")")
    return "; ".join(out) + "."
