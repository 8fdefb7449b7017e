r"""The control law of :class:`~.operational_space.OperationalSpaceController` with few calls per step.

From Python every numpy or Pinocchio call costs some 0.1 to 1 us whatever the size of its (small) operands, so the
time of a control step is set by the number of calls, not by the arithmetic. This evaluates exactly the
controller's law (PID eq. (9), the square system, the singularity checks) for the common coordinates, tip position
components (:class:`~underactuated_os.coordinates.Cartesian`) and joint positions
(:class:`~underactuated_os.coordinates.JointCoordinates`), alone or stacked, with:

* one ``pin.computeAllTerms`` and three frame queries. The Python ``computeAllTerms`` leaves M symmetric (its
  binding fills the lower triangle), b without friction in ``data.nle`` and the zero-acceleration accelerations
  in ``data.a``, whose frame value is :math:`\dot J \dot q`; M and nle are read through views held between steps
  (tests/test_fast.py checks these facts on the installed Pinocchio);
* the controller's dry-friction compensation (``ctrl.friction_compensation``,
  :mod:`~.friction_compensation`), when it has one, added to that b: the same torque as the general path;
* preallocated system rows: the joint components' Jacobian rows are constant unit rows written once;
* LAPACK's ``dgesv`` for the solve and ``dgeqrf`` for the measures (``np.linalg`` adds some 4 us of checks);
* the singularity measures from the QR factorization :math:`\hat A^T = QR` of the system with its rows scaled,
  :math:`\hat A = [D J_x; \hat M_p]`: since :math:`\hat A = R^T Q^T` and the last n - r columns of Q span the null
  space of :math:`J_x`, the coupling measure :math:`\sigma_{\min}(\hat M_p N)` is :math:`\sigma_{\min}(R_{22})`
  and the kinematic one :math:`\sigma_{\min}(D J_x)`. Only whether the latter reaches the threshold t matters,
  and that is decided exactly without a singular value: :math:`\sigma_{\min}(D J_x) \ge t` if and only if
  :math:`D J_x J_x^T D - t^2 I` is positive semi-definite, which its Cholesky factorization tells. For one motor
  and one passive joint the coupling measure is simply :math:`|\det A| / (\|J_x\| \|M_p\|)`, with the
  determinant from the LU factorization of the solve.

Any input it does not handle (other coordinates, a list or a non-float64 array, a wrong shape, a non-finite
value, an unnormalized continuous joint, a measure below a threshold or below ``MEASURE_FLOOR``) goes to the
controller's general path, which validates, raises the typed errors and returns the same numbers; the tests
compare the two to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..coordinates.base import Stack
from ..coordinates.cartesian import Cartesian
from ..coordinates.joint import JointCoordinates

_LWA = pin.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)  # native float64: other dtypes (big-endian, float32, ...) take the general path
MEASURE_FLOOR = 1e-6
"""Singularity measures below this go to the general path, whatever the controller's thresholds."""
_dgesv = lapack.dgesv
_dgeqrf = lapack.dgeqrf
_dpotrf = lapack.dpotrf


