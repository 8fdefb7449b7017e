r"""Small dense linear algebra for the compiled batch (:mod:`.kernel_loop`), written without allocation so that the
loop runs without numba's reference counting: Gaussian elimination with partial pivoting (solve and determinant),
a Cholesky test of the smallest eigenvalue, Gram matrices, cyclic Jacobi eigenvalues, and the two singularity
measures of :meth:`~.law.BatchLaw.measures` (one passive joint: the determinant form; several: the smallest
singular value on J_x's null space, its orthonormal basis from a Householder QR). Every function is inlined into
its caller (``inline="always"``).
"""

import math

import numba
import numpy as np

__all__ = ["above", "gram", "measures", "min_eig", "null_space_measure", "solve"]


@numba.njit(cache=True, error_model="numpy", inline="always")
def solve(A, x, n):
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
def above(G, L, r, c):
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
def gram(X, G, r, n):
    """G = X X^T of the rows of X (r, n)."""
    for i in range(r):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += X[i, c] * X[j, c]
            G[i, j] = s
            G[j, i] = s


@numba.njit(cache=True, error_model="numpy", inline="always")
def measures(Jx, Mp, r, m, n, use_scale, row_scale, kin_limit, W, X):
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
        gram(S, G, r, n)
        kin_ok = above(G, L, r, kin_limit * kin_limit)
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
        det_a = solve(A, x, n)
        det_g = 1.0
        if r > 1:
            gram(Jn, G, r, n)
            det_g = solve(G, x, r)
        if bad or not det_g > 1e-24:
            return kin_ok, 0.0
        return kin_ok, abs(det_a) / math.sqrt(det_g)
    return kin_ok, null_space_measure(Jn, Mn, r, m, n, bad, X)


@numba.njit(cache=True, error_model="numpy", inline="always")
def min_eig(A, B, m):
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
def null_space_measure(Jn, Mn, r, m, n, bad, X):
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
    if bad or min_eig(CC, B, r) <= 1e-15:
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
    return math.sqrt(max(min_eig(CC, B, m), 0.0))
