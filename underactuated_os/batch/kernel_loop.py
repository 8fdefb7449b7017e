r"""The whole batched run as numba-compiled loops (imported only with numba installed: :mod:`.compiled`).

The arm enters as two compiled scalar functions called through their addresses (:func:`call`): the plants' stage
``(z, out)`` (accelerations, kinetic and potential energy at z = (q, v, u, the plant's parameters, sin q, cos q):
:meth:`~.symbolic.TapedPlants.scalar_source`) and the controller's model ``(z, out)`` (at z = (q, v, sin q, cos q):
:meth:`~.symbolic.TapedModel.scalar_source`), generated per arm by :mod:`.compiled`. So this loop is compiled once
per machine (numba's cache beside this file), whatever the arm.

Per plant (the plants are independent: one plant's whole run, then the next), per control period, the arithmetic
of :func:`~.simulate.simulate_batch`'s numpy path: the sensors (noise drawn in advance by
:class:`~.sensing.BatchSensors`, encoders rounded half to even as ``np.round``), the reference (evaluated in
advance on the run's time grid), the law of :class:`~.law.BatchLaw` with its threshold margins, the torque limit,
the log row, the stiffness re-check screen, the RK4 substeps and the energy guard. A plant that leaves the batch's
exact envelope stops there with a reason code (:data:`REASONS`) and is run again by ``simulate``.
"""


import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .kernel_linalg import measures, solve

SIGNATURE = types.void(types.CPointer(types.float64), types.CPointer(types.float64))
"""The generated functions' C signature: ``void f(const double *z, double *out)``."""

C_OK, C_REF, C_SINGULAR, C_STIFF, C_ENERGY, C_FINITE = 0, 1, 2, 3, 4, 5
REASONS = {C_REF: "a reference that is not finite", C_SINGULAR: "the controller meets a singularity threshold",
           C_STIFF: "the stiffness re-check would estimate the stiffness again",
           C_ENERGY: "the energy guard would reject a period", C_FINITE: "the state is no longer finite"}



@intrinsic
def call(typingctx, address, z, out):
    """Call the compiled ``void f(double *z, double *out)`` at ``address`` (an integer) on the arrays' data."""
    sig = types.void(types.intp, z, out)

    def codegen(context, builder, signature, args):
        pointer = ir.DoubleType().as_pointer()
        fn = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [pointer, pointer]).as_pointer())
        za = context.make_array(signature.args[1])(context, builder, args[1])
        oa = context.make_array(signature.args[2])(context, builder, args[2])
        builder.call(fn, [za.data, oa.data])
        return context.get_dummy_value()

    return sig, codegen


# floats: the law's and the guards' constants, by index
F_SING, F_KIN, F_MARGIN, F_EREL, F_EABS, F_GMARGIN, F_SMARGIN, F_HLMAX, F_RECHECK_RAD = range(9)
# ints: the run's sizes and switches, by index
I_R, I_M, I_K, I_HAS_FRAME, I_USE_SCALE, I_RECHECK, I_SUBSTEPS, I_NSTEPS = range(8)


SMALL_ANGLE = 1.0 / 32.0
"""[rad] The largest step of an angle whose sine and cosine :func:`shift_trig` takes by angle addition (beyond it
they are computed): the series' truncation is below 1e-19 there, so the sums are exact to a few units in the last
place, as the functions themselves."""


@numba.njit(cache=True, error_model="numpy", inline="always")
def exact_trig(z, src, at, n):
    """z[at + j], z[at + n + j] = sin, cos of src[j] (j < n)."""
    for j in range(n):
        z[at + j] = math.sin(src[j])
        z[at + n + j] = math.cos(src[j])


@numba.njit(cache=True, error_model="numpy", inline="always")
def shift_trig(z, at, sc, base, new, n):
    """z[at + j], z[at + n + j] = sin, cos of new[j] from those of base[j] (sc = sin base, cos base): by angle
    addition with the step's sine and cosine from their series where the step is small (see :data:`SMALL_ANGLE`),
    computed otherwise. One RK4 stage needs no sine or cosine of its own this way (some 18 % of a 2-joint stage).
    """
    for j in range(n):
        x = new[j]
        d = x - base[j]
        if abs(d) <= SMALL_ANGLE:
            d2 = d * d
            sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))))
            cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 * (1.0 / 40320.0))))
            s0, c0 = sc[j], sc[n + j]
            z[at + j] = s0 * cd + c0 * sd
            z[at + n + j] = c0 * cd - s0 * sd
        else:
            z[at + j] = math.sin(x)
            z[at + n + j] = math.cos(x)


