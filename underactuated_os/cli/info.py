"""``uos info ROBOT``: a model summary, and ``uos list``: the arms that can be named."""

from __future__ import annotations

import numpy as np

from .common import add_robot_args, load_from_args

__all__ = ["add_info_commands"]


def _cmd_info(args) -> int:
    from ..exceptions import ActuationError
    from ..model import movable_joint_names

    try:
        robot = load_from_args(args)
    except ActuationError:
        if args.passive is not None:
            raise
        # No passive joint named and none in a spec: describe the arm with its last joint passive, and say so.
        args.passive = movable_joint_names(args.robot)[-1:]
        print(f"(no passive joint given: showing {args.passive[0]!r} as passive; choose with --passive JOINT ...)")
        robot = load_from_args(args)
    print(robot.summary())
    q = robot.neutral()
    terms = robot.terms(q, np.zeros(robot.nv))
    with np.printoptions(precision=5, suppress=True, linewidth=120):
        print("M at the neutral configuration [kg m^2]:")
        print(terms.M)
    return 0


def _cmd_list(args) -> int:
    from ..model import bundled_robots, erd_catalog

    catalog = erd_catalog()
    by_kind: dict[str, list[str]] = {}
    for entry in catalog:
        by_kind.setdefault(entry.kind, []).append(entry.name)
    print("bundled arms:", ", ".join(bundled_robots()))
    print("example-robot-data arms (fixed base; load as they are):", ", ".join(by_kind.get("arm", [])))
    if by_kind.get("tree"):
        print("example-robot-data trees (fixed base, branching joints; name the end effector with --tip FRAME):",
              ", ".join(by_kind["tree"]))
    refused = [(k, what) for k, what in (("mimic", "with mimic joints whose leaders move (lock=[...] in Python)"),
                                         ("floating", "floating-base (legged, humanoid, flying or on a vehicle)"),
                                         ("non-physical", "with non-physical inertials in their URDF"),
                                         ("no-urdf", "without a URDF (SDF only)"),
                                         ("broken", "whose URDF does not read")) if by_kind.get(k)]
    if refused:
        print("not listed (load_robot refuses them as they are): " + "; ".join(
            f"{len(by_kind[k])} {what}" for k, what in refused) + ". `uos list --all` names them.")
    if args.all:
        for entry in catalog:
            if entry.kind not in ("arm", "tree"):
                print(f"  {entry.name}: {entry.kind}: {entry.reason.splitlines()[0][:160]}")
    return 0


def add_info_commands(sub) -> None:
    """Register ``info`` and ``list``."""
    s = sub.add_parser("info", help="print a robot's model summary (joints, passive ones, armature, damping)")
    add_robot_args(s)
    s.set_defaults(func=_cmd_info)
    s = sub.add_parser("list", help="list the bundled arms and the example-robot-data arms that load")
    s.add_argument("--all", action="store_true", help="also name the example-robot-data robots that are refused, "
                                                      "and why")
    s.set_defaults(func=_cmd_list)
