"""Closed-loop simulation: one loop for every engine, its plant protocol, sensors, the hardware model (motors,
encoders, delays, torque perturbation profiles), references, logs, and the integration step chosen from the plant's
stiffness.
"""

from ..controllers.references import Constant, MinimumJerk, Ramp, Step
from .delay import DelayLine
from .disturbance import Disturbance, Wrench, wrench_at
from .hardware import Encoder, Hardware, Motor
from .integrators import lock_impact
from .log import SimulationLog
from .lookahead import LookAhead, SingularityWarning, look_ahead
from .plant import Plant, engine_names, register_engine
from .profiles import BandLimitedNoise, RandomSteps
from .report import component_unit, event_lines, run_name
from .run_size import check_run_size, run_periods
from .sensors import Sensor
from .simulator import Brakes, simulate
from .stick_slip import StickSlip
from .stiffness import StepControl, Stiffness, closed_loop_pole, linearized_dynamics, rk4_amplification, stiffness

__all__ = [
    "BandLimitedNoise",
    "Brakes",
    "Constant",
    "DelayLine",
    "Disturbance",
    "Encoder",
    "Hardware",
    "LookAhead",
    "MinimumJerk",
    "Motor",
    "Plant",
    "Ramp",
    "RandomSteps",
    "Sensor",
    "SimulationLog",
    "SingularityWarning",
    "Step",
    "StepControl",
    "StickSlip",
    "Stiffness",
    "Wrench",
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
    "wrench_at",
]
