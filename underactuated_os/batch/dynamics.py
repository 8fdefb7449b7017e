r"""Rigid-body dynamics of N fixed-base serial arms at once: the recursive algorithms looped over the joints and
vectorized over the plants.

The N plants share their kinematics (joint placements, axes, the frame of the tip) and differ in their inertial
parameters (mass, centre of mass, rotational inertia of every body), rotor inertia and viscous friction: the axes a
robustness campaign perturbs. Everything is written in world coordinates at the world origin (Featherstone's
spatial vectors, motion :math:`[\omega; v_O]`, force :math:`[n_O; f]`), so no transform is needed between bodies:

* joint i's motion axis :math:`S_i = [z_i; o_i \times z_i]` (revolute, axis :math:`z_i` through :math:`o_i`) or
  :math:`[0; z_i]` (prismatic);
* velocities :math:`V_i = V_{i-1} + S_i \dot q_i`, accelerations
  :math:`A_i = A_{i-1} + S_i \ddot q_i + V_i \times S_i \dot q_i` from :math:`A_0 = [0; -g]` (gravity);
* RNEA: :math:`F_i = I_i A_i + V_i \times^* I_i V_i`, summed from the tip, :math:`\tau_i = S_i^T F^c_i`;
* CRBA: the composite inertias :math:`I^c_j = \sum_{k \ge j} I_k` (mass, first moment, rotational inertia about
  the origin), :math:`M_{ij} = S_i^T I^c_j S_j` for i <= j, plus the armature on the diagonal.

A body's spatial inertia at the origin acts as :math:`I[\omega; v] = [J\omega + h \times v; m v - h \times \omega]`
with m its mass, :math:`h = m c` its first moment and :math:`J = I_c + m(|c|^2 1 - c c^T)`. The results equal
``pin.crba``, ``pin.nonLinearEffects``, ``pin.aba`` and the frame Jacobians to round-off (tests/test_batch.py).
Arrays put the plant index first: q, v (N, n), M (N, n, n).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import BatchUnsupported
from ..model import Robot

__all__ = ["BatchDynamics", "BatchState", "check_kinematics", "cross", "joint_axes"]

_REVOLUTE = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}
_I1, _I2 = np.array([1, 2, 0]), np.array([2, 0, 1])
_PRISMATIC = {"JointModelPX": (1.0, 0.0, 0.0), "JointModelPY": (0.0, 1.0, 0.0), "JointModelPZ": (0.0, 0.0, 1.0)}


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (cheaper than ``np.cross`` for many short rows)."""
    return a[..., _I1] * b[..., _I2] - a[..., _I2] * b[..., _I1]


def _skew(a) -> np.ndarray:
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def joint_axes(robot: Robot) -> list[tuple[bool, np.ndarray]]:
    """(revolute, unit axis in the joint frame) of every joint; BatchUnsupported for anything but a serial chain of
    one-coordinate revolute or prismatic joints.
    """
    m = robot.model
    out = []
    for i in range(1, m.njoints):
        j = m.joints[i]
        name = j.shortname()
        if m.parents[i] != i - 1:
            raise BatchUnsupported("plant", robot.name, f"a serial chain (joint {m.names[i]!r} hangs from joint "
                                   f"{m.names[m.parents[i]]!r}, not from the one before it)",
                                   "Run a branched arm with simulate(...) per plant.")
        if name in _REVOLUTE or name in _PRISMATIC:
            out.append((name in _REVOLUTE, np.array(_REVOLUTE.get(name) or _PRISMATIC[name])))
        elif name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.array(j.extract().axis, dtype=float).reshape(3)
            out.append((name == "JointModelRevoluteUnaligned", axis / np.linalg.norm(axis)))
        else:
            raise BatchUnsupported("plant", robot.name, f"revolute and prismatic joints only (joint {m.names[i]!r} "
                                   f"is a {name})", "Run it with simulate(...) per plant.")
    return out


def check_kinematics(robots: list[Robot]) -> None:
    """BatchUnsupported unless every robot has the joints and joint placements of ``robots[0]`` (to 1e-14)."""
    m0 = robots[0].model
    kinds = [m0.joints[i].shortname() for i in range(1, m0.njoints)]
    for rob in robots[1:]:
        m = rob.model
        if m is m0:
            continue
        if m.njoints != m0.njoints or any(not m.jointPlacements[i].isApprox(m0.jointPlacements[i], 1e-14)
                                          or m.joints[i].shortname() != kinds[i - 1] for i in range(1, m0.njoints)):
            raise BatchUnsupported("plants", rob.name, f"plants with the kinematics of {robots[0].name} (the batch "
                                   "perturbs inertias, armature and friction, not joint placements)",
                                   "Batch plants made by Robot.perturbed / with_payload of one arm.")


