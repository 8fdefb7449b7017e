r"""Dynamic singularities (paper Sec. II-D): where the passive joints cannot produce the commanded acceleration.

The control law solves :math:`[J_x; M_p]\ddot q = \dots` (see
:mod:`underactuated_os.controllers.operational_space`). With :math:`J_x` of full row rank, let the columns of
:math:`N` (n x m) be an orthonormal basis of its null space, the joint motions that leave the active components
still. Because :math:`J_x H_p = 0`, :math:`H_p = N T` with T invertible, so

.. math::

    M_p H_p = (M_p N)\,T, \qquad \det(M_p H_p) = 0 \iff \det(M_p N) = 0.

The **coupling measure** is :math:`\mu = \sigma_{\min}(\hat M_p N)`, where :math:`\hat M_p` has each passive row
of M scaled to unit norm: free of units, in [0, 1], and zero exactly at the dynamic singularities. For one passive
joint it is :math:`|\cos|` of the angle between the passive row of M and the null motion of the active components.
It is 0 as well where :math:`J_x` loses rank (a kinematic singularity of the active components); the kinematic
measure, the smallest singular value of the row-normalized :math:`J_x`, tells that case apart.
"""

from __future__ import annotations

import math

import numpy as np

from . import posture_batch
from .exceptions import KinematicSingularityError
from .sizes import SizeLimits, grid_estimate, resolve_limits

__all__ = [
    "batched_measures",
    "coupling_measure",
    "damped_pinv",
    "dynamic_singularity",
    "kinematic_conditioning",
    "scaled_jacobian",
    "singularity_map",
    "singularity_measures",
    "typical_row_scale",
]


def singularity_measures(J_x: np.ndarray, M_p: np.ndarray, row_scale: np.ndarray | None = None) -> tuple[float, float]:
    r"""(kinematic, dynamic) measures of the active components at one configuration.

    The kinematic measure is the smallest singular value of :math:`J_x` with each row divided by ``row_scale``
    (the row's typical norm over the workspace, see :func:`typical_row_scale`; by default its own norm): 0 where
    the active components cannot all be moved, small where one of them barely can. The dynamic one is the coupling
    measure :math:`\sigma_{\min}(\hat M_p N)` in [0, 1] (0 at a dynamic singularity, and 0 wherever
    :math:`J_x` loses rank).

    Args:
        J_x: Jacobian rows of the active components, shape (r, n).
        M_p: passive rows of the inertia matrix, shape (n - r, n).
        row_scale: typical norm of each row of J_x, shape (r,).
    """
    r = J_x.shape[0]
    m = M_p.shape[0]
    row = np.sqrt(np.einsum("ij,ij->i", J_x, J_x))
    if r == 0:
        kinematic = 1.0
    elif row.min() <= 1e-15 * max(row.max(), 1e-300):
        return 0.0, 0.0
    Jn = J_x / row[:, None]
    if m == 1 and r:
        # One passive joint: with G = Jn Jn^T, det[Jn; m]^2 = det(G) |P_null m|^2 for a unit row m, so the
        # coupling measure is |det[Jn; m]| / sqrt(det G), and the kinematic one sqrt(lambda_min(G)) (no SVD).
        G = Jn @ Jn.T
        lam = float(np.linalg.eigvalsh(G)[0]) if r > 1 else float(G[0, 0])
        if lam <= 1e-24:
            return max(lam, 0.0) ** 0.5, 0.0
        kinematic = lam**0.5
        if row_scale is not None:
            Js = J_x / row_scale[:, None]
            G2 = Js @ Js.T
            kinematic = max(float(np.linalg.eigvalsh(G2)[0]) if r > 1 else float(G2[0, 0]), 0.0) ** 0.5
        mp = M_p / np.sqrt(M_p[0] @ M_p[0])
        det_G = float(np.linalg.det(G)) if r > 1 else float(G[0, 0])
        if det_G <= 1e-300:  # rank lost to round-off
            return kinematic, 0.0
        return kinematic, abs(float(np.linalg.det(np.vstack((Jn, mp))))) / det_G**0.5
    _, s, Vt = np.linalg.svd(Jn) if r else (None, np.ones(0), np.eye(J_x.shape[1]))
    if r:
        kinematic = float(s[-1])
        if kinematic <= 1e-12:
            return kinematic, 0.0
        if row_scale is not None:
            kinematic = float(np.linalg.svd(J_x / row_scale[:, None], compute_uv=False)[-1])
    N = Vt[r:].T
    norms = np.sqrt(np.einsum("ij,ij->i", M_p, M_p))
    C = (M_p / norms[:, None]) @ N
    if C.shape[0] == 1:
        return kinematic, float(np.sqrt(C @ C.T)[0, 0])
    return kinematic, float(np.linalg.svd(C, compute_uv=False)[-1])


