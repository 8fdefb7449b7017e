r"""What the brake does at the two ends of the hardware-like runs: the paths' braked launch and release, and the
steps' stop with the brake (Sec. II-C), measured on the hardware-like plant of :mod:`.hardware_like`.

- :func:`launch_split`: a path's state where its passive joint comes free against the launch plan (joint 1's lag
  behind the plan, the tip's normal offset and normal velocity, how far along the path), and the path-tracking
  law's largest deviation from the *planned* release state with the same effects and the brake free from the start:
  what is left of a run's deviation once the launch is perfect. The difference between the two is what the launch
  (the braked joint servo against joint 1's friction, the brake's delay) adds.
- :func:`braked_step`: a step of Fig. 6 / the payload case whose passive joint is stopped with the brake (the paper
  did so in its experiments, Sec. II-C, at an instant it does not give): the brake is commanded at a fixed time, or
  once the measured error is inside a band and joint 2's reading has not changed for a while
  (:class:`BrakeWhenSettled`); after it locks the active joint holds where it was. Its steady error is measured as
  the budget's (over the last second, from the encoders).

Neither is part of the main job: they measure what the assumptions of :mod:`.hardware_like` would change (the
issue's notes quote their numbers).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...controllers import OperationalSpaceController, PIDGains
from ...controllers.path_tracking import PathTrackingController
from ...controllers.supervisor import StepOutput, Supervisor, TrackingSupervisor
from ...exceptions import InvalidArgument
from ...model import Robot, load_robot
from ...simulation import Brakes, SimulationLog, simulate
from .budget import PATH_DURATION_S, kind_of, steady_errors
from .common import ELBOW_GUESS, LAUNCH_S
from .hardware_like import ASSUMPTIONS, EFFECTS, HardwareAssumptions
from .paths import PATH_EXPERIMENTS, SPEED_M_S, path_paths
from .setups import setup_experiment

__all__ = ["BrakeRule", "BrakeWhenSettled", "braked_step", "launch_split"]


def launch_split(key: str, effects=EFFECTS, *, assumptions: HardwareAssumptions = ASSUMPTIONS,
                 model: Robot | None = None) -> dict:
    """A path's (``"fig10a"``, ``"fig10b"``) state at release against its launch plan, and the law's deviation from
    the planned release state.

    Returns:
        ``{"t_free_s", "joint1_lag_rad"`` (plan - actual at the joint coming free), ``"joint1_rate_error_rad_s"``,
        ``"normal_offset_m"``, ``"normal_velocity_m_s"``, ``"s_m"`` (arc length there), ``"max_deviation_m"`` (the
        run's, after release), ``"from_plan_max_deviation_m"`` (the law started at the planned release state, brake
        free, same effects)``}``; deviations from the true state's path coordinates.
    """
    if kind_of(key) != "path":
        raise InvalidArgument("key", key, "it is not a path experiment", "Pass 'fig10a' or 'fig10b'.")
    model = load_robot("arai2dof") if model is None else model
    _, which, _, _ = PATH_EXPERIMENTS[key]
    path = path_paths()[which]
    run = assumptions.effects(model, effects)
    plant = run.plant(model)
    tracker = PathTrackingController(model, path, gains=PIDGains.triple_pole(assumptions.pole_rad_s))
    launch = tracker.plan_launch(SPEED_M_S, LAUNCH_S, q_guess=ELBOW_GUESS)
    brakes = Brakes(engaged=True, release_at=LAUNCH_S - run.brake_release_anticipation_s,
                    release_delay=run.brake_release_delay_s, engage_delay=run.brake_engage_delay_s)
    log = simulate(plant, tracker.supervisor(launch), launch.q_start, None, PATH_DURATION_S, hardware=run.hardware,
                   brakes=brakes)
    i = int(np.flatnonzero(~log.brake)[0])
    tracker.coords.reset_hint()
    state = tracker.coords.evaluate(log.q[i], log.v[i])
    ia = model.active_idx
    rel = log.t >= min(LAUNCH_S, float(log.t[i])) - 1e-12
    free = PathTrackingController(model, path, gains=PIDGains.triple_pole(assumptions.pole_rad_s))
    log_plan = simulate(plant, free.supervisor(None), launch.q_release, launch.v_release, PATH_DURATION_S - LAUNCH_S,
                        hardware=run.hardware)
    return {"t_free_s": float(log.t[i]),
            "joint1_lag_rad": float((launch(float(log.t[i]))[0] - log.q[i][ia])[0]),
            "joint1_rate_error_rad_s": float((log.v[i][ia] - launch(float(log.t[i]))[1])[0]),
            "normal_offset_m": float(state.value[0]), "normal_velocity_m_s": float(state.velocity[0]),
            "s_m": float(state.value[-1]), "max_deviation_m": float(np.nanmax(np.abs(log.p[rel, :-1]))),
            "from_plan_max_deviation_m": float(np.nanmax(np.abs(log_plan.p[:, :-1])))}


@dataclass(frozen=True)
class BrakeRule:
    """When a step's passive brake is commanded.

    Attributes:
        at_s: at this time [s] (None: by the settled rule below).
        band_m: the settled rule: the measured error of the active component is within this band [m] ...
        still_s: ... and joint 2's reading has not changed for this long [s].
    """

    at_s: float | None = None
    band_m: float = 0.2e-3
    still_s: float = 0.1

    def label(self) -> str:
        """A short description for a report."""
        if self.at_s is not None:
            return f"at {self.at_s:g} s"
        return f"|error| < {self.band_m * 1e3:g} mm and joint 2 still for {self.still_s * 1e3:g} ms"


class BrakeWhenSettled(Supervisor):
    """A :class:`~underactuated_os.controllers.TrackingSupervisor` that commands the passive brake once, by
    ``rule``; the inner supervisor then holds the active joints where the brake engaged.
    """

    def __init__(self, inner: TrackingSupervisor, rule: BrakeRule):
        self.inner, self.rule = inner, rule
        self.robot, self.coords, self.active = inner.robot, inner.coords, inner.active
        self.t_command: float | None = None
        self._last_q2: float | None = None
        self._still_since = 0.0

    def controllers(self) -> list:
        return self.inner.controllers()

    def reset(self) -> None:
        self.inner.reset()
        self.t_command, self._last_q2, self._still_since = None, None, 0.0

    def step(self, t, q, v, brake_engaged) -> StepOutput:
        out = self.inner.step(t, q, v, brake_engaged)
        q2 = float(q[self.robot.passive_idx[0]])
        if self._last_q2 is None or q2 != self._last_q2:
            self._last_q2, self._still_since = q2, t
        if self.t_command is None:
            r = self.rule
            go = (t >= r.at_s - 1e-12 if r.at_s is not None else
                  abs(float(out.error[0])) < r.band_m and t - self._still_since >= r.still_s - 1e-12)
            if go:
                out.brake_command, self.t_command = True, float(t)
        return out


def braked_step(key: str, rule: BrakeRule, *, seeds: int = 3, assumptions: HardwareAssumptions = ASSUMPTIONS,
                model: Robot | None = None, duration_s: float | None = None) -> tuple[dict, list[SimulationLog]]:
    """A step (``"fig6a"``, ...) on the hardware-like plant (all effects, the brake's engage delay included) whose
    passive joint is stopped with the brake by ``rule``, over ``seeds`` torque-noise seeds (each ``duration_s``
    long [s]; None: the experiment's 3 s).

    Returns:
        (``{"rule", "measured_m"`` (per seed, from the encoders, over the budget's last-second window),
        ``"true_m"``, ``"median_m"``, ``"t_command_s"`` (per seed; None: never)``}``, the runs' logs).
    """
    if kind_of(key) != "step":
        raise InvalidArgument("key", key, "it is not a step experiment", "Pass 'fig6a', 'fig6b', 'payload6a' or "
                              "'payload6b'.")
    model = load_robot("arai2dof") if model is None else model
    measured, true, t_cmd, logs = [], [], [], []
    for k in range(seeds):
        a = dataclasses.replace(assumptions, seed=assumptions.seed + k)
        s = setup_experiment(key, robot=model, pole_rad_s=a.pole_rad_s)
        run = a.effects(model, EFFECTS)
        ctrl: OperationalSpaceController = s.controller
        sup = BrakeWhenSettled(TrackingSupervisor(ctrl, s.reference), rule)
        duration = s.experiment.duration_s if duration_s is None else duration_s
        log = simulate(run.plant(s.plant), sup, s.q0, None, duration, control_dt=ctrl.dt,
                       hardware=run.hardware, brakes=Brakes(engaged=False, engage_delay=a.brake_engage_delay_s))
        e = steady_errors(log, model, s.experiment.active)
        measured.append(e["measured_m"])
        true.append(e["true_m"])
        t_cmd.append(sup.t_command)
        logs.append(log)
    return {"rule": rule.label(), "measured_m": measured, "true_m": true, "median_m": float(np.median(measured)),
            "t_command_s": t_cmd}, logs
