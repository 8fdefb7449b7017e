r"""Inverse kinematics on chosen joints, and launch plans: accelerating with the passive brakes on (Sec. II-C).

With the brakes engaged the arm has only its r active joints, so initial conditions are set by inverse
kinematics on those joints: the active components' position :math:`x_0` and velocity :math:`\dot x_0` at release
determine the active joints' angles and rates (:math:`\dot q_a = J_{x,a}^{-1}\dot x_0`, :math:`\dot q_p = 0`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .checks import check_number
from .coordinates.base import OperationalCoordinates
from .exceptions import CoordinateError, KinematicSingularityError
from .singularity import damped_pinv

__all__ = ["Launch", "inverse_kinematics", "launch_from_release", "plan_launch"]


def inverse_kinematics(
    coords: OperationalCoordinates,
    target: Sequence[float],
    q_guess: np.ndarray,
    *,
    components: Sequence[str] | None = None,
    joints: Sequence[str] | None = None,
    tol: float = 1e-12,
    max_iter: int = 200,
    damping: float = 1e-3,
) -> np.ndarray:
    """Solve ``coords.value(q)[components] = target`` by damped Newton steps on the chosen joints only.

    Args:
        coords: operational coordinates.
        target: desired values of the components, shape (len(components),).
        q_guess: initial configuration (it picks the solution branch, e.g. elbow up or down), shape (nq,).
        components: which components to match (default: all).
        joints: which joints may move (default: all; pass ``robot.active_joints`` for "brakes on").
        tol: tolerance on the residual's max norm [m or rad].
        max_iter: iteration limit.
        damping: size of the singular region and damping of the damped-least-squares step
            (:func:`~underactuated_os.singularity.damped_pinv`, on the Jacobian scaled to unit norm).

    Returns:
        The configuration, shape (nq,).

    Raises:
        KinematicSingularityError: no convergence (the target is out of reach for these joints, or singular).
        CoordinateError: ``q_guess`` puts a prismatic joint outside its limits (the solution stays within them).
    """
    robot = coords.robot
    rows = coords.index(components) if components is not None else np.arange(coords.size)
    cols = (np.array([robot.joint_index(j) for j in joints], dtype=int) if joints is not None
            else np.arange(robot.nv))
    target = np.asarray(target, dtype=float).reshape(-1)
    if target.shape != (len(rows),):
        raise CoordinateError(f"target must have shape ({len(rows)},), got {target.shape}")
    q = robot.check_q(np.array(q_guess, dtype=float))
    zero = np.zeros(robot.nv)
    # prismatic joints stay within their finite limits (projected steps); revolute limits are not imposed
    bounded = [s for s in robot.prismatic_limits() if np.isfinite(s[3]) and np.isfinite(s[4])]
    slides = [s[1] for s in bounded]
    lo, hi = np.array([s[3] for s in bounded]), np.array([s[4] for s in bounded])
    if slides and (np.any(q[slides] < lo) or np.any(q[slides] > hi)):
        raise CoordinateError(f"q_guess puts prismatic joints outside their limits: {q[slides]} not in "
                              f"[{lo}, {hi}] [m]")
    for _ in range(max_iter):
        s = coords.evaluate(q, zero)
        desired = s.value.copy()
        desired[rows] = target
        e = coords.error(desired, s.value)[rows]  # wraps angles, orientation errors on SO(3)
        if np.max(np.abs(e)) < tol:
            return q
        J = s.jacobian[np.ix_(rows, cols)]
        # damped least squares on J scaled to unit norm: exact far from singularities, bounded near them
        scale = max(float(np.linalg.norm(J, 2)), 1e-300)
        dq_c = damped_pinv(J / scale, epsilon=damping, lambda_max=damping) @ e / scale
        step = np.zeros(robot.nv)
        step[cols] = dq_c
        # limit the step to keep Newton inside its basin
        norm = np.linalg.norm(step)
        if norm > 0.5:
            step *= 0.5 / norm
        q = pin.integrate(robot.model, q, step)
        if slides:
            q[slides] = np.clip(q[slides], lo, hi)
    at_limit = [s[0] for s in bounded if q[s[1]] in (s[3], s[4])]
    raise KinematicSingularityError(
        f"inverse kinematics did not converge to "
        f"{ {coords.names[i]: round(float(x), 6) for i, x in zip(rows, target, strict=True)} } "
        f"moving joints {[robot.joint_names[c] for c in cols]} (residual {np.max(np.abs(e)):.3e}): the target may "
        "be out of reach of these joints, or the arm singular there"
        + (f"; prismatic joints {at_limit} ended at their limits" if at_limit else "")
    )


@dataclass(frozen=True)
class Launch:
    r"""A braked acceleration phase: from rest at ``q_start`` the active joints accelerate, with an acceleration
    that varies linearly in time from ``a_start`` to ``a_release``, and reach ``q_release`` with velocity
    ``v_release`` at ``t_release``; the passive joints stay locked.

    Call it with a time to get the active joints' reference (q_a, qd_a, qdd_a), each shape (r,); after
    ``t_release`` it continues at constant velocity (for a brake that releases late).
    """

    q_start: np.ndarray
    """Configuration at rest at t = 0, shape (nq,)."""
    q_release: np.ndarray
    """Configuration at release, shape (nq,)."""
    v_release: np.ndarray
    """Joint velocities at release (zero on the passive joints), shape (nv,)."""
    t_release: float
    """Release time [s]."""
    active_idx: np.ndarray
    """Indices of the active joints into v."""
    a_release: np.ndarray | None = None
    """Active joints' acceleration at release, shape (r,) (None: constant acceleration)."""

    @property
    def a_start(self) -> np.ndarray:
        """Active joints' acceleration at t = 0 [rad/s^2], shape (r,)."""
        qd, T = self.v_release[self.active_idx], self.t_release
        return qd / T if self.a_release is None else 2 * qd / T - self.a_release

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ia = self.active_idx
        qd, T = self.v_release[ia], self.t_release
        a0 = self.a_start
        a1 = qd / T if self.a_release is None else self.a_release
        q0 = self.q_start[ia]
        if t <= 0:
            return q0.copy(), np.zeros_like(qd), a0.copy()
        if t <= T:
            j = (a1 - a0) / T  # constant jerk
            return q0 + a0 * t**2 / 2 + j * t**3 / 6, a0 * t + j * t**2 / 2, a0 + j * t
        return self.q_release[ia] + qd * (t - T), qd.copy(), np.zeros_like(qd)


