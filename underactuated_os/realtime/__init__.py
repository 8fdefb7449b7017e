"""Running a controller on an arm: the arm interface a driver implements, the real-time control loop with its
timing and safe stops, the in-process simulated arm, and the virtual arm served over UDP on 127.0.0.1.

Modules: :mod:`.interface` (:class:`ArmInterface`, :class:`Measurement`), :mod:`.clock` (monotonic and ideal
clocks), :mod:`.loop` (:class:`ControlLoop`, :class:`LoopResult`), :mod:`.safety` (watchdog, limits, signals),
:mod:`.timing` (latency and jitter statistics), :mod:`.compiled_law` (the compiled law in the loop),
:mod:`.simulated` (:class:`SimulatedArm`), :mod:`.protocol` (the UDP messages), :mod:`.udp_client`
(:class:`VirtualArmClient`), :mod:`.virtual_arm` (:class:`VirtualArmServer`), :mod:`.process` (the virtual arm in
a child process that dies with its parent).
"""

from .clock import IdealClock, MonotonicClock
from .interface import ArmInterface, Measurement
from .loop import COMPLETED, ControlLoop, LoopResult
from .process import VirtualArmProcess
from .simulated import SimulatedArm
from .timing import TimingStats
from .udp_client import VirtualArmClient
from .virtual_arm import VirtualArmServer

__all__ = [
    "COMPLETED",
    "ArmInterface",
    "ControlLoop",
    "IdealClock",
    "LoopResult",
    "Measurement",
    "MonotonicClock",
    "SimulatedArm",
    "TimingStats",
    "VirtualArmClient",
    "VirtualArmProcess",
    "VirtualArmServer",
]
