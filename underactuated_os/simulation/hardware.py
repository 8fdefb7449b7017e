r"""The hardware between the controller and the arm: motors, encoders and delays, per joint; defaults ideal.

A :class:`Hardware` is what ``simulate(..., hardware=...)`` takes. Every setting defaults to the ideal (no lag,
no noise, no limit, exact measurements, no delay): ``Hardware()`` gives the run without hardware, bit for bit.

**Motors** (:class:`Motor`, one per active joint; torques at the joint, after the gear):

- the torque the plant gets follows the command through a first-order lag of time constant
  :math:`T` = ``time_constant_s``: over a control period with the command :math:`\tau_c` held,
  :math:`\tau(t) = \tau_c + (\tau_0 - \tau_c)e^{-t/T}` exactly (the motors start at zero torque). The engines
  integrate a held torque, so the period is split into ``torque_substeps`` holds (default: 1 without a lag,
  else :math:`\min(16, \max(4, \lceil \Delta t / T_{min}\rceil))`), each holding the exact mean of the lag over it:
  the impulse of every hold, hence the velocity of a free inertia at every hold's end, is exact; the position's
  error is that of a piecewise-constant torque (second order in the hold);
- ``noise_std_N_m``: Gaussian torque noise, drawn once per control period and joint (seeded by ``Hardware.seed``),
  added to the lagged torque;
- ``torque_limit_N_m``: the torque the motor delivers (lag, noise and perturbation included) is clipped to it at
  every hold. ``simulate(torque_limit=...)`` clips the *command* (logged in ``log.tau``, ``log.saturated``);
- ``gear_ratio`` n (motor revolutions per joint revolution) and ``rotor_inertia_kg_m2`` :math:`J` (about the motor
  shaft) give the reflected inertia (armature) :math:`n^2 J` of the joint. It enters **the plant only**: the engine
  runs on a copy of the plant (:meth:`Hardware.plant_robot`) whose ``model.armature`` is the URDF's (or
  sidecar's) plus :math:`n^2 J`, so the mass matrix of eq. (1) holds it. The controller's model is the one the
  controller was built with: give it :meth:`Hardware.plant_robot` of the model for a controller that knows the
  rotors, or leave it for a controller that does not (the model mismatch the robustness campaign's ``armature``
  axis studies). Rotors coupled between joints (a motor at the base driving its joint through the joints before
  it): ``Hardware.coupling`` is the transmission T (r x r, rotor revolutions per joint revolution, the gears in
  it), the rotors' inertia :math:`T^T \mathrm{diag}(J) T`; its diagonal goes into the armature, its off-diagonal
  part into :class:`~.coupled_plant.CoupledRotorPlant` (engine ``"pinocchio"`` only: ABA takes a diagonal
  armature). The torques stay those at the joints.

**Encoders** (:class:`Encoder`, one per joint, passive ones too): ``counts_per_rev`` counts per revolution of the
encoder's shaft, which turns ``gear_ratio`` times per joint revolution (an encoder on the motor behind a harmonic
drive: the drive's ratio), so the joint's resolution is :math:`2\pi / (\text{counts}\cdot n)` rad (per metre for a
prismatic joint). The velocity is ``"exact"``, the backward ``"difference"`` of the readings (the default with
counts, as :class:`~.sensors.Sensor`), ``"filtered"``: that difference through the first-order low-pass
:math:`y_k = y_{k-1} + a (d_k - y_{k-1})`, :math:`a = 1 - e^{-\Delta t/T_f}` (the exact discretization of
:math:`T_f\dot y + y = d`), or ``"observer"``: a second-order tracking observer of the reading m,
:math:`\hat\theta^- = \hat\theta + \Delta t\,\hat\omega`, :math:`r = m - \hat\theta^-`,
:math:`\hat\theta = \hat\theta^- + \alpha r`, :math:`\hat\omega \mathrel{+}= \beta r / \Delta t` with its two poles at
:math:`p = e^{-\Delta t/T_f}` (:math:`\alpha = 1 - p^2`, :math:`\beta = (1 - p)^2`): it follows a ramp without
steady error, where the filter lags it. The first sample's velocity is the exact one (the run starts from a known
state); the positions the controller sees are the readings.

**Delays**, in whole control periods: ``measurement_delay_periods`` (the controller sees the measurement taken
that many periods earlier; the first one before that) and ``command_delay_periods`` (the motors get the command
computed that many periods earlier; zero torque before that), both through :class:`~.delay.DelayLine`.

**Perturbation**: ``torque_perturbation``, a profile ``f(t) -> (r,)`` [N m] added to the motors' torque
(:mod:`.profiles`: band-limited noise, random steps), evaluated at the start of every hold.

The run's part is :class:`~.hardware_run.HardwareRun`; ``log.meta["hardware"]`` records the settings, the
reflected inertia and the holds per period (``log.meta["substeps"]`` then counts the engine's steps per hold),
``log.tau_applied`` the mean torque the plant got over each period.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..checks import check_choice, check_int, check_number, check_optional_number, check_vector
from ..exceptions import InvalidArgument, InvalidArgumentType
from ..model import Robot

__all__ = ["VELOCITY_ESTIMATES", "Encoder", "Hardware", "Motor"]

VELOCITY_ESTIMATES = ("exact", "difference", "filtered", "observer")
"""How an encoder's joint velocity is estimated (see the module doc)."""