@numba.njit(cache=True, error_model="numpy", inline="always")
def linearization_norm(stage, z, n, out, ap, sums):
    r"""The infinity norm of the linearization :math:`[[0, I], [\partial a/\partial q, \partial a/\partial v]]` at
    the stage input z = (q, v, u, params, sin q, cos q) by central differences, as
    ``simulate._linearization_norm`` (z is restored; ap: work array (n)).
    """
    sums[:] = 0.0
    at = z.size - 2 * n
    for j in range(2 * n):
        x = z[j]
        eps = 1e-6 * max(1.0, abs(x))
        s0, c0 = (z[at + j], z[at + n + j]) if j < n else (0.0, 0.0)
        z[j] = x + eps
        if j < n:
            z[at + j], z[at + n + j] = math.sin(z[j]), math.cos(z[j])
        call(stage, z, out)
        for i in range(n):
            ap[i] = out[i]
        z[j] = x - eps
        if j < n:
            z[at + j], z[at + n + j] = math.sin(z[j]), math.cos(z[j])
        call(stage, z, out)
        z[j] = x
        if j < n:
            z[at + j], z[at + n + j] = s0, c0
        for i in range(n):
            sums[i] += abs((ap[i] - out[i]) / (2 * eps))
    big = 1.0
    for i in range(n):
        big = max(big, sums[i])
    return big


@numba.njit(cache=True, error_model="numpy", inline="always")
def energy_rejected(e0, t0, q0, tau, e1, t1, q1, active, fl):
    """Whether the energy guard would reject the period from q0 to q1, or is too close to its bound to tell."""
    work = 0.0
    for j in range(active.size):
        work += tau[j] * (q1[active[j]] - q0[active[j]])
    excess = e1 - e0 - work
    bound = fl[F_EREL] * (t0 + t1) + fl[F_EABS] * (1.0 + abs(e0))
    margin = fl[F_GMARGIN] * (1.0 + abs(e0) + abs(e1) + t0 + t1 + abs(work))
    return not (excess <= bound - margin)


@numba.njit(cache=True, error_model="numpy", inline="always")
def period_law(model, qm, vm, zm, REF, i, integral, dt, it, fl, gains, comp, active, passive, rows, row_scale, mout,
         p_out, e_out, tau, V, W, X):
    """One period of the law for one plant: (coupling measure, good); tau (r), p_out (k), e_out (r) filled. V: the
    work arrays (J, bias, Jx, Mp, rhs), W those of :func:`_measures`.
    """
    n, r, m, k = qm.size, it[I_R], it[I_M], it[I_K]
    J, bias, Jx, Mp, rhs = V
    A = W[3]
    call(model, zm, mout)
    o_b, o_p = n * n, n * n + n
    o_J, o_c = o_p + 3, o_p + 3 + 3 * n
    for c in range(k):
        idx = comp[1, c]
        if comp[0, c] == 0:
            p_out[c] = mout[o_p + idx]
            for j in range(n):
                J[c, j] = mout[o_J + idx * n + j]
            bias[c] = mout[o_c + idx]
        else:
            p_out[c] = qm[idx]
            for j in range(n):
                J[c, j] = 0.0
            J[c, idx] = 1.0
            bias[c] = 0.0
    for a in range(r):
        for j in range(n):
            Jx[a, j] = J[rows[a], j]
    for a in range(m):
        for j in range(n):
            Mp[a, j] = mout[passive[a] * n + j]
    kin_ok, measure = measures(Jx, Mp, r, m, n, it[I_USE_SCALE] != 0, row_scale, fl[F_KIN] * (1 + fl[F_MARGIN]), W, X)
    good = kin_ok and measure >= fl[F_SING] * (1 + fl[F_MARGIN]) and measure > 0
    if not good:
        return measure, False
    for a in range(r):
        e = REF[i, 0, a] - p_out[rows[a]]
        ed = 0.0
        for j in range(n):
            ed += Jx[a, j] * vm[j]
        ed = REF[i, 1, a] - ed
        integral[a] = integral[a] + e * dt
        e_out[a] = e
        acc = REF[i, 2, a] + gains[1, a] * ed + gains[0, a] * e + gains[2, a] * integral[a]
        rhs[a] = acc - bias[rows[a]]
        for j in range(n):
            A[a, j] = Jx[a, j]
    for a in range(m):
        for j in range(n):
            A[r + a, j] = Mp[a, j]
        rhs[r + a] = -mout[o_b + passive[a]]
    solve(A, rhs, n)
    for a in range(r):
        s = 0.0
        row = active[a]
        for j in range(n):
            s += mout[row * n + j] * rhs[j]
        tau[a] = s + mout[o_b + row]
    return measure, True


