r"""The instrumented algorithms: the torque of the square system computed on :class:`~.counting.Counted` scalars,
the cheaper passive-first elimination :func:`fast_torque`, and the Gauss-Jordan inversion of the paper's count.

They take the inputs the torque needs (M, b, :math:`J_x`, :math:`(\dot J v)_x`, :math:`\ddot x`; no :math:`J^{-1}`,
which they never form). The closed forms of their counts (:mod:`.formulas`) are derived here.

**1. Square system, the controller's algorithm** (:func:`~underactuated_os.controllers.square_system_torque`).
Gaussian elimination with partial pivoting of the augmented n x (n + 1) matrix :math:`[A \mid \mathrm{rhs}]`,
:math:`A = [J_x; M_p]`, with one division per multiplier, back substitution, then :math:`\tau = M_a\ddot q + b_a`.
Step k of the elimination (k = 0..n-2) has n-1-k multipliers and (n-1-k)(n-k) updates, the back substitution
n(n-1)/2 products and n divisions, the torque rn products:

.. math::

    \mathrm{mults} = \frac{n^3 - n}{3} + \frac{n(n-1)}{2} + rn, \qquad \mathrm{divs} = \frac{n(n+1)}{2}, \qquad
    N_{\mathrm{LU}}(n, r) = \frac{n^3 - n}{3} + n^2 + rn.

(LAPACK's ``getrf``, behind ``numpy.linalg.solve``, multiplies by the reciprocal of each pivot instead: one
division and n-1-k products per column, n - 1 operations more in all; LU followed by forward and back
substitution costs the same as the augmented elimination.)

**2. Passive-first symmetric elimination** (:func:`fast_torque`). Order the unknowns as
:math:`(\ddot q_p, \ddot q_a)` and the equations as (passive rows of eq. (1), active components):

.. math::

    \begin{bmatrix} M_{pp} & M_{pa} \\ J_{xp} & J_{xa} \end{bmatrix}
    \begin{bmatrix} \ddot q_p \\ \ddot q_a \end{bmatrix} =
    \begin{bmatrix} f \\ c \end{bmatrix}, \quad f = -b_p,\; c = \ddot x - (\dot J v)_x, \qquad
    \tau = M_{aa}\ddot q_a + M_{ap}\ddot q_p + b_a .

Three facts make it cheaper than the dense LU:

* :math:`M_{pp}` is a principal submatrix of the symmetric positive definite M, so its Gaussian elimination needs
  no pivoting (every pivot is a diagonal entry of a Schur complement of an SPD matrix, hence > 0) and keeps the
  trailing passive block symmetric: only its lower triangle is updated (this saves :math:`\binom{m}{3}`).
* Each passive pivot row k is divided once by its pivot, :math:`u_k = [T_{k+1:,k}, U_k, f_k]/T_{kk}`
  (m-1-k + r + 1 divisions); every row below, passive, J or output, is then updated with its own unscaled
  column-k entry as multiplier, with no further division; the scaled rows make the back substitution
  division-free.
* Only :math:`\tau` is needed. The torque expression is an extra row :math:`[M_{ap}, M_{aa} \mid b_a]` to
  reduce with the passive pivots; by symmetry its passive part is the transpose of the (already updated) passive
  rows' active part :math:`U = M_{pa}`, so it costs nothing, and its active part is the Schur complement
  :math:`S = M_{aa} - M_{ap}M_{pp}^{-1}M_{pa}`, symmetric, of which only the lower triangle is updated
  (r(r+1)/2 + r products per pivot). Reducing the output with the first q = m - j pivots and back-substituting
  only the last j passive accelerations gives

  .. math::

      \tau = S^{(q)}\ddot q_a + (U^{(q)}_{q:})^T \ddot q_{p,q:} + \beta^{(q)},

  where :math:`S^{(q)}, U^{(q)}, \beta^{(q)}` are the values after q pivots. Trading one output reduction
  (r(r+3)/2 products) for one more back-substituted row (j + 2r products) changes the count by
  j - r(r-1)/2, so the best split is :math:`j = \min(m, r(r-1)/2)` (j = 0 for r = 1: the torque then
  comes out of the Schur complement without any passive acceleration).

After the m passive pivots, the J rows hold the r x r system :math:`(J_{xa} - J_{xp}M_{pp}^{-1}M_{pa})\ddot q_a =
c - J_{xp}M_{pp}^{-1}f`, solved by Gaussian elimination with partial pivoting. Its determinant is
:math:`\pm\det A/\det M_{pp}`, so it is singular exactly where the square system is. Summing the steps
(p = m-1-k at pivot k):

.. math::

    \mathrm{divs} &= \frac{m(m-1)}{2} + m(r+1) + \frac{r(r+1)}{2}, \\
    \mathrm{mults} &= \frac{m^3 - m}{6} + (2r+1)\frac{m(m-1)}{2} + mr(r+1) + q\,\frac{r(r+3)}{2}
        + \frac{r^3 - r}{3} + \frac{r(r-1)}{2} + \frac{j(j-1)}{2} + 2rj + r^2,

with :math:`j = \min(m, r(r-1)/2)`, q = m - j. For m >= 3 it is below :math:`N_{\mathrm{LU}}` by at least
:math:`\binom{m}{3}` (by :math:`\binom{n}{3}` for r = 1); for m <= 2 it equals :math:`N_{\mathrm{LU}}` (except
at n = 3, r = 1, one less): with one or two passive joints there is no symmetry left to exploit, and in particular
nothing to gain for r = n - 1. :func:`~.formulas.our_multiplications` is the smaller of the two counts, which is
always the second.

Numerically the passive block is eliminated without pivoting, which is backward stable for the SPD block
itself; the J rows' multipliers grow like :math:`\|J_{xp}M_{pp}^{-1}\|`, large only when :math:`M_{pp}` is badly
conditioned. The controller keeps LAPACK's pivoted solve; :func:`fast_torque` is a Python-level loop meant to
establish the count, not to be fast in wall-clock time.
"""

