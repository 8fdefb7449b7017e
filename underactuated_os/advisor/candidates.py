r"""Candidate active-component sets of an arm, and their singularity measures at many postures at once.

A candidate set is exactly r components (r motors) drawn from a pool: the tip position axes the arm can move
(Cartesian x, y, z), or, for a planar arm whose first joint is revolute, polar r and phi about that joint; any
extra parts a caller adds (the hook for orientation components once they are valid coordinates); and the angles
of active joints to fill up to r. Cartesian and polar components are never mixed (both describe the tip
position).

:class:`SetPool` evaluates the whole pool at all postures in one vectorized pass (the tip's Jacobian and the
passive rows of M by :mod:`underactuated_os.posture_batch`; extra parts and arms of other joints one kinematics
pass and one CRBA per posture) and every set's measures from the pooled rows with
:func:`~underactuated_os.singularity.batched_measures`, so the cost of a posture hardly depends on the number of
sets.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .. import posture_batch
from ..coordinates import Cartesian, JointCoordinates, OperationalCoordinates, Polar, Stack
from ..exceptions import CoordinateError, KinematicSingularityError
from ..model import Robot
from ..singularity import batched_measures

__all__ = ["ComponentSet", "SetPool", "candidate_sets", "joint_box", "regular_sets"]

MOVABLE_REL = 1e-6
"""A tip axis counts as movable when its Jacobian row reaches this fraction of the arm's reach [1]."""


@dataclass(frozen=True)
class ComponentSet:
    """r active components: tip components of one family, components of extra parts, then active joints' angles.

    Attributes:
        tip: the tip-position components (``"x"``, ``"y"``, ``"z"`` or ``"r"``, ``"phi"``), possibly none.
        family: ``"cartesian"``, ``"polar"`` or ``"joints"`` (no tip component).
        extra: components of the extra parts (see :func:`candidate_sets`).
        joints: names of the active joints whose angles are components.
    """

    tip: tuple[str, ...]
    family: str
    extra: tuple[str, ...] = ()
    joints: tuple[str, ...] = ()

    @property
    def components(self) -> tuple[str, ...]:
        """All r component names, in order (tip, extra, joints)."""
        return self.tip + self.extra + self.joints

    @property
    def label(self) -> str:
        """A short readable name, e.g. ``"x, z + joint5"``."""
        head = ", ".join(self.tip + self.extra)
        tail = ", ".join(self.joints)
        return f"{head} + {tail}" if head and tail else (head or tail)

    def coordinates(self, robot: Robot, frame: str | None = None,
                    extra_parts: Sequence[OperationalCoordinates] = ()) -> OperationalCoordinates:
        """Operational coordinates whose components are exactly :attr:`components` (in that order)."""
        parts: list[OperationalCoordinates] = []
        if self.family == "cartesian" and self.tip:
            parts.append(Cartesian(robot, frame=frame, axes="".join(self.tip)))
        elif self.family == "polar" and self.tip:
            polar = Polar(robot, frame=frame)
            parts.append(polar if self.tip == polar.names else _Subset(polar, self.tip))
        for part in extra_parts:
            chosen = tuple(n for n in part.names if n in self.extra)
            if chosen:
                parts.append(part if chosen == part.names else _Subset(part, chosen))
        if self.joints:
            parts.append(JointCoordinates(robot, list(self.joints)))
        return parts[0] if len(parts) == 1 else Stack(*parts)


class _Subset(OperationalCoordinates):
    """Some components of other coordinates (their rows of value, Jacobian and bias)."""

    def __init__(self, base: OperationalCoordinates, names: Sequence[str]):
        self.robot = base.robot
        self.base = base
        self.rows = base.index(list(names))
        self.names = tuple(names)

    def read(self, data, q, v):
        value, J, bias = self.base.read(data, q, v)
        return value[self.rows], J[self.rows], bias[self.rows]

    def error(self, desired, value):
        full_d = np.zeros(self.base.size)
        full_v = np.zeros(self.base.size)
        full_d[self.rows] = desired
        full_v[self.rows] = value
        return self.base.error(full_d, full_v)[self.rows]


