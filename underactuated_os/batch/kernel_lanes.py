r"""The compiled run of :mod:`.kernel_loop` with the plants advanced in lockstep, a few at a time (lanes), so that
the plants' stage is evaluated for all of them in one call of its vector form (:mod:`.lanes`: each SIMD lane one
plant, the same operations in the same order as the scalar stage, so each lane's results are the scalar stage's
bit for bit).

Per control period each live lane runs the period's control exactly as :func:`~.kernel_loop.run_batch` does
(sensors, reference, law, torque limit, log row, stiffness re-check), then the RK4 substeps of all lanes go
together: the four stages of a substep one vector call each. A plant that leaves the batch's envelope stops with its
reason code as in :mod:`.kernel_loop`; its lane stays in the calls as a dummy whose results are discarded, as do
the lanes past the batch's end in its last group (they copy the group's first plant, so every lane is finite).
"""

import numba
import numpy as np

from .kernel_loop import (
    C_ENERGY,
    C_FINITE,
    C_OK,
    C_STIFF,
    I_NSTEPS,
    I_R,
    I_RECHECK,
    I_SUBSTEPS,
    call,
    energy_rejected,
    exact_trig,
    period_control,
    shift_trig,
    stiffness_recheck,
)

__all__ = ["run_batch_lanes"]

_RUNNING = -1  # a lane's reason while its plant runs


@numba.njit(cache=True, error_model="numpy", inline="always")
def _control(stage, model, i, l, kp, q, v, h, dt, REF, plant, law, logs, vec, work, Z4, state):
    """Period i of lane l (plant kp) up to its substeps, as :func:`~.kernel_loop._loop` (the same
    :func:`~.kernel_loop.period_control` and :func:`~.kernel_loop.stiffness_recheck`): the reason code that stops
    it, or _RUNNING; its torque written to the lane's column of Z4. The arguments packed in tuples (fewer than 30:
    numba inlines no call that Python passes as ``*args``).
    """
    POS, VEL, QSTEP, noisy, quant, limit, has_limit, rate = plant
    it, fl, active = law[0], law[1], law[4]
    integral, qm, vm, prev, u, out, mout, a1, z, zm, q_checked, p_row, e_row, tau, sums, sc = (
        vec[0][l], vec[1][l], vec[2][l], vec[3][l], vec[4][l], vec[5][l], vec[6][l], vec[7][l], vec[8][l], vec[9][l],
        vec[10][l], vec[11][l], vec[12][l], vec[13][l], vec[14][l], vec[15][l])
    n, r = q.size, it[I_R]
    at = z.size - 2 * n
    every = it[I_RECHECK]
    code = period_control(model, i, kp, q, v, dt, REF, (POS, VEL, QSTEP, noisy, quant, limit, has_limit), law, logs,
                          (integral, qm, vm, prev, zm, sc, mout, p_row, e_row, tau), work)
    if code != C_OK:
        return code
    if i == it[I_NSTEPS]:
        return _RUNNING
    for a in range(r):
        u[active[a]] = tau[a]
    for j in range(n):
        z[2 * n + j] = u[j]
        Z4[2 * n + j, l] = u[j]
    if i > 0 and i % every == 0:
        estimated_at = stiffness_recheck(stage, i, q, v, u, z, sc, at, q_checked, state[0], rate, h, fl, every, out,
                                         a1, sums)
        if estimated_at < 0:
            return C_STIFF
        state[0] = estimated_at
    return _RUNNING


@numba.njit(cache=True, error_model="numpy", inline="always")
def _stage_inputs(Z4, l, q, v, sc, at, n):
    for j in range(n):
        Z4[j, l], Z4[n + j, l] = q[j], v[j]
        Z4[at + j, l], Z4[at + n + j, l] = sc[j], sc[n + j]


