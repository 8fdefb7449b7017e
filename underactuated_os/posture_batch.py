r"""Kinematics, Jacobians and the joint-space inertia at many configurations at once, vectorized in numpy.

The recursive algorithms loop over joints, each step on all K configurations together (arrays of shape (K, 3) and
(K, 3, 3)), so a 200 x 200 map of a 6-DOF arm takes a few dozen numpy calls per joint instead of 40 000 Pinocchio
passes. Conventions are Pinocchio's: joint i's frame in its parent's is its placement times its motion (a rotation
about, or a translation along, its unit axis); a body's inertia ``(m, h = m c, I_o)`` at its frame's origin.

- :class:`PostureBatch`: world placements of every joint frame and world joint axes; :meth:`~PostureBatch.
  point_jacobian` (position and world-axes Jacobian of a frame's origin), :meth:`~PostureBatch.mass_matrix` (M
  with armature, by composite rigid bodies in world axes: :math:`M_{ij} = S_j^T I^c_i S_i` with
  :math:`S = (p \times a, a)` for a revolute joint and :math:`(a, 0)` for a prismatic one).
- :func:`stacked_jacobians`: the Jacobian of operational coordinates at every configuration: Cartesian, polar and
  joint coordinates (and stacks of them) batched, any other part evaluated point by point.

Scope: joints with one degree of freedom (revolute, including unbounded, and prismatic, axis-aligned or not); see
:func:`supports`. The results equal Pinocchio's (``pin.crba``, frame Jacobians) to round-off; the tests check it.
"""

from __future__ import annotations

import numpy as np

from .exceptions import KinematicSingularityError

__all__ = ["PostureBatch", "stacked_jacobians", "supports"]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def _joint(jm) -> tuple[bool, np.ndarray] | None:
    """(prismatic?, unit axis) of a one-degree-of-freedom joint model, None for any other joint."""
    short = jm.shortname()
    for prefix, prismatic in (("JointModelRUB", False), ("JointModelR", False), ("JointModelP", True)):
        if short.startswith(prefix) and short[len(prefix):] in _AXIS:
            a = np.zeros(3)
            a[_AXIS[short[len(prefix):]]] = 1.0
            return prismatic, a
    if short in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned",
                 "JointModelPrismaticUnaligned"):
        return short == "JointModelPrismaticUnaligned", np.array(jm.extract().axis, dtype=float).reshape(3)
    return None


