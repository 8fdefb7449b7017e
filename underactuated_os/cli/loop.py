"""``uos loop ROBOT``: the real-time control loop against the in-process simulated arm, MuJoCo, or the virtual arm
over UDP (started here, or already running with ``--port``), with its timing and safe stop.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import add_robot_args, load_from_args, output_dir, port_number, positive, positive_int, robot_options

__all__ = ["add_loop_command"]


def _setup(args, robot):
    """(controller, reference, q0) of the run: the paper's step experiment on arai2dof, else a tip step."""
    from ..controllers import OperationalSpaceController, PIDGains
    from ..studies.paper.experiments import setup_experiment
    from ..studies.tip_move import default_coords, step_reference

    if args.robot == "arai2dof" and args.q0 is None and not args.passive:
        s = setup_experiment(args.experiment, robot=robot)
        return s.controller, s.reference, s.q0
    coords = default_coords(robot)
    names = list(coords.names[: robot.n_active])
    q0 = robot.configuration(np.array(args.q0 if args.q0 is not None else [0.4] * robot.nv, dtype=float))
    ctrl = OperationalSpaceController(robot, coords, names, PIDGains.triple_pole(args.pole), dt=args.period)
    return ctrl, step_reference(coords.value(q0)[ctrl.active_rows], args.step, args.duration), q0


def _cmd_loop(args) -> int:
    from ..realtime import ControlLoop, SimulatedArm
    from ..realtime.process import VirtualArmProcess
    from ..realtime.udp_client import VirtualArmClient

    out = output_dir(args.out)
    robot = load_from_args(args)
    ctrl, reference, q0 = _setup(args, robot)
    child = None
    if args.arm == "virtual":
        port = args.port
        if port is None:
            child = VirtualArmProcess(args.robot, passive=robot.passive_joints, period_s=args.period,
                                      **robot_options(args),  # the child loads the same arm
                                      loss=args.loss or None, delay=args.delay or None, reorder=args.reorder or None)
            port = child.start()
            print(f"started the virtual arm (pid {child.pid}) on 127.0.0.1:{port}")
        arm = VirtualArmClient(robot, port, q0=q0, brakes_engaged=True)
    else:
        engine = "mujoco" if args.arm == "mujoco" else "pinocchio"
        arm = SimulatedArm(robot, q0, period_s=args.period, engine=engine,
                           timing="ideal" if args.ideal else "realtime")
    try:
        loop = ControlLoop(arm, ctrl, reference=reference, duration_s=args.duration, period_s=args.period,
                           law=args.law, torque_limit=args.torque_limit, watchdog_s=args.watchdog,
                           max_overruns=args.max_overruns, priority=args.priority, log_path=Path(out) / "loop")
        print(f"running the loop on the {arm.name} for {args.duration:g} s (SIGINT or SIGTERM stops it safely)",
              flush=True)
        result = loop.run()
    finally:
        if child is not None:
            child.stop()
    timing = result.log.meta["timing"]
    lat, jit = timing["latency_s"], timing["jitter_s"]

    def ms(x):
        return "n/a" if x is None else f"{x * 1e3:.3f}"

    print(f"{arm.name}, law {args.law}, period {args.period * 1e3:g} ms: {timing['periods']} periods, latency p50 "
          f"{ms(lat['p50'])} / p99 {ms(lat['p99'])} / max {ms(lat['max'])} ms, jitter p99 {ms(jit['p99'])} / max "
          f"{ms(jit['max'])} ms, {timing['overruns']} overruns")
    warning = skipped_warning(timing)
    if warning:
        print(warning)
    if len(result.log):
        print(f"final error {np.abs(result.log.error[-1]).max():.3e}")
    print(f"stopped: {result.reason}; safe state {'commanded' if result.safe else 'NOT confirmed'}; "
          f"wrote {result.path}")
    return result.exit_code


def skipped_warning(timing: dict, fraction: float = 0.05) -> str | None:
    """A warning line when more than ``fraction`` of the run's deadlines were skipped after overruns, else None."""
    skipped = int(timing.get("skipped_deadlines", 0))
    planned = int(timing["periods"]) + skipped
    if planned == 0 or skipped <= fraction * planned:
        return None
    return (f"warning: {skipped} of {planned} deadlines skipped ({100 * skipped / planned:.0f} %): this machine did "
            f"not keep the {timing['period_s'] * 1e3:g} ms period; raise --period, use --priority (SCHED_FIFO) or "
            f"unload the machine before trusting the run")


def add_loop_command(sub) -> None:
    """Register ``loop``."""
    s = sub.add_parser("loop", help="run the real-time control loop on a simulated or virtual arm (UDP)")
    add_robot_args(s)
    s.add_argument("--arm", choices=["sim", "mujoco", "virtual"], default="virtual",
                   help="the arm: in-process simulator, MuJoCo, or the virtual arm over UDP (default)")
    s.add_argument("--port", type=port_number, default=None,
                   help="a running `uos virtual-arm`'s port (default: start one)")
    s.add_argument("--ideal", action="store_true", help="with --arm sim/mujoco: ideal timing (no waiting)")
    s.add_argument("--experiment", choices=["fig6a", "fig6b"], default="fig6a", help="arai2dof's step experiment")
    s.add_argument("--q0", type=float, nargs="+", help="start angles [rad] (other arms; default 0.4 each)")
    s.add_argument("--step", type=float, default=0.01, help="other arms: move of the first component [m]")
    s.add_argument("--pole", type=positive, default=10.0, help="other arms: triple pole [rad/s]")
    s.add_argument("--duration", type=positive, default=3.0, help="run length [s], a whole number of periods")
    s.add_argument("--period", type=positive, default=0.002, help="control period [s]")
    s.add_argument("--law", choices=["python", "compiled"], default="python", help="the control law's evaluation")
    s.add_argument("--torque-limit", type=positive, default=None, help="stop when a torque exceeds this [N m]")
    s.add_argument("--watchdog", type=positive, default=None, help="longest time without a new sample [s]")
    s.add_argument("--max-overruns", type=positive_int, default=10, help="overruns in a row before a safe stop")
    s.add_argument("--priority", type=positive_int, default=None,
                   help="run the loop under SCHED_FIFO at this priority (1-99; Linux, root or CAP_SYS_NICE)")
    s.add_argument("--loss", type=float, default=0.0, help="started virtual arm: state packet loss probability")
    s.add_argument("--reorder", type=float, default=0.0, help="started virtual arm: reordering probability")
    s.add_argument("--delay", type=float, default=0.0, help="started virtual arm: state packet delay [s]")
    s.add_argument("--out", default="results/loop", help="output directory (loop.npz, loop.csv)")
    s.set_defaults(func=_cmd_loop)