def typical_row_scale(coords, rows, samples: int = 32, seed: int = 0) -> np.ndarray | None:
    """The largest norm of each Jacobian row over ``samples`` seeded random configurations (revolute joints in
    [-pi, pi], prismatic ones within their limits or +-0.5 m), or None when no sample could be evaluated.

    Dividing a row by it keeps the kinematic measure free of units while still telling a component that barely
    moves from one that moves well.
    """
    robot = coords.robot
    rng = np.random.default_rng(seed)
    lo = np.full(robot.nv, -np.pi)
    hi = np.full(robot.nv, np.pi)
    for _, _, iv, lower, upper in robot.prismatic_limits():
        lo[iv] = lower if np.isfinite(lower) else -0.5
        hi[iv] = upper if np.isfinite(upper) else 0.5
    best = np.zeros(len(rows))
    zero = np.zeros(robot.nv)
    from .exceptions import PathError

    for _ in range(samples):
        q = robot.configuration(rng.uniform(lo, hi))
        try:
            J = coords.evaluate(q, zero).jacobian[rows]
        except (PathError, KinematicSingularityError):
            continue
        best = np.maximum(best, np.linalg.norm(J, axis=1))
    coords.reset_hint()
    return best if np.all(best > 0) else None


def coupling_measure(J_x: np.ndarray, M_p: np.ndarray) -> float:
    r"""The dynamic-singularity measure :math:`\sigma_{\min}(\hat M_p N)` in [0, 1].

    See :func:`singularity_measures`.
    """
    return singularity_measures(J_x, M_p)[1]


# ----------------------------------------------------------------------------- dynamic singularity of a robot
def dynamic_singularity(robot, coords, active, q) -> float:
    r"""The coupling measure of ``active`` components of ``coords`` at configuration ``q`` (0 where
    :math:`\det(M_p H_p) = 0`, see :func:`singularity_measures`).
    """
    rows = coords.index(active)
    if len(rows) != robot.n_active:
        from .exceptions import CoordinateError

        raise CoordinateError(f"{len(rows)} active components for {robot.n_active} motors")
    zero = np.zeros(robot.nv)
    J_x = coords.evaluate(q, zero).jacobian[rows]
    return singularity_measures(J_x, robot.terms(q, zero).M_p)[1]


def _batched_measures(J_x: np.ndarray, M_p: np.ndarray, signed: bool = False) -> np.ndarray:
    """Coupling measures of stacks J_x (K, r, n) and M_p (K, m, n), shape (K,); ``signed``: times sign det A."""
    row = np.linalg.norm(J_x, axis=2)
    bad = row.min(axis=1) <= 1e-15 * np.maximum(row.max(axis=1), 1e-300)
    Jn = J_x / np.where(row > 0, row, 1.0)[:, :, None]
    Mn = M_p / np.linalg.norm(M_p, axis=2)[:, :, None]
    if M_p.shape[1] == 1:
        # one passive joint: |det[Jn; m]| / sqrt(det(Jn Jn^T)) (see singularity_measures), no SVD
        A = np.concatenate((Jn, Mn), axis=1)
        det_a = np.linalg.det(A)
        det_g = np.linalg.det(Jn @ np.swapaxes(Jn, 1, 2))
        ok = ~bad & (det_g > 1e-24)
        out = np.zeros(len(A))
        out[ok] = np.abs(det_a[ok]) / np.sqrt(det_g[ok])
        return out * np.sign(det_a) if signed else out
    _, s, Vt = np.linalg.svd(Jn)
    r = J_x.shape[1]
    bad |= s[:, -1] <= 1e-12
    N = Vt[:, r:, :]  # (K, m, n): rows span the null space
    C = Mn @ np.swapaxes(N, 1, 2)  # (K, m, m)
    if C.shape[1] == 1:
        out = np.abs(C[:, 0, 0])
    else:
        out = np.linalg.svd(C, compute_uv=False)[:, -1]
    out[bad] = 0.0
    if signed:
        out = out * np.sign(np.linalg.det(np.concatenate((Jn, Mn), axis=1)))
    return out