@dataclass
class BatchState:
    """The world-frame kinematics of N arms at (q, v): per joint i (0-based), rotation ``R[i]`` (N, 3, 3), origin
    ``o[i]`` (N, 3), motion axis ``S[i]`` (N, 6), spatial velocity ``V[i]`` (N, 6) and the zero-acceleration spatial
    acceleration ``A[i]`` (N, 6, gravity included as ``A_0 = [0; -g]``).
    """

    R: list
    o: list
    S: list
    V: list
    A: list


class BatchDynamics:
    """The dynamics of N plants with the kinematics of ``robots[0]`` (see the module doc).

    Args:
        robots: the plants (the same joints and joint placements; their inertias, armature and damping may
            differ). One robot stands for any number of identical plants (its parameters broadcast).

    Raises:
        BatchUnsupported: a joint that is not revolute or prismatic with one coordinate, a branched tree, or plants
            whose kinematics differ.
    """

    def __init__(self, robots: list[Robot]):
        ref = robots[0]
        self.robot = ref
        self.joints = joint_axes(ref)
        self.n = ref.nv
        m0 = ref.model
        self.placements = [(np.array(m0.jointPlacements[i].rotation), np.array(m0.jointPlacements[i].translation))
                           for i in range(1, m0.njoints)]
        check_kinematics(robots)
        self.K = [_skew(axis) for _, axis in self.joints]
        self.K2 = [k @ k for k in self.K]
        n = self.n
        mass = np.empty((len(robots), n))
        com = np.empty((len(robots), n, 3))
        inertia = np.empty((len(robots), n, 3, 3))
        for p, rob in enumerate(robots):
            for i in range(n):
                Y = rob.model.inertias[i + 1]
                mass[p, i] = Y.mass
                com[p, i] = Y.lever
                inertia[p, i] = Y.inertia
        self.mass, self.com, self.inertia = mass, com, inertia
        self.armature = np.array([np.asarray(r.model.armature, dtype=float) for r in robots])
        self.damping = np.array([np.asarray(r.damping, dtype=float) for r in robots])
        g = np.asarray(m0.gravity.linear, dtype=float)
        self.gravity = g
        self.A0 = np.concatenate((np.zeros(3), -g))

    # ------------------------------------------------------------------------------------------- kinematics
    def kinematics(self, q: np.ndarray, v: np.ndarray) -> BatchState:
        """Rotations, origins, motion axes, velocities and zero-acceleration accelerations of every joint."""
        N = q.shape[0]
        R_p = np.broadcast_to(np.eye(3), (N, 3, 3))
        o_p = np.zeros((N, 3))
        V_p = np.zeros((N, 6))
        A_p = np.broadcast_to(self.A0, (N, 6))
        Rs, os_, Ss, Vs, As = [], [], [], [], []
        for i, ((revolute, axis), (Rj, pj)) in enumerate(zip(self.joints, self.placements, strict=True)):
            Apl = R_p @ Rj
            o = o_p + R_p @ pj
            z = Apl @ axis
            qi, vi = q[:, i], v[:, i]
            if revolute:
                s, c = np.sin(qi)[:, None, None], (1.0 - np.cos(qi))[:, None, None]
                R = Apl + s * (Apl @ self.K[i]) + c * (Apl @ self.K2[i])
                S = np.concatenate((z, cross(o, z)), axis=1)
            else:
                R = Apl
                o = o + z * qi[:, None]
                S = np.concatenate((np.zeros_like(z), z), axis=1)
            Sv = S * vi[:, None]
            V = V_p + Sv
            A = A_p + _crm(V, Sv)
            Rs.append(R)
            os_.append(o)
            Ss.append(S)
            Vs.append(V)
            As.append(A)
            R_p, o_p, V_p, A_p = R, o, V, A
        return BatchState(Rs, os_, Ss, Vs, As)

    def _bodies(self, st: BatchState):
        """Per body: mass (N,), first moment h (N, 3) and rotational inertia about the origin J (N, 3, 3), world."""
        out = []
        for i in range(self.n):
            R = st.R[i]
            c = st.o[i] + np.einsum("nij,nj->ni", R, np.broadcast_to(self.com[:, i], st.o[i].shape))
            Ic = R @ self.inertia[:, i] @ np.swapaxes(R, 1, 2)
            m = np.broadcast_to(self.mass[:, i], c.shape[:1])
            cc = np.einsum("ni,nj->nij", c, c)
            J = Ic + m[:, None, None] * (np.einsum("ni,ni->n", c, c)[:, None, None] * np.eye(3) - cc)
            out.append((m, m[:, None] * c, J))
        return out

    # --------------------------------------------------------------------------------------- the algorithms
    def terms(self, q: np.ndarray, v: np.ndarray, *, friction: bool = True, st: BatchState | None = None):
        """(M (N, n, n) with armature, b (N, n): Coriolis, centrifugal and gravity, plus the viscous friction when
        ``friction``, potential energy (N,) [J]) at (q, v), the plants' ``Robot.terms``.
        """
        st = self.kinematics(q, v) if st is None else st
        bodies = self._bodies(st)
        n, N = self.n, q.shape[0]
        # RNEA at zero acceleration, then the composite inertias of the CRBA, both from the tip
        Fc = np.zeros((N, 6))
        mc, hc, Jc = np.zeros(N), np.zeros((N, 3)), np.zeros((N, 3, 3))
        M = np.zeros((N, n, n))
        b = np.empty((N, n))
        potential = np.zeros(N)
        g = self.gravity
        for i in range(n - 1, -1, -1):
            m, h, J = bodies[i]
            potential -= h @ g
            V, A, S = st.V[i], st.A[i], st.S[i]
            IV = _inertia_times(m, h, J, V)
            Fc = Fc + _inertia_times(m, h, J, A) + _crf(V, IV)
            b[:, i] = np.einsum("ni,ni->n", S, Fc)
            mc, hc, Jc = mc + m, hc + h, Jc + J
            F = _inertia_times(mc, hc, Jc, S)
            for k in range(i + 1):
                M[:, k, i] = np.einsum("ni,ni->n", st.S[k], F)
        iu = np.triu_indices(n, 1)
        M[:, iu[1], iu[0]] = M[:, iu[0], iu[1]]
        M[:, np.arange(n), np.arange(n)] += self.armature
        if friction:
            b = b + self.damping * v
        return M, b, potential

    def forward(self, q: np.ndarray, v: np.ndarray, u: np.ndarray):
        r"""Joint accelerations :math:`\ddot q = M^{-1}(u - b - D v)` (N, n), with M (N, n, n) and the potential
        energy (N,) [J] at (q, v) (the plants' ``Robot.forward_dynamics``).
        """
        M, b, potential = self.terms(q, v)
        return solve(M, u - b), M, potential

    def frame(self, st: BatchState, q: np.ndarray, v: np.ndarray, joint: int, offset: np.ndarray):
        r"""A point fixed to joint ``joint``'s body (0-based) at ``offset`` (3,) in its frame: its world position
        (N, 3), linear Jacobian (N, 3, n, world axes) and :math:`\dot J v` (N, 3, the classical acceleration at zero
        joint acceleration, gravity excluded), as ``pin.getFrameJacobian`` / ``getFrameClassicalAcceleration``
        with ``LOCAL_WORLD_ALIGNED``.
        """
        R, o = st.R[joint], st.o[joint]
        p = o + np.einsum("nij,j->ni", R, offset)
        N = q.shape[0]
        Jac = np.zeros((N, 3, self.n))
        for k in range(joint + 1):
            S = st.S[k]
            Jac[:, :, k] = S[:, 3:] + cross(S[:, :3], p)
        V, A = st.V[joint], st.A[joint] - self.A0
        w = V[:, :3]
        vp = V[:, 3:] + cross(w, p)
        bias = A[:, 3:] + cross(A[:, :3], p) + cross(w, vp)
        return p, Jac, bias


