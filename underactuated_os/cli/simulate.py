"""``uos simulate ROBOT``: a closed-loop move of the tip on any arm, on any engine, with its log and plot."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import add_limits_arg, add_robot_args, limits_from_args, load_from_args, output_dir, positive, positive_int

__all__ = ["add_simulate_command"]


def _cmd_simulate(args) -> int:
    from ..studies.arms import ARM_SCENARIOS
    from ..studies.tip_move import simulate_tip_move
    from ..viz import plot_response
    from ..viz.figures import unit_of

    output_dir(args.out)
    robot = load_from_args(args)
    if args.policy == "switch" and not args.switch_to:
        print("uos: error: --policy switch needs --switch-to COMPONENT ... (the components to make active)",
              file=sys.stderr)
        return 2
    move = simulate_tip_move(robot, scenario=ARM_SCENARIOS.get(args.robot), axes=args.axes, active=args.active,
                             switch_to=args.switch_to, q0=args.q0, step_m=args.step, duration_s=args.duration,
                             pole_rad_s=args.pole, policy=args.policy, engine=args.engine, substeps=args.substeps,
                             limits=limits_from_args(args), orientation=args.orientation,
                             on_advice=lambda a: print(a.describe(args.robot)))
    log = move.log
    out = Path(args.out)
    log.save(out / "simulate")
    step_unit = {"mm": "m", "rad": "rad"}.get(unit_of(move.active[0], log).label, "")
    plot_response(log, out / "simulate.png", robot=robot,
                  title=f"{robot.name} ({args.engine}): {move.active[0]} moves {args.step:g} {step_unit}".rstrip())
    for e in log.events_of("singularity"):
        print(f"near a dynamic singularity at t = {e['t']:.4f} s (measure {e['measure']:.3e}): policy "
              f"{e['policy']!r} {'engaged the brakes' if e['policy'] == 'brake' else 'switched the components'}")
    print(f"{move.summary(args.duration)}; wrote {out / 'simulate.npz'}, .csv, .png")
    return 0


def add_simulate_command(sub) -> None:
    """Register ``simulate``."""
    s = sub.add_parser("simulate", help="closed-loop move of the tip on any arm (engines: pinocchio, mujoco, "
                                        "compiled)")
    add_robot_args(s)
    s.add_argument("--axes", default=None, help="Cartesian components of the tip (default: those it can move along)")
    s.add_argument("--orientation", action="store_true",
                   help="let the advisor also offer the tip's roll, pitch and yaw (slower: more candidate sets)")
    s.add_argument("--engine", choices=["pinocchio", "mujoco", "compiled"], default="pinocchio",
                   help="the simulated plant: our RK4 on Pinocchio, MuJoCo built from the same URDF, or our RK4 "
                        "generated to C by CasADi (needs casadi and a C compiler; same numbers, faster)")
    s.add_argument("--active", nargs="+",
                   help="active components (default, without --q0 either: the advisor's choice, see `uos advise`; "
                        "with --q0: the first r of --axes); besides the tip's x, y, z these may be partial "
                        "orientation: roll, pitch, yaw (Euler angles) or <a>axis_<c>, the world component c of the "
                        "tip's axis a (e.g. xaxis_x xaxis_y)")
    s.add_argument("--step", type=float, default=0.01, help="move of the first active component [m] (min. jerk)")
    s.add_argument("--duration", type=positive, default=2.0,
                   help="simulated time [s], a whole number of control periods (0.002 s)")
    s.add_argument("--pole", type=positive, default=10.0, help="triple pole [rad/s]")
    s.add_argument("--policy", choices=["raise", "brake", "switch"], default="raise",
                   help="near a dynamic singularity: stop with an error, engage the brakes, or switch the active "
                        "components to --switch-to (default raise)")
    s.add_argument("--switch-to", nargs="+", metavar="COMPONENT", help="components made active by --policy switch")
    s.add_argument("--q0", type=float, nargs="+",
                   help="initial joint angles [rad] (default, without --active either: the advisor's posture; "
                        "with --active: the arm's scenario posture, else 0.4 each)")
    s.add_argument("--substeps", type=positive_int, default=None,
                   help="integration steps per 2 ms control period (default: chosen from the plant's stiffness, at "
                        "least 4)")
    s.add_argument("--out", default="results/simulate", help="output directory")
    add_limits_arg(s)
    s.set_defaults(func=_cmd_simulate)
