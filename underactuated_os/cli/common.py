"""What the subcommands share: the robot arguments, loading the robot they name, number parsers, path checks.

The path checks run before any work: an output directory that cannot be created (``--out /proc/x``, an existing
file), an output file that is a directory (``--html DIR``) or an input file that is missing are refused with
:class:`~underactuated_os.exceptions.InvalidArgument` naming the option, which ``uos`` prints on one line (exit 2).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from ..exceptions import InvalidArgument

__all__ = ["add_limits_arg", "add_robot_args", "input_file", "limits_from_args", "load_from_args", "output_dir",
           "output_file", "positive", "positive_int"]


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def output_dir(path, option: str = "--out") -> Path:
    """The output directory ``path``, created now (with its parents) so that an unusable one is refused before the
    work starts.
    """
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise InvalidArgument(option, str(path), "it exists and is not a directory",
                              f"Pass a directory for {option} (or remove the file).")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InvalidArgument(option, str(path), f"the directory cannot be created ({_reason(e)})",
                              f"Pass a writable directory for {option}.") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise InvalidArgument(option, str(path), "the directory is not writable",
                              f"Pass a writable directory for {option}.")
    return p


def output_file(path, option: str) -> Path:
    """The output file ``path``: not a directory, in a directory that exists (or is created now) and is writable."""
    p = Path(path).expanduser()
    if p.is_dir():
        raise InvalidArgument(option, str(path), "it is a directory", f"Pass a file name for {option}, e.g. "
                                                                      f"{p / 'out'}.")
    try:
        output_dir(p.parent, option)
    except InvalidArgument as e:
        raise InvalidArgument(option, str(path), f"its directory {str(p.parent)!r} is unusable: {e.expected}",
                              f"Pass a file in a writable directory for {option}.") from None
    if p.exists() and not os.access(p, os.W_OK):
        raise InvalidArgument(option, str(path), "the file exists and is not writable",
                              f"Pass a writable file for {option}.")
    return p


def input_file(path, option: str) -> Path:
    """The input file ``path``: an existing, readable file."""
    p = Path(path).expanduser()
    if not p.exists():
        raise InvalidArgument(option, str(path), "no such file", f"Pass an existing file for {option}.")
    if not p.is_file():
        raise InvalidArgument(option, str(path), "it is not a file", f"Pass a file for {option}.")
    if not os.access(p, os.R_OK):
        raise InvalidArgument(option, str(path), "the file is not readable", f"Pass a readable file for {option}.")
    return p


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


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (substeps, jobs)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return n


def positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (x > 0 and np.isfinite(x)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return x
