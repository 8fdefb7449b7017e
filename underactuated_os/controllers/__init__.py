"""Controllers: operational-space control of passive-joint arms (eq. (9)-(11)), its gains and its one law."""

from .breakaway import BreakawayState
from .friction_compensation import FrictionCompensation
from .gains import PID, PIDGains
from .law import eq11_torque, pid_acceleration, square_system, square_system_torque
from .operational_space import ControlCommand, OperationalSpaceController
from .passive_stuck import STUCK_POLICIES, PassiveStuckDetector, StuckPassiveSupervisor, predicted_accelerations
from .sampled import SampledDampingController, effective_mass, needs_sampled_damping

__all__ = ["PID", "STUCK_POLICIES", "BreakawayState", "ControlCommand", "FrictionCompensation",
           "OperationalSpaceController", "PIDGains", "PassiveStuckDetector", "SampledDampingController",
           "StuckPassiveSupervisor", "effective_mass", "eq11_torque", "needs_sampled_damping", "pid_acceleration",
           "predicted_accelerations", "square_system", "square_system_torque"]
