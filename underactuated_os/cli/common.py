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

__all__ = ["add_limits_arg", "add_physics_args", "add_robot_args", "forget_created_dirs", "input_file",
           "limits_from_args", "load_from_args", "output_dir", "output_file", "physics_from_args", "port_number",
           "positive", "positive_int", "remove_created_dirs", "robot_options"]


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


_CREATED: list[Path] = []
"""The directories :func:`output_dir` created in this process, parents first."""


def forget_created_dirs() -> None:
    """Forget the directories :func:`output_dir` created so far (a command starts: those of an earlier command in
    the same process, which succeeded, are not its to remove).
    """
    _CREATED.clear()


def remove_created_dirs() -> list[Path]:
    """Remove the directories :func:`output_dir` created that are still empty (a failed command leaves none
    behind), deepest first; returns the removed ones.
    """
    removed = []
    while _CREATED:
        d = _CREATED.pop()
        try:
            d.rmdir()  # only when empty
            removed.append(d)
        except OSError:
            pass
    return removed


def output_dir(path, option: str = "--out") -> Path:
    """The output directory ``path``, created now (with its parents) so that an unusable one is refused before the
    work starts; the directories it creates are removed by :func:`remove_created_dirs` if the command then fails
    before writing there.
    """
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise InvalidArgument(option, str(path), "it exists and is not a directory",
                              f"Pass a directory for {option} (or remove the file).")
    missing = [d for d in (p, *p.parents) if not d.exists()][::-1]  # parents first
    try:
        p.mkdir(parents=True, exist_ok=True)
        _CREATED.extend(d.absolute() for d in missing)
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
    add_physics_args(p)


def add_physics_args(p: argparse.ArgumentParser) -> None:
    """``--gravity GX GY GZ``, ``--friction``, ``--static-friction``: the arm's world and dry friction, passed to
    :func:`~underactuated_os.model.load_robot` by :func:`physics_from_args`.
    """
    p.add_argument("--gravity", nargs="+", metavar=("GX", "GY GZ"), default=None,
                   help="gravity in the world frame [m/s^2], 3 numbers (default: the sidecar's, else 0 0 -9.81; "
                        "e.g. --gravity 0 0 0 for none, --gravity 0 -9.81 0 for an arm drawn in the x-y plane)")
    p.add_argument("--friction", nargs="+", metavar="N_M|JOINT=N_M", default=None,
                   help="Coulomb (dry, sliding) friction [N m (N)]: one number for every joint, or JOINT=VALUE ... "
                        "(overrides the URDF's <dynamics friction> and the sidecar's [friction])")
    p.add_argument("--static-friction", nargs="+", metavar="N_M|JOINT=N_M", default=None,
                   help="breakaway friction [N m (N)], >= the Coulomb level: one number or JOINT=VALUE ... (default: "
                        "the Coulomb level)")
    p.add_argument("--stribeck-velocity", nargs="+", metavar="RAD_S|JOINT=RAD_S", default=None,
                   help="Stribeck velocity [rad/s (m/s)]: the speed over which the friction falls from its breakaway "
                        "to its Coulomb level, one number or JOINT=VALUE ... (default: the sidecar's, else 0: the "
                        "level drops at breakaway)")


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
    return load_robot(args.robot, passive=args.passive, tip=args.tip, payload=payload, **physics_from_args(args))


def physics_from_args(args) -> dict:
    """``gravity=``, ``friction=``, ``static_friction=`` of :func:`~underactuated_os.model.load_robot` from the
    options of :func:`add_physics_args` (None where not given); malformed values are refused with
    :class:`~underactuated_os.exceptions.InvalidArgument` naming the option.
    """
    return {"gravity": _gravity(getattr(args, "gravity", None)),
            "friction": _per_joint_option(getattr(args, "friction", None), "--friction"),
            "static_friction": _per_joint_option(getattr(args, "static_friction", None), "--static-friction"),
            "stribeck_velocity": _per_joint_option(getattr(args, "stribeck_velocity", None), "--stribeck-velocity",
                                                   unit="rad/s (m/s)")}


def robot_options(args) -> dict:
    """The robot options of ``args`` other than the robot and ``--passive``, as ``{option name: value}`` for a child
    ``uos`` command (``VirtualArmProcess(**options)``): the child loads the same arm.
    """
    names = ("tip", "payload_kg", "gravity", "friction", "static_friction", "stribeck_velocity")
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}


def _gravity(tokens) -> np.ndarray | None:
    """``--gravity GX GY GZ`` as 3 finite numbers [m/s^2] (None when not given)."""
    if tokens is None:
        return None
    fix = "Pass --gravity GX GY GZ, 3 finite numbers in the world frame [m/s^2], e.g. --gravity 0 0 -9.81."
    values = []
    for t in tokens:
        try:
            values.append(float(t))
        except ValueError:
            raise InvalidArgument("--gravity", " ".join(tokens), f"{t!r} is not a number", fix) from None
    if len(values) != 3:
        raise InvalidArgument("--gravity", " ".join(tokens), f"it must be 3 numbers [m/s^2], got {len(values)}", fix)
    if not np.isfinite(values).all():
        raise InvalidArgument("--gravity", " ".join(tokens), "every entry must be finite [m/s^2]", fix)
    return np.array(values)


def _per_joint_option(tokens, option: str, unit: str = "N m (N)") -> float | dict[str, float] | None:
    """``OPTION VALUE`` (every joint) or ``OPTION JOINT=VALUE ...`` as a number or ``{joint: number}`` (None when not
    given; a joint given twice is refused); the joint names are checked by
    :func:`~underactuated_os.model.load_robot`.
    """
    if tokens is None:
        return None
    fix = f"Pass {option} VALUE (every joint) or {option} JOINT=VALUE ... [{unit}], finite and >= 0."

    def number(text: str, field: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise InvalidArgument(field, text, "it is not a number", fix) from None
        if not np.isfinite(x):
            raise InvalidArgument(field, text, f"it must be finite [{unit}]", fix)
        if x < 0:  # here, so that the message names the option (load_robot's names its keyword friction=)
            raise InvalidArgument(field, x, f"it must be >= 0 [{unit}]", fix)
        return x

    if len(tokens) == 1 and "=" not in tokens[0]:
        return number(tokens[0], option)
    table: dict[str, float] = {}
    for t in tokens:
        joint, eq, value = t.partition("=")
        if not eq or not joint:
            raise InvalidArgument(option, " ".join(tokens), f"{t!r} is not JOINT=VALUE", fix)
        if joint in table:
            raise InvalidArgument(option, " ".join(tokens), f"it gives {joint} twice", f"Give each joint once. {fix}")
        table[joint] = number(value, f"{option} {joint}")
    return table


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (substeps, jobs)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return n


def port_number(text: str) -> int:
    """An argparse type: a UDP port, an integer in 0..65535 (0: any free one)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"must be a UDP port in 0..65535 (0: any free one), got {text}")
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