def batched_measures(J_x: np.ndarray, M_p: np.ndarray, row_scale: np.ndarray | None = None, *,
                     signed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    r"""(kinematic, dynamic) measures of :func:`singularity_measures` at K configurations at once.

    Args:
        J_x: Jacobian rows of the active components, shape (K, r, n).
        M_p: passive rows of the inertia matrix, shape (K, n - r, n).
        row_scale: typical norm of each row of J_x, shape (r,) (default: each row's own norm).
        signed: multiply the dynamic measure by the sign of :math:`\det[J_x; M_p]`, so that a path of
            configurations crosses a dynamic singularity where it changes sign (as :func:`singularity_map`).

    Returns:
        (kinematic (K,), dynamic (K,)): the same numbers as :func:`singularity_measures` point by point (to
        round-off), both 0 where a row of J_x vanishes.
    """
    J_x = np.asarray(J_x, dtype=float)
    M_p = np.asarray(M_p, dtype=float)
    dynamic = _batched_measures(J_x, M_p, signed)
    row = np.linalg.norm(J_x, axis=2)
    if row_scale is None:
        scaled = J_x / np.where(row > 0, row, 1.0)[:, :, None]
    else:
        scaled = J_x / np.asarray(row_scale, dtype=float)[None, :, None]
    kinematic = np.linalg.svd(scaled, compute_uv=False)[:, -1]
    dead = row.min(axis=1) <= 1e-15 * np.maximum(row.max(axis=1), 1e-300)
    kinematic[dead] = 0.0
    dynamic[dead] = 0.0
    return kinematic, dynamic


def singularity_map(robot, coords, active, grid, q_fixed=None, signed: bool = False,
                    limits: SizeLimits | None = None) -> np.ndarray:
    r"""The coupling measure over a grid of joint positions, batched.

    Args:
        robot: the robot.
        coords: operational coordinates.
        active: the active components.
        grid: ``{joint name: 1-D array of positions [rad or m]}``; the map has one axis per entry, in order.
        q_fixed: positions of the joints not in ``grid`` (one per joint, nv; default zero).
        signed: multiply by the sign of :math:`\det[J_x; M_p]`, so the singular set is where the map changes sign
            (contour it at 0).
        limits: the most memory and time the map may need (:class:`~underactuated_os.sizes.SizeLimits`; default
            2 GB and a day), checked on the grid's size before anything is evaluated.

    Returns:
        Measures, shape ``tuple(len(values) for values in grid.values())``.

    Raises:
        ResourceLimitError: the grid would need more memory or time than ``limits`` allow.

    Where the first joint is revolute, is swept by the grid and the coordinates are :class:`Cartesian` or
    :class:`Polar`, the map uses that M does not depend on the first joint's angle and that the world-frame
    Jacobian of a point rotates with it (:math:`J(q_1, \bar q) = R_a(q_1) J(0, \bar q)`), so it evaluates the
    dynamics once per value of the other joints; otherwise it evaluates every grid point, in one batched pass
    (:mod:`underactuated_os.posture_batch`: kinematics, Jacobians and CRBA vectorized over the points) on arms of
    one-degree-of-freedom joints, point by point on others.
    """
    from .coordinates.cartesian import Cartesian
    from .coordinates.polar import Polar

    names = list(grid)
    values = [np.asarray(grid[n], dtype=float).reshape(-1) for n in names]
    idx = [robot.joint_index(n) for n in names]
    rows = coords.index(active)
    base = np.zeros(robot.nv) if q_fixed is None else np.asarray(q_fixed, dtype=float).reshape(robot.nv)
    shape = tuple(len(v) for v in values)
    first = robot.model.joints[1]
    fast = (
        idx and idx[0] == first.idx_v and first.shortname().startswith(("JointModelR", "JointModelRevolute"))
        and isinstance(coords, Cartesian | Polar)
    )
    points = math.prod(shape)
    evaluations = points if not fast else math.prod(shape[1:])
    resolve_limits(limits).check(
        "grid (its shape)", shape,
        grid_estimate(points, robot.nv, len(rows), robot.n_passive, evaluations=evaluations),
        override="pass limits=SizeLimits(max_memory_gb=..., max_seconds=...) or limits=UNLIMITED "
                 "(from underactuated_os.sizes) to singularity_map")
    zero = np.zeros(robot.nv)
    if not fast:
        A = np.broadcast_to(base, (points, robot.nv)).copy()
        A[:, idx] = np.array(np.meshgrid(*values, indexing="ij")).reshape(len(values), -1).T
        if posture_batch.supports(robot):  # one batched pass: kinematics, Jacobians, CRBA on all points at once
            batch = posture_batch.PostureBatch(robot, A)
            J_x = posture_batch.stacked_jacobians(coords, batch, A)[:, rows, :]
            M_p = batch.mass_matrix(robot.passive_idx)
            return _batched_measures(J_x, M_p, signed).reshape(shape)
        out = np.empty(points)
        for k, a in enumerate(A):
            q = robot.configuration(a)
            try:
                J_x = coords.evaluate(q, zero).jacobian[rows]
            except KinematicSingularityError:  # coordinates undefined there (polar on the axis)
                out[k] = 0.0
                continue
            out[k] = _batched_measures(J_x[None], robot.terms(q, zero).M_p[None], signed)[0]
        return out.reshape(shape)

    # one dynamics evaluation per combination of the other swept joints, at q1 = 0
    rest_vals = values[1:]
    rest = np.array(np.meshgrid(*rest_vals, indexing="ij")).reshape(len(rest_vals), -1).T if rest_vals else (
        np.zeros((1, 0)))
    K2 = rest.shape[0]
    # Cartesian rows are a subset of x, y, z of the frame's linear velocity: rotating them needs all three rows
    evaluated = coords if isinstance(coords, Polar) else Cartesian(robot, frame=coords.frame, axes="xyz")
    Jp = np.empty((K2, evaluated.size, robot.nv))
    Mp = np.empty((K2, robot.n_passive, robot.nv))
    for k in range(K2):
        a = base.copy()
        a[idx[0]] = 0.0
        a[idx[1:]] = rest[k]
        q = robot.configuration(a)
        try:
            Jp[k] = evaluated.evaluate(q, zero).jacobian
        except KinematicSingularityError:  # coordinates undefined there: a zero row gives measure 0
            Jp[k] = 0.0
        Mp[k] = robot.terms(q, zero).M_p
    q1 = values[0]
    if isinstance(coords, Polar):
        # r, phi (and h) velocities do not depend on the first joint's angle
        J = np.broadcast_to(Jp[None, :, rows, :], (len(q1), K2, len(rows), robot.nv))
    else:
        R = _rotations(robot.first_joint_axis()[0], q1)  # (K1, 3, 3)
        J = np.einsum("aij,bjn->abin", R, Jp)[:, :, coords.axis_indices[rows], :]
    Mb = np.broadcast_to(Mp[None], (len(q1), K2, robot.n_passive, robot.nv))
    m = _batched_measures(J.reshape(-1, len(rows), robot.nv), Mb.reshape(-1, robot.n_passive, robot.nv), signed)
    return m.reshape(shape)


def _rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices about a unit axis, shape (K, 3, 3) (Rodrigues)."""
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3)[None] + s * K[None] + (1 - c) * (K @ K)[None]


# ----------------------------------------------------------------------------- kinematic singularity
def scaled_jacobian(robot, q, frame: str | None = None, reach: float | None = None) -> np.ndarray:
    r"""The frame Jacobian with its translational rows divided by the arm's reach (Spangelo et al.).

    :math:`J_s = \operatorname{diag}(I_3 / L, I_3)\,J`, with J world-aligned (rows [linear; angular]) and L the
    reach [m] (:meth:`~underactuated_os.model.robot.Robot.reach` by default). Scaled so, the largest singular value
    stays in a narrow band (measured: see the tests), so :math:`1/\sigma_{\min}` estimates the condition number.

    Returns:
        shape (6, nv), unit-free.
    """
    L = robot.reach() if reach is None else float(reach)
    J = np.array(robot.frame_jacobian(q, frame))
    J[:3] /= L
    return J


def kinematic_conditioning(J: np.ndarray) -> tuple[float, float]:
    """(largest, smallest) singular value of a (scaled) Jacobian."""
    s = np.linalg.svd(J, compute_uv=False)
    return float(s[0]), float(s[-1])


def damped_pinv(J: np.ndarray, epsilon: float = 0.05, lambda_max: float = 0.05) -> np.ndarray:
    r"""Damped-least-squares inverse whose damping rises as the smallest singular value falls.

    Maciejewski-Klein style: with :math:`\sigma_{\min}` the smallest singular value of J,

    .. math::

        \lambda^2 = \begin{cases} 0 & \sigma_{\min} \ge \epsilon \\
                    (1 - (\sigma_{\min}/\epsilon)^2)\,\lambda_{\max}^2 & \text{otherwise} \end{cases},
        \qquad J^\# = \sum_i \frac{\sigma_i}{\sigma_i^2 + \lambda^2} v_i u_i^T.

    Far from singularities it is the exact (pseudo-)inverse; near them its norm stays bounded by
    :math:`1/(2\lambda)`. Use it on a scaled Jacobian so that :math:`\epsilon` is unit-free.

    Args:
        J: shape (k, n).
        epsilon: size of the singular region, in units of J's singular values.
        lambda_max: damping at the singularity.

    Returns:
        shape (n, k).
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    smin = s[-1] if s.size else 0.0
    lam2 = 0.0 if smin >= epsilon else (1.0 - (smin / epsilon) ** 2) * lambda_max**2
    return (Vt.T * (s / (s**2 + lam2 + 1e-300))) @ U.T