from __future__ import annotations

import numpy as np

from ...exceptions import InvalidArgument
from .counting import Counted, OpCount, OpCounter, plain_values

__all__ = ["back_substituted", "counted_gauss_jordan_inverse", "fast_torque", "instrumented_fast_torque",
           "instrumented_square_system_torque"]


def _square_system_lists(M, b, J_x, bias_x, xdd, active_idx, passive_idx) -> list:
    """The controller's algorithm in pure Python on nested lists of scalars (float or :class:`Counted`)."""
    n, r = len(M), len(active_idx)
    # [A | rhs] with A = [J_x; M_p], rhs = [xdd - (Jdot v)_x; -b_p]
    aug = [list(J_x[i]) + [xdd[i] - bias_x[i]] for i in range(r)]
    aug += [list(M[p]) + [-b[p]] for p in passive_idx]
    for k in range(n - 1):
        best = max(range(k, n), key=lambda i: abs(aug[i][k]))  # first maximum, as LAPACK's i_amax
        aug[k], aug[best] = aug[best], aug[k]
        pivot_row = aug[k]
        for i in range(k + 1, n):
            row = aug[i]
            ell = row[k] / pivot_row[k]
            for j in range(k + 1, n + 1):
                row[j] = row[j] - ell * pivot_row[j]
    qdd = [None] * n
    for i in reversed(range(n)):
        s = aug[i][n]
        for j in range(i + 1, n):
            s = s - aug[i][j] * qdd[j]
        qdd[i] = s / aug[i][i]
    tau = []
    for a in active_idx:
        s = b[a]
        for j in range(n):
            s = s + M[a][j] * qdd[j]
        tau.append(s)
    return tau


