"""``uos info ROBOT``: a model summary, and ``uos list``: the arms that can be named."""

from __future__ import annotations

import numpy as np

from .common import add_robot_args, load_from_args

__all__ = ["add_info_commands"]


def _cmd_info(args) -> int:
    robot = load_from_args(args)
    print(robot.summary())
    q = robot.neutral()
    terms = robot.terms(q, np.zeros(robot.nv))
    with np.printoptions(precision=5, suppress=True, linewidth=120):
        print("M at the neutral configuration [kg m^2]:")
        print(terms.M)
    return 0


def _cmd_list(args) -> int:
    from ..model import bundled_robots, erd_names

    print("bundled arms:", ", ".join(bundled_robots()))
    print("example-robot-data:", ", ".join(erd_names()))
    return 0


def add_info_commands(sub) -> None:
    """Register ``info`` and ``list``."""
    s = sub.add_parser("info", help="print a robot's model summary (joints, passive ones, armature, damping)")
    add_robot_args(s)
    s.set_defaults(func=_cmd_info)
    s = sub.add_parser("list", help="list the bundled arms and the example-robot-data names")
    s.set_defaults(func=_cmd_list)
