"""What the subcommands share: the robot arguments, loading the robot they name, number parsers."""

from __future__ import annotations

import argparse

import numpy as np

__all__ = ["add_limits_arg", "add_robot_args", "limits_from_args", "load_from_args", "positive"]


def add_robot_args(p: argparse.ArgumentParser) -> None:
    """The robot positional and ``--passive``, ``--tip``, ``--payload-kg``."""
    p.add_argument("robot", nargs="?", default="arai2dof",
                   help="bundled arm, URDF path or example-robot-data name (default: arai2dof)")
    p.add_argument("--passive", nargs="+", metavar="JOINT",
                   help="passive joints (overrides the sidecar spec; a joint made passive keeps its rotor inertia "
                   "and friction from the spec, as a failed motor does)")
    p.add_argument("--tip", help="end-effector frame (overrides the sidecar spec)")
    p.add_argument("--payload-kg", type=float, default=None, help="point mass attached at the tip [kg]")


def add_limits_arg(p: argparse.ArgumentParser) -> None:
    """``--allow-large``: lift the size limits (:mod:`underactuated_os.sizes`) checked before the work starts."""
    p.add_argument("--allow-large", action="store_true",
                   help="run even when the estimated memory (> 2 GB) or time (> a day) is past the default limits")


def limits_from_args(args):
    """The :class:`~underactuated_os.sizes.SizeLimits` the arguments ask for: none with ``--allow-large``."""
    from ..sizes import DEFAULT_LIMITS, UNLIMITED

    return UNLIMITED if getattr(args, "allow_large", False) else DEFAULT_LIMITS


def load_from_args(args):
    """The robot the arguments name; an arm with a known scenario gets that scenario's passive joint by default."""
    from ..model import Payload, load_robot
    from ..studies.arms import ARM_SCENARIOS

    scenario = ARM_SCENARIOS.get(args.robot)
    if scenario is not None and args.passive is None:
        args.passive = list(scenario.passive)  # the arm's scenario: a passive joint that works
    payload = Payload(args.payload_kg, frame=args.tip or "tip") if args.payload_kg else None
    return load_robot(args.robot, passive=args.passive, tip=args.tip, payload=payload)


def positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (x > 0 and np.isfinite(x)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return x