def instrumented_square_system_torque(M, b, J_x, bias_x, xdd, active_idx, passive_idx) -> tuple[np.ndarray, OpCount]:
    r"""Run the controller's algorithm on counting scalars.

    It mirrors :func:`underactuated_os.controllers.law.square_system` (what
    :func:`~underactuated_os.controllers.square_system_torque` calls): the same augmented system
    :math:`[J_x; M_p \mid \ddot x - (\dot J v)_x; -b_p]`, solved by Gaussian elimination with partial pivoting
    (the first maximum, as LAPACK's), then :math:`\tau = M_a\ddot q + b_a`; the tests compare its torque with
    ``square_system_torque``.

    Args:
        M: inertia matrix, shape (n, n).
        b: bias, shape (n,).
        J_x: Jacobian rows of the active components, shape (r, n).
        bias_x: their Jdot v, shape (r,).
        xdd: commanded accelerations, shape (r,).
        active_idx: indices of the r active joints.
        passive_idx: indices of the m passive joints.

    Returns:
        (tau, shape (r,); the operations it took).
    """
    counter = OpCounter()
    args = [counter.wrap(x).tolist() for x in (M, b, J_x, bias_x, xdd)]
    tau = _square_system_lists(*args, [int(i) for i in active_idx], [int(i) for i in passive_idx])
    return plain_values(tau), counter.count()


