"""The ``uos robustness`` subcommand: a robustness campaign from the command line (parsing, executors, summary).

:func:`add_robustness_command` registers it on ``uos``'s subparsers; the campaign itself is
:func:`underactuated_os.studies.robustness.robustness_campaign`.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
from collections.abc import Sequence

from ..exceptions import CampaignError, InvalidArgument, PerturbationError
from ..model import Payload, load_robot
from ..progress import progress_bar, set_quiet
from ..studies.robustness import (
    AXES,
    SCENARIOS,
    SerialExecutor,
    TipStepScenario,
    default_perturbations,
    default_scenario,
    format_number,
    process_pool,
    robustness_campaign,
)
from .common import add_limits_arg, add_physics_args, limits_from_args, output_dir, physics_from_args, positive

__all__ = ["add_robustness_command"]


def _parse_sizes(items: Sequence[str] | None) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for item in items or ():
        name, sep, values = item.partition("=")
        if not sep or name not in AXES:
            raise PerturbationError(f"--size takes AXIS=V1,V2,... with AXIS among {list(AXES)}, got {item!r}")
        try:
            out[name] = [float(v) for v in values.split(",") if v.strip()]
        except ValueError:
            raise PerturbationError(f"--size {item!r}: the sizes must be numbers") from None
        if not out[name]:
            raise PerturbationError(f"--size {item!r} gives no size: pass AXIS=V1,V2,..., e.g. --size {name}=0.1,0.3")
    return out


def _connect(client_class, address: str, timeout_s: float = 10.0):
    """A Dask client of the scheduler at ``address``: a malformed address is an
    :class:`~underactuated_os.exceptions.InvalidArgument`, one where no scheduler answers within ``timeout_s`` [s] a
    :class:`~underactuated_os.exceptions.CampaignError`; both name it.
    """
    try:
        return client_class(address, timeout=f"{timeout_s}s")
    except (ValueError, TypeError) as e:  # malformed: a usage error
        raise InvalidArgument("--scheduler", address, f"it is not a scheduler address ({' '.join(str(e).split())})",
                              "Pass the address the scheduler prints, e.g. tcp://127.0.0.1:8786.") from None
    except (OSError, TimeoutError) as e:
        raise CampaignError(f"--scheduler {address!r}: no Dask scheduler answers there ({type(e).__name__}: "
                            f"{' '.join(str(e).split())[:200]}). Pass the address the scheduler prints, e.g. "
                            "tcp://127.0.0.1:8786, or drop --scheduler to run on local processes") from None


def _cmd_robustness(args: argparse.Namespace) -> int:
    sizes = _parse_sizes(args.size)
    axes = args.axes or list(AXES)
    unused = sorted(set(sizes) - set(axes))
    if unused:
        raise PerturbationError(f"--size gives sizes for {unused}, which --axes {axes} does not run: add them to "
                                "--axes, or drop their --size")
    perts = default_perturbations(axes, adaptive=not args.no_adaptive, sizes=sizes)
    payload = Payload(args.payload_kg, frame="tip") if args.payload_kg else None
    robot = load_robot(args.robot, passive=args.passive, payload=payload, **physics_from_args(args))
    out = output_dir(args.out)
    results = output_dir(args.results, "--results") if args.results else out / "runs"
    executor = None
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise CampaignError("--scheduler needs dask.distributed: pip install 'underactuated_os[distributed]' "
                                "(or pip install dask distributed)") from None
        client = _connect(Client, args.scheduler, args.connect_timeout)
        executor = client.get_executor(pure=False)
    elif args.workers is not None:
        executor = SerialExecutor() if args.workers <= 1 else process_pool(args.workers)
    scenario = _scenario_from_args(args, robot)
    print(f"robustness of '{scenario.name}' on {robot.name}: {len(perts)} perturbations, n = {args.n}, "
          f"seed {args.seed}; results in {results}/")
    if isinstance(scenario, TipStepScenario):
        print(f"  {_describe_tip_step(scenario)}")
    set_quiet(args.quiet)
    try:
        with progress_bar(0, "campaign chunks") as bar:
            res = robustness_campaign(robot, scenario, perts, args.n, args.seed, executor, results_path=results,
                                      chunk_size=args.chunk_size, progress=None if args.quiet else _chunk_done(bar),
                                      limits=limits_from_args(args),
                                      batch={"off": False, "numpy": True, "jit": "jit"}[args.batch])
    finally:
        if executor is not None and client is None:
            executor.shutdown(wait=True)
        if client is not None:
            client.close()
    paths = res.write(out)
    scores = res.scores()
    for name, c in scores["curves"].items():
        rates = " ".join("-" if r is None else f"{r:.0%}" for r in c["success_rate"])
        print(f"  {name:<24} sizes {', '.join(format(s, 'g') for s in c['sizes'])} [{c['unit']}]: success {rates}; "
              f"tolerated {format_number(c['tolerated_size'], fmt='g')}")
    for row in scores.get("payload_estimator", {}).get("rows", []):
        print(f"  payload {row['payload_kg']:g} kg: deviation {format_number(row['deviation_nominal_m'], 1e3)} mm "
              f"nominal, {format_number(row['deviation_adaptive_m'], 1e3)} mm with the estimator "
              f"({format_number(row['error_removed'], 100, '.1f')}% removed; "
              f"estimate {format_number(row['estimated_payload_kg'])} kg)")
    t = res.timing
    ov = "-" if t["overhead_fraction"] is None else f"{t['overhead_fraction']:.1%}"
    workers = "no new runs" if t["workers"] is None else f"{t['workers']} workers, overhead {ov}"
    print(f"{t['runs_executed']} runs executed, {t['runs_resumed']} resumed, in {t['wall_s']:.1f} s "
          f"({workers}); wrote {paths['scores']}, {paths['markdown']}, {paths['plot']}")
    hint = batch_hint(args.batch, t["runs_executed"], t["wall_s"], importlib.util.find_spec("numba") is not None)
    if hint:
        print(hint)
    return 0


def batch_hint(batch: str, runs: int, wall_s: float, have_numba: bool) -> str | None:
    """The line ``uos robustness`` adds after a long campaign run one by one (``--batch off``, at least
    :data:`HINT_RUNS` runs and :data:`HINT_WALL_S` seconds): how to run it batched; None otherwise.
    """
    if batch != "off" or runs < HINT_RUNS or wall_s < HINT_WALL_S:
        return None
    how = "--batch jit" if have_numba else "--batch jit (after pip install 'underactuated_os[batch-jit]': numba)"
    return (f"hint: {runs} runs one by one took {wall_s:.0f} s; {how} runs the step/ramp runs of the nominal "
            "controller together, compiled, with the same records (measured 9 to 28x faster: docs/speed.md)")


HINT_RUNS = 100
"""Fewest runs of a campaign after which :func:`batch_hint` suggests the batch."""
HINT_WALL_S = 20.0
"""Shortest wall time [s] of a campaign after which :func:`batch_hint` suggests the batch."""


def _scenario_from_args(args: argparse.Namespace, robot):
    """The campaign's scenario, chosen on the nominal ``robot``: ``--scenario``, else the paper's step where it fits
    the arm and the tip step of ``uos simulate`` elsewhere; ``--active``, ``--q0``, ``--step`` set the tip step's.
    """
    given = {k: v for k, v in (("active", tuple(args.active or ())), ("q0", tuple(args.q0 or ())),
                               ("step_m", args.step)) if v not in ((), None)}
    name = args.scenario
    if given and name not in (None, "tip_step"):
        flags = ", ".join("--" + ("step" if k == "step_m" else k) for k in given)
        raise InvalidArgument(flags, name, "--active, --q0 and --step set the tip_step scenario's move",
                              "Drop them, or pass --scenario tip_step.")
    if given:
        return TipStepScenario(**given).resolved(robot)
    return (default_scenario(robot) if name is None else SCENARIOS[name]).resolved(robot)


def _describe_tip_step(sc: TipStepScenario) -> str:
    how = (f"the advisor's choice #{sc.rank}" if sc.family != "given" else "given") + (
        ", the passive brakes engaged after the move" if sc.settle else "")
    return (f"tip step ({how}): active {list(sc.components)} moves {sc.step_m:g} (first component) from q0 = "
            f"[{', '.join(f'{a:.4f}' for a in sc.q_start)}] rad; success: error < {sc.tolerance_m:g} from "
            f"{sc.settle_s:g} s to {sc.duration_s:g} s")


def _chunk_done(bar):
    """The campaign's per-chunk callback: the line above the bar, and the bar moved to ``chunk k/N``."""

    def done(line: str) -> None:
        bar.print(line)
        m = re.match(r"chunk (\d+)/(\d+)", line)
        if m:
            bar.update(int(m.group(1)), int(m.group(2)))

    return done


