"""The plants' control period compiled with numba (the optional ``batch-jit`` extra): every plant's RK4 period in
one compiled loop, each stage the tape of :class:`~.symbolic.TapedPlants` as a compiled scalar function.

The stage values are those of the numpy path (:func:`.simulate` and
:class:`~underactuated_os.simulation.integrators.FreeRK4`): ``q2 = q + h/2 v``, ``v2 = v + h/2 a1``,
``q3 = q + h/2 v + h^2/4 a1``, ``v3 = v + h/2 a2``, ``q4 = q + h v + h^2/2 a2``, ``v4 = v + h a3``, then
``q+ = q + h v + h^2/6 (a1 + a2 + a3)``, ``v+ = v + h/6 (a1 + 2 a2 + 2 a3 + a4)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["period_kernel"]

_CACHE: dict = {}


def period_kernel(stage, n: int):
    """``period(Q, V, U, P, h, m, E)``: advance every plant's (Q, V) (N, n) in place by m RK4 steps of h [s] under
    the forces U (N, n), parameters P (N, n_par); E (N, 2) receives the kinetic and potential energies [J] at the
    period's start. ``stage(q, v, u, p, out)`` is the compiled tape (out: qdd (n), kinetic, potential).
    """
    key = (stage, n)
    if key in _CACHE:
        return _CACHE[key]
    import numba

    @numba.njit(cache=False, fastmath=False)
    def period(Q, V, U, P, h, m, E):
        hh = 0.5 * h
        out = np.empty(n + 2)
        a1, a2, a3 = np.empty(n), np.empty(n), np.empty(n)
        qs, vs = np.empty(n), np.empty(n)
        for k in range(Q.shape[0]):
            q, v, u, p = Q[k], V[k], U[k], P[k]
            for s in range(m):
                stage(q, v, u, p, out)
                for i in range(n):
                    a1[i] = out[i]
                if s == 0:
                    E[k, 0], E[k, 1] = out[n], out[n + 1]
                for i in range(n):
                    qs[i] = q[i] + hh * v[i]
                    vs[i] = v[i] + hh * a1[i]
                stage(qs, vs, u, p, out)
                for i in range(n):
                    a2[i] = out[i]
                    qs[i] = q[i] + hh * v[i] + hh * hh * a1[i]
                    vs[i] = v[i] + hh * a2[i]
                stage(qs, vs, u, p, out)
                for i in range(n):
                    a3[i] = out[i]
                    qs[i] = q[i] + h * v[i] + h * hh * a2[i]
                    vs[i] = v[i] + h * a3[i]
                stage(qs, vs, u, p, out)
                for i in range(n):
                    q[i] = q[i] + h * v[i] + (h * h / 6.0) * (a1[i] + a2[i] + a3[i])
                    v[i] = v[i] + (h / 6.0) * (a1[i] + 2 * a2[i] + 2 * a3[i] + out[i])

    _CACHE[key] = period
    return period
