"""Closed-loop simulation: one loop for every engine, its plant protocol, sensors, references, logs, and the
integration step chosen from the plant's stiffness.
"""

from ..controllers.references import Constant, MinimumJerk, Ramp, Step
from .integrators import lock_impact
from .log import SimulationLog
from .lookahead import LookAhead, SingularityWarning, look_ahead
from .plant import Plant, engine_names, register_engine
from .report import component_unit, event_lines, run_name
from .run_size import check_run_size, run_periods
from .sensors import Sensor
from .simulator import Brakes, simulate
from .stiffness import StepControl, Stiffness, closed_loop_pole, linearized_dynamics, rk4_amplification, stiffness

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
    "StepControl",
    "Stiffness",
    "closed_loop_pole",
    "check_run_size",
    "component_unit",
    "engine_names",
    "event_lines",
    "linearized_dynamics",
    "lock_impact",
    "look_ahead",
    "register_engine",
    "rk4_amplification",
    "run_name",
    "run_periods",
    "simulate",
    "stiffness",
]