@numba.njit(cache=True, error_model="numpy")
def _run_lanes(stage, lanes_fn, model, g0, G, Q0, V0, P, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy, quant, LIMIT,
               has_limit, RATE, it, fl, gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP, LE,
               LMEAS, LSAT, reason, L):
    """The plants g0 .. g0 + G - 1 (G <= L) in the L lanes of one group: the work arrays allocated here (one row per
    lane), the periods run by :func:`_lanes_loop`.
    """
    n, r, k = Q0.shape[1], it[I_R], LP.shape[2]
    m_p, big = n - r, max(n, 1)
    width = 5 * n + P.shape[1]
    Q, Vel = np.empty((L, n)), np.empty((L, n))
    Z, Z4 = np.zeros((L, width)), np.zeros((width, L))
    for l in range(L):
        kp = g0 + l if l < G else g0  # the lanes past the batch's end copy the group's first plant
        Q[l], Vel[l] = Q0[kp], V0[kp]
        Z[l, 3 * n:3 * n + P.shape[1]] = P[kp]
        for c in range(width):
            Z4[c, l] = Z[l, c]
        for j in range(n):  # a dummy lane's stage input: its plant's initial state, finite
            Z4[j, l], Z4[n + j, l] = Q0[kp, j], V0[kp, j]
        exact_trig(Z4[:, l], Q0[kp], width - 2 * n, n)
    lane = (np.zeros((L, r)), np.empty((L, n)), np.empty((L, n)), np.empty((L, n)), np.zeros((L, n)),
            np.empty((L, n + 2)), np.empty((L, n_model)), np.empty((L, n)), Z, np.empty((L, 4 * n)), Q.copy(),
            np.zeros((L, k)), np.zeros((L, r)), np.zeros((L, r)), np.zeros((L, n)), np.empty((L, 2 * n)))
    rk = (np.empty((L, n)), np.empty((L, n)), np.empty((L, n)), np.empty((L, n)), np.empty((L, r)))
    energy = np.zeros((L, 2))
    state = np.zeros((L, 1), dtype=np.int64)
    OUT4 = np.zeros((n + 2, L))
    V = (np.zeros((k, n)), np.zeros(k), np.zeros((r, n)), np.zeros((m_p, n)), np.zeros(n))
    W = (np.zeros((r, n)), np.zeros((r, n)), np.zeros((m_p, n)), np.zeros((n, n)), np.zeros((r, r)),
         np.zeros((r, r)), np.zeros(n))
    X = (np.zeros((n, n)), np.zeros((n, max(r, 1))), np.zeros(n), np.zeros((big, big)), np.zeros((big, big)),
         np.zeros((big, big)))
    code = np.full(L, _RUNNING, dtype=np.int64)
    _lanes_loop(stage, lanes_fn, model, g0, G, Q, Vel, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy, quant, LIMIT,
                has_limit, RATE, it, fl, gains, comp, active, passive, rows, row_scale, LQ, LV, LTAU, LP, LE, LMEAS,
                LSAT, lane, rk, energy, state, Z4, OUT4, V, W, X, code)
    for l in range(G):
        reason[g0 + l] = C_OK if code[l] == _RUNNING else code[l]


