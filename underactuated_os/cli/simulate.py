"""``uos simulate ROBOT``: a closed-loop move of the tip on any arm, on any engine, with its log and plot."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .common import add_limits_arg, add_robot_args, limits_from_args, load_from_args, positive

__all__ = ["add_simulate_command"]


def _cmd_simulate(args) -> int:
    from ..controllers import OperationalSpaceController, PIDGains
    from ..coordinates import Cartesian, JointCoordinates, Stack
    from ..simulation import MinimumJerk, simulate
    from ..singularity import typical_row_scale
    from ..studies.arms import ARM_SCENARIOS, arm_coordinates, with_orientation_components
    from ..viz import plot_response

    scenario = ARM_SCENARIOS.get(args.robot)
    robot = load_from_args(args)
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
    if args.active:  # partial orientation by name (roll, pitch, yaw, xaxis_x, ...): coordinates, not rx, ry, rz
        coords = with_orientation_components(robot, coords, list(args.active) + list(args.switch_to or []))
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
    # "compiled": the plant's period in C, the loop (singularity checks and policies included) in Python
    log = simulate(robot, ctrl, q0, None, args.duration, reference=reference, policy=args.policy,
                   switch_to=args.switch_to, engine=args.engine, limits=limits_from_args(args))
    out = Path(args.out)
    log.save(out / "simulate")
    plot_response(log, out / "simulate.png", title=f"{robot.name} ({args.engine}): {active[0]} moves {args.step}")
    print(f"{robot.name} on {args.engine}: passive {list(robot.passive_joints)}, active components {active}; final "
          f"error {np.abs(log.error[-1]).max():.3e} after {args.duration} s; wrote {out / 'simulate.npz'}, .csv, .png")
    return 0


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
                   help="active components (default: the first r of --axes); besides the tip's x, y, z these may "
                        "be partial orientation: roll, pitch, yaw (Euler angles) or <a>axis_<c>, the world "
                        "component c of the tip's axis a (e.g. xaxis_x xaxis_y)")
    s.add_argument("--step", type=float, default=0.01, help="move of the first active component [m] (min. jerk)")
    s.add_argument("--duration", type=positive, default=2.0,
                   help="simulated time [s], a whole number of control periods (0.002 s)")
    s.add_argument("--pole", type=positive, default=10.0, help="triple pole [rad/s]")
    s.add_argument("--policy", choices=["raise", "brake", "switch"], default="raise",
                   help="near a dynamic singularity: stop with an error, engage the brakes, or switch the active "
                        "components to --switch-to (default raise)")
    s.add_argument("--switch-to", nargs="+", metavar="COMPONENT", help="components made active by --policy switch")
    s.add_argument("--q0", type=float, nargs="+",
                   help="initial joint angles [rad] (default: the arm's scenario posture, else 0.4 each)")
    s.add_argument("--out", default="results/simulate", help="output directory")
    add_limits_arg(s)
    s.set_defaults(func=_cmd_simulate)
