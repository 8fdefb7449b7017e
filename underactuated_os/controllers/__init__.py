"""Controllers: operational-space control of passive-joint arms (eq. (9)-(11)), its gains and its one law."""

from .gains import PID, PIDGains
from .law import eq11_torque, pid_acceleration, square_system, square_system_torque
from .operational_space import ControlCommand, OperationalSpaceController

__all__ = ["PID", "ControlCommand", "OperationalSpaceController", "PIDGains", "eq11_torque", "pid_acceleration",
           "square_system", "square_system_torque"]
