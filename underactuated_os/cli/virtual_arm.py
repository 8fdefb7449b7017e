"""``uos virtual-arm ROBOT``: a plant run in real time and served over UDP on 127.0.0.1 (the rehearsal arm)."""

from __future__ import annotations

import argparse
import signal

from .common import add_robot_args, load_from_args, port_number, positive, positive_int

__all__ = ["add_virtual_arm_command"]


def _probability(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"must be a probability in [0, 1), got {text}")
    return x


def _cmd_virtual_arm(args) -> int:
    from ..realtime.safety import realtime_priority
    from ..realtime.virtual_arm import VirtualArmServer
    from ..simulation import Sensor

    if args.parent_pid is not None:  # started by a loop: end with it, SIGKILL included
        from ..studies.robustness.workers import die_with_parent

        die_with_parent(args.parent_pid)
    robot = load_from_args(args)
    sensor = None
    if args.counts or args.position_noise or args.velocity_noise:
        sensor = Sensor(counts_per_rev=args.counts, position_noise_std=args.position_noise,
                        velocity_noise_std=args.velocity_noise, seed=args.seed)
    q0 = None if args.q0 is None else robot.configuration(args.q0)
    server = VirtualArmServer(robot, q0, period_s=args.period, engine=args.engine, substeps=args.substeps,
                              sensor=sensor, brakes_engaged=not args.released, loss=args.loss, reorder=args.reorder,
                              delay_s=args.delay, stop_after_s=args.stop_after, freeze_after_s=args.freeze_after,
                              torque_timeout_s=args.torque_timeout, port=args.port, seed=args.seed)
    stop: list[int] = []
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda signum, frame: stop.append(signum))
    print(f"virtual arm listening on 127.0.0.1:{server.port} ({robot.name}, period {args.period * 1e3:g} ms, "
          f"engine {args.engine})", flush=True)
    with realtime_priority(args.priority):
        counters = server.serve(args.max_duration, should_stop=lambda: bool(stop))
    print("virtual arm stopped: " + ", ".join(f"{k} {v}" for k, v in counters.items()), flush=True)
    return 0


def add_virtual_arm_command(sub) -> None:
    """Register ``virtual-arm``."""
    s = sub.add_parser("virtual-arm", help="serve a simulated arm in real time over UDP on 127.0.0.1 (for "
                                           "`uos loop --arm virtual --port PORT`)")
    add_robot_args(s)
    s.add_argument("--port", type=port_number, default=47800,
                   help="UDP port on 127.0.0.1 (0: any free one; it is printed)")
    s.add_argument("--period", type=positive, default=0.002, help="the plant's period and state rate [s]")
    s.add_argument("--engine", choices=["pinocchio", "compiled", "mujoco"], default="pinocchio")
    s.add_argument("--substeps", type=positive_int, default=None, help="integration steps per period")
    s.add_argument("--q0", type=float, nargs="+", help="initial joint angles [rad] (a client's RESET restarts it)")
    s.add_argument("--released", action="store_true", help="start with the passive brakes released")
    s.add_argument("--counts", type=positive_int, default=None, help="encoder counts per revolution")
    s.add_argument("--position-noise", type=float, default=0.0, help="position noise std [rad]")
    s.add_argument("--velocity-noise", type=float, default=0.0, help="velocity noise std [rad/s]")
    s.add_argument("--loss", type=_probability, default=0.0, help="probability that a state packet is lost")
    s.add_argument("--reorder", type=_probability, default=0.0,
                   help="probability that a state packet is held back and sent after the next")
    s.add_argument("--delay", type=float, default=0.0, help="delay of every state packet [s]")
    s.add_argument("--stop-after", type=positive, default=None, help="no state packet after this time [s] (fault)")
    s.add_argument("--freeze-after", type=positive, default=None,
                   help="the state's timestamp and values freeze after this time [s] (fault)")
    s.add_argument("--torque-timeout", type=positive, default=0.05,
                   help="the torque falls to zero after this long without a command [s]")
    s.add_argument("--max-duration", type=positive, default=None, help="end after this long [s]")
    s.add_argument("--seed", type=int, default=0, help="seed of the loss and noise")
    s.add_argument("--priority", type=positive_int, default=None,
                   help="serve under SCHED_FIFO at this priority (1-99; Linux, root or CAP_SYS_NICE)")
    s.add_argument("--parent-pid", type=int, default=None, help="end when this process ends (set by `uos loop`)")
    s.set_defaults(func=_cmd_virtual_arm)
