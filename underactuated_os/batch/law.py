r"""The controller's law for N measured states at once, on the controller's (nominal) model.

The same equations as :mod:`underactuated_os.controllers.law` (PID of eq. (9), the square system
:math:`[J_x; M_p]\ddot q = [\ddot x_c - (\dot J\dot q)_x; -b_p]`, :math:`\tau = M_a\ddot q + b_a`) and the
coupling measure of :func:`underactuated_os.singularity.singularity_measures`, each plant with its own integral.
The model's terms, the operational components, their Jacobian and :math:`\dot J v` come from
:class:`~.symbolic.TapedModel`. Coordinates: tip position components
(:class:`~underactuated_os.coordinates.Cartesian`) and joint positions
(:class:`~underactuated_os.coordinates.JointCoordinates`), alone or stacked; anything else is refused.

Where the scalar controller would raise (a measure below its threshold, kinematic or dynamic) or where the batch
cannot decide as it would (within a relative 1e-9 of a threshold), the plant is flagged and left to the scalar path.
"""

from __future__ import annotations

import numpy as np

from ..controllers.operational_space import OperationalSpaceController
from ..coordinates.base import Stack
from ..coordinates.cartesian import Cartesian
from ..coordinates.joint import JointCoordinates
from ..exceptions import BatchUnsupported
from .dynamics import BatchDynamics, solve
from .symbolic import TapedModel

__all__ = ["BatchLaw"]

_MARGIN = 1e-9  # relative: a measure this close to its threshold is left to the scalar controller


