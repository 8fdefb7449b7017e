"""Controllers: operational-space control of passive-joint arms (eq. (9)-(11)), its gains and its one law."""

from .gains import PID, PIDGains
from .law import eq11_torque, pid_acceleration, square_system, square_system_torque
from .operational_space import ControlCommand, OperationalSpaceController
from .sampled import SampledDampingController, effective_mass, needs_sampled_damping

__all__ = ["PID", "ControlCommand", "OperationalSpaceController", "PIDGains", "SampledDampingController",
           "effective_mass", "eq11_torque", "needs_sampled_damping", "pid_acceleration", "square_system",
           "square_system_torque"]
