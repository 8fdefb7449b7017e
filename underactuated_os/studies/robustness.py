r"""Robustness campaigns: a scenario run many times on perturbed plants while the controller keeps the nominal model.

A campaign takes a nominal :class:`~underactuated_os.model.robot.Robot` (the controller's model), a :class:`Scenario`
(the paper's Fig. 6(a) step, Fig. 7(a) ramp or Fig. 10(a) line tracking) and a list of :class:`Perturbation`\ s,
one axis and one size each. Every perturbation is run ``n`` times (once when its axis has no randomness) on a plant
that differs from the model along that axis only, and every run is recorded: success (target reached within the
scenario's tolerance, no singularity or simulation error), the final and largest errors, the deviation of the active
error from the nominal run's (the error the model mismatch causes), the passive components' deviation, and the
peak torque. :meth:`CampaignResult.scores` gives the success rate of each axis at each size and
:meth:`CampaignResult.plot` draws success against size, one curve per axis.

Perturbation axes (:data:`AXES`):

========================  ==============  =============================================================
axis                      size            the plant differs from the model by
========================  ==============  =============================================================
``mass``                  fraction        each body's mass and rotational inertia x (1 + d), d ~ U(-f, f)
``inertia``               fraction        each body's rotational inertia about its centre of mass x (1 + d)
``com``                   fraction        each body's centre of mass (its lever from the joint) x (1 + d)
``armature``              fraction        each joint's rotor inertia x (1 + d)
``friction``              fraction        each joint's viscous friction x (1 + d)
``passive_friction``      N m s/rad       viscous friction added on the passive joints (nominally 0)
``payload``               kg              a point mass at the tip the model does not know
``quantization``          counts/rev      encoders on every joint (velocity by backward difference)
``position_noise``        rad             Gaussian noise on the measured positions (std)
``velocity_noise``        rad/s           Gaussian noise on the measured velocities (std)
``torque_limit``          N m             the motors saturate at +/- this torque
``delay``                 samples         the torque applied is the one computed k control periods earlier
========================  ==============  =============================================================

Each run's random numbers come from ``numpy.random.SeedSequence(seed, spawn_key=(stream,))`` where the stream is
a function of the run's index in the campaign's plan (never of the worker), so a campaign gives the same records
whatever executes it. By default (``common_random_numbers=True``) the stream is the run's replicate index: the same
replicate draws the same numbers d in [-1, 1] for every axis and size (the factors of the 30 % run are those of the
10 % run scaled by three), which makes the success-against-size curves smooth for a given n and the comparisons
between sizes paired. With ``common_random_numbers=False`` the stream is the run index itself: every run draws
independent numbers.

Execution: the runs are grouped in chunks, each chunk is one task of a :class:`concurrent.futures.Executor`
(default: a :class:`~concurrent.futures.ProcessPoolExecutor`; :class:`SerialExecutor` runs in the calling process;
``distributed.Client(address).get_executor()`` runs on a Dask cluster). With ``results_path`` every finished chunk
is written as one JSON file, atomically, as soon as it arrives; a campaign started again on the same directory
(after a crash or a kill) reads them and runs only the missing runs, so every run ends up exactly once.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..controllers.adaptive import PayloadEstimatingController
from ..controllers.gains import PIDGains
from ..controllers.operational_space import OperationalSpaceController
from ..controllers.path_tracking import PathTrackingController
from ..controllers.supervisor import StepOutput, Supervisor, TrackingSupervisor
from ..coordinates import Cartesian
from ..exceptions import CampaignError, CampaignMismatch, PerturbationError, UnderactuatedError
from ..io import atomic_write_text, save_figure
from ..kinematics import inverse_kinematics
from ..model import Payload, Robot, load_robot
from ..paths import LinePath
from ..simulation import Ramp, Sensor, SimulationLog, Step, simulate

__all__ = [
    "AXES",
    "DEFAULT_SIZES",
    "SCENARIOS",
    "Axis",
    "CampaignError",
    "CampaignMismatch",
    "CampaignResult",
    "DelayedSupervisor",
    "PathScenario",
    "Perturbation",
    "PerturbationError",
    "RampScenario",
    "Scenario",
    "SerialExecutor",
    "StepScenario",
    "add_robustness_command",
    "copy_robot",
    "default_perturbations",
    "get_scenario",
    "perturbed_robot",
    "robustness_campaign",
    "run_scenario",
]

FORMAT_VERSION = 1
"""Version of the on-disk result format (part of the campaign fingerprint)."""




# ============================================================================ axes and perturbations
@dataclass(frozen=True)
class Axis:
    """One perturbation axis.

    Attributes:
        name: its name (a key of :data:`AXES`).
        unit: the unit of its size.
        random: whether a run draws random numbers for it (else every replicate would be the same run: it is run
            once per size).
        worse_when: ``"larger"`` when a larger size is a larger perturbation, ``"smaller"`` when a smaller one is
            (encoder counts, torque limit).
        target: ``"plant"`` (the simulated arm), ``"sensor"`` or ``"loop"`` (torque limit, delay).
        description: what the size does.
    """

    name: str
    unit: str
    random: bool
    worse_when: str
    target: str
    description: str

    def severity(self, size: float) -> float:
        """A number that grows with the perturbation (the size, or its inverse when smaller is worse)."""
        if self.worse_when == "larger":
            return float(size)
        return 1.0 / float(size)

    def check(self, size: float) -> float:
        """Validate a size; return it as a float. Raises :class:`PerturbationError`."""
        try:
            s = float(size)
        except (TypeError, ValueError):
            raise PerturbationError(f"the size of axis {self.name!r} must be a number [{self.unit}], "
                                    f"got {size!r}") from None
        if not np.isfinite(s):
            raise PerturbationError(f"the size of axis {self.name!r} must be finite [{self.unit}], got {s}")
        if self.unit == "fraction" and not (0.0 <= s < 1.0):
            raise PerturbationError(f"axis {self.name!r} takes a fraction in [0, 1) (a factor 1 +/- fraction must "
                                    f"stay positive), got {s}")
        if self.name == "delay" and (s < 0 or s != int(s)):
            raise PerturbationError(f"axis 'delay' takes a whole number of control periods >= 0, got {s}")
        if self.worse_when == "smaller" and s <= 0:
            raise PerturbationError(f"axis {self.name!r} takes a positive size [{self.unit}], got {s}")
        if self.name == "quantization" and s != int(s):
            raise PerturbationError(f"axis 'quantization' takes a whole number of counts per revolution, got {s}")
        if s < 0:
            raise PerturbationError(f"axis {self.name!r} takes a size >= 0 [{self.unit}], got {s}")
        return s


AXES: dict[str, Axis] = {a.name: a for a in (
    Axis("mass", "fraction", True, "larger", "plant", "each body's mass and rotational inertia x (1 + d)"),
    Axis("inertia", "fraction", True, "larger", "plant", "each body's rotational inertia about its COM x (1 + d)"),
    Axis("com", "fraction", True, "larger", "plant", "each body's centre-of-mass lever x (1 + d)"),
    Axis("armature", "fraction", True, "larger", "plant", "each joint's rotor inertia x (1 + d)"),
    Axis("friction", "fraction", True, "larger", "plant", "each joint's viscous friction x (1 + d)"),
    Axis("passive_friction", "N m s/rad", False, "larger", "plant", "viscous friction added on the passive joints"),
    Axis("payload", "kg", False, "larger", "plant", "an unknown point mass at the tip"),
    Axis("quantization", "counts/rev", False, "smaller", "sensor", "encoder resolution on every joint"),
    Axis("position_noise", "rad", True, "larger", "sensor", "std of Gaussian noise on measured positions"),
    Axis("velocity_noise", "rad/s", True, "larger", "sensor", "std of Gaussian noise on measured velocities"),
    Axis("torque_limit", "N m", False, "smaller", "loop", "symmetric saturation of every motor torque"),
    Axis("delay", "samples", False, "larger", "loop", "control periods between measurement and torque"),
)}
"""The perturbation axes, by name."""

CONTROLLERS = ("nominal", "adaptive")
"""Controller variants: the nominal operational-space law, or the same with on-line payload identification."""

DEFAULT_SIZES: dict[str, tuple[float, ...]] = {
    "mass": (0.1, 0.2, 0.4, 0.6, 0.8),
    "inertia": (0.1, 0.2, 0.4, 0.6, 0.8),
    "com": (0.1, 0.2, 0.4, 0.6, 0.8),
    "armature": (0.1, 0.2, 0.4, 0.6, 0.8),
    "friction": (0.1, 0.2, 0.4, 0.6, 0.8),
    "passive_friction": (0.03, 0.1, 0.3, 1.0, 3.0),
    "payload": (0.1, 0.25, 0.5, 1.0, 2.0),
    "quantization": (16384, 4096, 1024, 256, 64),
    "position_noise": (1e-5, 1e-4, 3e-4, 1e-3, 3e-3),
    "velocity_noise": (1e-3, 1e-2, 3e-2, 0.1, 0.3),
    "torque_limit": (10.0, 5.0, 2.5, 1.5, 1.0),
    "delay": (4, 8, 16, 24, 32),
}
"""Sizes of the default campaign, per axis (in each axis' unit, from mild to severe)."""


@dataclass(frozen=True)
class Perturbation:
    """One axis at one size, and the controller that faces it.

    Attributes:
        axis: a key of :data:`AXES`.
        size: the size, in the axis' unit (see the module docstring).
        controller: ``"nominal"`` or ``"adaptive"`` (with :class:`PayloadEstimatingController`).
    """

    axis: str
    size: float
    controller: str = "nominal"

    def __post_init__(self):
        if self.axis not in AXES:
            raise PerturbationError(f"unknown perturbation axis {self.axis!r}; choose among {list(AXES)}")
        object.__setattr__(self, "size", AXES[self.axis].check(self.size))
        if self.controller not in CONTROLLERS:
            raise PerturbationError(f"controller must be one of {CONTROLLERS}, got {self.controller!r}")

    @property
    def curve(self) -> str:
        """The name of the curve this perturbation belongs to: the axis, with ``+adaptive`` for that controller."""
        return self.axis if self.controller == "nominal" else f"{self.axis}+{self.controller}"

    def to_json(self) -> dict:
        return {"axis": self.axis, "size": self.size, "controller": self.controller}


def default_perturbations(axes: Iterable[str] | None = None, *, adaptive: bool = True,
                          sizes: Mapping[str, Sequence[float]] | None = None) -> list[Perturbation]:
    """The default campaign's perturbations: every size of :data:`DEFAULT_SIZES` (or ``sizes``) of each axis.

    Args:
        axes: the axes (default: all of :data:`AXES`).
        adaptive: also run the payload sizes with the payload-estimating controller.
        sizes: sizes that replace the defaults, per axis.
    """
    axes = list(AXES) if axes is None else list(axes)
    table = {**DEFAULT_SIZES, **(dict(sizes) if sizes else {})}
    out = []
    for a in axes:
        if a not in AXES:
            raise PerturbationError(f"unknown perturbation axis {a!r}; choose among {list(AXES)}")
        out += [Perturbation(a, s) for s in table[a]]
        if adaptive and a == "payload":
            out += [Perturbation(a, s, "adaptive") for s in table[a]]
    return out


def _perturbation_list(perturbations) -> list[Perturbation]:
    if isinstance(perturbations, Mapping):
        return [Perturbation(a, s) for a, sizes in perturbations.items() for s in sizes]
    out = []
    for p in perturbations:
        if isinstance(p, Perturbation):
            out.append(p)
        elif isinstance(p, Mapping):
            out.append(Perturbation(**p))
        elif isinstance(p, Sequence) and not isinstance(p, str):
            out.append(Perturbation(*p))
        else:
            raise PerturbationError(f"a perturbation is a Perturbation, a dict or an (axis, size[, controller]) "
                                    f"tuple, got {p!r}")
    if not out:
        raise CampaignError("no perturbation given")
    return out


# ============================================================================ perturbed plants
def copy_robot(robot: Robot, *, name: str | None = None, damping: np.ndarray | None = None,
               payloads: Sequence[Payload] | None = None, model: pin.Model | None = None) -> Robot:
    """A :class:`Robot` with its own copy of ``robot``'s Pinocchio model (or ``model``), the same joints and tip.

    Args:
        robot: the robot to copy.
        name: the copy's name (default: the same).
        damping: viscous friction per joint [N m s/rad] (default: the same).
        payloads: the payloads it is said to carry (default: the same; only reported, the model holds them).
        model: a model to use instead of a copy of ``robot.model``.
    """
    return Robot(pin.Model(robot.model) if model is None else model, name=robot.name if name is None else name,
                 passive=robot.passive_joints, damping=robot.damping.copy() if damping is None else damping,
                 tip=robot.tip, urdf_path=robot.urdf_path, package_dirs=robot.package_dirs, locked=robot.locked,
                 payloads=robot.payloads if payloads is None else payloads)


def _draws(rng: np.random.Generator, robot: Robot) -> dict[str, np.ndarray]:
    """The random numbers in [-1, 1] of one run, always drawn in the same order whatever the axes."""
    nb = robot.model.njoints
    nv = robot.nv
    return {"mass": rng.uniform(-1.0, 1.0, nb), "inertia": rng.uniform(-1.0, 1.0, nb),
            "com": rng.uniform(-1.0, 1.0, nb), "armature": rng.uniform(-1.0, 1.0, nv),
            "friction": rng.uniform(-1.0, 1.0, nv)}


def _plant_from_draws(robot: Robot, draws: Mapping[str, np.ndarray], axes: Mapping[str, float]) -> Robot:
    model = pin.Model(robot.model)
    f = {a: float(axes.get(a, 0.0)) for a in ("mass", "inertia", "com", "armature", "friction")}
    for i in range(1, model.njoints):
        Y = model.inertias[i]
        if Y.mass <= 0:
            continue
        k_mass = 1.0 + f["mass"] * draws["mass"][i]
        k_inertia = 1.0 + f["inertia"] * draws["inertia"][i]
        k_com = 1.0 + f["com"] * draws["com"][i]
        # mass and rotational inertia scale together (a denser body); the inertia about the COM, then the lever:
        # positive factors keep the tensor positive and the triangle inequality, any lever is physical
        model.inertias[i] = pin.Inertia(Y.mass * k_mass, Y.lever * k_com, Y.inertia * (k_mass * k_inertia))
    model.armature = np.asarray(model.armature) * (1.0 + f["armature"] * draws["armature"])
    damping = robot.damping * (1.0 + f["friction"] * draws["friction"])
    extra = float(axes.get("passive_friction", 0.0))
    if extra:
        damping[robot.passive_idx] += extra
    payloads = list(robot.payloads)
    mass = float(axes.get("payload", 0.0))
    if mass > 0:
        p = Payload(mass, frame=robot.tip)
        fr = model.frames[robot.frame_id(robot.tip)]
        model.inertias[fr.parentJoint] = model.inertias[fr.parentJoint] + fr.placement.act(p.spatial_inertia())
        payloads.append(p)
    perturbed = any(axes.get(a) for a in axes)
    return copy_robot(robot, model=model, damping=damping, payloads=payloads,
                      name=f"{robot.name}~perturbed" if perturbed else robot.name)


PLANT_AXES = tuple(a for a, ax in AXES.items() if ax.target == "plant")
"""The axes :func:`perturbed_robot` applies."""


def perturbed_robot(robot: Robot, rng: np.random.Generator, axes: Mapping[str, float]) -> Robot:
    r"""A copy of ``robot`` whose inertial parameters, armature and friction are off along the given axes.

    The generator is always advanced by the same amount (one number in [-1, 1] per body for ``mass``, ``inertia``
    and ``com``, one per joint for ``armature`` and ``friction``, in this order), whatever the axes, so an axis'
    factors depend on the generator's state only.

    Args:
        robot: the nominal arm (it is not modified).
        rng: the run's generator.
        axes: ``{axis: size}`` for axes of :data:`PLANT_AXES`: fractions for ``mass``, ``inertia``, ``com``,
            ``armature``, ``friction``; N m s/rad for ``passive_friction``; kg for ``payload``.

    Returns:
        The perturbed :class:`Robot` (its own model; same joints, passive joints and tip).

    Raises:
        PerturbationError: an unknown axis, an axis that is not a plant's, or a size out of range.
    """
    sizes = {}
    for a, s in axes.items():
        if a not in AXES:
            raise PerturbationError(f"unknown perturbation axis {a!r}; choose among {list(AXES)}")
        if a not in PLANT_AXES:
            raise PerturbationError(f"axis {a!r} perturbs the {AXES[a].target}, not the plant: perturbed_robot takes "
                                    f"only {list(PLANT_AXES)}")
        sizes[a] = AXES[a].check(s)
    return _plant_from_draws(robot, _draws(rng, robot), sizes)


# ============================================================================ delayed loop
class DelayedSupervisor(Supervisor):
    """A supervisor whose torque reaches the motors ``delay`` control periods after it is computed.

    The first ``delay`` periods apply zero torque (nothing computed yet); everything else of the step (mode,
    components, brake commands, events) is passed on at once.

    Args:
        inner: the supervisor computing the torque.
        delay: the delay in control periods (>= 0).
    """

    def __init__(self, inner: Supervisor, delay: int):
        if delay < 0 or int(delay) != delay:
            raise PerturbationError(f"delay must be a whole number of control periods >= 0, got {delay}")
        self.inner = inner
        self.delay = int(delay)
        self.robot = inner.robot
        self.coords = inner.coords
        self.active = inner.active
        self.launch = getattr(inner, "launch", None)
        self._queue: list[np.ndarray] = []

    def reset(self) -> None:
        self.inner.reset()
        self._queue = []

    def step(self, t, q, v, brake_engaged) -> StepOutput:
        out = self.inner.step(t, q, v, brake_engaged)
        self._queue.append(np.asarray(out.tau, dtype=float).copy())
        if len(self._queue) > self.delay:
            tau = self._queue.pop(0)
        else:
            tau = np.zeros_like(self._queue[0])
        return dataclasses.replace(out, tau=tau)


# ============================================================================ scenarios
@dataclass(frozen=True)
class Nominal:
    """The nominal run of a scenario (plant = model): the reference of the deviation metrics.

    Attributes:
        t: time [s], shape (N,).
        error: active components' error x_d - x [m], shape (N, r).
        passive: the other operational components [m], shape (N, k - r).
        metrics: the nominal run's record.
    """

    t: np.ndarray
    error: np.ndarray
    passive: np.ndarray
    metrics: dict


@dataclass(frozen=True)
class Scenario:
    """A closed-loop experiment to repeat on perturbed plants.

    Subclasses build the supervisor and the initial state (:meth:`setup`) and judge a run (:meth:`evaluate`).

    Attributes:
        name: a short name.
        duration_s: simulated time [s].
        control_dt_s: control period [s].
        pole_rad_s: triple pole of the PID loop [rad/s].
        tolerance_m: the error that counts as success [m] (see each scenario).
        estimator_forgetting: forgetting factor of the ``adaptive`` controller's least squares.
        estimator_cutoff_hz: its regression filter's cut-off [Hz] (None: the method's default).
        estimator_method: ``"acceleration"`` (converges within some 50 ms on exact signals, so it removes most of
            the payload's error during the very move) or ``"momentum"`` (no differentiated velocity: robust to
            encoders and noise, but its filter makes it some 0.3 s slower).
    """

    name: str = "scenario"
    duration_s: float = 3.0
    control_dt_s: float = 0.002
    pole_rad_s: float = 10.0
    tolerance_m: float = 1e-3
    estimator_forgetting: float = 1.0
    estimator_cutoff_hz: float | None = None
    estimator_method: str = "acceleration"

    def setup(self, model: Robot, controller: str) -> tuple[Supervisor, np.ndarray]:  # pragma: no cover - abstract
        """(supervisor, q0) of a run whose controller uses ``model``; ``controller`` is ``"nominal"``/``"adaptive"``."""
        raise NotImplementedError

    def evaluate(self, log: SimulationLog | None, nominal: Nominal | None) -> dict:  # pragma: no cover - abstract
        """The run's metrics and success."""
        raise NotImplementedError

    def _controller(self, model: Robot, coords, active, kind: str) -> OperationalSpaceController:
        gains = PIDGains.triple_pole(self.pole_rad_s)
        if kind == "adaptive":
            return PayloadEstimatingController(model, coords, active, gains, dt=self.control_dt_s,
                                               forgetting=self.estimator_forgetting,
                                               cutoff_hz=self.estimator_cutoff_hz, method=self.estimator_method)
        return OperationalSpaceController(model, coords, active, gains, dt=self.control_dt_s)

    def to_json(self) -> dict:
        return {"type": type(self).__name__, **dataclasses.asdict(self)}


def _nanmax(a) -> float | None:
    a = np.asarray(a, dtype=float)
    return float(np.nanmax(a)) if a.size and np.any(np.isfinite(a)) else None


def _deviation(a: np.ndarray, b: np.ndarray | None, start: int = 0) -> float | None:
    """The largest |a - b| over the rows from ``start`` that both have (None when there is nothing to compare)."""
    if b is None or a.shape[1:] != b.shape[1:] or a.shape[1] == 0:
        return None
    n = min(len(a), len(b))
    return _nanmax(np.abs(a[start:n] - b[start:n]))


def _common_metrics(log: SimulationLog, nominal: Nominal | None, window_s: float, start_s: float = 0.0) -> dict:
    e = np.abs(log.error)
    t = log.t
    k = int(np.searchsorted(t, start_s - 1e-12))
    passive_rows = [i for i, c in enumerate(log.component_names) if c not in log.active_components]
    return {
        "final_error_m": _nanmax(e[t >= t[-1] - window_s - 1e-12]),
        "peak_error_m": _nanmax(e[k:]),
        "deviation_m": _deviation(log.error, None if nominal is None else nominal.error, k),
        "passive_deviation_m": _deviation(log.p[:, passive_rows], None if nominal is None else nominal.passive, k),
        "peak_torque_Nm": float(np.abs(log.tau).max()),
        "min_measure": float(np.nanmin(log.measure)) if np.any(np.isfinite(log.measure)) else None,
        "simulated_s": float(t[-1]),
    }


@dataclass(frozen=True)
class StepScenario(Scenario):
    """A step of one Cartesian component of the tip (default: the paper's Fig. 6(a), y from 0 to 0.05 m).

    Success: no error, the run lasts ``duration_s``, and the active error is within ``tolerance_m`` (default 1 mm,
    2 % of the step) from ``settle_s`` (default 1.5 s; the nominal run settles in 0.79 s) to the end, i.e.
    ``max_error_m`` (the largest error after ``settle_s``) < ``tolerance_m``. ``final_error_m`` is the largest error
    over the last ``window_s``, ``peak_error_m`` over the whole run.

    Attributes:
        active: the active component (``"x"`` or ``"y"``).
        start: initial tip position [m].
        target: the step's final value [m].
        q_guess: initial guess of the inverse kinematics (picks the elbow) [rad].
        settle_s: time from which the error must stay within the tolerance [s].
        window_s: the final window of ``final_error_m`` [s].
    """

    name: str = "step"
    active: str = "y"
    start: tuple[float, float] = (0.4, 0.0)
    target: float = 0.05
    q_guess: tuple[float, ...] = (-0.84, 1.68)
    settle_s: float = 1.5
    window_s: float = 0.2

    def _coords(self, model: Robot):
        return Cartesian(model, axes="xy")

    def _reference(self, x0: float):
        return Step([self.target], initial=[x0])

    def setup(self, model, controller):
        coords = self._coords(model)
        ctrl = self._controller(model, coords, [self.active], controller)
        q0 = inverse_kinematics(coords, self.start, np.asarray(self.q_guess, dtype=float))
        x0 = float(self.start["xy".index(self.active)])
        return TrackingSupervisor(ctrl, self._reference(x0)), q0

    def evaluate(self, log, nominal):
        m = _common_metrics(log, nominal, self.window_s)
        e = np.abs(log.error)
        after = log.t >= self.settle_s - 1e-12
        m["max_error_m"] = float(e[after].max()) if after.any() else None
        done = log.t[-1] >= self.duration_s - 1e-9
        m["success"] = bool(done and m["max_error_m"] is not None and m["max_error_m"] < self.tolerance_m)
        m["reason"] = None if m["success"] else (
            f"error {m['max_error_m']:.3g} m after {self.settle_s:g} s >= tolerance {self.tolerance_m:g} m" if done
            else f"stopped at t = {log.t[-1]:.3f} s")
        return m


@dataclass(frozen=True)
class RampScenario(StepScenario):
    """A ramp up and back of one component (default: the paper's Fig. 7(a), y at 0.1 m/s for 0.5 s, then back).

    Success as for :class:`StepScenario`: the error within ``tolerance_m`` (default 0.5 mm) from ``settle_s``
    (default 2 s, one second after the ramp's last corner; the nominal run settles 0.49 s after it) to the
    end. ``peak_error_m`` is the largest tracking error of the whole run.

    Attributes:
        velocity: the ramp's speed [m/s].
        rise_s: duration of the rise [s] (the fall lasts as long).
    """

    name: str = "ramp"
    tolerance_m: float = 0.5e-3
    velocity: float = 0.1
    rise_s: float = 0.5
    settle_s: float = 2.0

    def _reference(self, x0):
        return Ramp([x0], self.velocity, self.rise_s)


@dataclass(frozen=True)
class PathScenario(Scenario):
    """Path tracking after a braked launch (default: the paper's Fig. 10(a), the line x = 0.4 m at 0.7 m/s).

    As :func:`underactuated_os.studies.paper.paths.run_path_experiment`, with the plant apart from the model: the
    launch is planned on the model, the brake is released at ``launch_s``, the run stops when lambda > 1.
    Success: the end of the path is reached and the normal deviation after release (``max_error_m``) stays below
    ``tolerance_m``. The other metrics are taken after release too.

    Attributes:
        start, end: the line's ends [m].
        speed: the speed along the path at release [m/s].
        launch_s: the braked launch's duration [s].
        q_guess: initial guess of the inverse kinematics [rad].
    """

    name: str = "path"
    start: tuple[float, float] = (0.4, 0.0)
    end: tuple[float, float] = (0.4, 0.3)
    speed: float = 0.7
    launch_s: float = 0.3
    q_guess: tuple[float, ...] = (-0.84, 1.68)

    def setup(self, model, controller):
        tracker = PathTrackingController(model, LinePath(self.start, self.end),
                                         gains=PIDGains.triple_pole(self.pole_rad_s), axes="xy", dt=self.control_dt_s)
        if controller != "nominal":
            tracker.controller = self._controller(model, tracker.coords, list(tracker.active), controller)
        launch = tracker.plan_launch(self.speed, self.launch_s, q_guess=np.asarray(self.q_guess, dtype=float))
        return tracker.supervisor(launch), launch.q_start

    def evaluate(self, log, nominal):
        m = _common_metrics(log, nominal, 0.0, start_s=self.launch_s)
        m["max_error_m"] = m["peak_error_m"]
        stops = log.events_of("stop")
        reached = bool(stops) and str(stops[-1].get("reason", "")).startswith("lambda > 1")
        m["success"] = bool(reached and m["max_error_m"] is not None and m["max_error_m"] < self.tolerance_m)
        if m["success"]:
            m["reason"] = None
        elif not reached:
            m["reason"] = stops[-1]["reason"] if stops else "the end of the path was not reached"
        else:
            m["reason"] = f"max deviation {m['max_error_m']:.3g} m >= tolerance {self.tolerance_m:g} m"
        return m


SCENARIOS: dict[str, Scenario] = {
    "step": StepScenario(),
    "ramp": RampScenario(),
    "path": PathScenario(),
}
"""The named scenarios: ``step`` = Fig. 6(a), ``ramp`` = Fig. 7(a), ``path`` = Fig. 10(a), on arai2dof."""


def get_scenario(scenario: str | Scenario) -> Scenario:
    """A scenario by name (see :data:`SCENARIOS`), or the scenario itself."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise CampaignError(f"unknown scenario {scenario!r}; choose among {list(SCENARIOS)}")
    return SCENARIOS[scenario]


# ============================================================================ one run
_RUN_ERRORS = (UnderactuatedError, np.linalg.LinAlgError, FloatingPointError)


def _clean(x):
    """JSON-safe, NaN-free copy (non-finite floats become None) so that records compare equal after a round trip."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(float(x)) else None
    return x


def run_scenario(scenario: Scenario, plant: Robot, model: Robot, *, controller: str = "nominal",
                 sensor: Sensor | None = None, torque_limit: float | None = None, delay: int = 0,
                 nominal: Nominal | None = None) -> tuple[dict, SimulationLog | None]:
    """Run ``scenario`` once: ``plant`` is simulated, the controller uses a copy of ``model``.

    Args:
        scenario: the scenario.
        plant: the simulated arm.
        model: the controller's model (copied: the adaptive controller changes its copy).
        controller: ``"nominal"`` or ``"adaptive"``.
        sensor: encoders and noise.
        torque_limit: motor saturation [N m].
        delay: control periods between measurement and applied torque.
        nominal: the nominal run, for the deviation metrics.

    Returns:
        (record, log): the metrics (``success``, ``reason``, ``error`` (the exception's type or None),
        ``final_error_m``, ``max_error_m``, ``deviation_m``, ``passive_deviation_m``, ``peak_torque_Nm``,
        ``estimated_payload_kg``, ...) and the log (None when the run failed before its first step).
    """
    model = copy_robot(model)
    log = None
    error = None
    sup = None
    try:
        sup, q0 = scenario.setup(model, controller)
        if delay:
            sup = DelayedSupervisor(sup, delay)
        log = simulate(plant, sup, q0, None, scenario.duration_s, scenario.control_dt_s, sensor=sensor,
                       torque_limit=torque_limit)
    except _RUN_ERRORS as e:
        error = e
        log = getattr(e, "log", None)
    if log is not None and len(log) > 0:
        rec = scenario.evaluate(log, nominal)
    else:
        rec = {"success": False, "final_error_m": None, "peak_error_m": None, "max_error_m": None, "deviation_m": None,
               "passive_deviation_m": None, "peak_torque_Nm": None, "min_measure": None, "simulated_s": 0.0}
    if error is not None:
        rec["success"] = False
        rec["reason"] = f"{type(error).__name__}: {str(error).splitlines()[0][:200]}"
    rec["error"] = None if error is None else type(error).__name__
    ctrl = None
    if sup is not None:
        inner = sup.inner if isinstance(sup, DelayedSupervisor) else sup
        ctrl = getattr(inner, "controller", None)
    rec["estimated_payload_kg"] = ctrl.mass if isinstance(ctrl, PayloadEstimatingController) else None
    return _clean(rec), log


def _nominal_run(robot: Robot, scenario: Scenario) -> Nominal:
    rec, log = run_scenario(scenario, copy_robot(robot), robot)
    if log is None or rec["error"] is not None:
        raise CampaignError(f"the nominal run of scenario {scenario.name!r} on {robot.name} fails: {rec['reason']}; "
                            "a robustness campaign needs a scenario that works on the nominal model")
    passive_rows = [i for i, c in enumerate(log.component_names) if c not in log.active_components]
    return Nominal(log.t.copy(), log.error.copy(), log.p[:, passive_rows].copy(), rec)


# ============================================================================ runs, chunks, executors
@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: its index, its perturbation, its replicate and its random stream."""

    index: int
    perturbation_index: int
    replicate: int
    perturbation: Perturbation
    stream: int


def plan_runs(perturbations: Sequence[Perturbation], n: int, *, common_random_numbers: bool = True) -> list[RunSpec]:
    """Every run of a campaign, in index order: ``n`` replicates of each perturbation (one unless it is random).

    The stream (see :func:`run_generator`) is the replicate with ``common_random_numbers``, else the run index.
    """
    runs = []
    for pi, p in enumerate(perturbations):
        for rep in range(n if AXES[p.axis].random else 1):
            i = len(runs)
            runs.append(RunSpec(i, pi, rep, p, rep if common_random_numbers else i))
    return runs


def run_generator(seed: int, stream: int) -> np.random.Generator:
    """The generator of a run: ``default_rng(SeedSequence(seed, spawn_key=(stream,)))``."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(stream),)))


def execute_run(robot: Robot, scenario: Scenario, spec: RunSpec, seed: int, nominal: Nominal | None) -> dict:
    """Run one :class:`RunSpec`; return its record (JSON types only)."""
    rng = run_generator(seed, spec.stream)
    draws = _draws(rng, robot)
    sensor_seed = int(rng.integers(2**63 - 1))
    p = spec.perturbation
    axis = AXES[p.axis]
    plant_axes = {p.axis: p.size} if axis.target == "plant" else {}
    plant = _plant_from_draws(robot, draws, plant_axes)
    sensor = None
    if p.axis == "quantization":
        sensor = Sensor(counts_per_rev=int(p.size), seed=sensor_seed)
    elif p.axis == "position_noise":
        sensor = Sensor(position_noise_std=p.size, seed=sensor_seed)
    elif p.axis == "velocity_noise":
        sensor = Sensor(velocity_noise_std=p.size, seed=sensor_seed)
    rec, _ = run_scenario(scenario, plant, robot, controller=p.controller, sensor=sensor,
                          torque_limit=p.size if p.axis == "torque_limit" else None,
                          delay=int(p.size) if p.axis == "delay" else 0, nominal=nominal)
    head = {"index": spec.index, "axis": p.axis, "size": p.size, "controller": p.controller,
            "replicate": spec.replicate}
    return _clean({**head, **rec})


@dataclass(frozen=True)
class _ChunkTask:
    robot: Robot
    scenario: Scenario
    nominal: Nominal | None
    seed: int
    runs: tuple[RunSpec, ...]


def _run_chunk(task: _ChunkTask) -> dict:
    """Worker side: run every run of a chunk; the records and the time each took [s]."""
    t0 = time.perf_counter()
    records, seconds = [], []
    for spec in task.runs:
        t1 = time.perf_counter()
        records.append(execute_run(task.robot, task.scenario, spec, task.seed, task.nominal))
        seconds.append(time.perf_counter() - t1)
    return {"records": records, "seconds": seconds, "chunk_seconds": time.perf_counter() - t0}


class SerialExecutor(cf.Executor):
    """An executor that runs each task in the calling process, at submission (for debugging and tests)."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 - handed to the caller through the future
            f.set_exception(e)
        return f


def _workers(executor: cf.Executor) -> int | None:
    n = getattr(executor, "_max_workers", None)
    if isinstance(n, int) and n > 0:
        return n
    client = getattr(executor, "_client", None)  # distributed.cfexecutor.ClientExecutor
    if client is not None:
        try:
            return max(1, int(sum(client.nthreads().values())))
        except Exception:  # noqa: BLE001 - a cluster that cannot say: unknown
            return None
    return None


# ============================================================================ result storage
def _robot_fingerprint(robot: Robot) -> dict:
    m = robot.model
    return {
        "name": robot.name, "joints": list(robot.joint_names), "passive": list(robot.passive_joints),
        "tip": robot.tip,
        "inertias": [[float(Y.mass), *map(float, Y.lever), *map(float, Y.inertia.reshape(-1))] for Y in m.inertias],
        "armature": list(map(float, m.armature)), "damping": list(map(float, robot.damping)),
        "gravity": list(map(float, m.gravity.linear)),
    }


def _fingerprint(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


class _Store:
    """A results directory: ``manifest.json`` and one ``chunk-XXXXXX.json`` per finished chunk."""

    def __init__(self, path: str | os.PathLike, spec: dict):
        self.path = Path(path)
        self.fingerprint = _fingerprint(spec)
        self.path.mkdir(parents=True, exist_ok=True)
        manifest = self.path / "manifest.json"
        if manifest.exists():
            try:
                found = json.loads(manifest.read_text())["fingerprint"]
            except (OSError, ValueError, KeyError) as e:
                raise CampaignError(f"cannot read {manifest}: {e}") from e
            if found != self.fingerprint:
                raise CampaignMismatch(self.path, self.fingerprint, found)
        else:
            atomic_write_text(manifest, json.dumps({"fingerprint": self.fingerprint, "format": FORMAT_VERSION,
                                                    "campaign": spec}, indent=1) + "\n")

    def load(self) -> tuple[dict[int, dict], dict[int, float]]:
        records: dict[int, dict] = {}
        seconds: dict[int, float] = {}
        for f in sorted(self.path.glob("chunk-*.json")):
            try:
                data = json.loads(f.read_text())
            except (OSError, ValueError) as e:
                raise CampaignError(f"cannot read the finished chunk {f}: {e}") from e
            if data.get("fingerprint") != self.fingerprint:
                raise CampaignMismatch(self.path, self.fingerprint, str(data.get("fingerprint")))
            for rec, s in zip(data["records"], data["seconds"], strict=True):
                if rec["index"] in records:
                    raise CampaignError(f"run {rec['index']} appears twice in {self.path}")
                records[rec["index"]] = rec
                seconds[rec["index"]] = s
        return records, seconds

    def save(self, result: dict) -> Path:
        first = min(r["index"] for r in result["records"])
        path = self.path / f"chunk-{first:06d}.json"
        atomic_write_text(path, json.dumps({"fingerprint": self.fingerprint, **result}) + "\n")
        return path


# ============================================================================ the campaign
@dataclass
class CampaignResult:
    """The records of a campaign and what to make of them.

    Attributes:
        robot: the nominal robot's name.
        scenario: the scenario.
        perturbations: the perturbations, in order.
        n: replicates per random perturbation.
        seed: the campaign's seed.
        records: one dict per run, sorted by index (JSON types only; equal whatever executed the runs).
        baseline: the nominal run's record.
        timing: ``wall_s`` (this call), ``compute_s`` (sum of the runs' times in the workers, this call),
            ``workers``, ``overhead_fraction`` (1 - compute / (wall x workers): everything that is not simulating,
            process start-up and the tail included), ``runs_executed``, ``runs_resumed``, ``chunks``.
    """

    robot: str
    scenario: Scenario
    perturbations: list[Perturbation]
    n: int
    seed: int
    records: list[dict]
    baseline: dict
    timing: dict = field(default_factory=dict)

    def scores(self, threshold: float = 0.9) -> dict:
        """Success rate per curve (axis, or axis+controller) and size, with summary statistics.

        Args:
            threshold: success rate that counts as "tolerated".

        Returns:
            ``{"curves": {curve: {...}}, "payload_estimator": {...} (when both controllers faced payloads),
            "baseline": ..., ...}``. Per curve: ``axis``, ``controller``, ``unit``, ``sizes``, ``runs``,
            ``success_rate``, ``median_final_error_m``, ``max_deviation_m`` (the largest over the runs of the
            deviation from the nominal run's active error), ``median_deviation_m``, ``max_peak_torque_Nm``,
            ``score`` (mean success rate over the sizes) and ``tolerated_size`` (the most severe size up to which
            every size succeeds at ``threshold`` or more; None when the mildest already fails).
        """
        curves: dict[str, dict] = {}
        groups: dict[tuple[str, str, float], list[dict]] = {}
        for r in self.records:
            groups.setdefault((r["axis"], r["controller"], r["size"]), []).append(r)
        for p in self.perturbations:
            key = p.curve
            c = curves.setdefault(key, {"axis": p.axis, "controller": p.controller, "unit": AXES[p.axis].unit,
                                        "sizes": []})
            if p.size not in c["sizes"]:
                c["sizes"].append(p.size)
        for c in curves.values():
            ax = AXES[c["axis"]]
            c["sizes"].sort(key=ax.severity)
            cols: dict[str, list] = {k: [] for k in ("runs", "success_rate", "median_final_error_m",
                                                     "max_deviation_m", "median_deviation_m", "max_peak_torque_Nm")}
            for s in c["sizes"]:
                rs = groups.get((c["axis"], c["controller"], s), [])
                cols["runs"].append(len(rs))
                cols["success_rate"].append(float(np.mean([r["success"] for r in rs])) if rs else None)
                for name, key, fn in (("median_final_error_m", "final_error_m", np.median),
                                      ("max_deviation_m", "deviation_m", np.max),
                                      ("median_deviation_m", "deviation_m", np.median),
                                      ("max_peak_torque_Nm", "peak_torque_Nm", np.max)):
                    vals = [r[key] for r in rs if r.get(key) is not None]
                    cols[name].append(float(fn(vals)) if vals else None)
            c.update(cols)
            rates = [x for x in c["success_rate"] if x is not None]
            c["score"] = float(np.mean(rates)) if rates else None
            tolerated = None
            for s, rate in zip(c["sizes"], c["success_rate"], strict=True):
                if rate is None or rate < threshold:
                    break
                tolerated = s
            c["tolerated_size"] = tolerated
        out = {"robot": self.robot, "scenario": self.scenario.name, "n": self.n, "seed": self.seed,
               "runs": len(self.records), "threshold": threshold, "baseline": self.baseline, "curves": curves}
        if "payload" in curves and "payload+adaptive" in curves:
            a, b = curves["payload"], curves["payload+adaptive"]
            sizes = [s for s in a["sizes"] if s in b["sizes"]]
            rows = []
            for s in sizes:
                da = a["max_deviation_m"][a["sizes"].index(s)]
                db = b["max_deviation_m"][b["sizes"].index(s)]
                est = [r["estimated_payload_kg"] for r in groups.get(("payload", "adaptive", s), [])
                       if r.get("estimated_payload_kg") is not None]
                rows.append({"payload_kg": s, "deviation_nominal_m": da, "deviation_adaptive_m": db,
                             "error_removed": None if not da or db is None else 1.0 - db / da,
                             "estimated_payload_kg": est[0] if est else None})
            out["payload_estimator"] = {
                "metric": "max |e(t) - e_nominal(t)| of the active components [m] (over the run; after release for "
                          "a path): the error the unknown payload adds to the designed error dynamics",
                "rows": rows}
        return out

    def plot(self, path: str | os.PathLike, scores: dict | None = None) -> Path:
        """Success rate against perturbation size, one curve per axis; written atomically (PNG or by suffix)."""
        return plot_scores(self.scores() if scores is None else scores, path)

    def write(self, out: str | os.PathLike) -> dict[str, Path]:
        """Write ``scores.json``, ``scores.md``, ``records.jsonl`` and ``robustness.png`` into ``out``."""
        out = Path(out)
        scores = self.scores()
        paths = {
            "scores": atomic_write_text(out / "scores.json", json.dumps({**scores, "timing": self.timing},
                                                                        indent=1) + "\n"),
            "markdown": atomic_write_text(out / "scores.md", scores_markdown(scores)),
            "records": atomic_write_text(out / "records.jsonl",
                                         "".join(json.dumps(r) + "\n" for r in self.records)),
        }
        paths["plot"] = self.plot(out / "robustness.png", scores)
        return paths


def robustness_campaign(
    robot: Robot | str,
    scenario: Scenario | str,
    perturbations: Sequence[Perturbation] | Mapping[str, Sequence[float]],
    n: int,
    seed: int,
    executor: cf.Executor | None = None,
    *,
    results_path: str | os.PathLike | None = None,
    chunk_size: int | None = None,
    max_in_flight: int | None = None,
    progress: Callable[[str], None] | None = None,
    common_random_numbers: bool = True,
) -> CampaignResult:
    """Run a scenario on perturbed plants, the controller keeping the nominal model.

    Args:
        robot: the nominal arm (or a name for :func:`~underactuated_os.model.robot.load_robot`).
        scenario: a :class:`Scenario` or a name of :data:`SCENARIOS`.
        perturbations: :class:`Perturbation` s (or ``(axis, size[, controller])`` tuples), or ``{axis: sizes}``.
        n: replicates of each perturbation whose axis is random (>= 1).
        seed: the campaign's seed (each run's generator derives from it and the run's index, see
            ``common_random_numbers``).
        executor: where the chunks run (default: a new :class:`~concurrent.futures.ProcessPoolExecutor` with one
            worker per CPU, shut down at the end; an executor passed in is left running).
        results_path: a directory where every finished chunk is saved at once; a campaign restarted on it runs only
            the runs it does not hold. None: nothing is saved.
        chunk_size: runs per task (default: about 32 tasks per worker, at most 8 runs each).
        max_in_flight: tasks submitted ahead (default: twice the workers, one for a single worker); results are
            saved as they come.
        progress: called with a line of text after each chunk.
        common_random_numbers: the replicate k of every perturbation draws the same random numbers (paired
            comparisons between sizes and axes); False: every run draws its own (stream = run index).

    Returns:
        The :class:`CampaignResult` of every run (the resumed ones included).

    Raises:
        CampaignError: bad arguments, a nominal run that fails, a task that raises.
        CampaignMismatch: ``results_path`` holds another campaign.
        PerturbationError: an unknown axis or a size out of range.
    """
    t_start = time.perf_counter()
    if isinstance(robot, str):
        robot = load_robot(robot)
    scenario = get_scenario(scenario)
    perts = _perturbation_list(perturbations)
    if int(n) != n or n < 1:
        raise CampaignError(f"n must be a whole number of runs >= 1, got {n}")
    n = int(n)
    seed = int(seed)
    if chunk_size is not None and (int(chunk_size) != chunk_size or chunk_size < 1):
        raise CampaignError(f"chunk_size must be a whole number >= 1, got {chunk_size}")
    plan = plan_runs(perts, n, common_random_numbers=common_random_numbers)
    spec = {"format": FORMAT_VERSION, "robot": _robot_fingerprint(robot), "scenario": scenario.to_json(),
            "perturbations": [p.to_json() for p in perts], "n": n, "seed": seed,
            "common_random_numbers": bool(common_random_numbers)}
    store = _Store(results_path, spec) if results_path is not None else None
    done, seconds = store.load() if store is not None else ({}, {})
    unknown = set(done) - {s.index for s in plan}
    if unknown:
        raise CampaignError(f"{results_path} holds runs {sorted(unknown)[:5]} that this campaign does not have")
    resumed = len(done)
    pending = [s for s in plan if s.index not in done]
    nominal = _nominal_run(robot, scenario)

    own = executor is None and bool(pending)
    if own:
        executor = cf.ProcessPoolExecutor(max_workers=max(1, min(os.cpu_count() or 1, len(pending))))
    workers = _workers(executor) if executor is not None else None
    w = workers or (os.cpu_count() or 1)
    # ~32 tasks per worker keeps the idle tail short; a task's round trip (a few ms: the robot and the nominal trace
    # are pickled with it) stays under 2 % of even a one-run chunk, and 8 runs at most keep the resume granularity
    cs = int(chunk_size) if chunk_size is not None else max(1, min(8, math.ceil(len(pending) / (32 * w))))
    chunks = [tuple(pending[i:i + cs]) for i in range(0, len(pending), cs)]
    window = max(1, int(max_in_flight) if max_in_flight is not None else (2 * w if w > 1 else 1))
    compute = 0.0
    t_exec = time.perf_counter()
    queue = list(chunks)
    running: set[cf.Future] = set()
    finished = 0
    try:
        while queue or running:
            while queue and len(running) < window:
                running.add(executor.submit(_run_chunk, _ChunkTask(robot, scenario, nominal, seed, queue.pop(0))))
            ready, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in ready:
                try:
                    res = fut.result()
                except Exception as e:
                    raise CampaignError(f"a chunk of the campaign failed: {type(e).__name__}: {e}") from e
                if store is not None:
                    store.save(res)
                for rec, s in zip(res["records"], res["seconds"], strict=True):
                    done[rec["index"]] = rec
                    seconds[rec["index"]] = s
                compute += float(sum(res["seconds"]))
                finished += 1
                if progress is not None:
                    ok = sum(r["success"] for r in res["records"])
                    progress(f"chunk {finished}/{len(chunks)}: runs {res['records'][0]['index']}-"
                             f"{res['records'][-1]['index']}, {ok}/{len(res['records'])} succeeded "
                             f"[{len(done)}/{len(plan)} runs done]")
    except BaseException:
        for fut in running:
            fut.cancel()
        raise
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    t_end = time.perf_counter()
    records = [done[s.index] for s in plan]
    exec_wall = t_end - t_exec
    timing = {
        "wall_s": t_end - t_start, "execution_wall_s": exec_wall, "compute_s": compute, "workers": workers,
        "chunk_size": cs, "chunks": len(chunks), "runs_executed": len(pending), "runs_resumed": resumed,
        "overhead_fraction": (max(0.0, 1.0 - compute / (exec_wall * workers))
                              if workers and pending and exec_wall > 0 else None),
        "mean_run_s": float(np.mean(list(seconds.values()))) if seconds else None,
    }
    return CampaignResult(robot.name, scenario, perts, n, seed, records, nominal.metrics, timing)


# ============================================================================ reports
def _fmt(x, unit_scale=1.0, fmt=".3g"):
    return "-" if x is None else format(x * unit_scale, fmt)


def scores_markdown(scores: dict) -> str:
    """A Markdown report of :meth:`CampaignResult.scores`."""
    lines = [f"# Robustness of `{scores['scenario']}` on `{scores['robot']}`", "",
             f"{scores['runs']} runs, n = {scores['n']} per random perturbation, seed {scores['seed']}. "
             f"Success: the scenario's target within tolerance and no singularity or simulation error. "
             f"Tolerated size: the most severe size up to which the success rate is at least "
             f"{scores['threshold']:.0%}.", "",
             "| curve | unit | sizes | success rate | tolerated size | score | max deviation [mm] |",
             "|---|---|---|---|---|---|---|"]
    for name, c in scores["curves"].items():
        rates = ", ".join(_fmt(r, 100, ".0f") + "%" if r is not None else "-" for r in c["success_rate"])
        devs = ", ".join(_fmt(d, 1e3) for d in c["max_deviation_m"])
        lines.append(f"| `{name}` | {c['unit']} | {', '.join(format(s, 'g') for s in c['sizes'])} | {rates} | "
                     f"{_fmt(c['tolerated_size'], fmt='g')} | {_fmt(c['score'], fmt='.2f')} | {devs} |")
    pe = scores.get("payload_estimator")
    if pe:
        lines += ["", "## Unknown payload: nominal controller vs on-line payload identification", "",
                  f"Metric: {pe['metric']}.", "",
                  "| payload [kg] | nominal [mm] | with estimator [mm] | error removed | estimate [kg] |",
                  "|---|---|---|---|---|"]
        for r in pe["rows"]:
            lines.append(f"| {r['payload_kg']:g} | {_fmt(r['deviation_nominal_m'], 1e3)} | "
                         f"{_fmt(r['deviation_adaptive_m'], 1e3)} | {_fmt(r['error_removed'], 100, '.1f')}% | "
                         f"{_fmt(r['estimated_payload_kg'], fmt='.4g')} |")
    return "\n".join(lines) + "\n"


def plot_scores(scores: dict, path: str | os.PathLike) -> Path:
    """Success rate against perturbation size, written atomically.

    An overview (every axis, size relative to the largest of its axis) and one panel per axis in its own unit.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    curves = scores["curves"]
    axes_names = list(dict.fromkeys(c["axis"] for c in curves.values()))
    ncols = 4
    nrows = 1 + math.ceil(len(axes_names) / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.2 * nrows), constrained_layout=True)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(nrows, ncols)
    over = fig.add_subplot(gs[0, : ncols // 2])
    dev = fig.add_subplot(gs[0, ncols // 2:])
    import matplotlib as mpl

    cmap = mpl.colormaps["tab20"]  # twelve axes: ten colours would repeat
    colors = {a: cmap(i % 20) for i, a in enumerate(axes_names)}
    markers = "osD^v<>ph*XP"
    for name, c in curves.items():
        ax = AXES[c["axis"]]
        sev = np.array([ax.severity(s) for s in c["sizes"]])
        rel = sev / sev.max() if sev.max() > 0 else sev
        ok = [r if r is not None else np.nan for r in c["success_rate"]]
        d = [x * 1e3 if x is not None and x > 0 else np.nan for x in c["median_deviation_m"]]
        style = "-" if c["controller"] == "nominal" else "--"
        mk = markers[axes_names.index(c["axis"]) % len(markers)]
        kw = {"color": colors[c["axis"]], "lw": 1.6, "ms": 4, "marker": mk, "linestyle": style}
        over.plot(rel, ok, label=f"{name} ({c['unit']})", **kw)
        dev.plot(rel, d, **kw)
    for a in (over, dev):
        a.set_xscale("log")
        a.set_xlabel("size relative to the largest of its axis (1 / size for counts and torque limit)", fontsize=8)
        a.grid(alpha=0.3)
    over.set_ylabel("success rate")
    over.set_ylim(-0.05, 1.05)
    handles, labels = over.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(7, len(labels)), fontsize=7)
    over.set_title(f"success of '{scores['scenario']}' on {scores['robot']}: {scores['runs']} runs, "
                   f"n = {scores['n']}, seed {scores['seed']}", fontsize=9)
    dev.set_yscale("log")
    dev.set_ylabel("median max |e - e_nominal| [mm]")
    dev.set_title("error added by the perturbation (active components, vs the nominal run)", fontsize=9)
    for k, a in enumerate(axes_names):
        pane = fig.add_subplot(gs[1 + k // ncols, k % ncols])
        for c in curves.values():
            if c["axis"] != a:
                continue
            ok = [r if r is not None else np.nan for r in c["success_rate"]]
            style = "-o" if c["controller"] == "nominal" else "--s"
            pane.plot(c["sizes"], ok, style, color=colors[a], lw=1.6, ms=4, label=c["controller"])
        sizes = sorted({s for c in curves.values() if c["axis"] == a for s in c["sizes"]})
        if AXES[a].worse_when == "smaller" or a in ("position_noise", "velocity_noise", "passive_friction"):
            pane.set_xscale("log")
            pane.minorticks_off()
        pane.set_xticks(sizes, [format(s, "g") for s in sizes])
        if AXES[a].worse_when == "smaller":
            pane.invert_xaxis()
        pane.set_ylim(-0.05, 1.05)
        pane.set_title(a, fontsize=9)
        pane.set_xlabel(AXES[a].unit, fontsize=8)
        pane.grid(alpha=0.3)
        pane.tick_params(labelsize=7)
        if len([c for c in curves.values() if c["axis"] == a]) > 1:
            pane.legend(fontsize=7)
    return save_figure(fig, path, dpi=100)


# ============================================================================ command line
def _parse_sizes(items: Sequence[str] | None) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for item in items or ():
        name, sep, values = item.partition("=")
        if not sep or name not in AXES:
            raise PerturbationError(f"--size takes AXIS=V1,V2,... with AXIS among {list(AXES)}, got {item!r}")
        try:
            out[name] = [float(v) for v in values.split(",") if v.strip()]
        except ValueError:
            raise PerturbationError(f"--size {item!r}: the sizes must be numbers") from None
    return out


def _cmd_robustness(args: argparse.Namespace) -> int:
    sizes = _parse_sizes(args.size)
    axes = args.axes or list(AXES)
    perts = default_perturbations(axes, adaptive=not args.no_adaptive, sizes=sizes)
    payload = Payload(args.payload_kg, frame="tip") if args.payload_kg else None
    robot = load_robot(args.robot, passive=args.passive, payload=payload)
    out = Path(args.out)
    results = Path(args.results) if args.results else out / "runs"
    executor = None
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise CampaignError("--scheduler needs dask.distributed: pip install 'underactuated_os[distributed]' "
                                "(or pip install dask distributed)") from None
        client = Client(args.scheduler)
        executor = client.get_executor(pure=False)
    elif args.workers is not None:
        executor = SerialExecutor() if args.workers <= 1 else cf.ProcessPoolExecutor(max_workers=args.workers)
    print(f"robustness of '{args.scenario}' on {robot.name}: {len(perts)} perturbations, n = {args.n}, "
          f"seed {args.seed}; results in {results}/")
    try:
        res = robustness_campaign(robot, args.scenario, perts, args.n, args.seed, executor, results_path=results,
                                  chunk_size=args.chunk_size, progress=None if args.quiet else print)
    finally:
        if executor is not None and client is None:
            executor.shutdown(wait=True)
        if client is not None:
            client.close()
    paths = res.write(out)
    scores = res.scores()
    for name, c in scores["curves"].items():
        rates = " ".join("-" if r is None else f"{r:.0%}" for r in c["success_rate"])
        print(f"  {name:<24} sizes {', '.join(format(s, 'g') for s in c['sizes'])} [{c['unit']}]: success {rates}; "
              f"tolerated {_fmt(c['tolerated_size'], fmt='g')}")
    for row in scores.get("payload_estimator", {}).get("rows", []):
        print(f"  payload {row['payload_kg']:g} kg: deviation {_fmt(row['deviation_nominal_m'], 1e3)} mm nominal, "
              f"{_fmt(row['deviation_adaptive_m'], 1e3)} mm with the estimator "
              f"({_fmt(row['error_removed'], 100, '.1f')}% removed; estimate {_fmt(row['estimated_payload_kg'])} kg)")
    t = res.timing
    ov = "-" if t["overhead_fraction"] is None else f"{t['overhead_fraction']:.1%}"
    workers = "no new runs" if t["workers"] is None else f"{t['workers']} workers, overhead {ov}"
    print(f"{t['runs_executed']} runs executed, {t['runs_resumed']} resumed, in {t['wall_s']:.1f} s "
          f"({workers}); wrote {paths['scores']}, {paths['markdown']}, {paths['plot']}")
    return 0


def add_robustness_command(subparsers) -> argparse.ArgumentParser:
    """Register the ``robustness`` subcommand on ``uos``'s subparsers (it sets ``func``); return its parser."""
    s = subparsers.add_parser(
        "robustness", help="run a scenario on perturbed plants (model error, payload, sensors, limits, delay)",
        description="Robustness campaign: the scenario is run on plants perturbed along each axis while the "
                    "controller keeps the nominal model; writes scores.json, scores.md, records.jsonl and "
                    "robustness.png. Interrupted, it resumes from --results.")
    s.add_argument("robot", nargs="?", default="arai2dof", help="bundled arm, URDF path or example-robot-data name")
    s.add_argument("--passive", nargs="+", metavar="JOINT", help="passive joints (overrides the sidecar spec)")
    s.add_argument("--payload-kg", type=float, default=None, help="known payload in the nominal model [kg]")
    s.add_argument("--scenario", choices=list(SCENARIOS), default="step",
                   help="step = Fig. 6(a), ramp = Fig. 7(a), path = Fig. 10(a) (default: step)")
    s.add_argument("--axes", nargs="+", metavar="AXIS", choices=list(AXES),
                   help=f"perturbation axes (default: all of {', '.join(AXES)})")
    s.add_argument("--size", action="append", metavar="AXIS=V1,V2,...",
                   help="sizes of one axis in its unit (repeatable), e.g. --size mass=0.1,0.3; default: each axis's "
                        "sizes in underactuated_os.studies.robustness.DEFAULT_SIZES")
    s.add_argument("--n", type=int, default=8, help="runs per size of a random axis (default 8)")
    s.add_argument("--seed", type=int, default=0, help="seed of the campaign (default 0)")
    s.add_argument("--no-adaptive", action="store_true",
                   help="do not also run the payload sizes with on-line payload identification")
    s.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: one per CPU; 1 runs in this process)")
    s.add_argument("--chunk-size", type=int, default=None,
                   help="runs per task (default: about 32 tasks per worker, at most 8 runs)")
    s.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on a Dask cluster at this scheduler address (needs dask.distributed)")
    s.add_argument("--out", default="results/robustness", help="output directory (default results/robustness)")
    s.add_argument("--results", default=None, help="resumable results directory (default OUT/runs)")
    s.add_argument("--quiet", action="store_true", help="no progress line per chunk")
    s.set_defaults(func=_cmd_robustness)
    return s


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``robustness`` alone: ``python -m underactuated_os.studies.robustness [args]`` (same as ``uos robustness``)."""
    from ..cli.main import main as uos_main

    return uos_main(["robustness", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