def launch_from_release(q_release: np.ndarray, v_release: np.ndarray, active_idx: np.ndarray, duration: float,
                        a_release: np.ndarray | None = None) -> Launch:
    """The launch from rest that ends at (q_release, v_release) with acceleration ``a_release`` (linear in time)."""
    if len(q_release) != len(v_release):
        raise CoordinateError("launch plans need revolute/prismatic joints (nq == nv); continuous joints are not "
                              "supported")
    qd = v_release[active_idx]
    a1 = qd / duration if a_release is None else np.asarray(a_release, dtype=float)
    a0 = 2 * qd / duration - a1
    q_start = np.array(q_release, dtype=float)
    q_start[active_idx] -= (a0 / 2 + (a1 - a0) / 6) * duration**2
    return Launch(q_start, np.array(q_release, dtype=float), np.array(v_release, dtype=float), float(duration),
                  np.array(active_idx), None if a_release is None else a1)


def plan_launch(
    coords: OperationalCoordinates,
    active: Sequence[str],
    q_release: np.ndarray,
    xd_release: Sequence[float],
    duration: float,
) -> Launch:
    r"""Plan the braked acceleration that puts the arm at ``q_release`` with active-component velocity ``xd_release``.

    Args:
        coords: operational coordinates.
        active: the active components whose velocity is prescribed (r of them).
        q_release: configuration at release (typically from :func:`inverse_kinematics`), shape (nq,).
        xd_release: active components' velocity at release, shape (r,) [m/s or rad/s].
        duration: length of the acceleration phase [s].

    Raises:
        KinematicSingularityError: the active joints cannot produce that velocity with the passive joints locked
            (the r x r block :math:`J_{x,a}` is singular).
    """
    robot = coords.robot
    if robot.nq != robot.nv:
        raise CoordinateError("launch plans need revolute/prismatic joints (nq == nv)")
    check_number("duration", duration, low=0.0, low_open=True, unit="s")
    rows = coords.index(active)
    q_release = robot.check_q(q_release)
    J_full = coords.jacobian(q_release)[rows]
    J = J_full[:, robot.active_idx]
    xd = np.asarray(xd_release, dtype=float).reshape(-1)
    if xd.shape != (len(rows),):
        raise CoordinateError(f"xd_release must have shape ({len(rows)},), got {xd.shape}")
    s = np.linalg.svd(J, compute_uv=False)
    if s[-1] < 1e-9 * max(np.linalg.norm(J_full, 2), 1e-300):
        raise KinematicSingularityError(
            f"with the passive joints locked, the active joints cannot move {list(active)} independently at "
            f"q = {q_release}: choose another release configuration"
        )
    v_rel = np.zeros(robot.nv)
    v_rel[robot.active_idx] = np.linalg.solve(J, xd)
    return launch_from_release(q_release, v_rel, robot.active_idx, duration)
