"""Scenarios of a robustness campaign: the closed-loop experiment repeated on perturbed plants, and how it is judged.

A :class:`Scenario` builds a run's supervisor and initial state on the controller's model (:meth:`Scenario.setup`)
and turns the run's log into metrics and a success (:meth:`Scenario.evaluate`), against the :class:`Nominal` run
(plant = model) for the deviation metrics. The paper's runs: :class:`StepScenario` (Fig. 6(a)),
:class:`RampScenario` (Fig. 7(a)) and :class:`PathScenario` (Fig. 10(a)), by name in :data:`SCENARIOS`; their
defaults are the paper's setup of :mod:`underactuated_os.studies.paper.common`. On an arm they do not fit,
:class:`TipStepScenario` steps the tip as ``uos simulate`` does (:func:`default_scenario` picks it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...advisor import ComponentSet
from ...controllers.adaptive import PayloadEstimatingController
from ...controllers.gains import PIDGains
from ...controllers.operational_space import OperationalSpaceController
from ...controllers.path_tracking import PathTrackingController
from ...controllers.supervisor import Supervisor, TrackingSupervisor
from ...coordinates import Cartesian, Stack
from ...exceptions import CampaignError, NoRegularChoice, UnderactuatedError
from ...kinematics import inverse_kinematics
from ...model import Robot
from ...paths import LinePath
from ...simulation import Ramp, SimulationLog, Step
from ..arms import ARM_SCENARIOS
from ..paper.common import CONTROL_DT_S, ELBOW_GUESS, LAUNCH_S, PATH_SPEED_M_S, POLE_RAD_S, START_XY_M
from ..tip_move import (
    CONVERGED_TOL,
    advised_choice,
    check_reach,
    given_coords,
    given_start,
    move_supervisor,
    step_reference,
    stuck_policy,
)

__all__ = ["SCENARIOS", "Nominal", "PathScenario", "RampScenario", "Scenario", "StepScenario", "TipStepScenario",
           "default_scenario", "get_scenario"]

_ELBOW_GUESS = tuple(float(x) for x in ELBOW_GUESS)  # a frozen dataclass default is a tuple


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
    control_dt_s: float = CONTROL_DT_S
    pole_rad_s: float = POLE_RAD_S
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

    def resolved(self, robot: Robot) -> Scenario:
        """The scenario with everything it chooses on the nominal model chosen (the campaign calls it once, before
        its description is stored): itself, for the paper's scenarios.
        """
        return self

    def fits(self, robot: Robot) -> bool:
        """Whether the scenario can be set up on ``robot`` (its components, posture and controller exist there)."""
        try:
            self.setup(robot.copy(), "nominal")
        except (UnderactuatedError, np.linalg.LinAlgError):
            return False
        return True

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


def _peak_torque(log: SimulationLog) -> float:
    """The largest torque the motors gave [N m]: the plant's (``log.tau_applied``) with hardware, else the
    command's.
    """
    if len(log.tau_applied) == len(log) and len(log) > 1:
        return float(np.nanmax(np.abs(log.tau_applied[:-1])))
    return float(np.abs(log.tau).max())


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
        "peak_torque_Nm": _peak_torque(log),
        "min_measure": float(np.nanmin(log.measure)) if np.any(np.isfinite(log.measure)) else None,
        "simulated_s": float(t[-1]),
    }


def _settled_metrics(sc, log: SimulationLog, nominal: Nominal | None) -> dict:
    """The metrics of a step or ramp ``sc`` (its ``settle_s``, ``window_s``, ``tolerance_m``, ``duration_s``): success
    when the run lasts ``duration_s`` and its active error stays below ``tolerance_m`` from ``settle_s`` on.
    """
    m = _common_metrics(log, nominal, sc.window_s)
    e = np.abs(log.error)
    after = log.t >= sc.settle_s - 1e-12
    m["max_error_m"] = float(e[after].max()) if after.any() else None
    done = log.t[-1] >= sc.duration_s - 1e-9
    m["success"] = bool(done and m["max_error_m"] is not None and m["max_error_m"] < sc.tolerance_m)
    m["reason"] = None if m["success"] else (
        f"error {m['max_error_m']:.3g} m after {sc.settle_s:g} s >= tolerance {sc.tolerance_m:g} m" if done
        else f"stopped at t = {log.t[-1]:.3f} s")
    return m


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
    start: tuple[float, float] = START_XY_M
    target: float = 0.05
    q_guess: tuple[float, ...] = _ELBOW_GUESS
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
        return _settled_metrics(self, log, nominal)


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
    start: tuple[float, float] = START_XY_M
    end: tuple[float, float] = (0.4, 0.3)
    speed: float = PATH_SPEED_M_S
    launch_s: float = LAUNCH_S
    q_guess: tuple[float, ...] = _ELBOW_GUESS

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


@dataclass(frozen=True)
class TipStepScenario(Scenario):
    """A step of the tip for any arm: the move of ``uos simulate`` (:mod:`underactuated_os.studies.tip_move`).

    The first active component moves by ``step_m`` (default 1 cm; a minimum-jerk reference in 0.5 s,
    :func:`~underactuated_os.studies.tip_move.step_reference`), the others hold, for ``duration_s`` (default 2 s)
    with a triple pole at ``pole_rad_s`` (default 10 rad/s). The active components and the start posture are those
    ``uos simulate`` takes: given (``active`` and/or ``q0``, as its ``--active`` and ``--q0``), else the advisor's
    first choice whose run predicted on the model converges
    (:func:`~underactuated_os.studies.tip_move.advised_choice`, with the passive brakes engaged after the move when
    no choice settles without them). They are chosen once, on the nominal model, by :meth:`resolved` (which the
    campaign calls before it stores its description, so a resumed campaign, every worker and a Dask cluster run the
    same scenario): ``components``, ``q_start``, ``family``, ``rank`` and ``settle`` hold the choice.

    Success: no error, the run lasts ``duration_s``, and every active component's error stays within
    ``tolerance_m`` (default 0.2 mm or 0.2 mrad for an angle, 2 % of the step as in :class:`StepScenario`) from
    ``settle_s`` (default 1.5 s; the reference ends at 0.5 s, the nominal runs of ur5 and planar3 are within
    1e-5 by 1 s) to the end. ``final_error_m`` is the largest error over the last ``window_s``.

    Attributes:
        step_m: the move of the first active component [m, or rad for a joint's angle].
        axes: the tip's Cartesian components to choose from (default: those it can move along).
        active: the active components given by the user (empty: chosen with the posture by the advisor unless
            ``q0`` is given, then the first r components, as ``uos simulate`` does).
        q0: the start posture given by the user, one angle per joint [rad] (empty: the advisor's, or with
            ``active`` the arm scenario's, else 0.4 rad each).
        components: the active components chosen (filled by :meth:`resolved`).
        q_start: the start configuration chosen, shape (nq,) (filled by :meth:`resolved`).
        family: how the coordinates are built: the advisor's set family (``"cartesian"``, ``"polar"``,
            ``"joints"``), or ``"given"`` (:func:`~underactuated_os.studies.tip_move.given_coords`).
        rank: the advisor's rank of the choice (0 when given).
        settle: the passive brakes engage once the move is done (the advisor's ``settle``).
        settle_s: time from which the error must stay within the tolerance [s].
        window_s: the final window of ``final_error_m`` [s].
    """

    name: str = "tip_step"
    duration_s: float = 2.0
    tolerance_m: float = 2e-4
    step_m: float = 0.01
    axes: str | None = None
    active: tuple[str, ...] = ()
    q0: tuple[float, ...] = ()
    components: tuple[str, ...] = ()
    q_start: tuple[float, ...] = ()
    family: str = ""
    rank: int = 0
    settle: bool = False
    settle_s: float = 1.5
    window_s: float = 0.2

    def resolved(self, robot: Robot) -> TipStepScenario:
        """The scenario with its active components and start posture chosen on ``robot`` (the nominal model), as
        ``uos simulate`` chooses them; itself when they are chosen already.

        Raises:
            NoRegularChoice: the advisor chose and no tried choice's predicted run stays regular.
            CoordinateError: given components that do not exist or cannot be active together.
        """
        if self.components:
            return self
        arm = ARM_SCENARIOS.get(robot.name)
        arm_q0 = arm.q0 if arm is not None and list(arm.passive) == list(robot.passive_joints) else None
        if not self.active and not self.q0:
            check_reach(robot, None, None, self.step_m)
            a = advised_choice(robot, axes=self.axes, starts=[np.array(arm_q0)] if arm_q0 is not None else [],
                               step_m=self.step_m, duration_s=self.duration_s, pole_rad_s=self.pole_rad_s)
            if not a.verified:
                raise NoRegularChoice(robot.name, robot.passive_joints, a.rejected, tolerance=CONVERGED_TOL,
                                      duration_s=self.duration_s)
            c = a.choice
            return dataclasses.replace(self, components=tuple(c.components), q_start=_floats(c.q),
                                       family=c.set.family, rank=a.rank, settle=a.settle)
        coords, names = given_coords(robot, self.axes, list(self.active) or None)
        OperationalSpaceController(robot, coords, names, PIDGains.triple_pole(self.pole_rad_s))  # checks the names
        q = given_start(robot, list(self.q0) or None, arm_q0)
        if isinstance(coords, Cartesian | Stack):
            check_reach(robot, names[0], q, self.step_m)
        return dataclasses.replace(self, components=tuple(names), q_start=_floats(q), family="given", rank=0,
                                   settle=False)

    def coordinates(self, model: Robot):
        """The operational coordinates of the chosen components on ``model``."""
        if self.family == "given":
            return given_coords(model, self.axes, list(self.active) or None)[0]
        joints = tuple(c for c in self.components if c in model.active_joints)
        tip = tuple(c for c in self.components if c not in joints)
        return ComponentSet(tip, self.family, (), joints).coordinates(model)

    def setup(self, model, controller):
        if not self.components:  # not chosen yet (the campaign chooses once): choose on this model
            return self.resolved(model).setup(model, controller)
        coords = self.coordinates(model)
        q0 = np.array(self.q_start, dtype=float)
        rows = coords.index(list(self.components))
        reference = step_reference(coords.value(q0)[rows], self.step_m, self.duration_s)
        own = None if controller == "nominal" else self._controller(model, coords, list(self.components), controller)
        ctrl, run = move_supervisor(model, coords, self.components, q0, reference, self.pole_rad_s,
                                    settle=self.settle, stuck=stuck_policy(model), controller=own)
        return (TrackingSupervisor(ctrl, reference) if run is ctrl else run), q0

    def evaluate(self, log, nominal):
        return _settled_metrics(self, log, nominal)


def _floats(q) -> tuple[float, ...]:
    return tuple(float(x) for x in np.asarray(q, dtype=float))


SCENARIOS: dict[str, Scenario] = {
    "step": StepScenario(),
    "ramp": RampScenario(),
    "path": PathScenario(),
    "tip_step": TipStepScenario(),
}
"""The named scenarios: ``step`` = Fig. 6(a), ``ramp`` = Fig. 7(a), ``path`` = Fig. 10(a), on arai2dof; ``tip_step``
= the tip move of ``uos simulate`` on any arm (:class:`TipStepScenario`, chosen on the campaign's arm)."""


def default_scenario(robot: Robot) -> Scenario:
    """The scenario ``uos robustness ROBOT`` runs by default: the paper's step (Fig. 6(a)) when it fits the arm
    (:meth:`Scenario.fits`: arai2dof), else :class:`TipStepScenario`.
    """
    step = SCENARIOS["step"]
    return step if step.fits(robot) else SCENARIOS["tip_step"]


def get_scenario(scenario: str | Scenario) -> Scenario:
    """A scenario by name (see :data:`SCENARIOS`), or the scenario itself."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise CampaignError(f"unknown scenario {scenario!r}; choose among {list(SCENARIOS)}")
    return SCENARIOS[scenario]
