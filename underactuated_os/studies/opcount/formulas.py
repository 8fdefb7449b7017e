r"""Closed-form operation counts: ours (the two algorithms of :mod:`.algorithms`, derived there) and the paper's.

The paper (Arai, Tanie & Tachi 1993) states that eq. (11) takes

.. math::

    P(n, r) = n^3 - 2n^2 r + n r^2 + 7n^2 - 3nr + 2r^2 = n m^2 + 7n^2 - 3nr + 2r^2, \qquad m = n - r,

multiplications *plus* the inversion of the m x m matrix :math:`M_p H_p`, taking :math:`H = J^{-1}` as given.
For r = n - 1, P = 6n^2 + 2 (:func:`paper_multiplications`).

**Paper's inversion.** :func:`paper_inversion_multiplications` counts an m x m inversion as in-place Gauss-Jordan
elimination without pivoting: per pivot one reciprocal, m - 1 products to scale the pivot row, and m products
for each of the m - 1 other rows (m - 1 updates plus the new entry of the pivot column), that is m^2 per pivot
and :math:`m^3` in all (m divisions and :math:`m^3 - m` multiplications;
:func:`~.algorithms.counted_gauss_jordan_inverse` measures it). So the paper's total is :math:`P(n, r) + m^3`,
:math:`6n^2 + 3` for r = n - 1.

Our counts, :func:`square_system_count` (the controller's dense LU) and :func:`fast_count` (the passive-first
elimination), are checked against the instrumented runs of :mod:`.algorithms` by ``tests/test_opcount.py``.
"""

from __future__ import annotations

from .algorithms import back_substituted
from .counting import OpCount

__all__ = ["fast_count", "our_multiplications", "paper_inversion_multiplications", "paper_multiplications",
           "square_system_count"]


def square_system_count(n: int, r: int) -> OpCount:
    """Closed-form count of the controller's algorithm (dense LU of the augmented system, then the torque).

    Args:
        n: number of joints.
        r: number of active joints.
    """
    return OpCount((n**3 - n) // 3 + n * (n - 1) // 2 + r * n, n * (n + 1) // 2)


def fast_count(n: int, r: int) -> OpCount:
    """Closed-form count of :func:`fast_torque` (passive-first symmetric elimination).

    Args:
        n: number of joints.
        r: number of active joints.
    """
    m = n - r
    j = back_substituted(m, r)
    q = m - j
    divs = m * (m - 1) // 2 + m * (r + 1) + r * (r + 1) // 2
    mults = ((m**3 - m) // 6 + (2 * r + 1) * m * (m - 1) // 2 + m * r * (r + 1) + q * r * (r + 3) // 2
             + (r**3 - r) // 3 + r * (r - 1) // 2 + j * (j - 1) // 2 + 2 * r * j + r * r)
    return OpCount(mults, divs)


def our_multiplications(n: int, r: int) -> int:
    """Multiplications + divisions of the cheapest exact algorithm here (always :func:`fast_count`'s).

    Args:
        n: number of joints.
        r: number of active joints, 1 <= r <= n.
    """
    return min(square_system_count(n, r).total, fast_count(n, r).total)


def paper_multiplications(n: int, r: int) -> int:
    """The paper's count for eq. (11): n^3 - 2 n^2 r + n r^2 + 7 n^2 - 3 n r + 2 r^2 (inversion excluded)."""
    return n**3 - 2 * n**2 * r + n * r**2 + 7 * n**2 - 3 * n * r + 2 * r**2


def paper_inversion_multiplications(m: int) -> int:
    """Multiplications + divisions of an m x m inversion by Gauss-Jordan elimination: m^3.

    m reciprocals and m^3 - m multiplications (see :func:`~.algorithms.counted_gauss_jordan_inverse`).
    """
    return m**3
