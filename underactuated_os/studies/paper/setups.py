"""The paper's experiments' setups (Sec. V-B, Fig. 6-8 and the modeling-error test): what each runs, on which plant,
with which controller, reference and launch; :mod:`.experiments` runs them and :mod:`.budget` runs them on
hardware-like plants.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...controllers import OperationalSpaceController, PIDGains
from ...coordinates import Cartesian
from ...kinematics import inverse_kinematics, plan_launch
from ...model import Payload, Robot, load_robot
from ...simulation import Ramp, SimulationLog, Step, simulate
from .common import CONTROL_DT_S, ELBOW_GUESS, LAUNCH_S, PAYLOAD_KG, POLE_RAD_S, START_XY_M

__all__ = ["EXPERIMENTS", "LAUNCH_SPEED_M_S", "RAMP_RISE_S", "RAMP_VELOCITY_M_S", "STEP_TARGETS_M", "Experiment",
           "ExperimentSetup", "setup_experiment"]

@dataclass(frozen=True)
class Experiment:
    """One experiment of the paper."""

    key: str
    title: str
    active: str
    kind: str  # "step", "ramp" or "launch"
    paper_steady_error_m: float | None
    payload: bool = False
    duration_s: float = 3.0


EXPERIMENTS: dict[str, Experiment] = {
    e.key: e
    for e in (
        Experiment("fig6a", "Fig. 6(a): step of y (active) from 0 to 0.05 m", "y", "step", 0.14e-3),
        Experiment("fig6b", "Fig. 6(b): step of x (active) from 0.4 to 0.45 m", "x", "step", 0.08e-3),
        Experiment("fig7a", "Fig. 7(a): y (active) ramps up at 0.1 m/s for 0.5 s, then back", "y", "ramp", None),
        Experiment("fig7b", "Fig. 7(b): x (active) ramps up at 0.1 m/s for 0.5 s, then back", "x", "ramp", None),
        Experiment("fig8", "Fig. 8: y at constant velocity after a braked launch (stick diagram)", "y", "launch",
                   None, duration_s=1.6),
        Experiment("payload6a", "Sec. V-D: Fig. 6(a) with an unmodeled 0.5 kg at the tip", "y", "step", 0.24e-3,
                   payload=True),
        Experiment("payload6b", "Sec. V-D: Fig. 6(b) with an unmodeled 0.5 kg at the tip", "x", "step", 0.18e-3,
                   payload=True),
    )
}

STEP_TARGETS_M = {"y": 0.05, "x": 0.45}
RAMP_VELOCITY_M_S = 0.1
RAMP_RISE_S = 0.5
LAUNCH_SPEED_M_S = 0.2
"""Speed of y at release and during the constant-velocity phase of Fig. 8 [m/s]."""



@dataclass
class ExperimentSetup:
    """Everything one experiment's ``simulate`` call takes, and what its metrics need."""

    experiment: Experiment
    plant: Robot
    controller: OperationalSpaceController
    q0: np.ndarray
    reference: Callable
    launch: object | None
    band_m: float
    t_start_s: float

    def simulate(self, **kwargs) -> SimulationLog:
        """The experiment's run (``kwargs`` go to :func:`simulate`, e.g. ``duration`` or ``engine``)."""
        kwargs.setdefault("duration", self.experiment.duration_s)
        return simulate(self.plant, self.controller, self.q0, None, control_dt=self.controller.dt,
                        reference=self.reference, launch=self.launch, **kwargs)


def setup_experiment(key: str, *, pole_rad_s: float = POLE_RAD_S, robot: Robot | None = None) -> ExperimentSetup:
    """The plant, controller, initial state and reference of one experiment of :data:`EXPERIMENTS`."""
    exp = EXPERIMENTS[key]
    model = robot if robot is not None else load_robot("arai2dof")
    plant = load_robot("arai2dof", payload=Payload(PAYLOAD_KG, frame="tip")) if exp.payload else model
    coords = Cartesian(model, axes="xy")
    ctrl = OperationalSpaceController(model, coords, [exp.active], PIDGains.triple_pole(pole_rad_s),
                                      dt=CONTROL_DT_S)
    q_start = inverse_kinematics(coords, START_XY_M, ELBOW_GUESS)
    x0 = START_XY_M["xy".index(exp.active)]
    launch = None
    t_start = 0.0
    if exp.kind == "step":
        target = STEP_TARGETS_M[exp.active]
        reference: Callable = Step([target], initial=[x0])
        band = 0.02 * abs(target - x0)
        q0 = q_start
    elif exp.kind == "ramp":
        reference = Ramp([x0], RAMP_VELOCITY_M_S, RAMP_RISE_S)
        band = 0.5e-3
        q0 = q_start
    else:  # braked launch to START_XY_M with speed along y, then constant velocity
        launch = plan_launch(coords, [exp.active], q_start, [LAUNCH_SPEED_M_S], LAUNCH_S)
        reference = Ramp([x0 - LAUNCH_SPEED_M_S * LAUNCH_S], LAUNCH_SPEED_M_S, exp.duration_s, fall=False)
        band = 0.5e-3
        q0 = launch.q_start
        t_start = LAUNCH_S
    return ExperimentSetup(exp, plant, ctrl, q0, reference, launch, band, t_start)
