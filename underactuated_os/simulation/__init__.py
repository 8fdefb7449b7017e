"""Closed-loop simulation: one loop for every engine, its plant protocol, sensors, references, logs, and the
integration step chosen from the plant's stiffness.
"""

from ..controllers.references import Constant, MinimumJerk, Ramp, Step
from .disturbance import Disturbance, wrench_at
from .integrators import lock_impact
from .log import SimulationLog
from .lookahead import LookAhead, SingularityWarning, look_ahead
from .plant import Plant, engine_names, register_engine
from .run_size import check_run_size, run_periods
from .sensors import Sensor
from .simulator import Brakes, simulate
from .stick_slip import StickSlip
from .stiffness import StepControl, Stiffness, closed_loop_pole, linearized_dynamics, rk4_amplification, stiffness

__all__ = [
    "Brakes",
    "Constant",
    "Disturbance",
    "LookAhead",
    "MinimumJerk",
    "Plant",
    "Ramp",
    "Sensor",
    "SimulationLog",
    "SingularityWarning",
    "Step",
    "StepControl",
    "StickSlip",
    "Stiffness",
    "closed_loop_pole",
    "check_run_size",
    "engine_names",
    "linearized_dynamics",
    "lock_impact",
    "look_ahead",
    "register_engine",
    "rk4_amplification",
    "run_periods",
    "simulate",
    "stiffness",
    "wrench_at",
]
