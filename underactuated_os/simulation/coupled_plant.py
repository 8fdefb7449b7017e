r"""The plant of a run whose motors' rotors are coupled: a reflected inertia that is not diagonal.

When the rotors turn at :math:`\omega = T\dot q_a` (T the r x r transmission of
:class:`~.hardware.Hardware`'s ``coupling``), their kinetic energy is :math:`\frac12\dot q_a^T T^T J T\dot q_a`:
a constant inertia :math:`A = T^T J T` on the active joints. Its diagonal goes into the plant's armature (Pinocchio
takes it there); its off-diagonal part :math:`A_o` does not fit Pinocchio's ABA, so this plant integrates
:math:`(M(q) + A_o)\ddot q + b(q, \dot q) = u` by classical RK4 with the accelerations from a linear solve
(:func:`~.integrators.rk4_step`), the passive joints locked while braked (their rows removed), the brakes' lock
impact with :math:`M + A_o`.

The substeps are explicit or chosen from the stiffness of the plant without its rotors
(:class:`~.stiffness.StepControl`, re-estimated along the run): adding the rotors' positive inertia only slows the
plant's modes, so that step is safe. The energy guard is not run (its balance is that of the rotor-free plant); a
non-finite state raises :class:`~underactuated_os.exceptions.SimulationError`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import SimulationError
from ..model import Robot
from .integrators import rk4_step
from .stiffness import StepControl

__all__ = ["CoupledRotorPlant"]


class CoupledRotorPlant:
    """The Pinocchio plant with an off-diagonal rotor inertia (see the module doc); the :class:`~.plant.Plant`
    protocol.

    Args:
        robot: the plant with the diagonal of the rotors' inertia in its armature.
        off_diagonal: the off-diagonal part A_o of the rotors' inertia [kg m^2], shape (nv, nv), symmetric, zero
            on the diagonal and on the passive joints' rows and columns.
        control_dt: the period the engine advances at a time [s]; substeps: RK4 steps in it (None: chosen from
            ``stiffness_robot``).
        stiffness_robot: the rotor-free plant the automatic step is chosen from.
    """

    has_brakes = True
    engine = "pinocchio, coupled rotors"

    def __init__(self, robot: Robot, off_diagonal: np.ndarray, control_dt: float, substeps: int | None,
                 stiffness_robot: Robot):
        self.robot = robot
        self.off_diagonal = np.array(off_diagonal, dtype=float)
        self.control_dt = float(control_dt)
        self.step = StepControl(stiffness_robot, control_dt, substeps, engine=self.engine)
        self.q = robot.neutral()
        self.v = np.zeros(robot.nv)
        self._data = robot.model.createData()

    @property
    def meta(self) -> dict:
        return {**self.step.meta, "energy_guard": False}

    @property
    def substeps(self) -> int:
        return self.step.substeps

    def mass_matrix(self, q) -> np.ndarray:
        """:math:`M(q) + A_o`: the plant's inertia with its rotors, shape (nv, nv)."""
        return pin.crba(self.robot.model, self._data, q) + self.off_diagonal

    def accelerations(self, q, v, u, locked: bool) -> np.ndarray:
        r""":math:`\ddot q` under the generalized forces u (nv,), the passive joints locked or free."""
        m = self.robot.model
        b = pin.nonLinearEffects(m, self._data, q, v) + self.robot.damping * v
        M = self.mass_matrix(q)
        if not locked:
            return np.linalg.solve(M, u - b)
        f = self.robot.active_idx
        a = np.zeros(self.robot.nv)
        a[f] = np.linalg.solve(M[np.ix_(f, f)], u[f] - b[f])
        return a

    def reset(self, q, v) -> None:
        self.q, self.v = np.array(q, dtype=float), np.array(v, dtype=float)
        self.step.start(q, v)

    def state(self):
        return self.q, self.v

    def lock(self) -> None:
        """The inelastic impact of the brakes, with the rotors' inertia in M."""
        r = self.robot
        M = self.mass_matrix(self.q)
        S = np.zeros((r.n_passive, r.nv))
        S[np.arange(r.n_passive), r.passive_idx] = 1.0
        Minv_St = np.linalg.solve(M, S.T)
        v = self.v - Minv_St @ np.linalg.solve(S @ Minv_St, S @ self.v)
        v[r.passive_idx] = 0.0
        self.v = v
        self.step.state_changed()

    def advance(self, tau, engaged: bool) -> None:
        r = self.robot
        self.step.before_period(self.q, self.v, tau)
        u = r.actuate(tau)
        m = r.model
        if r.nq == r.nv:
            def move(qq, dq):
                return qq + dq
        else:
            def move(qq, dq):
                return pin.integrate(m, qq, dq)
        q, v, h = self.q, self.v, self.step.h
        for _ in range(self.step.substeps):
            q, v = rk4_step(lambda qq, vv: self.accelerations(qq, vv, u, engaged), move, q, v, h)
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            raise SimulationError(f"the {self.engine} plant's state is not finite after a period")
        self.step.period += 1
        self.q, self.v = q, v