MAX_COUNTS_PER_REV = 2**53
"""The most counts per joint revolution an encoder may read (a finer step is below a double's resolution)."""
MAX_TORQUE_SUBSTEPS = 16
"""The most holds per control period the automatic choice takes."""


@dataclass(frozen=True)
class Motor:
    """One joint's motor (all torques at the joint, after the gear).

    Attributes:
        torque_limit_N_m: the most torque it delivers [N m] (None: no limit).
        time_constant_s: the first-order lag of its torque behind the command [s] (0: none).
        noise_std_N_m: standard deviation of the Gaussian noise on its torque [N m], drawn once per period.
        gear_ratio: motor revolutions per joint revolution (> 0).
        rotor_inertia_kg_m2: the rotor's inertia about its shaft [kg m^2]; the plant's joint gets
            ``gear_ratio**2 * rotor_inertia_kg_m2`` of armature on top of its own.
    """

    torque_limit_N_m: float | None = None
    time_constant_s: float = 0.0
    noise_std_N_m: float = 0.0
    gear_ratio: float = 1.0
    rotor_inertia_kg_m2: float = 0.0

    def __post_init__(self):
        check_optional_number("Motor.torque_limit_N_m", self.torque_limit_N_m, low=0.0, low_open=True, unit="N m",
                              fix="Pass the motor's largest torque at the joint, or None for no limit.")
        check_number("Motor.time_constant_s", self.time_constant_s, low=0.0, unit="s",
                     fix="Pass the torque response's time constant in seconds (0 for an instant response).")
        check_number("Motor.noise_std_N_m", self.noise_std_N_m, low=0.0, unit="N m",
                     fix="Pass a standard deviation >= 0 (0 for no noise).")
        check_number("Motor.gear_ratio", self.gear_ratio, low=0.0, low_open=True,
                      fix="Pass the motor revolutions per joint revolution (1 for a direct drive).")
        check_number("Motor.rotor_inertia_kg_m2", self.rotor_inertia_kg_m2, low=0.0, unit="kg m^2",
                     fix="Pass the rotor's inertia about its shaft (0 for none).")
        n = float(self.gear_ratio)
        if not math.isfinite(float(self.rotor_inertia_kg_m2) * n * n):  # a float product overflows to inf
            raise InvalidArgument("Motor.gear_ratio", self.gear_ratio, f"the rotor's reflected inertia J n^2 = "
                                  f"{self.rotor_inertia_kg_m2:g} x {self.gear_ratio:g}^2 overflows",
                                  "Pass a gear ratio of a real drive (e.g. 100).")

    @property
    def ideal(self) -> bool:
        """Whether it delivers the command exactly (no limit, lag, noise or rotor)."""
        return (self.torque_limit_N_m is None and self.time_constant_s == 0 and self.noise_std_N_m == 0
                and self.rotor_inertia_kg_m2 == 0)

    @property
    def reflected_inertia_kg_m2(self) -> float:
        """The armature it adds to its joint: ``gear_ratio**2 * rotor_inertia_kg_m2`` [kg m^2]."""
        return float(self.gear_ratio) ** 2 * float(self.rotor_inertia_kg_m2)