@numba.njit(cache=True, error_model="numpy", inline="always")
def period_control(model, i, kp, q, v, dt, REF, sense, law, logs, buf, work):
    """Period i's control of plant kp, shared by :func:`_loop` and :mod:`.kernel_lanes`: the sensors' readings, the
    reference's check, the law, the torque limit and the period's log row; C_OK, or the reason code that stops the
    plant. The torque (limited) is left in ``buf``'s ``tau``. The arguments packed in tuples (numba inlines no call
    that Python passes as ``*args``, i.e. with more than 30 arguments).
    """
    POS, VEL, QSTEP, noisy, quant, limit, has_limit = sense
    it, fl, gains, comp, active, passive, rows, row_scale = law
    LQ, LV, LTAU, LP, LE, LMEAS, LSAT = logs
    integral, qm, vm, prev, zm, sc, mout, p_row, e_row, tau = buf
    V, W, X = work
    n, r, k = q.size, it[I_R], LP.shape[2]
    if noisy:
        for j in range(n):
            ang = q[j] + POS[i, j]
            if quant:
                ang = np.rint(ang / QSTEP[j]) * QSTEP[j]
                vm[j] = (ang - prev[j]) / dt if i > 0 else v[j]
                prev[j] = ang
            else:
                vm[j] = v[j]
            qm[j] = ang
            vm[j] = vm[j] + VEL[i, j]
    else:
        for j in range(n):
            qm[j], vm[j] = q[j], v[j]
    for j in range(n):
        zm[j], zm[n + j] = qm[j], vm[j]
    exact_trig(zm, qm, 2 * n, n)
    if noisy:
        exact_trig(sc, q, 0, n)
    else:  # measured = true state: the model's sines and cosines are the plant's
        for j in range(2 * n):
            sc[j] = zm[2 * n + j]
    for c in range(3):
        for a in range(r):
            if not np.isfinite(REF[i, c, a]):
                return C_REF
    measure, good = period_law(model, qm, vm, zm, REF, i, integral, dt, it, fl, gains, comp, active, passive, rows,
                               row_scale, mout, p_row, e_row, tau, V, W, X)
    if not good:
        return C_SINGULAR
    sat = False
    for a in range(r):
        t = tau[a]
        if t > limit[a]:
            t = limit[a]
        elif t < -limit[a]:
            t = -limit[a]
        if t != tau[a]:
            sat = True
        tau[a] = t
    LSAT[kp, i] = has_limit and sat
    for j in range(n):
        LQ[kp, i, j], LV[kp, i, j] = q[j], v[j]
    for a in range(r):
        LTAU[kp, i, a], LE[kp, i, a] = tau[a], e_row[a]
    for c in range(k):
        LP[kp, i, c] = p_row[c]
    LMEAS[kp, i] = measure
    return C_OK


@numba.njit(cache=True, error_model="numpy", inline="always")
def stiffness_recheck(stage, i, q, v, u, z, sc, at, q_checked, estimated_at, rate, h, fl, every, out, a1, sums):
    """The period's stiffness re-check (every ``every`` periods, when the arm moved, the substep is thin or the last
    estimate is old), shared by :func:`_loop` and :mod:`.kernel_lanes`: the period of the last estimate, or -1 when
    the linearization's norm leaves the substep's margin (C_STIFF).
    """
    n = q.size
    moved = 0.0
    for j in range(n):
        moved = max(moved, abs(q[j] - q_checked[j]))
    thin = rate * h > 0.5 * fl[F_HLMAX]
    if moved > fl[F_RECHECK_RAD] or thin or i >= estimated_at + 5 * every:
        for j in range(n):
            z[j], z[n + j], z[2 * n + j] = q[j], v[j], u[j]
            z[at + j], z[at + n + j] = sc[j], sc[n + j]
        norm = linearization_norm(stage, z, n, out, a1, sums)
        for j in range(n):
            q_checked[j] = q[j]
        estimated_at = i
        if not norm * h <= 0.5 * fl[F_HLMAX] * (1.0 - fl[F_SMARGIN]):
            return -1
    return estimated_at