def supports(robot) -> bool:
    """Whether every joint of the robot has one degree of freedom of a kind :class:`PostureBatch` handles."""
    m = robot.model
    return all(m.joints[i].nv == 1 and m.joints[i].idx_v == i - 1 and _joint(m.joints[i]) is not None
               for i in range(1, m.njoints))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (..., 3) arrays."""
    return np.stack((a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]), axis=-1)


def _times(R: np.ndarray, B: np.ndarray) -> np.ndarray:
    """R_k B for K matrices R (K, 3, 3) and one B (3, 3), shape (K, 3, 3) (einsum: no threaded BLAS call, which
    costs more than the product on a loaded machine).
    """
    return np.einsum("kil,lj->kij", R, B)


def _apply(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """R_k x for K matrices R (K, 3, 3) and one vector x (3,), shape (K, 3)."""
    return np.einsum("kij,j->ki", R, x)


def _rotate(A: np.ndarray, a: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """A_k R(a, q_k) for K matrices A (K, 3, 3): about a coordinate axis only two columns change; about any other
    axis A R = A + sin q (A K) + (1 - cos q) (A K^2), K the axis' cross-product matrix (Rodrigues).
    """
    s, c = np.sin(angles), np.cos(angles)
    axis = np.flatnonzero(a)
    if len(axis) == 1 and a[axis[0]] == 1.0:
        i, j = [(1, 2), (2, 0), (0, 1)][int(axis[0])]  # R e_i = c e_i + s e_j, R e_j = -s e_i + c e_j
        out = A.copy()
        out[:, :, i] = c[:, None] * A[:, :, i] + s[:, None] * A[:, :, j]
        out[:, :, j] = c[:, None] * A[:, :, j] - s[:, None] * A[:, :, i]
        return out
    Kx = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return A + s[:, None, None] * _times(A, Kx) + (1.0 - c)[:, None, None] * _times(A, Kx @ Kx)


class PostureBatch:
    """A robot's kinematics at K configurations: world placements of every joint frame, world joint axes.

    Args:
        robot: the robot (:func:`supports` must hold).
        angles: one coordinate per joint at every configuration, shape (K, nv) [rad or m].

    Attributes:
        oR: world rotation of every joint frame, shape (nv, K, 3, 3); op: its origin [m], shape (nv, K, 3).
        axes: world joint axes, shape (nv, K, 3); prismatic: per joint, bool (nv,).
    """

    def __init__(self, robot, angles: np.ndarray):
        if not supports(robot):
            raise ValueError(f"{robot.name}: PostureBatch handles one-degree-of-freedom joints only")
        self.robot = robot
        m = robot.model
        Q = np.atleast_2d(np.asarray(angles, dtype=float))
        self.K = len(Q)
        n = robot.nv
        self.parents = [int(m.parents[i]) - 1 for i in range(1, m.njoints)]
        self.prismatic = np.zeros(n, dtype=bool)
        self.oR = np.empty((n, self.K, 3, 3))
        self.op = np.empty((n, self.K, 3))
        self.axes = np.empty((n, self.K, 3))
        for i in range(n):
            prismatic, a = _joint(m.joints[i + 1])
            self.prismatic[i] = prismatic
            X = m.jointPlacements[i + 1]
            R0, p0 = np.asarray(X.rotation), np.asarray(X.translation)
            lam = self.parents[i]
            # A = oR_parent R0 (the parent's rotation then the placement's), one (3K x 3) x (3 x 3) product
            if lam < 0:
                A = np.broadcast_to(R0, (self.K, 3, 3))
            else:
                A = self.oR[lam] if np.array_equal(R0, np.eye(3)) else _times(self.oR[lam], R0)
            origin = np.broadcast_to(p0, (self.K, 3)) if lam < 0 else self.op[lam] + _apply(self.oR[lam], p0)
            if prismatic:
                self.oR[i] = A
                self.op[i] = origin + Q[:, i, None] * _apply(A, a)
            else:
                self.oR[i] = _rotate(A, a, Q[:, i])
                self.op[i] = origin
            self.axes[i] = _apply(self.oR[i], a)

    def ancestors(self, i: int) -> list[int]:
        """Joint i and its ancestors (velocity indices), from i towards the base; [] for the base (-1)."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.parents[i]
        return out

    def point_jacobian(self, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
        """(position (K, 3) [m], Jacobian (K, 3, nv) in world axes) of a frame's origin."""
        f = self.robot.model.frames[frame_id]
        t = np.asarray(f.placement.translation, dtype=float)
        body = int(f.parentJoint) - 1
        J = np.zeros((self.K, 3, self.robot.nv))
        if body < 0:
            return np.broadcast_to(t, (self.K, 3)).copy(), J
        pos = self.op[body] + self.oR[body] @ t
        for i in self.ancestors(body):
            J[:, :, i] = self.axes[i] if self.prismatic[i] else _cross(self.axes[i], pos - self.op[i])
        return pos, J

    def mass_matrix(self, rows=None) -> np.ndarray:
        """The joint-space inertia with armature at every configuration, shape (K, nv, nv) [kg m^2 or kg]; with
        ``rows`` (velocity indices), only those rows (K, len(rows), nv): composite inertias are then formed only
        for the joints of those rows and their descendants (a passive wrist's row needs one body's inertia).
        """
        m, n, K = self.robot.model, self.robot.nv, self.K
        rows = list(range(n)) if rows is None else [int(i) for i in rows]
        need = np.zeros(n, dtype=bool)  # joints whose F_i = I^c_i S_i enters the rows: the rows and their subtrees
        for i in range(n):
            need[i] = any(j in rows for j in self.ancestors(i))
        sl = np.empty((n, K, 3))
        sa = np.zeros((n, K, 3))
        for i in range(n):
            if self.prismatic[i]:
                sl[i] = self.axes[i]
            else:
                sl[i] = _cross(self.op[i], self.axes[i])
                sa[i] = self.axes[i]
        cm, ch, cI = {}, {}, {}
        for i in np.flatnonzero(need):
            inertia = m.inertias[int(i) + 1]
            c = np.asarray(inertia.lever, dtype=float)
            mass = float(inertia.mass)
            cx = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
            Io = np.asarray(inertia.inertia, dtype=float) - mass * cx @ cx
            R, p = self.oR[i], self.op[i]
            hr = _apply(R, mass * c)
            I_w = _times(R, Io) @ np.swapaxes(R, 1, 2)
            d = 2.0 * np.einsum("ki,ki->k", hr, p) + mass * np.einsum("ki,ki->k", p, p)
            outer = hr[:, :, None] * p[:, None, :]
            I_w -= outer + np.swapaxes(outer, 1, 2) + mass * p[:, :, None] * p[:, None, :]
            I_w += d[:, None, None] * np.eye(3)[None]
            cm[i], ch[i], cI[i] = mass, hr + mass * p, I_w
        out = np.zeros((len(rows), n, K))  # (row, column, configuration): contiguous writes, one transpose
        where = {j: k for k, j in enumerate(rows)}
        armature = np.asarray(m.armature, dtype=float)
        for i in range(n - 1, -1, -1):
            if not need[i]:
                continue
            fl = cm[i] * sl[i] - _cross(ch[i], sa[i])
            fa = np.einsum("kij,kj->ki", cI[i], sa[i]) + _cross(ch[i], sl[i])
            for j in self.ancestors(i):
                value = np.einsum("ki,ki->k", sl[j], fl) + np.einsum("ki,ki->k", sa[j], fa)
                if j == i:
                    value += armature[i]
                if i in where:
                    out[where[i], j] = value
                if j in where:
                    out[where[j], i] = value
            lam = self.parents[i]
            if lam >= 0 and need[lam]:
                cm[lam] += cm[i]
                ch[lam] = ch[lam] + ch[i]
                cI[lam] = cI[lam] + cI[i]
        return np.ascontiguousarray(out.transpose(2, 0, 1))


def _part_jacobian(part, batch: PostureBatch, angles: np.ndarray) -> np.ndarray:
    """Jacobian (K, size, nv) of one coordinate part (not a stack) at the batch's configurations."""
    from .coordinates import Cartesian, JointCoordinates, Polar

    robot, K = batch.robot, batch.K
    if isinstance(part, JointCoordinates):
        J = np.zeros((K, part.size, robot.nv))
        J[:, np.arange(part.size), part.v_indices] = 1.0
        return J
    if isinstance(part, Cartesian):
        return batch.point_jacobian(part.frame_id)[1][:, part.axis_indices, :]
    if isinstance(part, Polar):
        pos, Jp = batch.point_jacobian(part.frame_id)
        a, o = robot.first_joint_axis()
        d = pos - o
        d_perp = d - (d @ a)[:, None] * a
        r = np.linalg.norm(d_perp, axis=1)
        ok = r >= 1e-12  # on the first joint's axis polar coordinates are undefined: rows of zeros there
        u = d_perp / np.where(ok, r, 1.0)[:, None]
        t = _cross(np.broadcast_to(a, u.shape), u)
        rows = [np.einsum("ki,kin->kn", u, Jp), np.einsum("ki,kin->kn", t, Jp) / np.where(ok, r, 1.0)[:, None]]
        if part.with_axial:
            rows.append(np.einsum("i,kin->kn", a, Jp))
        J = np.stack(rows, axis=1)
        J[~ok] = 0.0
        return J
    J = np.zeros((K, part.size, robot.nv))  # any other coordinates: one kinematics pass per configuration
    zero = np.zeros(robot.nv)
    for k in range(K):
        q = robot.configuration(angles[k])
        try:
            J[k] = part.read(robot.update_kinematics(q, zero), q, zero)[1]
        except KinematicSingularityError:
            pass
    return J


def stacked_jacobians(coords, batch: PostureBatch, angles: np.ndarray) -> np.ndarray:
    """The Jacobian of ``coords`` at the batch's configurations ``angles`` (K, nv), shape (K, size, nv).

    Cartesian, polar and joint coordinates (and stacks of them) are batched; other parts are read point by point.
    Where a part is undefined (polar coordinates on the first joint's axis) its rows are zero.
    """
    from .coordinates import Stack

    angles = np.atleast_2d(np.asarray(angles, dtype=float))
    if isinstance(coords, Stack):
        return np.concatenate([stacked_jacobians(p, batch, angles) for p in coords.parts], axis=1)
    return _part_jacobian(coords, batch, angles)