@dataclass(frozen=True)
class Encoder:
    """One joint's encoder and velocity estimate.

    Attributes:
        counts_per_rev: counts per revolution of the encoder's shaft (per metre for a prismatic joint); None for
            exact positions.
        gear_ratio: encoder shaft revolutions per joint revolution (> 0; the drive's ratio for an encoder on the
            motor).
        velocity: ``"exact"``, ``"difference"``, ``"filtered"`` or ``"observer"`` (None: ``"difference"`` with
            counts, else ``"exact"``).
        filter_time_constant_s: the low-pass of ``"filtered"``, the poles' time constant of ``"observer"`` [s]
            (> 0 there).
    """

    counts_per_rev: int | None = None
    gear_ratio: float = 1.0
    velocity: str | None = None
    filter_time_constant_s: float = 0.0

    def __post_init__(self):
        if self.counts_per_rev is not None:
            check_int("Encoder.counts_per_rev", self.counts_per_rev, low=1,
                      fix="Pass the encoder's counts per revolution (>= 1), or None for exact positions.")
            if self.counts_per_rev > MAX_COUNTS_PER_REV:
                raise InvalidArgument("Encoder.counts_per_rev", self.counts_per_rev, f"it is beyond "
                                      f"{MAX_COUNTS_PER_REV:.3g} counts (2^53: the step would fall below a double's "
                                      "resolution of an angle)", "Pass the encoder's counts per revolution, or None "
                                      "for exact positions.")
        check_number("Encoder.gear_ratio", self.gear_ratio, low=0.0, low_open=True,
                     fix="Pass the encoder revolutions per joint revolution (1 for an encoder on the joint).")
        if self.counts_per_rev is not None and float(self.counts_per_rev) * float(self.gear_ratio) > MAX_COUNTS_PER_REV:
            raise InvalidArgument("Encoder.gear_ratio", self.gear_ratio, f"with {self.counts_per_rev} counts per "
                                  f"revolution the joint reads more than {MAX_COUNTS_PER_REV:.3g} counts per "
                                  "revolution (2^53: a step below a double's resolution of an angle)",
                                  "Pass the drive's ratio (e.g. 100), or None counts for exact positions.")
        if self.velocity is not None:
            check_choice("Encoder.velocity", self.velocity, VELOCITY_ESTIMATES,
                         "Pass 'exact', 'difference', 'filtered' or 'observer' (or None for the default).")
        low_open = self.velocity in ("filtered", "observer")
        check_number("Encoder.filter_time_constant_s", self.filter_time_constant_s, low=0.0, low_open=low_open,
                     unit="s", fix="Pass the velocity filter's time constant in seconds (> 0 with "
                                   "velocity='filtered' or 'observer').")
        if not low_open and self.filter_time_constant_s > 0:
            raise InvalidArgument("Encoder.filter_time_constant_s", self.filter_time_constant_s, f"the velocity "
                                  f"estimate {self.velocity_estimate!r} has no filter: the time constant would be "
                                  "ignored", "Pass velocity='filtered' (a low-pass on the differences) or "
                                  "'observer' with it, or no time constant.")

    @property
    def velocity_estimate(self) -> str:
        """The velocity estimate in use (the default resolved)."""
        if self.velocity is not None:
            return self.velocity
        return "exact" if self.counts_per_rev is None else "difference"

    @property
    def ideal(self) -> bool:
        """Whether it measures exactly (no counts, exact velocity)."""
        return self.counts_per_rev is None and self.velocity_estimate == "exact"

    def counts_per_joint_rev(self) -> float | None:
        """Counts per revolution of the joint (``counts_per_rev * gear_ratio``), None for exact positions."""
        return None if self.counts_per_rev is None else float(self.counts_per_rev) * float(self.gear_ratio)


def _per_joint(field_name: str, value, kind: type, names: Sequence[str], what: str) -> list:
    """One ``kind`` per name from one for all, a sequence in ``names``' order or a mapping name -> value (the
    names it leaves out get ``kind()``, the ideal).
    """
    if isinstance(value, kind):
        return [value] * len(names)
    if isinstance(value, Mapping):
        unknown = [k for k in value if k not in names]
        if unknown:
            raise InvalidArgument(field_name, unknown, f"its keys must be {what} names, among {list(names)}",
                                  "Name the joints as the robot does (robot.joint_names).")
        out = [value.get(n, kind()) for n in names]
    elif isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != len(names):
            raise InvalidArgument(field_name, value, f"it must hold one {kind.__name__} per {what} "
                                  f"({len(names)}: {list(names)}), got {len(value)}",
                                  f"Pass one {kind.__name__}, a list of {len(names)} or a dict by joint name.")
        out = list(value)
    else:
        raise InvalidArgumentType(field_name, value, f"it must be a {kind.__name__}, a list of them or a dict by "
                                  f"joint name, not a {type(value).__name__}")
    for x in out:
        if not isinstance(x, kind):
            raise InvalidArgumentType(field_name, x, f"every entry must be a {kind.__name__}")
    return out