@numba.njit(cache=True, error_model="numpy")
def _run_one(stage, model, kp, q, v, P, h, dt, REF, POS, VEL, QSTEP, noisy, quant, limit, has_limit, rate, it, fl,
             gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP, LE, LMEAS, LSAT):
    """Plant kp's whole run from (q, v), logged into row kp of the log arrays; its reason code (C_OK: it stayed).
    The work arrays are allocated here, the periods run in :func:`_loop`.
    """
    n, r, k = q.size, it[I_R], LP.shape[2]
    m_p, big = n - r, max(n, 1)
    z = np.zeros(5 * n + P.size)  # the stage's input: q, v, u, the plant's parameters, sin q, cos q
    z[3 * n:3 * n + P.size] = P
    vec = (np.zeros(r), np.empty(n), np.empty(n), np.empty(n), np.zeros(n), np.empty(n + 2), np.empty(n_model),
           np.empty(n), np.empty(n), np.empty(n), z, np.empty(4 * n), q.copy(), np.empty(n), np.empty(r), np.zeros(k),
           np.zeros(r), np.zeros(r), np.zeros(n), np.empty(2 * n), np.empty(n))
    V = (np.zeros((k, n)), np.zeros(k), np.zeros((r, n)), np.zeros((m_p, n)), np.zeros(n))
    W = (np.zeros((r, n)), np.zeros((r, n)), np.zeros((m_p, n)), np.zeros((n, n)), np.zeros((r, r)),
         np.zeros((r, r)), np.zeros(n))
    X = (np.zeros((n, n)), np.zeros((n, max(r, 1))), np.zeros(n), np.zeros((big, big)), np.zeros((big, big)),
         np.zeros((big, big)))
    return _loop(stage, model, kp, q, v, h, dt, REF, POS, VEL, QSTEP, noisy, quant, limit, has_limit, rate, it, fl,
                 gains, comp, active, passive, rows, row_scale, LQ, LV, LTAU, LP, LE, LMEAS, LSAT, vec, V, W, X)


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _loop(stage, model, kp, q, v, h, dt, REF, POS, VEL, QSTEP, noisy, quant, limit, has_limit, rate, it, fl, gains,
          comp, active, passive, rows, row_scale, LQ, LV, LTAU, LP, LE, LMEAS, LSAT, vec, V, W, X):
    """The periods of :func:`_run_one` on its work arrays ``vec``, V, W, X, compiled without numba's reference
    counting (nothing is allocated here: some 30 % of the loop's time saved on small arms).
    """
    integral, qm, vm, prev, u, out, mout, a1, a2, a3, z, zm, q_checked, q_prev, tau_prev, p_row, e_row, tau, sums, \
        sc, q_new = vec
    n, r = q.size, it[I_R]
    at = z.size - 2 * n  # where the stage reads sin q, cos q (the model: at 2 n)
    n_steps, m, every = it[I_NSTEPS], it[I_SUBSTEPS], it[I_RECHECK]
    hh = 0.5 * h
    estimated_at = 0
    pending = False
    e_prev, t_prev = 0.0, 0.0
    sense = (POS, VEL, QSTEP, noisy, quant, limit, has_limit)
    law = (it, fl, gains, comp, active, passive, rows, row_scale)
    logs = (LQ, LV, LTAU, LP, LE, LMEAS, LSAT)
    buf = (integral, qm, vm, prev, zm, sc, mout, p_row, e_row, tau)
    work = (V, W, X)
    for i in range(n_steps + 1):
        code = period_control(model, i, kp, q, v, dt, REF, sense, law, logs, buf, work)
        if code != C_OK:
            return code
        if i == n_steps:
            break
        for a in range(r):
            u[active[a]] = tau[a]
        for j in range(n):
            z[2 * n + j] = u[j]
        if i > 0 and i % every == 0:
            estimated_at = stiffness_recheck(stage, i, q, v, u, z, sc, at, q_checked, estimated_at, rate, h, fl, every,
                                             out, a1, sums)
            if estimated_at < 0:
                return C_STIFF
        for s in range(m):
            for j in range(n):
                z[j], z[n + j] = q[j], v[j]
                z[at + j], z[at + n + j] = sc[j], sc[n + j]
            call(stage, z, out)
            for j in range(n):
                a1[j] = out[j]
            if s == 0:
                if pending and energy_rejected(e_prev, t_prev, q_prev, tau_prev, out[n] + out[n + 1], out[n], q,
                                               active, fl):
                    return C_ENERGY
                pending = True
                e_prev, t_prev = out[n] + out[n + 1], out[n]
                for j in range(n):
                    q_prev[j] = q[j]
                for a in range(r):
                    tau_prev[a] = tau[a]
            for j in range(n):
                z[j] = q[j] + hh * v[j]
                z[n + j] = v[j] + hh * a1[j]
            shift_trig(z, at, sc, q, z, n)
            call(stage, z, out)
            for j in range(n):
                a2[j] = out[j]
                z[j] = q[j] + hh * v[j] + hh * hh * a1[j]
                z[n + j] = v[j] + hh * a2[j]
            shift_trig(z, at, sc, q, z, n)
            call(stage, z, out)
            for j in range(n):
                a3[j] = out[j]
                z[j] = q[j] + h * v[j] + h * hh * a2[j]
                z[n + j] = v[j] + h * a3[j]
            shift_trig(z, at, sc, q, z, n)
            call(stage, z, out)
            for j in range(n):
                q_new[j] = q[j] + h * v[j] + (h * h / 6.0) * (a1[j] + a2[j] + a3[j])
                v[j] = v[j] + (h / 6.0) * (a1[j] + 2 * a2[j] + 2 * a3[j] + out[j])
            if s + 1 < m:  # the next substep's first stage: its sines and cosines from these
                shift_trig(sc, 0, sc, q, q_new, n)
            for j in range(n):
                q[j] = q_new[j]
        for j in range(n):
            if not (np.isfinite(q[j]) and np.isfinite(v[j])):
                return C_FINITE
    if pending and n_steps > 0:
        for j in range(n):
            z[j], z[n + j], z[2 * n + j] = q[j], v[j], 0.0
        exact_trig(z, q, at, n)
        call(stage, z, out)
        if energy_rejected(e_prev, t_prev, q_prev, tau_prev, out[n] + out[n + 1], out[n], q, active, fl):
            return C_ENERGY
    return C_OK


