"""``uos advise ROBOT --passive J...``: the advisor's ranked active-component sets and postures, and its figure."""

from __future__ import annotations

from pathlib import Path

from .common import add_robot_args, load_from_args, output_file

__all__ = ["add_advise_command"]


def _cmd_advise(args) -> int:
    from ..advisor import advise

    if args.plot:
        output_file(args.plot, "--plot")
    robot = load_from_args(args)
    advice = advise(robot, radius_rad=args.radius, seed=args.seed, axes=args.axes, orientation=args.orientation)
    print(advice.table(top=args.top))
    best = advice.best
    print(f"best: active {list(best.components)} at q0 = [{', '.join(f'{a:.4f}' for a in best.angles)}] "
          f"(uos simulate {args.robot} --passive {' '.join(robot.passive_joints)} uses it by default)")
    if args.plot:
        path = advice.plot(Path(args.plot))
        print(f"wrote {path}")
    return 0


def add_advise_command(sub) -> None:
    """Register ``advise``."""
    s = sub.add_parser("advise", help="which active components and postures keep an arm with passive joints "
                                      "regular (a ranked table, a plot)")
    add_robot_args(s)
    s.add_argument("--radius", type=float, default=0.1,
                   help="radius of the joint-space neighbourhood that must stay regular [rad] (the size of the "
                        "intended move; default 0.1)")
    s.add_argument("--seed", type=int, default=0, help="seed of the posture search (default 0)")
    s.add_argument("--axes", default=None, help="Cartesian axes the sets may use (default: those the tip moves "
                                                "along)")
    s.add_argument("--orientation", action="store_true",
                   help="also offer the tip's roll, pitch and yaw (any subset is a valid coordinate; slower)")
    s.add_argument("--top", type=int, default=10, help="rows of the table (default 10)")
    s.add_argument("--plot", metavar="PNG", help="write the advisor's figure there")
    s.set_defaults(func=_cmd_advise)
