"""``uos simulate ROBOT``: a closed-loop move of the tip on any arm, on any engine, with its log and plot."""

from __future__ import annotations

import sys

import numpy as np

from .common import add_limits_arg, add_robot_args, limits_from_args, load_from_args, output_dir, positive, positive_int

__all__ = ["add_simulate_command"]


def _cmd_simulate(args) -> int:
    from ..progress import set_quiet
    from ..simulation.report import component_unit, event_lines, run_name
    from ..studies.arms import ARM_SCENARIOS
    from ..studies.tip_move import simulate_tip_move
    from ..viz import plot_response

    set_quiet(args.quiet)
    if args.policy == "switch" and not args.switch_to:
        print("uos: error: --policy switch needs --switch-to COMPONENT ... (the components to make active)",
              file=sys.stderr)
        return 2
    out = output_dir(args.out if args.out is not None else DEFAULT_OUT)
    robot = load_from_args(args)
    move = simulate_tip_move(robot, scenario=ARM_SCENARIOS.get(args.robot), axes=args.axes, active=args.active,
                             switch_to=args.switch_to, q0=args.q0, step_m=args.step, duration_s=args.duration,
                             pole_rad_s=args.pole, policy=args.policy, engine=args.engine, substeps=args.substeps,
                             limits=limits_from_args(args), orientation=args.orientation,
                             compensation=args.friction_compensation,
                             on_advice=lambda a: print(a.describe(args.robot, robot.passive_joints)))
    log = move.log
    # --out DIR: one stable name, DIR/simulate.*; by default every run its own name (never overwritten)
    stem = out / ("simulate" if args.out is not None else run_name("simulate", robot.name, robot.passive_joints))
    log.save(stem)
    unit = component_unit(move.active[0])
    step = f"{args.step * 1e3:g} mm" if unit == "mm" else f"{args.step:g} {unit or ''}".rstrip()
    plot_response(log, stem.with_suffix(".png"), robot=robot,
                  title=f"{robot.name} ({args.engine}): {move.active[0]} moves {step}")
    for line in event_lines(log, EVENT_KINDS):
        print(line)
    errors = ", ".join(_error_text(n, e, component_unit(n)) for n, e in zip(move.active, log.error[-1], strict=False))
    print(f"{robot.name} on {move.engine}: passive {list(robot.passive_joints)}, active components "
          f"{list(move.active)}; final error {errors} after {args.duration:g} s ({log.meta['substeps']} integration "
          f"substeps per period, {log.meta['substeps_mode']}); peak torque {np.abs(log.tau).max():.3g} N m")
    if move.meta.get("controller") == "SampledDampingController":
        print("the law's model takes the viscous friction over the control period (SampledDampingController: the "
              "plant's damped modes are fast against it)")
    if move.meta.get("stuck_policy"):
        print(f"a passive joint has dry friction: the move ran in StuckPassiveSupervisor(policy="
              f"{move.meta['stuck_policy']!r}) (while it sticks the law takes it as locked); "
              f"{len(log.events_of('passive_stuck'))} stuck report(s), {len(log.events_of('passive_released'))} "
              "release(s)")
    if move.meta.get("compensation", "none") != "none":
        print(f"the controller compensates the arm's dry friction ({move.meta['compensation']}: "
              "FrictionCompensation" + ("(breakaway=True)" if move.meta["compensation"] == "breakaway" else "") + ")")
    elif args.friction_compensation not in (None, "none"):  # asked for, but there is nothing to compensate
        print(f"--friction-compensation {args.friction_compensation}: {robot.name} has no dry friction, so the "
              "controller compensates none (give the arm some with --friction N_M|JOINT=N_M ...)")
    print(f"wrote {stem.with_suffix('.npz')}, .csv, .png; replay it in 3-D: uos view {stem.with_suffix('.npz')} "
          f"(--html OUT.html for a file)")
    return 0


EVENT_KINDS = ("singularity", "brake", "switch", "switch_back", "fallback", "stop", "limit", "error")
"""The events ``uos simulate`` prints, one line each (every event stays in the log's ``events``)."""
DEFAULT_OUT = "results/simulate"
"""Where ``uos simulate`` writes without ``--out``: files named after the run."""


def _error_text(name: str, error: float, unit: str) -> str:
    scale = 1e3 if unit == "mm" else 1.0
    return f"{name} {abs(float(error)) * scale:.3g} {unit}".rstrip() if np.isfinite(error) else f"{name} {error}"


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
    s.add_argument("--out", default=None,
                   help="output directory; files DIR/simulate.npz, .csv, .png (one stable name). Default: "
                        f"{DEFAULT_OUT}/ with files named after the run, "
                        "simulate-ROBOT-passive-JOINTS-YYYYMMDDTHHMMSS.*")
    s.add_argument("--friction-compensation", choices=["none", "smooth", "breakaway"], default=None,
                   help="the controller's compensation of the arm's dry friction (default none): the smooth tanh "
                        "form, or with the active joints' static level at rest when the law asks them to move "
                        "(docs/breakaway.md); nothing on an arm without dry friction")
    s.add_argument("--quiet", action="store_true", help="no progress line on stderr (the first compile)")
    add_limits_arg(s)
    s.set_defaults(func=_cmd_simulate)
