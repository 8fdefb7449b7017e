"""Operational coordinates p(q): Cartesian, polar, joint, orientation (whole, pointing, Euler), user-defined, stacks."""

from .base import CoordinateState, OperationalCoordinates, Stack
from .cartesian import Cartesian
from .euler import EulerAngles
from .function import FunctionCoordinates
from .joint import JointCoordinates
from .orientation import Orientation
from .pointing import PointingDirection
from .polar import Polar

__all__ = [
    "Cartesian",
    "CoordinateState",
    "EulerAngles",
    "FunctionCoordinates",
    "JointCoordinates",
    "OperationalCoordinates",
    "Orientation",
    "PointingDirection",
    "Polar",
    "Stack",
]