def add_robustness_command(subparsers) -> argparse.ArgumentParser:
    """Register the ``robustness`` subcommand on ``uos``'s subparsers (it sets ``func``); return its parser."""
    s = subparsers.add_parser(
        "robustness", help="run a scenario on perturbed plants (model error, payload, sensors, limits, delay)",
        description="Robustness campaign: the scenario is run on plants perturbed along each axis while the "
                    "controller keeps the nominal model; writes scores.json, scores.md, records.jsonl and "
                    "robustness.png. Interrupted, it resumes from --results.")
    s.add_argument("robot", nargs="?", default="arai2dof", help="bundled arm, URDF path or example-robot-data name")
    s.add_argument("--passive", nargs="+", metavar="JOINT", help="passive joints (overrides the sidecar spec)")
    s.add_argument("--payload-kg", type=float, default=None, help="known payload in the nominal model [kg]")
    add_physics_args(s)
    s.add_argument("--scenario", choices=list(SCENARIOS), default=None,
                   help="step = Fig. 6(a), ramp = Fig. 7(a), path = Fig. 10(a) (on arai2dof's x-y plane); tip_step = "
                        "the tip move of `uos simulate` on any arm (default: step where it fits the arm, else "
                        "tip_step)")
    s.add_argument("--active", nargs="+", metavar="COMPONENT",
                   help="tip_step: the active components (default, without --q0 either: the advisor's choice, as "
                        "uos simulate)")
    s.add_argument("--q0", type=float, nargs="+", metavar="RAD",
                   help="tip_step: the start posture, one angle per joint [rad] (default: the advisor's)")
    s.add_argument("--step", type=float, default=None,
                   help="tip_step: move of the first active component [m or rad] (default 0.01)")
    s.add_argument("--axes", nargs="+", metavar="AXIS", choices=list(AXES),
                   help=f"perturbation axes (default: all of {', '.join(AXES)})")
    s.add_argument("--size", action="append", metavar="AXIS=V1,V2,...",
                   help="sizes of one axis in its unit (repeatable), e.g. --size mass=0.1,0.3; default: each axis's "
                        "sizes in underactuated_os.studies.robustness.DEFAULT_SIZES")
    s.add_argument("--n", type=int, default=8, help="runs per size of a random axis (default 8)")
    s.add_argument("--seed", type=int, default=0, help="seed of the campaign (default 0)")
    s.add_argument("--no-adaptive", action="store_true",
                   help="do not also run the payload sizes with on-line payload identification")
    s.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: one per CPU; 1 runs in this process)")
    s.add_argument("--chunk-size", type=int, default=None,
                   help="runs per task (default: about 32 tasks per worker, at most 8 runs)")
    s.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on a Dask cluster at this scheduler address (needs dask.distributed)")
    s.add_argument("--connect-timeout", type=positive, default=10.0, metavar="SECONDS",
                   help="how long to wait for the --scheduler to answer [s] (default 10)")
    s.add_argument("--out", default="results/robustness", help="output directory (default results/robustness)")
    s.add_argument("--results", default=None, help="resumable results directory (default OUT/runs)")
    s.add_argument("--quiet", action="store_true", help="no progress line per chunk, no progress bar")
    s.add_argument("--batch", choices=("off", "numpy", "jit"), default="off",
                   help="run each chunk's step/ramp runs of the nominal controller together (simulate_batch; the same "
                        "records); jit: their whole runs compiled by numba (the batch-jit extra). Default off")
    add_limits_arg(s)
    s.set_defaults(func=_cmd_robustness)
    return s
