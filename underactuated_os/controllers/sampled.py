r"""The law's model for a plant whose viscous friction is fast against the control period (zero-order hold).

The law of :mod:`.law` asks for the joint accelerations :math:`\ddot q` that make the active components accelerate as
commanded, with the torque held over the period. On a plant with strong viscous friction :math:`D` and light links
(e.g. xarm7's URDF: 2-10 N m s/rad, no rotor inertia), the damped modes of :math:`A = M^{-1} D` decay within a
period, so the acceleration the held torque produces is not the one the law computed at the period's start.

With :math:`M`, the Coriolis and gravity terms frozen over the period :math:`h`, the velocity obeys
:math:`\dot v = M^{-1}(u - h_0) - A v`, and the mean acceleration over the period is exactly

.. math::
    \frac{v(h) - v(0)}{h} = M_{eff}^{-1}\,(u - h_0 - D v(0)), \qquad
    M_{eff} = M\,\Phi^{-1}, \quad \Phi = (hA)^{-1}(I - e^{-hA}),

that is the law's equation with :math:`M_{eff}` in place of :math:`M` and the same bias :math:`b = h_0 + Dv`.
With :math:`M = LL^T` and :math:`L^{-1} D L^{-T} = U \Lambda U^T`,
:math:`M_{eff} = L\,U\,\mathrm{diag}(f(h\lambda_i))\,U^T L^T` with :math:`f(x) = x / (1 - e^{-x})`: symmetric,
positive definite, equal to :math:`M + hD/2 + O(h^2)` and to :math:`M` without friction.

:class:`SampledDampingController` is the operational-space controller with this model. :func:`needs_sampled_damping`
says when it matters: when the fastest damped mode times the period exceeds :data:`SAMPLED_DAMPING_H_LAMBDA`.
"""

from __future__ import annotations

import numpy as np

from ..model import Robot, Terms
from .operational_space import OperationalSpaceController

__all__ = ["SAMPLED_DAMPING_H_LAMBDA", "SampledDampingController", "effective_mass", "needs_sampled_damping"]

SAMPLED_DAMPING_H_LAMBDA = 0.1
"""Above this product of the control period and the fastest rate of :math:`M^{-1}D` (at the run's start), the held
torque's mean acceleration differs from the law's by more than ~5 %: use :class:`SampledDampingController`."""


def _ratio(x: np.ndarray) -> np.ndarray:
    """f(x) = x / (1 - exp(-x)), 1 at x = 0 (its series 1 + x/2 + x^2/12 below 1e-8)."""
    x = np.asarray(x, dtype=float)
    small = x < 1e-8
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 + x / 2, safe / -np.expm1(-safe))


def _whitened(M: np.ndarray, damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L, S): M = L L^T and the symmetric S = L^-1 diag(d) L^-T, whose eigenvalues are the rates of M^-1 D."""
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)
    S = Linv @ (damping[:, None] * Linv.T)
    return L, (S + S.T) / 2


def effective_mass(M: np.ndarray, damping: np.ndarray, h: float) -> np.ndarray:
    r""":math:`M_{eff} = M\,[(hA)^{-1}(I - e^{-hA})]^{-1}` with :math:`A = M^{-1}\mathrm{diag}(d)`, shape (nv, nv).

    Args:
        M: the joint-space inertia matrix (symmetric positive definite), shape (nv, nv).
        damping: viscous friction per joint [N m s/rad or N s/m], shape (nv,), >= 0.
        h: the control period [s].
    """
    L, S = _whitened(M, damping)
    lam, U = np.linalg.eigh(S)
    LU = L @ U
    out = (LU * _ratio(h * np.maximum(lam, 0.0))) @ LU.T
    return (out + out.T) / 2


def fastest_damping_rate(robot: Robot, q: np.ndarray) -> float:
    """The fastest rate of :math:`M^{-1} D` at ``q`` [1/s] (0 without viscous friction)."""
    d = np.asarray(robot.damping, dtype=float)
    if not np.any(d > 0):
        return 0.0
    _, S = _whitened(robot.terms(q, np.zeros(robot.nv)).M, d)
    return float(np.linalg.eigvalsh(S).max())


def needs_sampled_damping(robot: Robot, q: np.ndarray, control_dt: float) -> bool:
    """Whether ``robot``'s viscous friction is fast against ``control_dt`` [s] at ``q`` (see the module)."""
    return fastest_damping_rate(robot, q) * float(control_dt) > SAMPLED_DAMPING_H_LAMBDA


class SampledDampingController(OperationalSpaceController):
    """The operational-space controller whose model's inertia is :func:`effective_mass` over its period ``dt``.

    The same arguments as :class:`OperationalSpaceController`; ``dt`` (the control period, set by ``simulate``)
    enters the model. Without viscous friction its torque equals the plain controller's.
    """

    def model_terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        terms = super().model_terms(q, v)
        d = np.asarray(self.robot.damping, dtype=float)
        if not np.any(d > 0):
            return terms
        return Terms(effective_mass(terms.M, d, float(self.dt)), terms.b, terms.active_idx, terms.passive_idx)