class BatchLaw:
    """The law of ``ctrl`` (an :class:`OperationalSpaceController` on the nominal model) for N plants.

    Raises:
        BatchUnsupported: coordinates other than Cartesian tip components and joint positions, a controller whose
            model changes while it runs (the adaptive one), an arm the batched dynamics do not take, a dry-friction
            compensation or locked passive joints.
    """

    def __init__(self, ctrl: OperationalSpaceController):
        if type(ctrl).model_terms is not OperationalSpaceController.model_terms:
            raise BatchUnsupported("controller", type(ctrl).__name__, "a controller on a fixed model (this one "
                                   "changes its model while it runs)", "Run it with simulate(...) per plant.")
        if ctrl.friction_compensation is not None:
            raise BatchUnsupported("friction_compensation", ctrl.friction_compensation, "a controller without dry-"
                                   "friction compensation (the batched law has none)",
                                   "Run it with simulate(...) per plant, or pass friction_compensation=None.")
        if ctrl.locked_joints:
            raise BatchUnsupported("locked_joints", list(ctrl.locked_joints), "no locked passive joints",
                                   "Run it with simulate(...) per plant.")
        robot = ctrl.robot
        self.ctrl = ctrl
        self.robot = robot
        BatchDynamics([robot])  # refuses the joints and trees the batch does not take
        parts = list(ctrl.coords.parts) if isinstance(ctrl.coords, Stack) else [ctrl.coords]
        self.cart: list[tuple[int, int]] = []  # (component, axis)
        self.joint: list[tuple[int, int]] = []  # (component, joint index)
        frame = None
        k = 0
        for part in parts:
            if isinstance(part, Cartesian):
                if frame is not None and part.frame_id != frame:
                    raise BatchUnsupported("coords", list(ctrl.coords.names), "Cartesian components of one frame",
                                           "Run it with simulate(...) per plant.")
                frame = part.frame_id
                self.cart += [(k + j, int(a)) for j, a in enumerate(part.axis_indices)]
            elif isinstance(part, JointCoordinates):
                self.joint += [(k + j, int(iv)) for j, iv in enumerate(part.v_indices)]
            else:
                raise BatchUnsupported("coords", type(part).__name__, "Cartesian tip components or joint positions",
                                       "Run other coordinates with simulate(...) per plant.")
            k += part.size
        self.k = k
        if frame is not None:
            f = robot.model.frames[frame]
            self.frame_joint = int(f.parentJoint) - 1
            self.frame_offset = np.array(f.placement.translation, dtype=float)
        self.has_frame = frame is not None
        self.model = TapedModel(robot, self.frame_joint if self.has_frame else None,
                                self.frame_offset if self.has_frame else None)
        self.rows = np.asarray(ctrl.active_rows, dtype=int)
        self.active, self.passive = robot.active_idx, robot.passive_idx
        self.kp, self.kv, self.ki = ctrl.pid.kp, ctrl.pid.kv, ctrl.pid.ki
        self.row_scale = ctrl.row_scale
        self.integral: np.ndarray | None = None

    def reset(self, n_plants: int) -> None:
        """Clear every plant's integral."""
        self.integral = np.zeros((n_plants, len(self.rows)))

    def components(self, q: np.ndarray, v: np.ndarray):
        """(p (N, k), J (N, k, n), Jdot v (N, k), M (N, n, n), b (N, n)) of the model at the measured states."""
        M, b, pos, Jf, bf = self.model.terms(q, v)
        N, n = q.shape
        p, J, bias = np.zeros((N, self.k)), np.zeros((N, self.k, n)), np.zeros((N, self.k))
        if self.has_frame:
            for c, a in self.cart:
                p[:, c], J[:, c], bias[:, c] = pos[:, a], Jf[:, a], bf[:, a]
        for c, iv in self.joint:
            p[:, c] = q[:, iv]
            J[:, c, iv] = 1.0
        return p, J, bias, M, b

    def step(self, q, v, x_des, xd_des, xdd_des, dt: float, ok: np.ndarray):
        """One control period for every plant: (tau (N, r), p (N, k), error (N, r), measure (N,), ok (N,)).

        ``ok`` (N,) marks the plants still in the batch; on return, False also where the scalar controller would
        raise or where the batch cannot decide as it would. Only those plants' integrals advance.
        """
        ctrl = self.ctrl
        p, J, bias, M, b = self.components(q, v)
        rows = self.rows
        J_x, bias_x = J[:, rows], bias[:, rows]
        M_p = M[:, self.passive]
        kinematic, measure = self.measures(J_x, M_p)
        good = ok & (measure >= ctrl.singularity_threshold * (1 + _MARGIN)) & (measure > 0) \
            & (kinematic >= ctrl.kinematic_threshold * (1 + _MARGIN)) & (kinematic > 0)
        e = x_des - p[:, rows]
        ed = xd_des - np.einsum("nij,nj->ni", J_x, v)
        integral = self.integral + e * dt
        self.integral = np.where(good[:, None], integral, self.integral)
        xdd = xdd_des + self.kv * ed + self.kp * e + self.ki * integral
        A = np.concatenate((J_x, M_p), axis=1)
        A[~good] = np.eye(A.shape[1])  # keeps the stack solvable; those plants' numbers are not used
        rhs = np.concatenate((xdd - bias_x, -b[:, self.passive]), axis=1)
        qdd = solve(A, rhs)
        tau = np.einsum("nij,nj->ni", M[:, self.active], qdd) + b[:, self.active]
        return tau, p, e, measure, good

    def measures(self, J_x: np.ndarray, M_p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(a kinematic measure that is below the threshold exactly where the scalar one is, the coupling measure)
        of stacks J_x (N, r, n) and M_p (N, n - r, n), as :func:`~underactuated_os.singularity.singularity_measures`.
        """
        r, m = J_x.shape[1], M_p.shape[1]
        row = np.sqrt(np.einsum("nij,nij->ni", J_x, J_x))
        Jn = J_x / np.where(row > 0, row, 1.0)[:, :, None]
        scaled = J_x / self.row_scale[None, :, None] if self.row_scale is not None else Jn
        if r == 1:
            kinematic = np.sqrt(np.einsum("nij,nij->n", scaled, scaled))
        else:
            kinematic = np.sqrt(np.maximum(np.linalg.eigvalsh(scaled @ np.swapaxes(scaled, 1, 2))[:, 0], 0.0))
        bad = row.min(axis=1) <= 1e-15 * np.maximum(row.max(axis=1), 1e-300)
        Mn = M_p / np.sqrt(np.einsum("nij,nij->ni", M_p, M_p))[:, :, None]
        if m == 1:
            A = np.concatenate((Jn, Mn), axis=1)
            if A.shape[1] == 2:
                det_a = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
            else:
                det_a = np.linalg.det(A)
            det_g = np.ones(len(A)) if r == 1 else np.linalg.det(Jn @ np.swapaxes(Jn, 1, 2))
            good = ~bad & (det_g > 1e-24)
            measure = np.where(good, np.abs(det_a) / np.sqrt(np.where(good, det_g, 1.0)), 0.0)
        else:
            _, s, Vt = np.linalg.svd(Jn)
            C = Mn @ np.swapaxes(Vt[:, r:, :], 1, 2)
            measure = np.linalg.svd(C, compute_uv=False)[:, -1]
            measure[bad | (s[:, -1] <= 1e-12)] = 0.0
        return np.where(bad, 0.0, kinematic), measure
