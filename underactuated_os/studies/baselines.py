"""Baselines of the speed table, and how they are timed: interleaved with the measured code, medians over rounds.

A ratio is only as steady as the load of the machine between its two timings, so every ratio here is taken per
round from timings made back to back in that round (:func:`interleaved`), and the median over rounds is reported:
a load change between rounds moves both timings of a round alike. The timings are the process's CPU time, which
the other processes of a shared machine do not inflate.

The baselines of the Fig. 6(a) run (arai2dof: one motor, one passive joint, the tip's y active):

* :func:`period_floor`: the calls one control period of ``simulate`` cannot avoid from Python, and nothing else:
  the plant's 16 ABA calls and 20 matrix-vector products (4 RK4 steps of :class:`~underactuated_os.simulation.
  integrators.FreeRK4`) with the copies of the accelerations into the products' operand, the energy guard's
  ``computeMechanicalEnergy``, and the law's ``computeAllTerms``, three frame queries, five small products and one
  LAPACK solve;
* :class:`TightLaw`: the law of :class:`~underactuated_os.controllers.fast.LeanLaw` for this case written as one
  function with the same checks (input types, finiteness, the singularity measures against the thresholds) and the
  same calls in the same order, so the same bits (the tests hold it to the controller bitwise);
* :class:`ScalarLaw`: the same law with everything after the Pinocchio calls on Python floats (a 2 x 2 solve by
  hand): the fewest calls, but not the same bits, since OpenBLAS fuses the multiply-adds of its products (equal to
  1e-12 in the tests). It shows what keeping the paper's numbers bitwise costs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _dgesv

from ..controllers.fast import MEASURE_FLOOR
from ..exceptions import InvalidArgument

__all__ = ["ScalarLaw", "TightLaw", "interleaved", "period_floor", "ratio"]

_LWA = pin.LOCAL_WORLD_ALIGNED
_F64 = np.dtype(np.float64)


def interleaved(functions: dict[str, Callable[[], object]], *, rounds: int = 7, batch_s: float = 0.002,
                warmup: int = 1, clock: Callable[[], float] = time.process_time) -> dict[str, dict]:
    """Time every function in every round (the order rotating), and return per name ``{"median_s": the median
    time of one call [s], "times_s": per round, "batch": calls per timing}``; :func:`ratio` divides them round by
    round.

    Each timing is a batch of calls that lasts about ``batch_s`` (calibrated in the warm-up; one call for the
    longer ones), so short and long functions are timed alike. ``clock`` is the process's CPU time by default: on a
    shared machine the time other processes take the cores from this one is not counted (a wall-clock timing of a
    long batch would be), so the ratios hold under load; pass ``time.perf_counter`` for wall time.
    """
    names = list(functions)
    batches = {}
    for name, f in functions.items():
        t0 = time.perf_counter()
        for _ in range(max(1, warmup)):
            f()
        one = (time.perf_counter() - t0) / max(1, warmup)
        batches[name] = max(1, int(batch_s / one)) if one > 0 else 1000
    times: dict[str, list[float]] = {n: [] for n in names}
    for k in range(rounds):
        order = names[k % len(names):] + names[: k % len(names)]
        for name in order:
            f, batch = functions[name], batches[name]
            t0 = clock()
            for _ in range(batch):
                f()
            times[name].append((clock() - t0) / batch)
    return {n: {"median_s": float(np.median(times[n])), "times_s": times[n], "batch": batches[n]} for n in names}


def ratio(timings: dict[str, dict], num: str, den: str) -> float:
    """The median over rounds of ``num``'s time over ``den``'s time in the same round."""
    a, b = np.asarray(timings[num]["times_s"]), np.asarray(timings[den]["times_s"])
    return float(np.median(a / b))


def _case(ctrl):
    """(lean law, robot) of a controller the tight and scalar laws cover: one motor, one passive joint, a tip
    component active.
    """
    lean = ctrl.fast
    if lean is None or not getattr(lean, "one_tip_row", False) or not lean.p_is_translation:
        raise InvalidArgument("controller", repr(ctrl), "the tight and scalar baselines cover one motor, one passive "
                              "joint and one tip component active", "Use arai2dof with x or y active.")
    return lean, ctrl.robot


class TightLaw:
    """The law of ``ctrl`` (see the module doc) as one call ``step(q, v, x_des, xd_des, xdd_des)`` returning what
    the controller's command holds, ``(tau, qdd, xdd_cmd, p, error, measure)`` (or None where the controller's
    general path would decide); it advances ``ctrl``'s integral like the controller.
    """

    def __init__(self, ctrl):
        lean, robot = _case(ctrl)
        self.ctrl = ctrl
        m = robot.model
        d = m.createData()
        fid, axis, ia, ip, row, t_axes = lean.fid, lean.axis, lean.ia, lean.ip, lean.x_row, lean.t_axes
        A, z, rhs = np.zeros((2, 2)), np.zeros(3), np.zeros(2)
        A_x, M_a = A[:1], d.M[ia:ia + 1]
        K = lean.K
        scale00 = lean.scale00
        integral = ctrl.pid.integral
        cat, lwa, f64, nd, isfinite, sqrt = pin.computeAllTerms, _LWA, _F64, np.ndarray, math.isfinite, math.sqrt
        jac, acc, place = pin.getFrameJacobian, pin.getFrameClassicalAcceleration, pin.updateFramePlacement
        nle, M, damping = d.nle, d.M, robot.damping
        dt, s_thr, k_thr = ctrl.dt, ctrl.singularity_threshold, ctrl.kinematic_threshold

        def step(q, v, x_des, xd_des, xdd_des):
            if not (type(q) is nd and type(v) is nd and type(x_des) is nd and type(xd_des) is nd
                    and type(xdd_des) is nd and q.dtype is f64 and v.dtype is f64 and x_des.dtype is f64
                    and xd_des.dtype is f64 and xdd_des.dtype is f64 and q.shape == (2,) and v.shape == (2,)
                    and x_des.shape == (1,) and xd_des.shape == (1,) and xdd_des.shape == (1,)):
                return None
            q0, q1 = q.tolist()
            v0, v1 = v.tolist()
            x0, xd0, xdd0 = x_des[0], xd_des[0], xdd_des[0]
            if not isfinite(q0 * q0 + q1 * q1 + v0 * v0 + v1 * v1 + x0 * x0 + xd0 * xd0 + xdd0 * xdd0):
                return None
            cat(m, d, q, v)
            dl, nl, vs = damping.tolist(), nle.tolist(), (v0, v1)
            b_a, b_p = nl[ia] + dl[ia] * vs[ia], nl[ip] + dl[ip] * vs[ip]
            A[0] = jac(m, d, fid, lwa)[axis]
            bias = acc(m, d, fid, lwa).linear[axis]
            p = place(m, d, fid).translation[t_axes]
            A[1] = M[ip]
            e = x0 - p[row]
            z[0] = e
            z[1] = xd0 - (A_x @ v)[0]
            z_i = e * dt + integral[0]
            z[2] = z_i
            xdd = K @ z
            xdd += xdd_des
            rhs[0] = xdd[0] - bias
            rhs[1] = -b_p
            lu, _, qdd, _ = _dgesv(A, rhs)
            jj, mm = float(A[0] @ A[0]), float(A[1] @ A[1])
            d0, d1 = lu.diagonal().tolist()
            measure = abs(d0 * d1) / sqrt(jj * mm) if jj * mm > 0.0 else 0.0
            kinematic = sqrt(jj) * scale00
            if not (measure >= s_thr and measure >= MEASURE_FLOOR and kinematic >= k_thr
                    and kinematic >= MEASURE_FLOOR):
                return None
            tau = M_a @ qdd
            tau += b_a
            integral[0] = z_i
            return tau, qdd, xdd, p, np.array([e]), measure

        self.step = step


class ScalarLaw:
    """The law of ``ctrl`` on Python floats after the Pinocchio calls (see the module doc): ``step(q, v, x_des,
    xd_des, xdd_des) -> tau`` (or None), advancing ``ctrl``'s integral; equal to the controller to 1e-12, not bitwise.
    """

    def __init__(self, ctrl):
        lean, robot = _case(ctrl)
        m = robot.model
        d = m.createData()
        fid, axis, ia, ip, row, t_axes = lean.fid, lean.axis, lean.ia, lean.ip, lean.x_row, lean.t_axes
        kp, kv, ki = (float(x) for x in lean.K[0])
        scale00 = lean.scale00
        integral = ctrl.pid.integral
        cat, lwa, f64, nd, isfinite, sqrt = pin.computeAllTerms, _LWA, _F64, np.ndarray, math.isfinite, math.sqrt
        jac, acc, place = pin.getFrameJacobian, pin.getFrameClassicalAcceleration, pin.updateFramePlacement
        nle, M, damping = d.nle, d.M, robot.damping
        dt, s_thr, k_thr = ctrl.dt, ctrl.singularity_threshold, ctrl.kinematic_threshold

        def step(q, v, x_des, xd_des, xdd_des):
            if not (type(q) is nd and type(v) is nd and q.dtype is f64 and v.dtype is f64 and q.shape == (2,)
                    and v.shape == (2,)):
                return None
            q0, q1 = q.tolist()
            v0, v1 = v.tolist()
            x0, xd0, xdd0 = float(x_des[0]), float(xd_des[0]), float(xdd_des[0])
            if not isfinite(q0 * q0 + q1 * q1 + v0 * v0 + v1 * v1 + x0 * x0 + xd0 * xd0 + xdd0 * xdd0):
                return None
            cat(m, d, q, v)
            dl, nl, vs = damping.tolist(), nle.tolist(), (v0, v1)
            b_a, b_p = nl[ia] + dl[ia] * vs[ia], nl[ip] + dl[ip] * vs[ip]
            j0, j1 = jac(m, d, fid, lwa)[axis].tolist()
            bias = float(acc(m, d, fid, lwa).linear[axis])
            p = float(place(m, d, fid).translation[t_axes][row])
            Ml = M.tolist()
            m0, m1 = Ml[ip]
            e = x0 - p
            z_i = e * dt + integral[0]
            xdd = kp * e + kv * (xd0 - (j0 * v0 + j1 * v1)) + ki * z_i + xdd0
            # [j0 j1; m0 m1] qdd = [xdd - bias, -b_p], by Cramer's rule
            det = j0 * m1 - j1 * m0
            jj, mm = j0 * j0 + j1 * j1, m0 * m0 + m1 * m1
            measure = abs(det) / sqrt(jj * mm) if jj * mm > 0.0 else 0.0
            kinematic = sqrt(jj) * scale00
            if not (measure >= s_thr and measure >= MEASURE_FLOOR and kinematic >= k_thr
                    and kinematic >= MEASURE_FLOOR):
                return None
            r0, r1 = xdd - bias, -b_p
            qdd0, qdd1 = (r0 * m1 - j1 * r1) / det, (j0 * r1 - r0 * m0) / det
            ma = Ml[ia]
            integral[0] = z_i
            return ma[0] * qdd0 + ma[1] * qdd1 + b_a

        self.step = step


def period_floor(setup, substeps: int = 4) -> Callable[[], None]:
    """One control period's unavoidable calls on ``setup``'s plant and controller (see the module doc), as a
    function of no arguments to time; it computes nothing useful.
    """
    from ..simulation.integrators import FreeRK4

    robot, ctrl = setup.plant, setup.controller
    lean, _ = _case(ctrl)
    rk = FreeRK4(robot, ctrl.dt / substeps, substeps)
    m, d, d2 = robot.model, robot.model.createData(), robot.model.createData()
    q, v = np.array(setup.q0, dtype=float), np.zeros(robot.nv)
    yq, yv, yu = rk.args
    dots, accs, final, S, Y, qv = rk.stage_dots, rk.acc, rk.final_dot, rk.S, rk.Y, rk.qv
    aba, cat, energy = pin.aba, pin.computeAllTerms, pin.computeMechanicalEnergy
    jac, acc, place, fid = pin.getFrameJacobian, pin.getFrameClassicalAcceleration, pin.updateFramePlacement, lean.fid
    A, rhs, K, z = np.eye(2) + 0.1, np.ones(2), lean.K, np.zeros(3)
    rk.q[:] = q

    def floor() -> None:
        for _ in range(substeps):
            for w, a in zip(dots, accs, strict=True):
                w(S, Y)
                a[:] = aba(m, d, yq, yv, yu)
            final(S, qv)
        energy(m, d2, q, v)
        cat(m, d2, q, v)
        jac(m, d2, fid, _LWA)
        acc(m, d2, fid, _LWA)
        place(m, d2, fid)
        A[:1] @ v
        K @ z
        A[0] @ A[0]
        A[1] @ A[1]
        _dgesv(A, rhs)
        A[:1] @ rhs

    return floor