def _index(idx) -> slice | np.ndarray:
    """A slice when the indices are consecutive (a view, cheaper to read and write), else the index array."""
    idx = np.asarray(idx, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def _parts(coords):
    return list(coords.parts) if isinstance(coords, Stack) else [coords]


class LeanLaw:
    """The controller's law for position and joint components, evaluated with few calls (see the module doc).

    Built by :meth:`build`, which returns None for the coordinates it does not handle. Calling it returns the
    fields of a :class:`~.operational_space.ControlCommand`, ``(tau, qdd, xdd_cmd, p, error, measure)``, after
    advancing the controller's integral (``ctrl.pid.integral``), or None (nothing changed) when the general path
    must decide. It evaluates the equations of :func:`.law.pid_acceleration` and :func:`.law.square_system` (the
    tests hold the two to 1e-12).
    """

    @classmethod
    def build(cls, ctrl) -> LeanLaw | None:
        """The lean law of an :class:`OperationalSpaceController`, or None when its coordinates are not handled."""
        robot, coords = ctrl.robot, ctrl.coords
        if ctrl.row_scale is None or robot.n_passive == 0:
            return None
        cart_axes: list[int] = []  # per component: axis or -1
        joint_iq: list[int] = []  # per component: q index or -1
        joint_iv: list[int] = []
        fid = None
        for part in _parts(coords):
            if isinstance(part, Cartesian):
                if fid is not None and part.frame_id != fid:
                    return None
                fid = part.frame_id
                for a in part.axis_indices:
                    cart_axes.append(int(a))
                    joint_iq.append(-1)
                    joint_iv.append(-1)
            elif isinstance(part, JointCoordinates):
                for (iq, nq), iv in zip(part.q_slices, part.v_indices, strict=True):
                    if nq != 1:  # a continuous joint's angle wraps: the general path handles it
                        return None
                    cart_axes.append(-1)
                    joint_iq.append(int(iq))
                    joint_iv.append(int(iv))
            else:
                return None
        rows = [int(i) for i in ctrl.active_rows]
        kinds = [cart_axes[i] >= 0 for i in rows]
        if kinds != sorted(kinds, reverse=True):  # the active tip components must come before the joints
            return None
        return cls(ctrl, fid, cart_axes, joint_iq, joint_iv, rows)

    def __init__(self, ctrl, fid, cart_axes, joint_iq, joint_iv, rows):
        robot = ctrl.robot
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        n, r = robot.nv, ctrl.n_active
        self.n, self.r = n, r
        self.fid = fid
        comp = np.arange(len(cart_axes))
        is_cart = np.array(cart_axes) >= 0
        self.p_cart, self.t_axes = _index(comp[is_cart]), _index(np.array(cart_axes)[is_cart])
        self.p_joint, self.q_joint = _index(comp[~is_cart]), _index(np.array(joint_iq)[~is_cart])
        self.has_cart, self.has_joint = bool(is_cart.any()), bool((~is_cart).any())
        self.k = len(cart_axes)
        self.x_rows = _index(rows)
        rc = sum(cart_axes[i] >= 0 for i in rows)
        self.rc = rc
        self.J_axes = _index([cart_axes[i] for i in rows[:rc]])
        self.A = np.zeros((n, n))
        for row, i in enumerate(rows[rc:], start=rc):
            self.A[row, joint_iv[i]] = 1.0
        self.active = _index(robot.active_idx)
        self.passive = _index(robot.passive_idx)
        self.continuous = robot.nq != robot.nv  # (cos, sin) pairs in q: checked for unit norm
        self.two_joints = n == 2 and ctrl.n_active == 1
        # row scales of the QR: the active rows by their typical norm, the passive ones per step by their norm
        self.scale = np.ones((n, 1))
        self.scale[:r, 0] = 1.0 / ctrl.row_scale
        self.scale_p = self.scale[r:, 0]
        self.Ahat = np.empty((n, n))
        self.G = np.empty((r, r))  # Gram matrix of the scaled active rows, and a view of its diagonal
        self.G_diag = self.G.ravel()[:: r + 1]
        self.rhs = np.empty(n)
        self.rhs_x = self.rhs[:r]
        self.rhs_cart = self.rhs[:rc]
        self.rhs_p = self.rhs[r:]
        self.A_x = self.A[:r]
        self.A_cart = self.A[:rc]
        self.A_p = self.A[r:]
        self.zeros = np.zeros(r)
        self.zeros.setflags(write=False)
        # the PID of eq. (9) as one product: xdd = K z + xdd_d with z = [e; ed; integral + e dt]
        self.K = np.zeros((r, 3 * r))
        i = np.arange(r)
        self.K[i, i], self.K[i, r + i], self.K[i, 2 * r + i] = ctrl.pid.kp, ctrl.pid.kv, ctrl.pid.ki
        self.z = np.zeros(3 * r)
        self.z_e, self.z_ed, self.z_i = self.z[:r], self.z[r:2 * r], self.z[2 * r:]
        self.q_shape, self.v_shape, self.x_shape = (robot.nq,), (n,), (r,)
        self.M = self.data.M  # views into the data, refreshed by computeAllTerms
        self.nle = self.data.nle
        self.p_is_translation = not self.has_joint and isinstance(self.t_axes, slice)
        # one motor, one passive joint, a tip component active: the scalar glue of _two_joints_tip
        self.one_tip_row = self.two_joints and rc == 1 and not self.continuous
        if self.one_tip_row:
            self.ia, self.ip = int(robot.active_idx[0]), int(robot.passive_idx[0])
            self.axis = int(cart_axes[rows[0]])
            self.x_row = rows[0]
            self.scale00 = float(self.scale[0, 0])
            self.M_a = self.M[self.ia:self.ia + 1]
        self.tip_step = self._tip_law() if self.one_tip_row else None
        """The closure of :meth:`_tip_law` for the paper's case, or None."""

    def __call__(self, ctrl, q, v, x_des, xd_des, xdd_des):
        if self.tip_step is not None:
            return self.tip_step(ctrl, q, v, x_des, xd_des, xdd_des)
        nd, shape, f64 = np.ndarray, self.x_shape, _F64
        if not (type(q) is nd and type(v) is nd and type(x_des) is nd and q.dtype is f64 and v.dtype is f64
                and x_des.dtype is f64 and q.shape == self.q_shape and v.shape == self.v_shape
                and x_des.shape == shape and self.robot.model is self.model):
            return None
        # non-finite inputs (and overflowing ones: the sum of squares) go to the general path, which names them
        values = q.tolist()
        values += v.tolist()
        values += x_des.tolist()
        if xd_des is None:
            xd_des = self.zeros
        elif type(xd_des) is nd and xd_des.dtype is f64 and xd_des.shape == shape:
            values += xd_des.tolist()
        else:
            return None
        if xdd_des is not None:
            if not (type(xdd_des) is nd and xdd_des.dtype is f64 and xdd_des.shape == shape):
                return None
            values += xdd_des.tolist()
        finite = 0.0
        for x in values:
            finite += x * x
        if not math.isfinite(finite):
            return None
        if self.continuous and not pin.isNormalized(self.model, q, 1e-9):
            return None
        m, d, A, M, z = self.model, self.data, self.A, self.M, self.z
        active, passive = self.active, self.passive
        pin.computeAllTerms(m, d, q, v)
        b = self.nle + self.robot.damping * v  # read each step: the damping may be reassigned
        comp = ctrl.friction_compensation  # the dry-friction compensation, read each step too
        if comp is not None:
            b += comp.torque(v)
        if self.has_cart:
            fid = self.fid
            J = pin.getFrameJacobian(m, d, fid, _LWA)
            bias = pin.getFrameClassicalAcceleration(m, d, fid, _LWA).linear
            tip = pin.updateFramePlacement(m, d, fid).translation
            self.A_cart[:] = J[self.J_axes]
            if self.p_is_translation:
                p = tip[self.t_axes]
            else:
                p = np.empty(self.k)
                p[self.p_cart] = tip[self.t_axes]
        else:
            p = np.empty(self.k)
        if self.has_joint:
            p[self.p_joint] = q[self.q_joint]
        A_p = self.A_p
        A_p[:] = M[passive]
        # PID, eq. (9), on the active components
        z_e = self.z_e
        np.subtract(x_des, p[self.x_rows], out=z_e)
        np.subtract(xd_des, self.A_x @ v, out=self.z_ed)
        z_i = self.z_i
        np.multiply(z_e, ctrl.dt, out=z_i)
        z_i += ctrl.pid.integral
        xdd = self.K @ z
        if xdd_des is not None:
            xdd += xdd_des
        rhs = self.rhs
        if self.rc == self.r:  # tip components only
            np.subtract(xdd, bias[self.J_axes], out=self.rhs_x)
        else:
            self.rhs_x[:] = xdd
            if self.rc:
                self.rhs_cart[:] -= bias[self.J_axes]
        np.negative(b[passive], out=self.rhs_p)
        if self.two_joints:  # one motor, one passive joint: the measures from the determinant of the LU
            lu, _, qdd, _ = _dgesv(A, rhs)
            jj, mm = float(self.A_x[0] @ self.A_x[0]), float(A_p[0] @ A_p[0])
            d0, d1 = lu.diagonal().tolist()
            measure = abs(d0 * d1) / math.sqrt(jj * mm) if jj * mm > 0.0 else 0.0
            kinematic = math.sqrt(jj) * self.scale[0, 0]
        else:
            kinematic, measure = self.measures(max(ctrl.kinematic_threshold, MEASURE_FLOOR))
            qdd = None
        # below MEASURE_FLOOR the general path decides (its eigenvalue-based kinematic measure resolves no
        # further, and it returns exactly 0 there), whatever the thresholds
        if not (measure >= ctrl.singularity_threshold and measure >= MEASURE_FLOOR
                and kinematic >= ctrl.kinematic_threshold and kinematic >= MEASURE_FLOOR):
            return None
        if qdd is None:
            qdd = _dgesv(A, rhs)[2]
        tau = M[active] @ qdd
        tau += b[active]
        ctrl.pid.integral[:] = z_i  # the command is issued: the integral advances
        return tau, qdd, xdd, p, z_e.copy(), measure

    def _tip_law(self):
        """The law for one motor, one passive joint and one tip component active (the paper's arm), as a closure
        ``step(ctrl, q, v, x_des, xd_des, xdd_des)`` over this object's buffers: the checks of :meth:`__call__` and
        the operations of the general case in the same order, the element-wise ones on Python floats (the same IEEE
        operations without a numpy call each). The products of two or more terms stay numpy and LAPACK calls
        (OpenBLAS fuses their multiply-adds, so Python floats would round them differently).
        """
        robot, m, d, A, z, rhs = self.robot, self.model, self.data, self.A, self.z, self.rhs
        K, zeros = self.K, self.zeros
        ia, ip, axis, fid, row, scale00 = self.ia, self.ip, self.axis, self.fid, self.x_row, self.scale00
        M, nle, A_x, M_a, A0, A1 = self.M, self.nle, self.A_x, self.M_a, self.A[0], self.A[1]
        translation, t_axes, k, p_cart = self.p_is_translation, self.t_axes, self.k, self.p_cart
        nd, f64, isfinite, sqrt, floor, array, empty = np.ndarray, _F64, math.isfinite, math.sqrt, MEASURE_FLOOR, \
            np.array, np.empty
        all_terms, jacobian, classical = pin.computeAllTerms, pin.getFrameJacobian, pin.getFrameClassicalAcceleration
        placement, lwa, dgesv = pin.updateFramePlacement, _LWA, _dgesv

        def step(ctrl, q, v, x_des, xd_des, xdd_des):
            # types, shapes, finiteness (the sum of squares: an overflowing input goes to the general path too)
            if not (type(q) is nd and type(v) is nd and type(x_des) is nd and q.dtype is f64 and v.dtype is f64
                    and x_des.dtype is f64 and q.shape == (2,) and v.shape == (2,) and x_des.shape == (1,)
                    and robot.model is m):
                return None
            q0, q1 = q.tolist()
            vs = v.tolist()
            v0, v1 = vs
            (x0,) = x_des.tolist()
            finite = q0 * q0 + q1 * q1 + v0 * v0 + v1 * v1 + x0 * x0
            if xd_des is None:
                xd_des = zeros
            elif not (type(xd_des) is nd and xd_des.dtype is f64 and xd_des.shape == (1,)):
                return None
            (xd0,) = xd_des.tolist()
            finite += xd0 * xd0
            if xdd_des is not None:
                if not (type(xdd_des) is nd and xdd_des.dtype is f64 and xdd_des.shape == (1,)):
                    return None
                (xdd0,) = xdd_des.tolist()
                finite += xdd0 * xdd0
            if not isfinite(finite):
                return None
            all_terms(m, d, q, v)
            damping = robot.damping.tolist()  # read each step: the damping may be reassigned
            b = nle.tolist()
            b_a = b[ia] + damping[ia] * vs[ia]
            b_p = b[ip] + damping[ip] * vs[ip]
            comp = ctrl.friction_compensation  # the dry-friction compensation, read each step too
            if comp is not None:
                f = comp.torque(v).tolist()
                b_a += f[ia]
                b_p += f[ip]
            A[0] = jacobian(m, d, fid, lwa)[axis]
            bias = classical(m, d, fid, lwa).linear[axis]
            tip = placement(m, d, fid).translation
            A[1] = M[ip]
            if translation:
                p = tip[t_axes]
            else:
                p = empty(k)
                p[p_cart] = tip[t_axes]
            # PID, eq. (9): z = [e, ed, integral + e dt]
            e = x0 - p[row]
            z[0] = e
            z[1] = xd0 - (A_x @ v)[0]
            integral = ctrl.pid.integral
            z_i = e * ctrl.dt + integral[0]
            z[2] = z_i
            xdd = K @ z
            if xdd_des is not None:
                xdd += xdd_des
            rhs[0] = xdd[0] - bias
            rhs[1] = -b_p
            lu, _, qdd, _ = dgesv(A, rhs)
            jj, mm = float(A0 @ A0), float(A1 @ A1)
            d0, d1 = lu.diagonal().tolist()
            measure = abs(d0 * d1) / sqrt(jj * mm) if jj * mm > 0.0 else 0.0
            kinematic = sqrt(jj) * scale00
            if not (measure >= ctrl.singularity_threshold and measure >= floor
                    and kinematic >= ctrl.kinematic_threshold and kinematic >= floor):
                return None
            tau = M_a @ qdd
            tau += b_a
            integral[0] = z_i  # the command is issued: the integral advances
            return tau, qdd, xdd, p, array([e]), measure

        return step

    def measures(self, kinematic_threshold: float) -> tuple[float, float]:
        """(a lower bound of the kinematic measure that reaches ``kinematic_threshold`` exactly when the measure
        does, the coupling measure) of the system last assembled in ``A``, from the QR factorization of its scaled
        rows (see the module doc). For one motor the bound is the measure itself.
        """
        A, A_p, n, r, sp = self.A, self.A_p, self.n, self.r, self.scale_p
        if n - r == 1:
            row = A_p[0]
            sp[0] = 1.0 / math.sqrt(row @ row)
        else:
            np.einsum("ij,ij->i", A_p, A_p, out=sp)
            np.sqrt(sp, out=sp)
            np.reciprocal(sp, out=sp)
        Ahat = np.multiply(A, self.scale, out=self.Ahat)
        R = _dgeqrf(Ahat.T)[0]
        diag = R.diagonal().tolist()
        if n - r == 1:
            measure = abs(diag[-1])
        elif n - r == 2:  # the smaller singular value of [[a, c], [0, e]] in closed form
            a, c, e = diag[-2], float(R[n - 2, n - 1]), diag[-1]
            s = a * a + c * c + e * e
            big = math.sqrt(0.5 * (s + math.sqrt(max(s * s - 4.0 * (a * e) ** 2, 0.0))))
            measure = abs(a * e) / big if big > 0.0 else 0.0
        else:
            measure = float(np.linalg.svd(np.triu(R[r:, r:]), compute_uv=False)[-1])
        if r == 1:
            return abs(diag[0]), measure
        Ax = Ahat[:r]
        np.dot(Ax, Ax.T, out=self.G)
        self.G_diag -= kinematic_threshold * kinematic_threshold
        return (kinematic_threshold if _dpotrf(self.G)[1] == 0 else 0.0), measure