def solve(A: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """The solution x of A x = rhs for stacks A (N, n, n), rhs (N, n): closed form for n <= 2, else LAPACK."""
    n = A.shape[-1]
    if n == 1:
        return rhs / A[:, 0]
    if n == 2:
        a, b, c, d = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
        det = a * d - b * c
        r0, r1 = rhs[:, 0], rhs[:, 1]
        return np.stack(((d * r0 - b * r1) / det, (a * r1 - c * r0) / det), axis=1)
    return np.linalg.solve(A, rhs[..., None])[..., 0]


def _crm(V: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Spatial motion cross product V x m, rows (N, 6) = [w; v]."""
    w, vo = V[:, :3], V[:, 3:]
    return np.concatenate((cross(w, m[:, :3]), cross(w, m[:, 3:]) + cross(vo, m[:, :3])), axis=1)


def _crf(V: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Spatial force cross product V x* f, rows (N, 6): f = [n; f]."""
    w, vo = V[:, :3], V[:, 3:]
    return np.concatenate((cross(w, f[:, :3]) + cross(vo, f[:, 3:]), cross(w, f[:, 3:])), axis=1)


def _inertia_times(m, h, J, V) -> np.ndarray:
    """A spatial inertia (mass m (N,), first moment h (N, 3), rotational inertia about the origin J (N, 3, 3))
    times motions V (N, 6): ``[J w + h x v; m v - h x w]``.
    """
    w, vo = V[:, :3], V[:, 3:]
    return np.concatenate((np.einsum("nij,nj->ni", J, w) + cross(h, vo), m[:, None] * vo - cross(h, w)), axis=1)

