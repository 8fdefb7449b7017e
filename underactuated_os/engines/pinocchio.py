"""The package's own plant: RK4 on Pinocchio's ABA with viscous friction, holding brakes and their lock impact.

Engine ``"pinocchio"``: over a free control period the matrix form of RK4 (:class:`~..simulation.integrators.
FreeRK4`; the stage-wise :func:`~..simulation.integrators.rk4` for continuous joints); with the passive joints locked
the reduced dynamics, stage-wise. Engine ``"compiled"``: the same, with the free period generated to C
(:func:`underactuated_os.engines.compiled.compile_plant`, equal to round-off), imported only when asked for.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..exceptions import SimulationError
from ..model import Robot
from ..simulation.integrators import FreeRK4, lock_impact, rk4
from ..simulation.plant import register_engine

__all__ = ["PinocchioPlant"]

FreePeriod = Callable[[np.ndarray, np.ndarray, np.ndarray], "tuple[np.ndarray, np.ndarray] | None"]


class PinocchioPlant:
    """The Pinocchio plant of a run (see the module doc); built by ``simulate(..., engine="pinocchio")``.

    Args:
        robot: the simulated arm.
        control_dt: control period [s]; substeps: RK4 steps per period.
        free_period: ``period(q, v, tau) -> (q, v) | None`` of a free period (None when not finite); default the
            matrix RK4 (nq == nv) or the stage-wise one.
        engine: the name logged in ``log.meta["engine"]``.
    """

    has_brakes = True

    def __init__(self, robot: Robot, control_dt: float, substeps: int, *, free_period: FreePeriod | None = None,
                 engine: str = "pinocchio"):
        self.robot = robot
        self.engine = engine
        self.meta: dict = {}
        self.substeps = int(substeps)
        self.h = control_dt / self.substeps
        if free_period is None and robot.nq == robot.nv:
            free_period = FreeRK4(robot, self.h, self.substeps).period
        self.free_period = free_period
        self.q = robot.neutral()
        self.v = np.zeros(robot.nv)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        self.q, self.v = q, v

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q, self.v

    def lock(self) -> None:
        self.v = lock_impact(self.robot, self.q, self.v)

    def advance(self, tau: np.ndarray, engaged: bool) -> None:
        q, v = self.q, self.v
        if self.free_period is not None and not engaged:
            state = self.free_period(q, v, tau)
        else:
            u = self.robot.actuate(tau)
            for _ in range(self.substeps):
                q, v = rk4(self.robot, q, v, u, self.h, engaged)
            state = (q, v) if np.isfinite(q).all() and np.isfinite(v).all() else None
        if state is None:
            raise SimulationError("the state became non-finite")
        self.q, self.v = state


def _compiled_plant(robot: Robot, control_dt: float, substeps: int) -> PinocchioPlant:
    from .compiled import compile_plant

    return PinocchioPlant(robot, control_dt, substeps, free_period=compile_plant(robot, control_dt, substeps).period,
                          engine="pinocchio, compiled plant")


register_engine("pinocchio", PinocchioPlant)
register_engine("compiled", _compiled_plant)
