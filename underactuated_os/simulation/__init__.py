"""Closed-loop simulation: one loop for every engine, its plant protocol, sensors, references and logs."""

from ..controllers.references import Constant, MinimumJerk, Ramp, Step
from .integrators import lock_impact
from .log import SimulationLog
from .lookahead import LookAhead, SingularityWarning, look_ahead
from .plant import Plant, engine_names, register_engine
from .run_size import check_run_size, run_periods
from .sensors import Sensor
from .simulator import Brakes, simulate

__all__ = [
    "Brakes",
    "Constant",
    "LookAhead",
    "MinimumJerk",
    "Plant",
    "Ramp",
    "Sensor",
    "SimulationLog",
    "SingularityWarning",
    "Step",
    "check_run_size",
    "engine_names",
    "lock_impact",
    "look_ahead",
    "register_engine",
    "run_periods",
    "simulate",
]
