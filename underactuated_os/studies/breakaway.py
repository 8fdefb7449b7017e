"""The breakaway-aware compensation measured: final error and settling time of moves on arms whose active joints
have dry friction, with no compensation, the smooth one and the breakaway-aware one, on the nominal plant and on
plants whose friction is 20 % higher or lower than the controller's model (its numbers are in docs/breakaway.md).

Cases: the paper's Fig. 6(a) step on arai2dof with 1.0 N m Coulomb / 1.3 N m static friction on the motor and
0.01 / 0.012 N m on the passive elbow (:func:`arai_case`), and the ``uos simulate`` move on an arm with its URDF's
friction (:func:`arm_case`: xarm7, z1), the advisor's choice of active components taken once (on the nominal run
with no compensation) and kept for every compensation and plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..controllers import OperationalSpaceController, PIDGains
from ..model import Robot, load_robot
from ..simulation import SimulationLog, simulate
from .paper.setups import setup_experiment
from .tip_move import (
    CONTROL_DT_S,
    component_error,
    move_compensation,
    move_supervisor,
    simulate_tip_move,
    step_reference,
    stuck_policy,
)

__all__ = ["ARAI_FRICTION", "BreakawayRow", "arai_case", "arm_case", "settle_time", "with_scaled_friction"]

ARAI_FRICTION = {"coulomb": {"joint1": 1.0, "joint2": 0.01}, "static": {"joint1": 1.3, "joint2": 0.012}}
"""arai2dof's friction in :func:`arai_case` [N m]: the motor's (joint1) Coulomb and static levels, the passive
elbow's small ones."""

MODES = ("none", "smooth", "breakaway")


@dataclass(frozen=True)
class BreakawayRow:
    """One run's numbers."""

    case: str
    mode: str
    """``"none"``, ``"smooth"`` or ``"breakaway"``."""
    plant_scale: float
    """The plant's dry-friction levels over the model's (1: the nominal plant)."""
    final_error: float
    """Largest error of an active component at the run's end [m or rad]."""
    tail_error: float
    """Largest over the run's last 0.5 s [m or rad]."""
    settle_s: dict
    """Per tolerance [m or rad]: the time from which the error stays within it [s] (inf: not by the end)."""
    kicks: int
    """How many times an active joint at rest left rest (the plant's velocity went from exactly 0 to non-zero)."""
    tail_kicks: int
    """How many of them in the run's last 0.5 s (a converged run that keeps kicking its joints hunts)."""
    torque_steps: int
    """How many periods of the last 0.5 s an active torque jumped by more than half the largest static level."""

    def to_json(self) -> dict:
        return {"case": self.case, "mode": self.mode, "plant_scale": self.plant_scale,
                "final_error": self.final_error, "tail_error": self.tail_error,
                "settle_s": {f"{k:g}": v for k, v in self.settle_s.items()}, "kicks": self.kicks,
                "tail_kicks": self.tail_kicks, "torque_steps": self.torque_steps}


TOLERANCES = (1e-4, 1e-5, 1e-6)


def settle_time(t: np.ndarray, error: np.ndarray, tol: float) -> float:
    """The time from which ``max |error|`` (per sample, over its components) stays within ``tol`` [s] (inf when
    the last sample is beyond it).
    """
    e = np.abs(np.asarray(error, dtype=float).reshape(len(t), -1)).max(axis=1)
    out = np.flatnonzero(e > tol)
    if out.size == 0:
        return float(t[0])
    if out[-1] == len(t) - 1:
        return float("inf")
    return float(t[out[-1] + 1])


def with_scaled_friction(robot: Robot, scale: float) -> Robot:
    """A copy of ``robot`` whose dry-friction levels (Coulomb and static) are ``scale`` times its own."""
    fr = robot.dry_friction
    return robot.copy(dry_friction=fr.with_levels(coulomb_N_m=fr.coulomb_N_m * scale, static_N_m=fr.static_N_m * scale))


def _row(case: str, mode: str, scale: float, log: SimulationLog, final_error: float, robot: Robot) -> BreakawayRow:
    tail = log.t >= log.t[-1] - 0.5 - 1e-12
    va = log.v[:, robot.active_idx]
    left = (va[:-1] == 0.0) & (va[1:] != 0.0)
    jump = 0.5 * float(robot.dry_friction.static_N_m.max())
    steps = np.abs(np.diff(log.tau, axis=0)) > jump
    return BreakawayRow(case, mode, float(scale), float(final_error), float(np.abs(log.error[tail]).max()),
                        {tol: settle_time(log.t, log.error, tol) for tol in TOLERANCES}, int(np.count_nonzero(left)),
                        int(np.count_nonzero(left[tail[1:]])), int(np.count_nonzero(steps[tail[1:]].any(axis=1))))


def arai_case(mode: str, *, scale: float = 1.0, duration_s: float = 4.0, pole_rad_s: float = 10.0) -> BreakawayRow:
    """Fig. 6(a)'s step (y, 0.05 m) on arai2dof with :data:`ARAI_FRICTION` in the model, ``scale`` times it in
    the plant.
    """
    model = load_robot("arai2dof", friction=ARAI_FRICTION["coulomb"], static_friction=ARAI_FRICTION["static"])
    plant = model if scale == 1.0 else with_scaled_friction(model, scale)
    s = setup_experiment("fig6a", robot=model, pole_rad_s=pole_rad_s)
    ctrl = OperationalSpaceController(model, s.controller.coords, ["y"], PIDGains.triple_pole(pole_rad_s),
                                      friction_compensation=move_compensation(model, mode))
    log = simulate(plant, ctrl, s.q0, reference=s.reference, duration=duration_s)
    return _row("arai2dof fig6a", mode, scale, log, float(abs(log.error[-1, 0])), model)


def arm_case(arm: str, passive: str, modes=MODES, scales=(1.0, 1.2, 0.8),
             duration_s: float = 3.0) -> list[BreakawayRow]:
    """``uos simulate ARM --passive PASSIVE --duration 3``'s move with each compensation of ``modes`` on plants
    with ``scales`` times the URDF's friction. The advisor chooses once, with no compensation, and its choice
    (active components, start posture, settling brakes) is kept for every run.
    """
    model = load_robot(arm, passive=[passive])
    first = simulate_tip_move(model, duration_s=duration_s, compensation="none")
    coords, names, q0 = first.coords, list(first.active), first.q0
    settle = first.advised is not None and first.advised.settle
    rows = np.asarray(first.active_rows)
    out = []
    for mode in modes:
        for scale in scales:
            plant = model if scale == 1.0 else with_scaled_friction(model, scale)
            reference = step_reference(coords.value(q0)[rows], 0.01, duration_s)
            ctrl, run = move_supervisor(model, coords, names, q0, reference, 10.0, settle=settle,
                                        stuck=stuck_policy(model), compensation=mode)
            log = simulate(plant, run, q0, None, duration_s, CONTROL_DT_S, reference=reference if run is ctrl else None)
            err = component_error(coords, rows, reference.goal, log.q[-1])
            out.append(_row(f"{arm} passive {passive}", mode, scale, log, err, model))
    return out
