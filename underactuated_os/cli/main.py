"""The ``uos`` command line: model summaries, the paper's reproduction, simulations."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ..exceptions import UnderactuatedError

__all__ = ["main"]


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", nargs="?", default="arai2dof",
                   help="bundled arm, URDF path or example-robot-data name (default: arai2dof)")
    p.add_argument("--passive", nargs="+", metavar="JOINT",
                   help="passive joints (overrides the sidecar spec; a joint made passive keeps its rotor inertia "
                   "and friction from the spec, as a failed motor does)")
    p.add_argument("--tip", help="end-effector frame (overrides the sidecar spec)")
    p.add_argument("--payload-kg", type=float, default=None, help="point mass attached at the tip [kg]")


def _load(args):
    from ..model import Payload, load_robot
    from ..studies.arms import ARM_SCENARIOS

    scenario = ARM_SCENARIOS.get(args.robot)
    if scenario is not None and args.passive is None:
        args.passive = list(scenario.passive)  # the arm's scenario: a passive joint that works

    payload = Payload(args.payload_kg, frame=args.tip or "tip") if args.payload_kg else None
    return load_robot(args.robot, passive=args.passive, tip=args.tip, payload=payload)


def _cmd_info(args) -> int:
    robot = _load(args)
    print(robot.summary())
    q = robot.neutral()
    terms = robot.terms(q, np.zeros(robot.nv))
    with np.printoptions(precision=5, suppress=True, linewidth=120):
        print("M at the neutral configuration [kg m^2]:")
        print(terms.M)
    return 0


def _cmd_list(args) -> int:
    from ..model import bundled_robots, erd_names

    print("bundled arms:", ", ".join(bundled_robots()))
    print("example-robot-data:", ", ".join(erd_names()))
    return 0


def _cmd_reproduce(args) -> int:
    from ..studies.paper.experiments import all_keys, reproduce

    keys = args.only or None
    if keys:
        unknown = [k for k in keys if k not in all_keys()]
        if unknown:
            print(f"unknown experiment(s) {unknown}; choose among {all_keys()}", file=sys.stderr)
            return 2
    t0 = time.perf_counter()
    print(f"reproducing Arai, Tanie & Tachi (1993) Sec. V on arai2dof into {args.out}/ "
          f"(triple pole at -{args.pole:g} rad/s)")
    reproduce(args.out, pole_rad_s=args.pole, keys=keys)
    print(f"wrote {Path(args.out) / 'summary.md'} and {Path(args.out) / 'summary.json'} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_simulate(args) -> int:
    from ..controllers import OperationalSpaceController, PIDGains
    from ..coordinates import Cartesian, JointCoordinates, Stack
    from ..simulation import MinimumJerk, simulate
    from ..singularity import typical_row_scale
    from ..studies.arms import ARM_SCENARIOS, arm_coordinates
    from ..viz.plots import plot_response

    scenario = ARM_SCENARIOS.get(args.robot)
    robot = _load(args)
    if args.axes:
        coords = Cartesian(robot, axes=args.axes)
    else:  # the Cartesian axes the tip can move along (drops z for a horizontal planar arm)
        full = Cartesian(robot, axes="xyz")
        scale = typical_row_scale(full, [0, 1, 2])
        axes = "".join(a for a, sc in zip("xyz", scale if scale is not None else [1, 1, 1], strict=True)
                       if sc > 1e-9)
        coords = Cartesian(robot, axes=axes) if len(axes) >= robot.n_active or len(axes) < 3 else None
        if coords is None:
            coords = arm_coordinates(robot)
    extra = robot.n_active - coords.size
    if extra > 0 and not args.active:
        # more motors than components: the last active joints join as joint coordinates
        coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[-extra:])))
    active = args.active or list(coords.names[: robot.n_active])
    ctrl = OperationalSpaceController(robot, coords, active, PIDGains.triple_pole(args.pole))
    if args.policy == "switch" and not args.switch_to:
        print("uos: error: --policy switch needs --switch-to COMPONENT ... (the components to make active)",
              file=sys.stderr)
        return 2
    if args.q0:
        q0 = robot.configuration(np.array(args.q0, dtype=float))
    elif scenario is not None and list(scenario.passive) == list(robot.passive_joints):
        q0 = robot.configuration(np.array(scenario.q0))
    else:  # the all-zero pose is singular for most arms (stretched out): start from a generic posture
        q0 = robot.configuration(np.full(robot.nv, 0.4))
    x0 = coords.value(q0)[ctrl.active_rows]
    goal = x0.copy()
    goal[0] += args.step
    reference = MinimumJerk(x0, goal, min(0.5, args.duration))
    if args.engine == "mujoco":
        from ..engines import simulate_mujoco

        log = simulate_mujoco(robot, ctrl, q0, None, args.duration, reference=reference, policy=args.policy,
                              switch_to=args.switch_to)
    else:  # "compiled": the plant's period in C, the loop (singularity checks and policies included) in Python
        log = simulate(robot, ctrl, q0, None, args.duration, reference=reference, policy=args.policy,
                       switch_to=args.switch_to,
                       plant_backend="compiled" if args.engine == "compiled" else "pinocchio")
    out = Path(args.out)
    log.save(out / "simulate")
    plot_response(log, out / "simulate.png", title=f"{robot.name} ({args.engine}): {active[0]} moves {args.step}")
    print(f"{robot.name} on {args.engine}: passive {list(robot.passive_joints)}, active components {active}; final "
          f"error {np.abs(log.error[-1]).max():.3e} after {args.duration} s; wrote {out / 'simulate.npz'}, .csv, .png")
    return 0


def _cmd_bench(args) -> int:
    from ..studies import bench, opcount

    if args.table:
        print(opcount.format_table(opcount.table()))
    if args.plot:
        print("wrote", opcount.plot_counts(args.plot))
    if args.readme or args.timing:
        rows = bench.ratio_table()
        sim = bench.simulator_speed()
        maps = {n: bench.singularity_map_time(n) for n in ("arai2dof", "planar3", "vertical2")}
        try:
            compiled, compiled_sim = bench.compiled_rows(), bench.compiled_simulator_speed()
            plant_sim = bench.simulator_speed(plant_backend="compiled")
        except ImportError:
            compiled, compiled_sim, plant_sim = {}, None, None
        text = bench.markdown(rows, sim, maps, compiled, compiled_sim, plant_sim)
        print(text)
        if args.readme:
            bench.update_readme(args.readme, text)
            print("updated", args.readme)
    if not (args.table or args.plot or args.readme or args.timing):
        print("nothing to do: pass --table, --plot PATH, --timing or --readme README.md", file=sys.stderr)
        return 2
    return 0


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (x > 0 and np.isfinite(x)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return x


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``uos``."""
    p = argparse.ArgumentParser(
        prog="uos",
        description="underactuated_os: operational-space control of arms with passive joints "
                    "(Arai, Tanie & Tachi 1993).",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    s = sub.add_parser("info", help="print a robot's model summary (joints, passive ones, armature, damping)")
    _add_robot_args(s)
    s.set_defaults(func=_cmd_info)
    s = sub.add_parser("list", help="list the bundled arms and the example-robot-data names")
    s.set_defaults(func=_cmd_list)
    s = sub.add_parser("reproduce", help="reproduce the paper's experiments (Fig. 6-12, payload, positioning, "
                                         "two passive joints, minimum speed) with plots and playbacks")
    s.add_argument("--out", default="results", help="output directory (default: results)")
    s.add_argument("--pole", type=_positive, default=10.0, help="triple pole of the PID loop [rad/s] (default 10)")
    s.add_argument("--only", nargs="+", metavar="KEY", help="run only these experiments (e.g. fig6a fig8)")
    s.set_defaults(func=_cmd_reproduce)
    s = sub.add_parser("simulate", help="closed-loop move of the tip on any arm (engines: pinocchio, mujoco, "
                                        "compiled)")
    _add_robot_args(s)
    s.add_argument("--axes", default=None, help="Cartesian components of the tip (default: those it can move along)")
    s.add_argument("--engine", choices=["pinocchio", "mujoco", "compiled"], default="pinocchio",
                   help="the simulated plant: our RK4 on Pinocchio, MuJoCo built from the same URDF, or our RK4 "
                        "generated to C by CasADi (needs casadi and a C compiler; same numbers, faster)")
    s.add_argument("--active", nargs="+", help="active components (default: the first r of --axes)")
    s.add_argument("--step", type=float, default=0.01, help="move of the first active component [m] (min. jerk)")
    s.add_argument("--duration", type=_positive, default=2.0, help="simulated time [s]")
    s.add_argument("--pole", type=_positive, default=10.0, help="triple pole [rad/s]")
    s.add_argument("--policy", choices=["raise", "brake", "switch"], default="raise",
                   help="near a dynamic singularity: stop with an error, engage the brakes, or switch the active "
                        "components to --switch-to (default raise)")
    s.add_argument("--switch-to", nargs="+", metavar="COMPONENT", help="components made active by --policy switch")
    s.add_argument("--q0", type=float, nargs="+",
                   help="initial joint angles [rad] (default: the arm's scenario posture, else 0.4 each)")
    s.add_argument("--out", default="results/simulate", help="output directory")
    s.set_defaults(func=_cmd_simulate)
    s = sub.add_parser("bench", help="multiplication counts against the paper, and speed ratios")
    s.add_argument("--table", action="store_true", help="print the multiplication-count table (n = 2..12)")
    s.add_argument("--plot", metavar="PNG", help="plot ours and the paper's count against n")
    s.add_argument("--timing", action="store_true", help="time the control step, simulator and maps")
    s.add_argument("--readme", metavar="README", help="time them and rewrite the README's speed table")
    s.set_defaults(func=_cmd_bench)
    from ..studies.robustness import add_robustness_command
    from .view import add_view_command

    add_view_command(sub)
    add_robustness_command(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``uos`` and ``python -m underactuated_os``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (UnderactuatedError, ValueError) as e:  # our checks raise these with the fix in the message
        print(f"uos: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