def joint_box(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of each joint coordinate [rad or m], shape (nv,) each: the URDF limits within [-pi, pi]
    for revolute and continuous joints, the finite limits (else +-0.5 m) for prismatic ones.
    """
    m = robot.model
    lo, hi = np.full(robot.nv, -np.pi), np.full(robot.nv, np.pi)
    prismatic = robot.prismatic
    for k in range(1, m.njoints):
        j = m.joints[k]
        iv = j.idx_v
        if prismatic[k - 1]:
            a, b = float(m.lowerPositionLimit[j.idx_q]), float(m.upperPositionLimit[j.idx_q])
            lo[iv] = a if np.isfinite(a) and abs(a) < 1e10 else -0.5
            hi[iv] = b if np.isfinite(b) and abs(b) < 1e10 else 0.5
        elif j.nq == 1:
            a, b = float(m.lowerPositionLimit[j.idx_q]), float(m.upperPositionLimit[j.idx_q])
            if np.isfinite(a) and np.isfinite(b) and b > a:
                lo[iv], hi[iv] = max(a, -np.pi), min(b, np.pi)
            if hi[iv] <= lo[iv]:  # limits outside [-pi, pi]: keep the URDF's
                lo[iv], hi[iv] = a, b
    return lo, hi


def _tip_parts(robot: Robot, frame: str | None, samples: int, seed: int
               ) -> tuple[tuple[str, ...], bool, np.ndarray]:
    """(movable Cartesian axes, whether polar coordinates apply, typical row norms of x, y, z, r, phi)."""
    cart = Cartesian(robot, frame=frame, axes="xyz")
    revolute_first = robot.model.joints[1].shortname().startswith(("JointModelR", "JointModelRevolute"))
    polar = Polar(robot, frame=frame, with_axial=True) if revolute_first else None
    lo, hi = joint_box(robot)
    rng = np.random.default_rng(seed)
    zero = np.zeros(robot.nv)
    best = np.zeros(6)
    for _ in range(samples):
        q = robot.configuration(rng.uniform(lo, hi))
        best[:3] = np.maximum(best[:3], np.linalg.norm(cart.evaluate(q, zero).jacobian, axis=1))
        if polar is not None:
            try:
                best[3:] = np.maximum(best[3:], np.linalg.norm(polar.evaluate(q, zero).jacobian, axis=1))
            except KinematicSingularityError:
                pass
    reach = max(robot.reach(), 1e-9)
    axes = tuple(a for a, s in zip("xyz", best[:3], strict=True) if s > MOVABLE_REL * reach)
    # planar: the tip never moves along the first joint's axis (h), and r, phi do move
    planar = polar is not None and best[5] <= MOVABLE_REL * reach and best[3] > 0 and best[4] > 0
    return axes, planar, best[:5]


def candidate_sets(robot: Robot, *, frame: str | None = None, axes: str | None = None, polar: bool | None = None,
                   extra_parts: Sequence[OperationalCoordinates] = (), max_sets: int = 400,
                   samples: int = 32, seed: int = 0) -> list[ComponentSet]:
    """Every candidate set of exactly r components for the robot's r motors, most tip components first.

    Args:
        robot: the arm and its passive joints.
        frame: the tip frame (default: the robot's tip).
        axes: the Cartesian axes to draw from (default: those the tip can move along over ``samples`` seeded
            random postures).
        polar: offer polar r, phi (default: when the arm is planar about a revolute first joint).
        extra_parts: more operational coordinates whose components may join the tip components (the hook for
            orientation components that are valid coordinates); their component names must be new.
        max_sets: at most this many sets (the first ones in the order below).
        samples, seed: the postures that decide which axes move.

    Order: the number of tip components (decreasing), then Cartesian before polar, then fillers from the most
    distal active joints first.
    """
    found_axes, planar, _ = _tip_parts(robot, frame, samples, seed)
    axes = found_axes if axes is None else tuple(axes)
    for a in axes:
        if a not in "xyz":
            raise CoordinateError(f"axes must be letters among 'xyz', got {axes!r}")
    use_polar = planar if polar is None else bool(polar)
    r = robot.n_active
    families = [("cartesian", tuple(axes))] + ([("polar", ("r", "phi"))] if use_polar else [])
    extra_names = [tuple(p.names) for p in extra_parts]
    joints = tuple(reversed(robot.active_joints))  # distal first
    out: list[ComponentSet] = []
    seen: set[tuple[str, ...]] = set()
    for k in range(min(r, max(len(c) for _, c in families) + sum(map(len, extra_names))), -1, -1):
        for family, comps in families:
            for kt in range(min(k, len(comps)), -1, -1):
                for tip in combinations(comps, kt):
                    for extra in _extra_subsets(extra_names, k - kt):
                        for fill in combinations(joints, r - k):
                            s = ComponentSet(tip, family if tip else "joints", extra,
                                             tuple(j for j in robot.active_joints if j in fill))
                            if s.components not in seen:
                                seen.add(s.components)
                                out.append(s)
    return out[:max_sets]


def _extra_subsets(parts: list[tuple[str, ...]], k: int):
    """Subsets of the extra parts' components of total size k (one tuple of names each)."""
    pool = [n for p in parts for n in p]
    return combinations(pool, k) if k <= len(pool) else iter(())


class SetPool:
    """Every candidate set's (kinematic, dynamic) measures at many postures, from one evaluation per posture.

    Args:
        robot: the arm (its model gives M_p).
        sets: the candidate sets (default :func:`candidate_sets`).
        frame: the tip frame (default: the robot's tip).
        extra_parts: the extra parts the sets draw from (as for :func:`candidate_sets`).
        row_scale: typical norm of each pooled row (x, y, z, r, phi, extra..., then one per joint); default:
            measured over seeded random postures as the controller's kinematic measure does.
    """

    def __init__(self, robot: Robot, sets: Sequence[ComponentSet] | None = None, *, frame: str | None = None,
                 extra_parts: Sequence[OperationalCoordinates] = (), row_scale: np.ndarray | None = None):
        self.robot = robot
        self.frame = robot.tip if frame is None else frame
        self.extra_parts = tuple(extra_parts)
        self.sets = list(sets) if sets is not None else candidate_sets(robot, frame=frame, extra_parts=extra_parts)
        if not self.sets:
            raise CoordinateError(f"{robot.name}: no candidate set of {robot.n_active} components")
        self.cartesian = Cartesian(robot, frame=self.frame, axes="xyz")
        self.polar = Polar(robot, frame=self.frame) if any(s.family == "polar" for s in self.sets) else None
        names = ["x", "y", "z", "r", "phi"] + [n for p in self.extra_parts for n in p.names]
        self.names = tuple(names) + tuple(f"joint:{j}" for j in robot.joint_names)
        """Pooled row names: x, y, z, r, phi, the extra parts' components, then every joint's angle."""
        n_tip = len(names)
        row_of = {n: i for i, n in enumerate(names)}
        row_of.update({j: n_tip + robot.joint_index(j) for j in robot.joint_names})
        self.rows = np.array([[row_of[c] for c in s.components] for s in self.sets], dtype=int)
        """Pooled rows of each set, shape (S, r)."""
        if row_scale is None:
            _, _, tip_scale = _tip_parts(robot, frame, 32, 0)
            row_scale = np.concatenate((tip_scale, np.ones(len(names) - 5 + robot.nv)))
            for k, p in enumerate(self.extra_parts):  # extra parts: their own typical norms
                from ..singularity import typical_row_scale

                sc = typical_row_scale(p, np.arange(p.size))
                start = 5 + sum(q.size for q in self.extra_parts[:k])
                row_scale[start:start + p.size] = 1.0 if sc is None else sc
        self.row_scale = np.where(np.asarray(row_scale, dtype=float) > 0, row_scale, 1.0)
        """Typical norm of each pooled row (the kinematic measure divides by it)."""

    @property
    def size(self) -> int:
        """Number of sets S."""
        return len(self.sets)

    def evaluate(self, angles: np.ndarray, M_p: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pooled Jacobians (K, P, nv) and passive inertia rows (K, n_p, nv) at postures ``angles`` (K, nv).

        ``M_p`` (K, n_p, nv) replaces the robot's own passive rows (a controller whose model differs).
        """
        robot = self.robot
        angles = np.atleast_2d(np.asarray(angles, dtype=float))
        K, n_tip = len(angles), len(self.names) - robot.nv
        J = np.zeros((K, len(self.names), robot.nv))
        J[:, n_tip:, :] = np.eye(robot.nv)[None]
        Mp = np.empty((K, robot.n_passive, robot.nv)) if M_p is None else np.asarray(M_p, dtype=float)
        zero = np.zeros(robot.nv)
        batched = posture_batch.supports(robot)
        if batched:  # the tip's rows and M_p at every posture in one vectorized pass
            batch = posture_batch.PostureBatch(robot, angles)
            J[:, :3] = batch.point_jacobian(self.cartesian.frame_id)[1]
            if self.polar is not None:
                J[:, 3:5] = posture_batch.stacked_jacobians(self.polar, batch, angles)
            if M_p is None:
                Mp = batch.mass_matrix(robot.passive_idx)
            if not self.extra_parts:
                return J, Mp
        for k in range(K):
            q = robot.configuration(angles[k])
            data = robot.update_kinematics(q, zero)
            if not batched:
                J[k, :3] = self.cartesian.read(data, q, zero)[1]
                if self.polar is not None:
                    try:
                        J[k, 3:5] = self.polar.read(data, q, zero)[1]
                    except KinematicSingularityError:  # on the first joint's axis: polar rows stay 0 (measure 0)
                        pass
            start = 5
            for p in self.extra_parts:
                try:
                    J[k, start:start + p.size] = p.read(data, q, zero)[1]
                except KinematicSingularityError:  # e.g. Euler angles at gimbal lock: rows 0 (measure 0)
                    J[k, start:start + p.size] = 0.0
                start += p.size
            if M_p is None and not batched:
                Mp[k] = robot.terms(q, zero, check=False).M_p
        return J, Mp

    def measures(self, J: np.ndarray, M_p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kinematic, dynamic) measures of every set at every evaluated posture, shape (K, S) each."""
        K = J.shape[0]
        kin = np.empty((K, self.size))
        dyn = np.empty((K, self.size))
        for s, rows in enumerate(self.rows):
            kin[:, s], dyn[:, s] = batched_measures(J[:, rows, :], M_p, self.row_scale[rows])
        return kin, dyn

    def at(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kinematic, dynamic) measures of every set at postures ``angles`` (K, nv), shape (K, S) each."""
        return self.measures(*self.evaluate(angles))


def regular_sets(robot: Robot, q: np.ndarray, *, threshold: float = 1e-2, kinematic_threshold: float = 1e-3,
                 pool: SetPool | None = None, M_p: np.ndarray | None = None, limit: int = 8
                 ) -> list[tuple[tuple[str, ...], float]]:
    """The candidate sets that are regular at configuration q, best first: ``[(components, coupling measure)]``.

    Regular: the coupling measure is at least ``threshold`` and the kinematic one at least
    ``kinematic_threshold``. At most ``limit`` sets, those with the most tip components first, then by measure.

    Args:
        robot: the arm.
        q: the configuration, shape (nq,).
        pool: the candidate sets (default: a new :class:`SetPool` of :func:`candidate_sets`).
        M_p: the passive inertia rows to use (default: the robot's at q), shape (n_p, nv).
    """
    pool = pool if pool is not None else SetPool(robot)
    angles = robot.angles(q)[None]
    J, Mp = pool.evaluate(angles, None if M_p is None else np.asarray(M_p, dtype=float)[None])
    kin, dyn = pool.measures(J, Mp)
    ok = np.flatnonzero((dyn[0] >= threshold) & (kin[0] >= kinematic_threshold))
    ranked = sorted(ok, key=lambda s: (-len(pool.sets[s].tip + pool.sets[s].extra), -dyn[0, s]))
    return [(pool.sets[s].components, float(dyn[0, s])) for s in ranked[:limit]]