# ----------------------------------------------------------------------------- algorithm 2: passive-first
def back_substituted(m: int, r: int) -> int:
    """Number j of passive accelerations to back-substitute (the rest are reduced into the torque row)."""
    return min(m, r * (r - 1) // 2)


def _sum(a):
    """Sum of a non-empty array without a zero start (object arrays reduce from their first element)."""
    return np.add.reduce(a)


def _fast_kernel(M, b, J_x, bias_x, xdd, active_idx, passive_idx) -> np.ndarray:
    """Passive-first symmetric elimination on arrays of float or of :class:`Counted` (see the module docstring)."""
    a = np.asarray(active_idx, dtype=int)
    p = np.asarray(passive_idx, dtype=int)
    r, m = len(a), len(p)
    if r == 0:
        return b[a].copy()
    T = M[np.ix_(p, p)].copy()  # passive block, lower triangle used
    U = M[np.ix_(p, a)].copy()  # passive rows, active columns
    f = -b[p]  # right-hand side of the passive rows
    G = J_x[:, p].copy()  # J rows, passive columns
    B = J_x[:, a].copy()  # J rows, active columns
    c = xdd - bias_x
    S = M[np.ix_(a, a)].copy()  # torque row, active columns (lower triangle used): Schur complement
    beta = b[a].copy()  # torque row, constant term
    j = back_substituted(m, r)
    q = m - j
    O = U[:0].copy()  # torque rows' passive columns q.., transposed (= U after q pivots, by symmetry)
    scaled = []
    for k in range(m):
        if k == q:
            O = U[q:].copy()
        piv = T[k, k]
        tail = T[k + 1:, k] / piv
        w = U[k] / piv
        phi = f[k] / piv
        for i in range(k + 1, m):
            e = T[i, k]
            T[i, k + 1:i + 1] = T[i, k + 1:i + 1] - e * tail[:i - k]
            U[i] = U[i] - e * w
            f[i] = f[i] - e * phi
        for i in range(r):
            g = G[i, k]
            if k + 1 < m:
                G[i, k + 1:] = G[i, k + 1:] - g * tail
            B[i] = B[i] - g * w
            c[i] = c[i] - g * phi
        if k < q:
            for i in range(r):
                e = U[k, i]
                S[i, :i + 1] = S[i, :i + 1] - e * w[:i + 1]
                beta[i] = beta[i] + e * phi
        scaled.append((tail, w, phi))
    # the r x r system of the J rows: Gaussian elimination with partial pivoting
    for k in range(r - 1):
        best = k + int(np.argmax([abs(x) for x in B[k:, k]]))
        if best != k:
            B[[k, best]] = B[[best, k]]
            c[[k, best]] = c[[best, k]]
        for i in range(k + 1, r):
            ell = B[i, k] / B[k, k]
            B[i, k + 1:] = B[i, k + 1:] - ell * B[k, k + 1:]
            c[i] = c[i] - ell * c[k]
    qa = c.copy()
    for i in reversed(range(r)):
        s = c[i]
        if i + 1 < r:
            s = s - _sum(B[i, i + 1:] * qa[i + 1:])
        qa[i] = s / B[i, i]
    # the last j passive accelerations, from the scaled pivot rows (no division)
    qp = f.copy()
    for i in reversed(range(q, m)):
        tail, w, phi = scaled[i]
        s = phi - _sum(w * qa)
        if i + 1 < m:
            s = s - _sum(tail * qp[i + 1:])
        qp[i] = s
    tau = beta.copy()
    for i in range(r):
        row = np.concatenate((S[i, :i + 1], S[i + 1:, i]))  # row i of the symmetric S from its lower triangle
        t = _sum(row * qa)
        if j:
            t = t + _sum(O[:, i] * qp[q:])
        tau[i] = tau[i] + t
    return tau


def _check_inputs(M, b, J_x, bias_x, xdd, active_idx, passive_idx):
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    if M.shape != (n, n):
        raise InvalidArgument("M", M, f"it must be square, got shape {M.shape}")
    b = np.asarray(b, dtype=float).reshape(n)
    a = np.asarray(active_idx, dtype=int).reshape(-1)
    p = np.asarray(passive_idx, dtype=int).reshape(-1)
    if sorted(np.concatenate((a, p)).tolist()) != list(range(n)):
        raise InvalidArgument("active_idx", a.tolist(), f"with passive_idx {p.tolist()} it must partition "
                              f"range({n})")
    r = len(a)
    J_x = np.asarray(J_x, dtype=float).reshape(r, n)
    bias_x = np.asarray(bias_x, dtype=float).reshape(r)
    xdd = np.asarray(xdd, dtype=float).reshape(r)
    return M, b, J_x, bias_x, xdd, a, p


def fast_torque(M, b, J_x, bias_x, xdd, active_idx, passive_idx) -> np.ndarray:
    """The torque of :func:`~underactuated_os.controllers.square_system_torque` by passive-first elimination.

    Same result (in exact arithmetic) with fewer multiplications and divisions: see the module docstring for the
    derivation and :func:`~.formulas.fast_count` for the count.

    Args:
        M: inertia matrix, shape (n, n), symmetric positive definite.
        b: bias, shape (n,).
        J_x: Jacobian rows of the active components, shape (r, n).
        bias_x: their Jdot v, shape (r,).
        xdd: commanded accelerations, shape (r,).
        active_idx: indices of the r active joints.
        passive_idx: indices of the m = n - r passive joints.

    Returns:
        tau, shape (r,).

    Raises:
        ValueError: inconsistent shapes or indices.
    """
    return _fast_kernel(*_check_inputs(M, b, J_x, bias_x, xdd, active_idx, passive_idx))


def instrumented_fast_torque(M, b, J_x, bias_x, xdd, active_idx, passive_idx) -> tuple[np.ndarray, OpCount]:
    """Run :func:`fast_torque`'s own code on counting scalars.

    Args:
        M, b, J_x, bias_x, xdd, active_idx, passive_idx: as for :func:`fast_torque`.

    Returns:
        (tau, shape (r,); the operations it took).
    """
    M, b, J_x, bias_x, xdd, a, p = _check_inputs(M, b, J_x, bias_x, xdd, active_idx, passive_idx)
    counter = OpCounter()
    tau = _fast_kernel(*(counter.wrap(x) for x in (M, b, J_x, bias_x, xdd)), a, p)
    return plain_values(tau), counter.count()


def counted_gauss_jordan_inverse(A) -> tuple[np.ndarray, OpCount]:
    """In-place Gauss-Jordan inversion without pivoting, the convention of
    :func:`~.formulas.paper_inversion_multiplications`.

    Args:
        A: square matrix with nonzero leading principal minors, shape (m, m).

    Returns:
        (the inverse; the operations it took: m divisions and m^3 - m multiplications).
    """
    counter = OpCounter()
    a = counter.wrap(A).tolist()
    m = len(a)
    for k in range(m):
        inv = a[k][k]
        inv = Counted(1.0, counter) / inv  # the one reciprocal of the pivot (the 1 is not a product)
        a[k][k] = inv
        for j in range(m):
            if j != k:
                a[k][j] = a[k][j] * inv
        for i in range(m):
            if i == k:
                continue
            e = a[i][k]
            for j in range(m):
                if j != k:
                    a[i][j] = a[i][j] - e * a[k][j]
            a[i][k] = -(e * inv)
    return plain_values(a), counter.count()

