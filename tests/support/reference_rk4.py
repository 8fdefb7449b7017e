"""A period of the plant written out independently of it: m classical RK4 steps on ``pin.aba`` with the held
generalized force ``u`` and the arm's viscous friction."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from underactuated_os.simulation.integrators import rk4_step


def aba_rk4_period(robot, q, v, u, h: float, m: int):
    """(q, v) after m RK4 steps of h [s] on pin.aba with u [N m] held and the viscous friction D v subtracted."""
    data = robot.model.createData()

    def acc(qq, vv):
        return pin.aba(robot.model, data, qq, vv, u - robot.damping * vv)
    for _ in range(m):
        q, v = rk4_step(acc, np.add, q, v, h)
    return q, v
