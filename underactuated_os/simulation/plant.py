"""The plant protocol: what an engine gives :func:`~underactuated_os.simulation.simulate` between control periods.

An engine is the physics behind one run: it holds the plant's state, advances it over one control period under
the zero-order-hold torque of the active joints, and (where it models them) locks the passive joints when their
brakes engage. The loop of :func:`~underactuated_os.simulation.simulate` (references, sensors, the supervisor,
brakes, singularity policies, the log) is the same for every engine.

Engines register a factory under a name (:func:`register_engine`); ``simulate(..., engine="NAME")`` builds the
plant through it. The package's own engines (``"pinocchio"``, ``"compiled"``, ``"mujoco"``, in
:mod:`underactuated_os.engines`) register themselves when the package is imported; a user's engine does the same,
or is passed to ``simulate`` as a :class:`Plant` object.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from ..exceptions import EngineError
from ..model import Robot

__all__ = ["Plant", "engine_names", "make_plant", "register_engine"]


@runtime_checkable
class Plant(Protocol):
    """One run's plant.

    Attributes:
        robot: the simulated arm.
        engine: the engine's name as logged in ``log.meta["engine"]``.
        has_brakes: whether it models the passive joints' holding brakes (``lock`` and braked periods).
        meta: engine settings recorded in the log's ``meta`` (JSON-serializable).
    """

    robot: Robot
    engine: str
    has_brakes: bool
    meta: dict

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Set the state: configuration q (nq,), velocities v (nv,) [rad/s or m/s]."""

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current (q, v)."""

    def advance(self, tau: np.ndarray, engaged: bool) -> None:
        """Advance one control period with the active torques tau (r,) [N m or N] held, the passive joints
        locked while ``engaged``; raise :class:`~underactuated_os.exceptions.SimulationError` on a non-finite or
        diverging state (:class:`~underactuated_os.exceptions.StiffnessError` when the step is too large for the
        plant's stiffness).
        """

    def lock(self) -> None:
        """The passive brakes engage now: the inelastic impact that stops the passive joints."""


PlantFactory = Callable[[Robot, float, "int | None"], Plant]
"""``factory(robot, control_dt [s], substeps) -> Plant``; substeps None asks the engine to choose them from the
plant's stiffness (:class:`~underactuated_os.simulation.stiffness.StepControl` does it for the package's engines;
an engine with a fixed step may take 4)."""

_ENGINES: dict[str, PlantFactory] = {}


def register_engine(name: str, factory: PlantFactory) -> None:
    """Make ``simulate(..., engine=name)`` build its plant with ``factory(robot, control_dt, substeps)`` (substeps
    an int >= 1, or None for the engine's automatic choice).
    """
    _ENGINES[name] = factory


def engine_names() -> list[str]:
    """The registered engine names."""
    return sorted(_ENGINES)


def make_plant(engine: str | Plant, robot: Robot, control_dt: float, substeps: int | None) -> Plant:
    """The plant of a run: a registered engine's, by name, or ``engine`` itself when it is a :class:`Plant`.

    Raises:
        EngineError: an unknown engine name (the registered ones are listed), or a plant of another robot.
    """
    if isinstance(engine, str):
        factory = _ENGINES.get(engine)
        if factory is None:
            raise EngineError(f"unknown engine {engine!r}: choose one of {engine_names()} (or pass a Plant)")
        return factory(robot, control_dt, substeps)
    if not isinstance(engine, Plant):
        raise EngineError(f"engine must be a name among {engine_names()} or a Plant, got {type(engine).__name__}")
    if engine.robot is not robot:
        raise EngineError("the plant object passed as engine must be built on the simulated robot")
    return engine