@numba.njit(cache=True, error_model="numpy", _nrt=False)
def _lanes_loop(stage, lanes_fn, model, g0, G, Q, Vel, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy, quant, LIMIT,
                has_limit, RATE, it, fl, gains, comp, active, passive, rows, row_scale, LQ, LV, LTAU, LP, LE, LMEAS,
                LSAT, lane, rk, energy, state, Z4, OUT4, V, W, X, code):
    """The periods of one group (see :func:`_run_lanes`), compiled without reference counting as
    :func:`~.kernel_loop._loop`; code[l]: lane l's reason, _RUNNING while it runs.
    """
    integral, qm, vm, prev, u, out, mout, a1, z, zm, q_checked, p_row, e_row, tau, sums, sc = lane
    a2, a3, q_new, q_prev, tau_prev = rk
    n = Q.shape[1]
    at = z.shape[1] - 2 * n
    law = (it, fl, gains, comp, active, passive, rows, row_scale)
    logs = (LQ, LV, LTAU, LP, LE, LMEAS, LSAT)
    work = (V, W, X)
    n_steps, m = it[I_NSTEPS], it[I_SUBSTEPS]
    hh = 0.5 * h
    pending = False  # the energy guard's pending period: the same for every lane (all start and step together)
    for i in range(n_steps + 1):
        alive = 0
        for l in range(G):
            if code[l] != _RUNNING:
                continue
            kp = g0 + l
            plant = (POS[:, kp], VEL[:, kp], QSTEP[kp], noisy[kp], quant[kp], LIMIT[kp], has_limit[kp], RATE[kp])
            code[l] = _control(stage, model, i, l, kp, Q[l], Vel[l], h, dt, REF[ref_of[kp]], plant, law, logs, lane,
                               work, Z4, state[l])
            if code[l] == _RUNNING:
                alive += 1
        if i == n_steps or alive == 0:
            break
        for s in range(m):
            for l in range(G):
                if code[l] == _RUNNING:
                    _stage_inputs(Z4, l, Q[l], Vel[l], sc[l], at, n)
            call(lanes_fn, Z4, OUT4)
            for l in range(G):
                if code[l] != _RUNNING:
                    continue
                for j in range(n):
                    a1[l, j] = OUT4[j, l]
                if s == 0:
                    e1, t1 = OUT4[n, l] + OUT4[n + 1, l], OUT4[n, l]
                    if pending and energy_rejected(energy[l, 0], energy[l, 1], q_prev[l], tau_prev[l], e1, t1, Q[l],
                                                   active, fl):
                        code[l] = C_ENERGY
                        continue
                    energy[l, 0], energy[l, 1] = e1, t1
                    for j in range(n):
                        q_prev[l, j] = Q[l, j]
                    for a in range(tau.shape[1]):
                        tau_prev[l, a] = tau[l, a]
                for j in range(n):
                    Z4[j, l] = Q[l, j] + hh * Vel[l, j]
                    Z4[n + j, l] = Vel[l, j] + hh * a1[l, j]
                zl = Z4[:, l]
                shift_trig(zl, at, sc[l], Q[l], zl, n)
            call(lanes_fn, Z4, OUT4)
            for l in range(G):
                if code[l] != _RUNNING:
                    continue
                for j in range(n):
                    a2[l, j] = OUT4[j, l]
                    Z4[j, l] = Q[l, j] + hh * Vel[l, j] + hh * hh * a1[l, j]
                    Z4[n + j, l] = Vel[l, j] + hh * a2[l, j]
                zl = Z4[:, l]
                shift_trig(zl, at, sc[l], Q[l], zl, n)
            call(lanes_fn, Z4, OUT4)
            for l in range(G):
                if code[l] != _RUNNING:
                    continue
                for j in range(n):
                    a3[l, j] = OUT4[j, l]
                    Z4[j, l] = Q[l, j] + h * Vel[l, j] + h * hh * a2[l, j]
                    Z4[n + j, l] = Vel[l, j] + h * a3[l, j]
                zl = Z4[:, l]
                shift_trig(zl, at, sc[l], Q[l], zl, n)
            call(lanes_fn, Z4, OUT4)
            for l in range(G):
                if code[l] != _RUNNING:
                    continue
                for j in range(n):
                    q_new[l, j] = Q[l, j] + h * Vel[l, j] + (h * h / 6.0) * (a1[l, j] + a2[l, j] + a3[l, j])
                    Vel[l, j] = Vel[l, j] + (h / 6.0) * (a1[l, j] + 2 * a2[l, j] + 2 * a3[l, j] + OUT4[j, l])
                if s + 1 < m:
                    shift_trig(sc[l], 0, sc[l], Q[l], q_new[l], n)
                for j in range(n):
                    Q[l, j] = q_new[l, j]
            if s == 0:
                pending = True
        for l in range(G):
            if code[l] != _RUNNING:
                continue
            for j in range(n):
                if not (np.isfinite(Q[l, j]) and np.isfinite(Vel[l, j])):
                    code[l] = C_FINITE
                    break
    if pending and n_steps > 0:
        for l in range(G):
            if code[l] != _RUNNING:
                continue
            for j in range(n):
                z[l, j], z[l, n + j], z[l, 2 * n + j] = Q[l, j], Vel[l, j], 0.0
            exact_trig(z[l], Q[l], at, n)
            call(stage, z[l], out[l])
            if energy_rejected(energy[l, 0], energy[l, 1], q_prev[l], tau_prev[l], out[l, n] + out[l, n + 1],
                               out[l, n], Q[l], active, fl):
                code[l] = C_ENERGY


@numba.njit(cache=True, error_model="numpy")
def run_batch_lanes(stage, lanes_fn, L, model, Q0, V0, P, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy, quant, LIMIT,
                    has_limit, RATE, it, fl, gains, comp, active, passive, rows, row_scale, n_model, LQ, LV, LTAU, LP,
                    LE, LMEAS, LSAT, reason):
    """:func:`~.kernel_loop.run_batch` with ``lanes_fn``, the stage of L plants at once (inputs and outputs
    lane-interleaved: value c of lane l at c * L + l), in groups of L plants.
    """
    N = Q0.shape[0]
    for g0 in range(0, N, L):
        _run_lanes(stage, lanes_fn, model, g0, min(L, N - g0), Q0, V0, P, h, dt, REF, ref_of, POS, VEL, QSTEP, noisy,
                   quant, LIMIT, has_limit, RATE, it, fl, gains, comp, active, passive, rows, row_scale, n_model, LQ,
                   LV, LTAU, LP, LE, LMEAS, LSAT, reason, L)
