r"""The whole batched run as numba-compiled loops (imported only with numba installed: :mod:`.compiled`).

The arm enters as two compiled scalar functions called through their addresses (:func:`call`): the plants' stage
``(z, out)`` (accelerations, kinetic and potential energy at z = (q, v, u, the plant's parameters):
:meth:`~.symbolic.TapedPlants.scalar_source`) and the controller's model ``(z, out)`` (at z = (q, v):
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


@numba.njit(cache=True, error_model="numpy", inline="always")
def _solve(A, x, n):
    """A y = x by Gaussian elimination with partial pivoting, in place (A is destroyed, x becomes y); det(A)."""
    det = 1.0
    for c in range(n):
        p = c
        big = abs(A[c, c])
        for r in range(c + 1, n):
            if abs(A[r, c]) > big:
                big = abs(A[r, c])
                p = r
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            x[c], x[p] = x[p], x[c]
            det = -det
        piv = A[c, c]
        det *= piv
        if piv == 0.0:
            return 0.0
        for r in range(c + 1, n):
            f = A[r, c] / piv
            if f != 0.0:
                for j in range(c + 1, n):
                    A[r, j] -= f * A[c, j]
                x[r] -= f * x[c]
    for c in range(n - 1, -1, -1):
        s = x[c]
        for j in range(c + 1, n):
            s -= A[c, j] * x[j]
        x[c] = s / A[c, c]
    return det


@numba.njit(cache=True, error_model="numpy", inline="always")
def _above(G, L, r, c):
    """Whether the symmetric G (r, r) minus c times the identity is positive definite (Cholesky's pivots, L the
    work array), i.e. whether G's smallest eigenvalue exceeds c.
    """
    for j in range(r):
        d = G[j, j] - c
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, r):
            s = G[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def _gram(X, G, r, n):
    """G = X X^T of the rows of X (r, n)."""
    for i in range(r):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += X[i, c] * X[j, c]
            G[i, j] = s
            G[j, i] = s


@numba.njit(cache=True, error_model="numpy", inline="always")
def _measures(Jx, Mp, r, m, n, use_scale, row_scale, kin_limit, W, X):
    """(whether the kinematic measure reaches ``kin_limit`` and is positive, the coupling measure) of J_x (r, n) and
    M_p (m, n), as :meth:`~.law.BatchLaw.measures`; W the work arrays (Jn, S, Mn, A, G, L, x).
    """
    Jn, S, Mn, A, G, L, x = W
    rmin, rmax = np.inf, 0.0
    for i in range(r):
        s = 0.0
        for j in range(n):
            s += Jx[i, j] * Jx[i, j]
        s = math.sqrt(s)
        rmin, rmax = min(rmin, s), max(rmax, s)
        d = s if s > 0 else 1.0
        for j in range(n):
            Jn[i, j] = Jx[i, j] / d
    bad = rmin <= 1e-15 * max(rmax, 1e-300)
    for i in range(r):
        for j in range(n):
            S[i, j] = Jx[i, j] / row_scale[i] if use_scale else Jn[i, j]
    if r == 1:
        s = 0.0
        for j in range(n):
            s += S[0, j] * S[0, j]
        kin = math.sqrt(s)
        kin_ok = kin >= kin_limit and kin > 0
    else:
        _gram(S, G, r, n)
        kin_ok = _above(G, L, r, kin_limit * kin_limit)
    kin_ok = kin_ok and not bad
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += Mp[i, j] * Mp[i, j]
        s = math.sqrt(s)
        for j in range(n):
            Mn[i, j] = Mp[i, j] / s
    if m == 1:
        for j in range(n):
            for i in range(r):
                A[i, j] = Jn[i, j]
            A[r, j] = Mn[0, j]
        det_a = _solve(A, x, n)
        det_g = 1.0
        if r > 1:
            _gram(Jn, G, r, n)
            det_g = _solve(G, x, r)
        if bad or not det_g > 1e-24:
            return kin_ok, 0.0
        return kin_ok, abs(det_a) / math.sqrt(det_g)
    return kin_ok, _null_space_measure(Jn, Mn, r, m, n, bad, X)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _min_eig(A, B, m):
    """The smallest eigenvalue of the symmetric A (m, m), by cyclic Jacobi rotations on the work array B."""
    for i in range(m):
        for j in range(m):
            B[i, j] = A[i, j]
    for _ in range(60):
        off, scale = 0.0, 0.0
        for i in range(m):
            scale += B[i, i] * B[i, i]
            for j in range(i + 1, m):
                off += B[i, j] * B[i, j]
        if off <= 1e-32 * scale or off == 0.0:
            break
        for p in range(m):
            for q in range(p + 1, m):
                if B[p, q] == 0.0:
                    continue
                theta = (B[q, q] - B[p, p]) / (2.0 * B[p, q])
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(m):
                    bkp, bkq = B[k, p], B[k, q]
                    B[k, p], B[k, q] = c * bkp - s * bkq, s * bkp + c * bkq
                for k in range(m):
                    bpk, bqk = B[p, k], B[q, k]
                    B[p, k], B[q, k] = c * bpk - s * bqk, s * bpk + c * bqk
    low = B[0, 0]
    for i in range(1, m):
        low = min(low, B[i, i])
    return low


@numba.njit(cache=True, error_model="numpy", inline="always")
def _null_space_measure(Jn, Mn, r, m, n, bad, X):
    """The coupling measure of two or more passive joints, as :meth:`~.law.BatchLaw.measures`: the smallest
    singular value of M_p's normalized rows on the null space of J_x's normalized rows (a Householder QR of
    J_x^T gives its orthonormal basis), 0 where J_x is singular (its smallest singular value below 3e-8: a
    conservative bound, such plants go to ``simulate``). X: the work arrays (Q, H, v, C, CC, B).
    """
    Q, H, hv, C, CC, B = X
    for i in range(r):
        for j in range(r):
            s = 0.0
            for c in range(n):
                s += Jn[i, c] * Jn[j, c]
            CC[i, j] = s
    if bad or _min_eig(CC, B, r) <= 1e-15:
        return 0.0
    for i in range(n):
        for j in range(n):
            Q[i, j] = 1.0 if i == j else 0.0
        for j in range(r):
            H[i, j] = Jn[j, i]
    for j in range(r):
        norm = 0.0
        for i in range(j, n):
            norm += H[i, j] * H[i, j]
        norm = math.sqrt(norm)
        alpha = -norm if H[j, j] > 0 else norm
        vv = 0.0
        for i in range(j, n):
            hv[i] = H[i, j]
        hv[j] -= alpha
        for i in range(j, n):
            vv += hv[i] * hv[i]
        if vv == 0.0:
            continue
        for c in range(j, r):
            f = 0.0
            for i in range(j, n):
                f += hv[i] * H[i, c]
            f *= 2.0 / vv
            for i in range(j, n):
                H[i, c] -= f * hv[i]
        for k in range(n):
            f = 0.0
            for i in range(j, n):
                f += Q[k, i] * hv[i]
            f *= 2.0 / vv
            for i in range(j, n):
                Q[k, i] -= f * hv[i]
    for a in range(m):
        for c in range(n - r):
            s = 0.0
            for i in range(n):
                s += Mn[a, i] * Q[i, r + c]
            C[a, c] = s
    for a in range(m):
        for b in range(m):
            s = 0.0
            for c in range(n - r):
                s += C[a, c] * C[b, c]
            CC[a, b] = s
    return math.sqrt(max(_min_eig(CC, B, m), 0.0))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _linearization_norm(stage, z, n, out, ap, sums):
    r"""The infinity norm of the linearization :math:`[[0, I], [\partial a/\partial q, \partial a/\partial v]]` at
    the stage input z = (q, v, u, params) by central differences, as ``simulate._linearization_norm`` (z is
    restored; ap: work array (n)).
    """
    sums[:] = 0.0
    for j in range(2 * n):
        x = z[j]
        eps = 1e-6 * max(1.0, abs(x))
        z[j] = x + eps
        call(stage, z, out)
        for i in range(n):
            ap[i] = out[i]
        z[j] = x - eps
        call(stage, z, out)
        z[j] = x
        for i in range(n):
            sums[i] += abs((ap[i] - out[i]) / (2 * eps))
    big = 1.0
    for i in range(n):
        big = max(big, sums[i])
    return big


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rejected(e0, t0, q0, tau, e1, t1, q1, active, fl):
    """Whether the energy guard would reject the period from q0 to q1, or is too close to its bound to tell."""
    work = 0.0
    for j in range(active.size):
        work += tau[j] * (q1[active[j]] - q0[active[j]])
    excess = e1 - e0 - work
    bound = fl[F_EREL] * (t0 + t1) + fl[F_EABS] * (1.0 + abs(e0))
    margin = fl[F_GMARGIN] * (1.0 + abs(e0) + abs(e1) + t0 + t1 + abs(work))
    return not (excess <= bound - margin)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _law(model, qm, vm, zm, REF, i, integral, dt, it, fl, gains, comp, active, passive, rows, row_scale, mout,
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
    kin_ok, measure = _measures(Jx, Mp, r, m, n, it[I_USE_SCALE] != 0, row_scale, fl[F_KIN] * (1 + fl[F_MARGIN]), W, X)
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
    _solve(A, rhs, n)
    for a in range(r):
        s = 0.0
        row = active[a]
        for j in range(n):
            s += mout[row * n + j] * rhs[j]
        tau[a] = s + mout[o_b + row]
    return measure, True


@numba.njit(cache=True, error_model="numpy")
def _run_one(stage, model, kp, q, v, P, h, dt, REF, POS, VEL, QSTEP, noisy, quant, limit, has_limit, rate, it, fl,
             gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP, LE, LMEAS, LSAT):
    """Plant kp's whole run from (q, v), logged into row kp of the log arrays; its reason code (C_OK: it stayed).
    The work arrays are allocated here, the periods run in :func:`_loop`.
    """
    n, r, k = q.size, it[I_R], LP.shape[2]
    m_p, big = n - r, max(n, 1)
    z = np.zeros(3 * n + P.size)  # the stage's input: q, v, u, the plant's parameters
    z[3 * n:] = P
    vec = (np.zeros(r), np.empty(n), np.empty(n), np.empty(n), np.zeros(n), np.empty(n + 2), np.empty(n_model),
           np.empty(n), np.empty(n), np.empty(n), z, np.empty(2 * n), q.copy(), np.empty(n), np.empty(r), np.zeros(k),
           np.zeros(r), np.zeros(r), np.zeros(n))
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
    integral, qm, vm, prev, u, out, mout, a1, a2, a3, z, zm, q_checked, q_prev, tau_prev, p_row, e_row, tau, sums = vec
    n, r, k = q.size, it[I_R], LP.shape[2]
    n_steps, m, every = it[I_NSTEPS], it[I_SUBSTEPS], it[I_RECHECK]
    hh = 0.5 * h
    estimated_at = 0
    pending = False
    e_prev, t_prev = 0.0, 0.0
    for i in range(n_steps + 1):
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
        for c in range(3):
            for a in range(r):
                if not np.isfinite(REF[i, c, a]):
                    return C_REF
        measure, good = _law(model, qm, vm, zm, REF, i, integral, dt, it, fl, gains, comp, active,
                             passive, rows, row_scale, mout, p_row, e_row, tau, V, W, X)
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
        if i == n_steps:
            break
        for a in range(r):
            u[active[a]] = tau[a]
        for j in range(n):
            z[2 * n + j] = u[j]
        if i > 0 and i % every == 0:
            moved = 0.0
            for j in range(n):
                moved = max(moved, abs(q[j] - q_checked[j]))
            thin = rate * h > 0.5 * fl[F_HLMAX]
            if moved > fl[F_RECHECK_RAD] or thin or i >= estimated_at + 5 * every:
                for j in range(n):
                    z[j], z[n + j], z[2 * n + j] = q[j], v[j], u[j]
                norm = _linearization_norm(stage, z, n, out, a1, sums)
                for j in range(n):
                    q_checked[j] = q[j]
                estimated_at = i
                if not norm * h <= 0.5 * fl[F_HLMAX] * (1.0 - fl[F_SMARGIN]):
                    return C_STIFF
        for s in range(m):
            for j in range(n):
                z[j], z[n + j] = q[j], v[j]
            call(stage, z, out)
            for j in range(n):
                a1[j] = out[j]
            if s == 0:
                if pending and _rejected(e_prev, t_prev, q_prev, tau_prev, out[n] + out[n + 1], out[n], q, active,
                                         fl):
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
            call(stage, z, out)
            for j in range(n):
                a2[j] = out[j]
                z[j] = q[j] + hh * v[j] + hh * hh * a1[j]
                z[n + j] = v[j] + hh * a2[j]
            call(stage, z, out)
            for j in range(n):
                a3[j] = out[j]
                z[j] = q[j] + h * v[j] + h * hh * a2[j]
                z[n + j] = v[j] + h * a3[j]
            call(stage, z, out)
            for j in range(n):
                q[j] = q[j] + h * v[j] + (h * h / 6.0) * (a1[j] + a2[j] + a3[j])
                v[j] = v[j] + (h / 6.0) * (a1[j] + 2 * a2[j] + 2 * a3[j] + out[j])
        for j in range(n):
            if not (np.isfinite(q[j]) and np.isfinite(v[j])):
                return C_FINITE
    if pending and n_steps > 0:
        for j in range(n):
            z[j], z[n + j], z[2 * n + j] = q[j], v[j], 0.0
        call(stage, z, out)
        if _rejected(e_prev, t_prev, q_prev, tau_prev, out[n] + out[n + 1], out[n], q, active, fl):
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