@numba.njit(cache=True, error_model="numpy")
def run_batch(stage, model, Q0, V0, P, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy, quant, LIMIT, has_limit, RATE, it,
              fl, gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP, LE, LMEAS, LSAT, reason):
    """Every plant's run (see the module doc): logs (N, rows, ...) filled, reason (N,) the codes of :data:`REASONS`
    (C_OK for the plants whose logs stand). POS, VEL: (rows, N, n) sensor noise; REF (n_refs, rows, 3, r).
    """
    for kp in range(Q0.shape[0]):
        reason[kp] = _run_one(stage, model, kp, Q0[kp].copy(), V0[kp].copy(), P[kp], h, dt, REF[ref_of[kp]], POS[:, kp],
                              VEL[:, kp], QSTEP[kp], noisy[kp], quant[kp], LIMIT[kp], has_limit[kp], RATE[kp], it,
                              fl, gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP, LE,
                              LMEAS, LSAT)


@numba.njit(cache=True, error_model="numpy")
def limit_rows(Q, V, v_lim, lo, hi, active, flag):
    """flag[k, row] = plant k's state at that row is beyond a velocity limit (|v| > v_lim[k]) or outside its
    position bounds (lo[k], hi[k]), for the plants whose monitor is active (the others False).
    """
    for k in range(Q.shape[0]):
        if not active[k]:
            continue
        for row in range(Q.shape[1]):
            out = False
            for j in range(V.shape[2]):
                out = out or abs(V[k, row, j]) > v_lim[k, j]
            for j in range(Q.shape[2]):
                out = out or Q[k, row, j] < lo[k, j] or Q[k, row, j] > hi[k, j]
            flag[k, row] = out
