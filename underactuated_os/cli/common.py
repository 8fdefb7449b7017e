"""What the subcommands share: the robot arguments, loading the robot they name, number parsers."""

from __future__ import annotations

import argparse

import numpy as np

__all__ = ["add_robot_args", "load_from_args", "positive"]


def add_robot_args(p: argparse.ArgumentParser) -> None:
    """The robot positional and ``--passive``, ``--tip``, ``--payload-kg``."""
    p.add_argument("robot", nargs="?", default="arai2dof",
                   help="bundled arm, URDF path or example-robot-data name (default: arai2dof)")
    p.add_argument("--passive", nargs="+", metavar="JOINT",
                   help="passive joints (overrides the sidecar spec; a joint made passive keeps its rotor inertia "
                   "and friction from the spec, as a failed motor does)")
    p.add_argument("--tip", help="end-effector frame (overrides the sidecar spec)")
    p.add_argument("--payload-kg", type=float, default=None, help="point mass attached at the tip [kg]")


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
