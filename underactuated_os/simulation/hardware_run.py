r"""A :class:`~.hardware.Hardware` in a run: the motors' torque state, the noise generator, the encoders' last
readings and filters, the delay lines; what :func:`~.simulator.simulate` calls between the plant and the controller.

:func:`lag_hold` is the closed form of the first-order torque lag over one hold: with the command :math:`c` held
from a torque :math:`\tau_0`, :math:`\tau(s) = c + (\tau_0 - c)e^{-s/T}`, so after a hold of length h the torque
is :math:`c + (\tau_0 - c)e^{-h/T}` and its mean over the hold is :math:`c + (\tau_0 - c)\,T/h\,(1 - e^{-h/T})`.
:meth:`HardwareRun.advance` splits the control period into ``holds`` such holds and lets the engine integrate each
with its mean held (the engine's plant is built for the hold, ``control_dt / holds``).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InvalidArgument
from ..model import Robot
from .coupled_plant import CoupledRotorPlant
from .delay import DelayLine
from .hardware import Hardware
from .plant import make_plant
from .sensors import Sensor, encoder_steps, quantize, wrapped_difference

__all__ = ["HardwareRun", "hardware_plant", "lag_hold", "start_hardware"]


def lag_hold(tau0: np.ndarray, command: np.ndarray, time_constant_s: np.ndarray, h: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """The first-order lag over one hold of length h [s]: (its mean torque over the hold, its torque at the end)
    [N m], per joint; a zero time constant follows the command at once.
    """
    T = np.asarray(time_constant_s, dtype=float)
    lagged = T > 0
    ratio = np.divide(h, T, out=np.full(T.shape, np.inf), where=lagged)
    decay = np.where(lagged, np.exp(-ratio), 0.0)
    mean_fraction = np.where(lagged, -np.expm1(-ratio) / np.where(lagged, ratio, 1.0), 0.0)
    gap = np.asarray(tau0, dtype=float) - command
    return command + gap * mean_fraction, command + gap * decay


def start_hardware(hardware: Hardware | None, plant: Robot, control_dt: float, substeps: int | None,
                   sensor: Sensor | None) -> HardwareRun | None:
    """The run's :class:`HardwareRun`, or None when there is no hardware or it is ideal (the run is then the run
    without hardware, bit for bit).
    """
    if hardware is None:
        return None
    if not isinstance(hardware, Hardware):
        raise InvalidArgument("hardware", hardware, "it must be a Hardware or None",
                              "Pass hardware=Hardware(motors=..., encoders=...).")
    if hardware.is_ideal(plant):
        return None
    return HardwareRun(hardware, plant, control_dt, substeps, sensor)


class HardwareRun:
    """The state of a :class:`~.hardware.Hardware` over one run of ``plant`` (see the module doc).

    Attributes:
        robot: the plant the engine runs on (``hardware.plant_robot(plant)``: the rotors' armature added).
        holds: holds per control period; hold_dt: their length [s]; substeps: the engine's substeps per hold
            (``ceil(substeps / holds)`` of an explicit count, None for the automatic choice).
    """

    def __init__(self, hardware: Hardware, plant: Robot, control_dt: float, substeps: int | None,
                 sensor: Sensor | None):
        self.hardware = hardware
        self.plant = plant
        self.control_dt = float(control_dt)
        motors, encoders = hardware.motors_for(plant), hardware.encoders_for(plant)
        counts = [e.counts_per_joint_rev() for e in encoders]
        if sensor is not None and sensor.counts_per_rev is not None and any(c is not None for c in counts):
            raise InvalidArgument("sensor", sensor, "a Sensor with counts_per_rev and Hardware encoders with counts "
                                  "would quantize the angles twice", "Give the encoders to one of them (the "
                                  "Hardware's are per joint); a Sensor's noise alone composes with them.")
        self.robot = hardware.plant_robot(plant)
        self.holds = hardware.torque_substeps_for(plant, control_dt)
        self.hold_dt = self.control_dt / self.holds
        self.substeps = None if substeps is None else max(1, math.ceil(int(substeps) / self.holds))
        self.time_constant = np.array([m.time_constant_s for m in motors], dtype=float)
        self.noise_std = np.array([m.noise_std_N_m for m in motors], dtype=float)
        self.limit = np.array([np.inf if m.torque_limit_N_m is None else m.torque_limit_N_m for m in motors])
        self.limited = bool(np.isfinite(self.limit).any())
        self.perturbation = hardware.torque_perturbation
        if self.perturbation is not None:
            self._perturbation_at(0.0)
        self.quantized = np.array([c is not None for c in counts])
        self.steps = encoder_steps(np.array([1.0 if c is None else c for c in counts]), plant.prismatic)
        modes = [e.velocity_estimate for e in encoders]
        self.exact_velocity = np.array([m == "exact" for m in modes])
        self.filtered = np.array([m == "filtered" for m in modes])
        Tf = np.array([e.filter_time_constant_s for e in encoders], dtype=float)
        self.alpha = np.where(self.filtered, -np.expm1(-self.control_dt / np.where(Tf > 0, Tf, 1.0)), 1.0)
        self.observed = np.array([m == "observer" for m in modes])
        pole = np.where(self.observed, np.exp(-self.control_dt / np.where(Tf > 0, Tf, 1.0)), 0.0)
        self.observer_gains = (1.0 - pole**2, (1.0 - pole) ** 2)  # (alpha, beta): a double pole at p
        m = plant.model
        self.continuous = np.array([m.joints[i].nq == 2 for i in range(1, m.njoints)])
        self.any_encoder = not all(e.ideal for e in encoders)
        self.measurements = DelayLine(hardware.measurement_delay_periods, fill="first")
        self.commands = DelayLine(hardware.command_delay_periods, fill="zero")
        self.reset()

    def reset(self) -> None:
        """The run's start: motors at zero torque, no reading yet, empty delay lines, the noise reseeded."""
        self.rng = np.random.default_rng(int(self.hardware.seed))
        self.tau = np.zeros(self.plant.n_active)
        self.previous: np.ndarray | None = None
        self.velocity: np.ndarray | None = None
        self.estimate: np.ndarray | None = None  # the observer's angles
        self.measurements.reset()
        self.commands.reset()
        self.saturated_holds = np.zeros(self.plant.n_active, dtype=int)  # holds each motor's limit clipped

    # ------------------------------------------------------------------ measurements
    def read_encoders(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The encoders' (q, v) of the state (q, v) at this sample (no delay)."""
        if not self.any_encoder:
            return q, v
        ang = self.plant.angles(q)
        ang = np.where(self.quantized, quantize(ang, self.steps), ang)
        v = np.asarray(v, dtype=float)
        if self.previous is None:
            vm = v.copy()
            self.estimate = ang.copy()
        else:
            dt = self.control_dt
            d = wrapped_difference(ang, self.previous, self.continuous) / dt
            y = d if self.velocity is None else self.velocity + self.alpha * (d - self.velocity)
            if self.observed.any():
                alpha, beta = self.observer_gains
                predicted = self.estimate + dt * self.velocity
                residual = wrapped_difference(ang, predicted, self.continuous)
                self.estimate = predicted + alpha * residual
                y = np.where(self.observed, self.velocity + beta * residual / dt, y)
            vm = np.where(self.exact_velocity, v, y)
        self.previous = ang
        self.velocity = vm.copy()
        q_m = self.plant.configuration(ang) if self.quantized.any() else q
        return q_m, vm

    def measure(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller sees of (q, v) now: the encoders' reading, ``measurement_delay_periods`` old."""
        q_m, v_m = self.read_encoders(q, v)
        return self.measurements.push((np.array(q_m, dtype=float), np.array(v_m, dtype=float)))

    # ------------------------------------------------------------------ torques
    def advance(self, physics, command: np.ndarray, engaged: bool, t: float) -> np.ndarray:
        """Advance ``physics`` (built for ``hold_dt``) one control period under ``command`` (r,) through the
        command delay, the lag, the noise, the perturbation and the motor limit; return the mean torque the plant
        got over the period [N m], shape (r,).
        """
        cmd = self.commands.push(np.array(command, dtype=float))
        noise = self.rng.normal(0.0, self.noise_std) if self.noise_std.any() else 0.0
        total = np.zeros(self.plant.n_active)
        for j in range(self.holds):
            mean, self.tau = lag_hold(self.tau, cmd, self.time_constant, self.hold_dt)
            applied = mean + noise
            if self.perturbation is not None:
                applied = applied + self._perturbation_at(t + j * self.hold_dt)
            if self.limited:  # (an infinite limit clips nothing: skipped)
                clipped = np.clip(applied, -self.limit, self.limit)
                self.saturated_holds += clipped != applied
                applied = clipped
            physics.advance(applied, engaged)
            total += applied
        return total / self.holds

    def _perturbation_at(self, t: float) -> np.ndarray:
        """The torque perturbation's value at t [N m], checked: (r,) finite torques."""
        value = np.asarray(self.perturbation(t), dtype=float)
        r = self.plant.n_active
        if value.shape != (r,) or not np.isfinite(value).all():
            raise InvalidArgument("Hardware.torque_perturbation", f"f({t:.6g}) = {value!r}", f"it must return {r} "
                                  f"finite torques [N m] at every instant (one per active joint "
                                  f"{list(self.plant.active_joints)})", f"Build the profile with n_joints = {r}, "
                                  "finite for every t of the run.")
        return value

    def meta(self) -> dict:
        """``log.meta["hardware"]``: the settings per joint, the holds per period and the reflected inertia."""
        return {**self.hardware.to_json(self.plant), "holds_per_period": int(self.holds),
                "hold_dt_s": self.hold_dt, "ideal": False,
                "motor_limit_saturated_holds": [int(n) for n in self.saturated_holds]}


def hardware_plant(hw: HardwareRun | None, engine, plant: Robot, control_dt: float, substeps: int | None):
    """The engine's plant of a run: ``make_plant`` on the plant and period, or on the hardware's plant (the rotors'
    armature) and hold.

    Raises:
        InvalidArgument: a :class:`~.plant.Plant` object as the engine with hardware that needs its own plant (the
            rotors' armature) or shorter holds (a torque lag): the hardware must build the engine itself; coupled
            rotors with another engine than ``"pinocchio"``.
    """
    if hw is None:
        return make_plant(engine, plant, control_dt, substeps)
    if not isinstance(engine, str) and (hw.holds > 1 or hw.robot is not plant):
        raise InvalidArgument("engine", type(engine).__name__, "a Plant object is built for one robot and one control "
                              "period; a Hardware with rotor inertia or a torque lag needs an engine built on its own "
                              "plant and hold", "Pass the engine's name (e.g. engine='pinocchio').")
    off = hw.hardware.coupled_inertia(plant)
    if off is None:
        return make_plant(engine, hw.robot, hw.hold_dt, hw.substeps)
    if engine != "pinocchio":
        raise InvalidArgument("engine", engine, "coupled rotors (an off-diagonal reflected inertia) are modelled by "
                              "the 'pinocchio' engine only (CoupledRotorPlant)", "Pass engine='pinocchio', or a "
                              "diagonal coupling.")
    return CoupledRotorPlant(hw.robot, off, hw.hold_dt, hw.substeps, plant)
