r"""The campaign's hardware axes: the :class:`~underactuated_os.simulation.hardware.Hardware` a run of an axis gets.

:func:`run_hardware` turns one perturbation into the run's ``Hardware`` (None for the axes that are not the
hardware's), with the seed the run drew for its sensors and motors:

=======================  ==========  ================================================================================
axis                     size        the run's hardware
=======================  ==========  ================================================================================
``quantization``         counts/rev  an :class:`~underactuated_os.simulation.hardware.Encoder` of that resolution on
                                     every joint, velocity by backward difference (the numbers of the former
                                     ``Sensor(counts_per_rev=...)``, bit for bit)
``delay``                samples     ``command_delay_periods``: the torque applied is the one computed k periods
                                     earlier (the numbers of the former ``DelayedSupervisor``, bit for bit)
``measurement_delay``    samples     ``measurement_delay_periods``: the controller sees the state of k periods earlier
``torque_noise``         N m         Gaussian noise of that std on every motor torque, a fresh draw every period
``torque_lag``           s           a first-order torque response of that time constant on every motor
``torque_steps``         N m         :class:`~underactuated_os.simulation.profiles.RandomSteps`: +-size on every motor,
                                     a random sign every :data:`STEP_INTERVAL_S`
``torque_band_noise``    N m         :class:`~underactuated_os.simulation.profiles.BandLimitedNoise` of that std,
                                     band :data:`NOISE_BANDWIDTH_HZ`
=======================  ==========  ================================================================================

The torque perturbations act on the motors (the active joints). The Coulomb and static friction axes are the
plant's (:mod:`.friction_axes`), and disturbances on the passive joints come with ``simulate``'s disturbance hook.
"""

from __future__ import annotations

from ...model import Robot
from ...simulation import BandLimitedNoise, Encoder, Hardware, Motor, RandomSteps
from .axes import Perturbation

__all__ = ["HARDWARE_AXES", "NOISE_BANDWIDTH_HZ", "STEP_INTERVAL_S", "run_hardware"]

HARDWARE_AXES = ("quantization", "delay", "measurement_delay", "torque_noise", "torque_lag", "torque_steps",
                 "torque_band_noise")
"""The axes :func:`run_hardware` builds a ``Hardware`` for."""

STEP_INTERVAL_S = 0.25
"""How long each level of the ``torque_steps`` axis holds [s]."""

NOISE_BANDWIDTH_HZ = 5.0
"""The bandwidth of the ``torque_band_noise`` axis [Hz] (the closed loop's band: the paper's gains put its poles
near 2 Hz)."""


def run_hardware(perturbation: Perturbation, robot: Robot, seed: int) -> Hardware | None:
    """The ``Hardware`` of a run of ``perturbation`` on ``robot`` (None when its axis is not a hardware axis).

    Args:
        perturbation: the run's axis and size.
        robot: the nominal arm (its active joints get the motors).
        seed: the run's seed of the motor noise and the perturbation profiles (an integer >= 0).
    """
    a, s = perturbation.axis, perturbation.size
    r = robot.n_active
    if a == "quantization":
        return Hardware(encoders=Encoder(counts_per_rev=int(s), velocity="difference"))
    if a == "delay":
        return Hardware(command_delay_periods=int(s))
    if a == "measurement_delay":
        return Hardware(measurement_delay_periods=int(s))
    if a == "torque_noise":
        return Hardware(motors=Motor(noise_std_N_m=s), seed=seed)
    if a == "torque_lag":
        return Hardware(motors=Motor(time_constant_s=s))
    if a == "torque_steps":
        return Hardware(torque_perturbation=RandomSteps(s, STEP_INTERVAL_S, r, seed=seed))
    if a == "torque_band_noise":
        return Hardware(torque_perturbation=BandLimitedNoise(s, NOISE_BANDWIDTH_HZ, r, seed=seed))
    return None
