"""``uos simulate ROBOT``: a closed-loop move of the tip on any arm, on any engine, with its log and plot."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .common import add_limits_arg, add_robot_args, limits_from_args, load_from_args, output_dir, positive

__all__ = ["add_simulate_command"]


def _cmd_simulate(args) -> int:
    from ..controllers import OperationalSpaceController, PIDGains
    from ..coordinates import JointCoordinates, Stack
    from ..simulation import simulate
    from ..studies.arms import ARM_SCENARIOS, with_orientation_components
    from ..viz import plot_response

    output_dir(args.out)
    scenario = ARM_SCENARIOS.get(args.robot)
    robot = load_from_args(args)
    if args.policy == "switch" and not args.switch_to:
        print("uos: error: --policy switch needs --switch-to COMPONENT ... (the components to make active)",
              file=sys.stderr)
        return 2
    chosen = None
    if not args.active and not args.q0:  # the advisor chooses the active components and the start posture
        starts = [scenario.q0] if scenario is not None and list(scenario.passive) == list(robot.passive_joints) \
            else []
        chosen, rank, verified, radius = _advised(robot, args, starts)
        coords, active, q0 = chosen.coords, list(chosen.components), chosen.q
    else:
        coords = _default_coords(robot, args)
        extra = robot.n_active - coords.size
        if extra > 0 and not args.active:
            # more motors than components: the last active joints join as joint coordinates
            coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[-extra:])))
        if args.active:  # partial orientation by name (roll, pitch, yaw, xaxis_x, ...): coordinates, not rx, ry, rz
            coords = with_orientation_components(robot, coords, list(args.active) + list(args.switch_to or []))
        active = args.active or list(coords.names[: robot.n_active])
        if args.q0:
            q0 = robot.configuration(np.array(args.q0, dtype=float))
        elif scenario is not None and list(scenario.passive) == list(robot.passive_joints):
            q0 = robot.configuration(np.array(scenario.q0))
        else:  # the all-zero pose is singular for most arms (stretched out): start from a generic posture
            q0 = robot.configuration(np.full(robot.nv, 0.4))
    ctrl = OperationalSpaceController(robot, coords, active, PIDGains.triple_pole(args.pole))
    reference = _reference(coords.value(q0)[ctrl.active_rows], args)
    if chosen is not None:
        how = ("its run predicted regular on the model" if verified else
               "no choice's run was predicted regular on the model: this is the best-ranked")
        print(f"advisor's choice #{rank} (no --active/--q0): active {active} at q0 = "
              f"[{', '.join(f'{a:.4f}' for a in chosen.angles)}] (coupling measure {chosen.measure:.3f}, margin "
              f"{chosen.margin:.3f} over a {radius:g} rad ball; {how}; see `uos advise {args.robot}`)")
    # "compiled": the plant's period in C, the loop (singularity checks and policies included) in Python
    log = simulate(robot, ctrl, q0, None, args.duration, reference=reference, policy=args.policy,
                   switch_to=args.switch_to, engine=args.engine, substeps=args.substeps,
                   limits=limits_from_args(args))
    out = Path(args.out)
    log.save(out / "simulate")
    plot_response(log, out / "simulate.png", title=f"{robot.name} ({args.engine}): {active[0]} moves {args.step}")
    for e in log.events_of("singularity"):
        print(f"near a dynamic singularity at t = {e['t']:.4f} s (measure {e['measure']:.3e}): policy "
              f"{e['policy']!r} {'engaged the brakes' if e['policy'] == 'brake' else 'switched the components'}")
    print(f"{robot.name} on {args.engine}: passive {list(robot.passive_joints)}, active components {active}; final "
          f"error {np.abs(log.error[-1]).max():.3e} after {args.duration} s ({log.meta['substeps']} integration "
          f"substeps per period, {log.meta['substeps_mode']}); wrote {out / 'simulate.npz'}, .csv, .png")
    return 0


def _reference(x0, args):
    """The run's reference: the first active component moves by ``--step`` (minimum jerk in 0.5 s)."""
    from ..simulation import MinimumJerk

    goal = x0.copy()
    goal[0] += args.step
    return MinimumJerk(x0, goal, min(0.5, args.duration))


def _advised(robot, args, starts, tries: int = 6):
    """The advisor's first choice (of its ``tries`` best) whose run a look-ahead on the model predicts regular.

    Returns:
        (choice, its rank from 1, whether a look-ahead verified it, the advisor's radius [rad]).
    """
    from ..advisor import advise
    from ..controllers import OperationalSpaceController, PIDGains
    from ..simulation import look_ahead

    advice = advise(robot, axes=args.axes, starts=starts)
    for k, c in enumerate(advice.choices[:tries], 1):
        ctrl = OperationalSpaceController(robot, c.coords, list(c.components), PIDGains.triple_pole(args.pole))
        pred = look_ahead(ctrl, c.q, None, args.duration, reference=_reference(c.coords.value(c.q), args),
                          on_crossing="ignore")
        if pred.ok and np.isfinite(pred.log.error[-1]).all():
            return c, k, True, advice.radius_rad
    return advice.best, 1, False, advice.radius_rad


def _default_coords(robot, args):
    """Cartesian coordinates of the tip: ``--axes``, else the axes it can move along (all three, or the arm's)."""
    from ..coordinates import Cartesian
    from ..singularity import typical_row_scale
    from ..studies.arms import arm_coordinates

    if args.axes:
        return Cartesian(robot, axes=args.axes)
    full = Cartesian(robot, axes="xyz")
    scale = typical_row_scale(full, [0, 1, 2])
    axes = "".join(a for a, sc in zip("xyz", scale if scale is not None else [1, 1, 1], strict=True) if sc > 1e-9)
    coords = Cartesian(robot, axes=axes) if len(axes) >= robot.n_active or len(axes) < 3 else None
    return coords if coords is not None else arm_coordinates(robot)


def _substeps(text: str) -> int:
    """An argparse type: an integer >= 1."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return n


def add_simulate_command(sub) -> None:
    """Register ``simulate``."""
    s = sub.add_parser("simulate", help="closed-loop move of the tip on any arm (engines: pinocchio, mujoco, "
                                        "compiled)")
    add_robot_args(s)
    s.add_argument("--axes", default=None, help="Cartesian components of the tip (default: those it can move along)")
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
    s.add_argument("--substeps", type=_substeps, default=None,
                   help="integration steps per 2 ms control period (default: chosen from the plant's stiffness, at "
                        "least 4)")
    s.add_argument("--out", default="results/simulate", help="output directory")
    add_limits_arg(s)
    s.set_defaults(func=_cmd_simulate)
