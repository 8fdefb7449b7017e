r"""The extended-Jacobian method for more passive joints than the path (or task) needs (paper Sec. IV-D).

With n joints, r motors and m = n - r passive joints, the r active components x leave n - r components free;
the paper adds auxiliary coordinates z so that p = [x; y] with y = [s; z] (eq. (32)) has a square, invertible
Jacobian, and computes the torque by eq. (35):

.. math::

    \tau = \{M_a - M_a H_p (M_p H_p)^{-1} M_p\}(H_a \ddot x - H \dot J \dot\theta) + b_a
           - M_a H_p (M_p H_p)^{-1} b_p, \qquad H = J^{-1}.

The square-system form of :class:`~underactuated_os.controllers.OperationalSpaceController` needs no z at all:
:math:`[J_x; M_p]\ddot\theta = [\ddot x - (\dot J\dot\theta)_x; -b_p]`, :math:`\tau = M_a\ddot\theta + b_a`. Both
give the unique joint acceleration with the commanded :math:`\ddot x` and zero passive torque, so eq. (35) does
not depend on the choice of z (as long as J stays invertible and :math:`M_p H_p` regular) — a property the tests
check over random states and random z.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..coordinates.base import OperationalCoordinates, Stack
from ..exceptions import CoordinateError
from .law import eq11_torque
from .operational_space import OperationalSpaceController

__all__ = ["ExtendedJacobianController"]


class ExtendedJacobianController(OperationalSpaceController):
    """Eq. (35): the operational-space law with auxiliary coordinates z that make the Jacobian square.

    Args:
        robot: the controller's model.
        coords: the task's coordinates (operational or path coordinates); fewer than the joints.
        active: the active components among ``coords``.
        auxiliary: coordinates z appended to ``coords`` (default: the angles of the passive joints except the
            first, as in the paper: "by default, angles of some passive joints").
        **kwargs: gains, dt, thresholds, as for :class:`OperationalSpaceController`.

    Raises:
        CoordinateError: the extended coordinates do not have as many components as joints.
    """

    def __init__(self, robot, coords: OperationalCoordinates, active: Sequence[str],
                 auxiliary: OperationalCoordinates | None = None, **kwargs):
        if auxiliary is None:
            from ..coordinates.joint import JointCoordinates

            missing = robot.nv - coords.size
            if missing <= 0:
                raise CoordinateError("the coordinates are already square: use OperationalSpaceController")
            auxiliary = JointCoordinates(robot, list(robot.passive_joints[-missing:]))
        extended = Stack(coords, auxiliary)
        if extended.size != robot.nv:
            raise CoordinateError(f"coords ({coords.size}) + auxiliary ({auxiliary.size}) components must equal the "
                                  f"{robot.nv} joints of {robot.name}")
        super().__init__(robot, extended, active, **kwargs)
        self.task_coords = coords
        self.auxiliary = auxiliary

    def command(self, q, v, x_des, xd_des=None, xdd_des=None, *, t=None):
        """As :meth:`OperationalSpaceController.command`, but the torque from the literal eq. (35)."""
        cmd = super().command(q, v, x_des, xd_des, xdd_des, t=t)
        state = self.coords.evaluate(q, v)
        terms = self.model_terms(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
        tau = eq11_torque(terms, state.jacobian, state.bias, self.active_rows, cmd.xdd_cmd)
        return cmd._replace(tau=np.asarray(tau))
