"""The in-process simulated arm: a :class:`~underactuated_os.simulation.plant.Plant` (any engine: Pinocchio, the
compiled plant, MuJoCo, a user's) behind the :class:`~underactuated_os.realtime.interface.ArmInterface`.

The plant advances by whole control periods under the torque last written (zero-order hold), as many periods as
the clock says have passed since :meth:`SimulatedArm.open`: with the loop's :class:`~.clock.IdealClock` exactly one
per period (the run is then :func:`~underactuated_os.simulation.simulate`'s, to round-off), with the
:class:`~.clock.MonotonicClock` as many as the wall clock has let pass (a late loop holds its torque longer, as
on an arm). The sensors are :class:`~underactuated_os.simulation.Sensor`'s, sampled once per period.
"""

from __future__ import annotations

import numpy as np

from ..checks import check_choice, check_number
from ..model import Robot
from ..simulation.plant import Plant, make_plant
from ..simulation.sensors import Sensor, SensorState
from .clock import IdealClock, MonotonicClock
from .interface import Measurement

__all__ = ["SimulatedArm"]


class SimulatedArm:
    """An arm simulated in this process, read and commanded like hardware.

    Args:
        robot: the simulated arm.
        q0: initial configuration, shape (nq,); v0: initial velocities (default zero), shape (nv,).
        period_s: the plant's period [s] (the zero-order hold; the loop's period in ideal timing).
        engine: an engine name (``"pinocchio"``, ``"compiled"``, ``"mujoco"``) or a Plant built on ``robot``.
        substeps: integration steps per period (None: the engine's automatic choice, as in ``simulate``).
        sensor: encoder quantization and noise (default: exact).
        brakes_engaged: whether the brakes hold at start (engines without brakes: never).
        timing: ``"ideal"`` (an :class:`~.clock.IdealClock`: no waiting, one plant period per loop period) or
            ``"realtime"`` (the monotonic wall clock).
    """

    def __init__(self, robot: Robot, q0, v0=None, *, period_s: float = 0.002, engine: str | Plant = "pinocchio",
                 substeps: int | None = None, sensor: Sensor | None = None, brakes_engaged: bool = False,
                 timing: str = "ideal"):
        check_number("period_s", period_s, low=0.0, low_open=True, unit=" s", fix="Pass a positive period.")
        check_choice("timing", timing, ("ideal", "realtime"),
                     "Pass timing='ideal' (no waiting) or timing='realtime' (the wall clock).")
        self.robot = robot
        self.period_s = float(period_s)
        self.plant = make_plant(engine, robot, self.period_s, substeps)
        self.has_brakes = bool(self.plant.has_brakes) and robot.n_passive > 0
        self.name = f"simulated ({self.plant.engine}, {timing})"
        self.clock = IdealClock() if timing == "ideal" else MonotonicClock()
        self.q0 = np.array(robot.check_q(q0, "q0"), dtype=float)
        self.v0 = np.zeros(robot.nv) if v0 is None else np.array(robot.check_v(v0, "v0"), dtype=float)
        self.engaged = bool(brakes_engaged) and self.has_brakes
        self._sensor = SensorState(sensor, robot, self.period_s)
        self._tau = np.zeros(robot.n_active)
        self._t0 = 0.0
        self._done = 0
        self._sample: Measurement | None = None
        self._faults: list[str] = []

    @property
    def meta(self) -> dict:
        """The engine's settings (the substeps it chose), for the log."""
        return dict(self.plant.meta)

    @property
    def periods(self) -> int:
        """Plant periods advanced since :meth:`open`."""
        return self._done

    def open(self) -> None:
        v = self.v0.copy()
        if self.engaged:
            v[self.robot.passive_idx] = 0.0
        self.plant.reset(self.q0, v)
        self._t0 = self.clock.now()
        self._done = 0
        self._sample = None

    def _catch_up(self) -> None:
        due = int(np.floor((self.clock.now() - self._t0) / self.period_s + 1e-9))
        while self._done < due and not self._faults:
            try:
                self.plant.advance(self._tau, self.engaged)
            except Exception as e:  # the plant diverged: the arm reports it as a fault
                self._faults.append(f"the simulated plant failed at t = {self._done * self.period_s:.4f} s: {e}")
                return
            self._done += 1
            self._sample = None

    def read(self) -> Measurement:
        self._catch_up()
        if self._sample is None:
            q, v = self.plant.state()
            q_m, v_m = self._sensor.measure(q, v)
            self._sample = Measurement(np.array(q_m, dtype=float), np.array(v_m, dtype=float),
                                       self._done * self.period_s, self._done, self.engaged)
        return self._sample

    def true_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The plant's (q, v) (not measured)."""
        return self.plant.state()

    def write_torque(self, tau) -> None:
        self._catch_up()  # the torque held so far applies up to now
        self._tau = np.array(tau, dtype=float).reshape(self.robot.n_active)

    def command_brakes(self, engage: bool) -> None:
        if not self.has_brakes:
            return
        self._catch_up()
        if engage and not self.engaged:
            self.plant.lock()
        self.engaged = bool(engage)
        self._sample = None

    def brakes_engaged(self) -> bool:
        return self.engaged

    def faults(self) -> list[str]:
        return list(self._faults)

    def close(self) -> None:
        self._tau = np.zeros(self.robot.n_active)