@dataclass(frozen=True)
class Hardware:
    """The motors, encoders and delays of a run (see the module doc); every default is the ideal.

    Attributes:
        motors: a :class:`Motor` for every active joint, a list of them (in ``robot.active_joints`` order) or a
            dict by active joint name (the others ideal).
        encoders: an :class:`Encoder` for every joint, a list (``robot.joint_names`` order) or a dict by name.
        measurement_delay_periods: control periods between a measurement and the controller seeing it (>= 0).
        command_delay_periods: control periods between a command and the motors getting it (>= 0).
        torque_perturbation: ``f(t) -> (r,)`` torques [N m] added to the motors' (None: none), e.g. a
            :class:`~.profiles.BandLimitedNoise` or :class:`~.profiles.RandomSteps`.
        torque_substeps: holds per control period for the torque lag (None: the automatic choice).
        seed: seed of the torque noise.
        coupling: the rotors' transmission T, r x r (rotor revolutions per joint revolution: rotor speeds
            ``T @ v_active``; the gears in it, so the motors' ``gear_ratio`` stay 1), or None for
            ``diag(gear_ratio)``; the rotors' inertia is ``T.T @ diag(rotor_inertia) @ T``.
    """

    motors: Motor | Sequence[Motor] | Mapping[str, Motor] = field(default_factory=Motor)
    encoders: Encoder | Sequence[Encoder] | Mapping[str, Encoder] = field(default_factory=Encoder)
    measurement_delay_periods: int = 0
    command_delay_periods: int = 0
    torque_perturbation: Callable | None = None
    torque_substeps: int | None = None
    seed: int = 0
    coupling: Sequence[Sequence[float]] | None = None

    def __post_init__(self):
        if self.coupling is not None:
            fix = "Pass the rotors' transmission: one row per motor, one column per active joint, finite numbers."
            try:
                T = np.array(self.coupling, dtype=float)
            except (TypeError, ValueError):
                raise InvalidArgumentType("Hardware.coupling", self.coupling, "it must be a square matrix of "
                                          "numbers", fix) from None
            if T.ndim != 2 or T.shape[0] != T.shape[1] or T.size == 0:
                raise InvalidArgument("Hardware.coupling", self.coupling, f"it must be a square matrix (r x r, r the "
                                      f"active joints), got shape {T.shape}", fix)
            check_vector("Hardware.coupling", T.ravel(), None, fix=fix)  # finite
            object.__setattr__(self, "coupling", tuple(tuple(float(x) for x in row) for row in T))
        for name in ("measurement_delay_periods", "command_delay_periods"):
            check_int(f"Hardware.{name}", getattr(self, name), low=0,
                      fix="Pass the delay as a whole number of control periods >= 0.")
        if self.torque_substeps is not None:
            check_int("Hardware.torque_substeps", self.torque_substeps, low=1,
                      fix="Pass the holds per control period (>= 1), or None for the automatic choice.")
        if self.torque_perturbation is not None and not callable(self.torque_perturbation):
            raise InvalidArgumentType("Hardware.torque_perturbation", self.torque_perturbation,
                                      "it must be a function f(t) -> torques (r,) [N m], or None")
        check_int("Hardware.seed", self.seed, low=0, fix="Pass an integer seed >= 0.")
        for name, kind in (("motors", Motor), ("encoders", Encoder)):
            v = getattr(self, name)
            if not isinstance(v, kind | Mapping) and not (isinstance(v, Sequence) and not isinstance(v, str)):
                raise InvalidArgumentType(f"Hardware.{name}", v, f"it must be a {kind.__name__}, a list of them or "
                                          "a dict by joint name")

    def motors_for(self, robot: Robot) -> list[Motor]:
        """One :class:`Motor` per active joint of ``robot`` (``robot.active_joints`` order)."""
        return _per_joint("Hardware.motors", self.motors, Motor, list(robot.active_joints), "active joint")

    def encoders_for(self, robot: Robot) -> list[Encoder]:
        """One :class:`Encoder` per joint of ``robot`` (``robot.joint_names`` order)."""
        return _per_joint("Hardware.encoders", self.encoders, Encoder, list(robot.joint_names), "joint")

    def is_ideal(self, robot: Robot) -> bool:
        """Whether it changes nothing of a run of ``robot`` (then ``simulate`` runs without it, bit for bit)."""
        return (all(m.ideal for m in self.motors_for(robot)) and self.coupled_inertia(robot) is None
                and all(e.ideal for e in self.encoders_for(robot))
                and self.measurement_delay_periods == 0 and self.command_delay_periods == 0
                and self.torque_perturbation is None)

    def reflected_inertia_matrix(self, robot: Robot) -> np.ndarray:
        """The inertia the rotors add to ``robot``'s joints [kg m^2], shape (nv, nv): ``diag(n^2 J)``, or
        ``T^T diag(J) T`` with a ``coupling`` T, on the active joints' rows and columns.

        Raises:
            InvalidArgument: a coupling that is not r x r, or given with motors' gear ratios other than 1.
        """
        motors = self.motors_for(robot)
        J = np.array([m.rotor_inertia_kg_m2 for m in motors], dtype=float)
        if self.coupling is None:
            block = np.diag([m.reflected_inertia_kg_m2 for m in motors])
        else:
            T = np.array(self.coupling, dtype=float)
            if T.shape != (robot.n_active, robot.n_active):
                raise InvalidArgument("Hardware.coupling", self.coupling, f"it must be {robot.n_active} x "
                                      f"{robot.n_active} (one row per motor, one column per active joint of "
                                      f"{list(robot.active_joints)})", "Pass the rotors' transmission matrix.")
            if any(m.gear_ratio != 1.0 for m in motors):
                raise InvalidArgument("Hardware.motors", [m.gear_ratio for m in motors], "the gear ratios must stay "
                                      "1 with a coupling (the coupling matrix holds the gears)",
                                      "Put the gears in Hardware.coupling.")
            block = T.T @ np.diag(J) @ T
        out = np.zeros((robot.nv, robot.nv))
        out[np.ix_(robot.active_idx, robot.active_idx)] = block
        return out

    def reflected_inertia(self, robot: Robot) -> np.ndarray:
        """The armature the rotors add, per joint of ``robot`` (zero on passive joints) [kg m^2], shape (nv,): the
        diagonal of :meth:`reflected_inertia_matrix`.
        """
        return np.diag(self.reflected_inertia_matrix(robot)).copy()

    def coupled_inertia(self, robot: Robot) -> np.ndarray | None:
        """The off-diagonal part of :meth:`reflected_inertia_matrix` [kg m^2], (nv, nv), or None when it is zero."""
        A = self.reflected_inertia_matrix(robot)
        off = A - np.diag(np.diag(A))
        return off if off.any() else None

    def plant_robot(self, robot: Robot) -> Robot:
        """``robot`` with the rotors' reflected inertia (its diagonal, :meth:`reflected_inertia`) added to its
        armature (``robot`` itself when there is none).

        The engine runs on it; pass it as the controller's model too for a controller that knows the rotors (a
        coupling's off-diagonal part is the plant's only: :class:`~.coupled_plant.CoupledRotorPlant`).
        """
        extra = self.reflected_inertia(robot)
        if not extra.any():
            return robot
        model = type(robot.model)(robot.model)
        model.armature = np.asarray(model.armature, dtype=float) + extra
        return robot.copy(model=model)

    def torque_substeps_for(self, robot: Robot, control_dt: float) -> int:
        """Holds per control period: ``torque_substeps``, else 1 without a lag and
        ``min(16, max(4, ceil(control_dt / smallest time constant)))`` with one.
        """
        if self.torque_substeps is not None:
            return int(self.torque_substeps)
        lags = [m.time_constant_s for m in self.motors_for(robot) if m.time_constant_s > 0]
        if not lags:
            return 1
        return min(MAX_TORQUE_SUBSTEPS, max(4, math.ceil(control_dt / min(lags))))

    def to_json(self, robot: Robot) -> dict:
        """The settings resolved per joint of ``robot``, JSON types only (``log.meta["hardware"]``)."""
        def motor(m: Motor) -> dict:
            return {"torque_limit_N_m": m.torque_limit_N_m, "time_constant_s": m.time_constant_s,
                    "noise_std_N_m": m.noise_std_N_m, "gear_ratio": m.gear_ratio,
                    "rotor_inertia_kg_m2": m.rotor_inertia_kg_m2}

        def encoder(e: Encoder) -> dict:
            return {"counts_per_rev": e.counts_per_rev, "gear_ratio": e.gear_ratio,
                    "velocity": e.velocity_estimate, "filter_time_constant_s": e.filter_time_constant_s}

        p = self.torque_perturbation
        return {
            "motors": {n: motor(m) for n, m in zip(robot.active_joints, self.motors_for(robot), strict=True)},
            "encoders": {n: encoder(e) for n, e in zip(robot.joint_names, self.encoders_for(robot), strict=True)},
            "measurement_delay_periods": int(self.measurement_delay_periods),
            "command_delay_periods": int(self.command_delay_periods),
            "torque_perturbation": None if p is None else (p.to_json() if hasattr(p, "to_json") else repr(p)),
            "reflected_inertia_kg_m2": self.reflected_inertia(robot).tolist(),
            "coupling": None if self.coupling is None else [list(row) for row in self.coupling],
            "seed": int(self.seed),
        }
