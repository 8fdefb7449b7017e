"""The package's own plant: RK4 on Pinocchio's ABA with viscous friction, holding brakes and their lock impact.

Engine ``"pinocchio"``: over a free control period the matrix form of RK4 (:class:`~..simulation.integrators.
FreeRK4`; the stage-wise :func:`~..simulation.integrators.rk4` for continuous joints); with the passive joints locked
the reduced dynamics, stage-wise. Engine ``"compiled"``: the same, with the free period generated to C
(:func:`underactuated_os.engines.compiled.compile_plant`, equal to round-off), imported only when asked for.

A robot with dry friction (``robot.dry_friction``) is integrated by the event-exact stick-slip scheme
(:class:`~..simulation.stick_slip.StickSlip`: RK4 between the instants a joint stops or breaks away), free or
braked; the compiled engine refuses it (:class:`~..exceptions.EngineError`). A disturbance
(``simulate(..., disturbance=...)``, held over the period) is added to the generalized forces of the stage-wise RK4.

The number of RK4 steps per period is explicit or chosen from the plant's stiffness, and every period passes the
energy guard (:class:`~..simulation.stiffness.StepControl`): a numerical blow-up is caught before the controller
sees the state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..exceptions import EngineError
from ..model import Robot
from ..simulation.integrators import FreeRK4, lock_impact, rk4
from ..simulation.plant import register_engine
from ..simulation.stick_slip import StickSlip
from ..simulation.stiffness import StepControl

__all__ = ["PinocchioPlant"]

FreePeriod = Callable[[np.ndarray, np.ndarray, np.ndarray], "tuple[np.ndarray, np.ndarray] | None"]
PeriodFactory = Callable[[int], "FreePeriod | None"]


class PinocchioPlant:
    """The Pinocchio plant of a run (see the module doc); built by ``simulate(..., engine="pinocchio")``.

    Args:
        robot: the simulated arm.
        control_dt: control period [s]; substeps: RK4 steps per period, or None to choose them from the plant's
            stiffness (at least 4; see :mod:`underactuated_os.simulation.stiffness`).
        period_factory: ``period_factory(substeps)`` gives the ``period(q, v, tau) -> (q, v) | None`` of a free
            period (None when not finite), or None for the stage-wise RK4; default the matrix RK4 (nq == nv).
        engine: the name logged in ``log.meta["engine"]``.

    Attributes:
        step: the run's :class:`~underactuated_os.simulation.stiffness.StepControl` (substeps, stiffness).
    """

    has_brakes = True

    def __init__(self, robot: Robot, control_dt: float, substeps: int | None = None, *,
                 period_factory: PeriodFactory | None = None, engine: str = "pinocchio"):
        self.robot = robot
        self.engine = engine
        self.control_dt = float(control_dt)
        self.step = StepControl(robot, control_dt, substeps, engine=engine)
        if period_factory is None:
            def period_factory(m: int):
                return FreeRK4(robot, self.control_dt / m, m).period if robot.nq == robot.nv else None
        self.period_factory = period_factory
        self.free_period: FreePeriod | None = None
        self._built_for = 0
        self.q = robot.neutral()
        self.v = np.zeros(robot.nv)
        self.stick_slip = None if robot.dry_friction is None else StickSlip(robot)
        self.disturbance: np.ndarray | None = None

    def set_disturbance(self, u_ext: np.ndarray | None) -> None:
        """Generalized forces (nv,) [N m or N] added to the plant's over the next periods (None: none)."""
        self.disturbance = None if u_ext is None else np.asarray(u_ext, dtype=float)

    @property
    def substeps(self) -> int:
        """RK4 steps per control period (the current choice)."""
        return self.step.substeps

    @property
    def h(self) -> float:
        """The RK4 step [s]."""
        return self.step.h

    @property
    def meta(self) -> dict:
        """The step's settings and the stiffness met (and the stick-slip events), for ``log.meta``."""
        return self.step.meta if self.stick_slip is None else {**self.step.meta, **self.stick_slip.meta}

    def _build(self) -> None:
        if self._built_for != self.step.substeps:
            self.free_period = self.period_factory(self.step.substeps)
            self._built_for = self.step.substeps

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        self.q, self.v = q, v
        self.step.start(q, v)
        self._build()

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.q, self.v

    def lock(self) -> None:
        self.v = lock_impact(self.robot, self.q, self.v)
        self.step.state_changed()

    def _period(self, q, v, tau, engaged: bool):
        if self.stick_slip is not None or self.disturbance is not None:
            u = self.robot.actuate(tau) if self.disturbance is None else self.robot.actuate(tau) + self.disturbance
            if self.stick_slip is not None:
                return self.stick_slip.period(q, v, u, self.step.h, self.step.substeps, engaged)
            for _ in range(self.step.substeps):
                q, v = rk4(self.robot, q, v, u, self.step.h, engaged)
            return q, v
        if self.free_period is not None and not engaged:
            state = self.free_period(q, v, tau)
            return (np.full_like(q, np.nan), v) if state is None else state
        u = self.robot.actuate(tau)
        h = self.step.h
        for _ in range(self.step.substeps):
            q, v = rk4(self.robot, q, v, u, h, engaged)
        return q, v

    def advance(self, tau: np.ndarray, engaged: bool) -> None:
        q, v, step = self.q, self.v, self.step
        if step.before_period(q, v, tau):
            self._build()
        free = self.free_period
        if free is not None and not engaged and self.stick_slip is None and self.disturbance is None:
            state = free(q, v, tau)  # the common period, as _period takes it
            q1, v1 = (np.full_like(q, np.nan), v) if state is None else state
            if step.accept(q, v, q1, v1, tau, None):
                self.q, self.v = q1, v1
                return
            if not step.refine(q, v, tau):
                raise step.error(q, v, tau, self.engine)
            self._build()
        while True:
            q1, v1 = self._period(q, v, tau, engaged)
            if step.accept(q, v, q1, v1, tau, self.disturbance):
                break
            if not step.refine(q, v, tau):
                raise step.error(q, v, tau, self.engine)
            self._build()
        self.q, self.v = q1, v1


def _compiled_plant(robot: Robot, control_dt: float, substeps: int | None) -> PinocchioPlant:
    if robot.dry_friction is not None:
        joints = [robot.joint_names[i] for i in robot.dry_friction.joints]
        raise EngineError(f"the compiled engine has no dry friction, and {robot.name} has some on {joints}: use "
                          "engine='pinocchio' (its stick-slip scheme), or load the robot with friction=0, "
                          "static_friction=0 (and stribeck_velocity=0 if the sidecar sets one)")
    from .compiled import compile_plant

    return PinocchioPlant(robot, control_dt, substeps,
                          period_factory=lambda m: compile_plant(robot, control_dt, m).period,
                          engine="pinocchio, compiled plant")


register_engine("pinocchio", PinocchioPlant)
register_engine("compiled", _compiled_plant)
