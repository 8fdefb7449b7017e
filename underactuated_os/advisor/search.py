r"""The controllability advisor: which active components and which posture keep an arm regular over a move.

For every candidate set (:func:`~.candidates.candidate_sets`) the advisor looks for a posture within the joint
limits where the set stays regular over a neighbourhood: a ball of radius ``radius_rad`` in joint space (the
size of the intended move), sampled at its centre, at :math:`\pm` the radius along every joint and along
seeded random directions. Its **margin** there is the worst, over the samples, of the smaller of the coupling
measure :math:`\sigma_{\min}(\hat M_p N)` and the kinematic measure (the smallest singular value of the active
Jacobian with each row divided by its typical norm); both are 0 at a singularity.

The search is seeded and of fixed size, so it is deterministic for a seed and its time bounded:

1. ``n_starts`` random postures in the joint box (plus any ``starts`` given), every set evaluated at each
   (:class:`~.candidates.SetPool`: one kinematics pass and one CRBA per posture for all the sets);
2. for each set, the ball around its ``per_set`` best postures gives their margins;
3. the ``improve`` best sets are improved by a seeded local search (random steps of shrinking size, a step kept
   when it raises the margin).

Under gravity, holding the active components still is an equilibrium only where the passive joints carry no
gravity torque (else they accelerate and the arm drifts, typically into a singularity), so the advisor
maximises the **score** :math:`\min(\text{margin}, \max(0, 1 - \text{load}/0.1))`, with the load the passive
joints' gravity torque relative to its largest value over the joint box (0 for a horizontal arm): a posture whose
passive joints carry a tenth of their largest gravity torque scores 0.

Sets are ranked by: score at least ``acceptable`` first; among those, more tip components first; then by score.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..checks import check_int, check_number
from ..coordinates import EulerAngles, OperationalCoordinates
from ..exceptions import InvalidArgument
from ..model import Robot
from ..singularity import batched_measures
from .candidates import ComponentSet, SetPool, candidate_sets, joint_box

__all__ = ["Advice", "Choice", "advise"]

LOAD_TOL = 0.1
"""A passive gravity load (relative to its largest) at which the balance, and so the score, is 0."""


def _balance(load):
    """1 for balanced passive joints, falling linearly to 0 at a load of ``LOAD_TOL``."""
    return np.clip(1.0 - np.asarray(load, dtype=float) / LOAD_TOL, 0.0, 1.0)


DEFAULT_RADIUS_RAD = 0.1
"""Default radius of the neighbourhood over which a posture must stay regular [rad (or m for a slider)]."""


@dataclass(frozen=True)
class Choice:
    """One candidate set at the best posture the advisor found for it."""

    set: ComponentSet
    """The active components (:attr:`ComponentSet.components`)."""
    coords: OperationalCoordinates
    """Operational coordinates whose components are exactly the active ones (pass them to a controller)."""
    q: np.ndarray
    """The posture, shape (nq,)."""
    angles: np.ndarray
    """The posture, one coordinate per joint [rad or m], shape (nv,)."""
    measure: float
    """Coupling (dynamic-singularity) measure at the posture, in [0, 1]."""
    kinematic: float
    """Kinematic measure at the posture (smallest singular value of the row-scaled active Jacobian)."""
    margin: float
    """Worst of both measures over the neighbourhood of the posture."""
    passive_load: float = 0.0
    """Gravity torque on the passive joints at the posture, relative to its largest value over the joint box, in
    [0, 1] (0: the passive joints are balanced, so holding the active components still is an equilibrium)."""

    @property
    def score(self) -> float:
        """What the advisor maximises: the margin, capped by the balance ``1 - passive_load / LOAD_TOL``."""
        return min(self.margin, float(_balance(self.passive_load)))

    @property
    def components(self) -> tuple[str, ...]:
        """The active component names."""
        return self.set.components


@dataclass
class Advice:
    """The advisor's ranked choices for an arm and its passive joints (best first)."""

    robot: Robot
    choices: list[Choice]
    radius_rad: float
    seed: int
    threshold: float
    """The coupling-measure threshold of the controller the advice is for."""
    elapsed_s: float = 0.0
    pool: SetPool | None = field(default=None, repr=False)

    @property
    def best(self) -> Choice:
        """The first-ranked choice."""
        return self.choices[0]

    def __iter__(self) -> Iterator[Choice]:
        return iter(self.choices)

    def __len__(self) -> int:
        return len(self.choices)

    def __getitem__(self, k: int) -> Choice:
        return self.choices[k]

    def table(self, top: int = 10) -> str:
        """A short table of the ``top`` choices: set, posture, measure, kinematic measure, margin."""
        rows = self.choices[:top]
        w = max([len("active components")] + [len(c.set.label) for c in rows])
        head = (f"{self.robot.name}: passive {list(self.robot.passive_joints)}, {self.robot.n_active} motors; "
                f"margin = worst measure over a {self.radius_rad:g} rad ball (seed {self.seed}, "
                f"{len(self.choices)} sets, {self.elapsed_s:.2f} s)")
        lines = [head, f"{'#':>2}  {'active components':<{w}}  {'measure':>8}  {'kinem.':>8}  {'margin':>8}  "
                       f"{'load':>6}  posture [rad]"]
        for k, c in enumerate(rows, 1):
            posture = "[" + ", ".join(f"{a:.3f}" for a in c.angles) + "]"
            lines.append(f"{k:>2}  {c.set.label:<{w}}  {c.measure:>8.4f}  {c.kinematic:>8.4f}  {c.margin:>8.4f}  "
                         f"{c.passive_load:>6.3f}  {posture}")
        lines.append("measure: coupling measure at the posture; kinem.: kinematic measure; margin: the worst of both "
                     "over the ball; load: gravity torque on the passive joints / its largest value")
        if self.choices and self.best.score < self.threshold:
            lines.append(f"no set keeps both measures above {self.threshold:g} over the ball: try a smaller "
                         "radius, other passive joints, or more starts")
        return "\n".join(lines)

    def plot(self, path, top: int = 12):
        """Write a figure: the ``top`` sets' measure and margin, and the best set's measure along each joint.

        Returns:
            The path written.
        """
        from .figure import plot_advice

        return plot_advice(self, path, top=top)


def _ball(nv: int, radius: float, n_random: int, rng: np.random.Generator) -> np.ndarray:
    """Offsets of the neighbourhood samples: the centre, +-radius along each joint, random directions."""
    axes = np.vstack((np.eye(nv), -np.eye(nv))) * radius
    d = rng.normal(size=(n_random, nv))
    d *= radius / np.linalg.norm(d, axis=1, keepdims=True)
    return np.vstack((np.zeros((1, nv)), axes, d))


class _Search:
    """The margins of sets at postures (the ball evaluated once per posture for all the sets asked)."""

    def __init__(self, pool: SetPool, offsets: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        self.pool, self.offsets, self.lo, self.hi = pool, offsets, lo, hi
        robot = pool.robot
        self.g_scale = np.ones(robot.n_passive)

    def load(self, angles: np.ndarray) -> np.ndarray:
        """Gravity torque on the passive joints / ``g_scale`` (the worst passive joint), shape (K,)."""
        robot = self.pool.robot
        g = np.array([pin.computeGeneralizedGravity(robot.model, robot.data, robot.configuration(a))[robot.passive_idx]
                      for a in np.atleast_2d(angles)])
        return np.abs(g / self.g_scale).max(axis=1)

    def margins(self, center: np.ndarray, sets: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(margin, measure, kinematic) of the given sets at ``center``, shape (len(sets),) each."""
        pts = np.clip(center[None] + self.offsets, self.lo, self.hi)
        J, Mp = self.pool.evaluate(pts)
        rows = self.pool.rows[list(sets)]
        margin, meas, kin = (np.empty(len(rows)) for _ in range(3))
        for i, rr in enumerate(rows):
            k, d = batched_measures(J[:, rr, :], Mp, self.pool.row_scale[rr])
            margin[i] = np.minimum(k, d).min()
            meas[i], kin[i] = d[0], k[0]
        return margin, meas, kin


def advise(
    robot: Robot,
    *,
    radius_rad: float = DEFAULT_RADIUS_RAD,
    seed: int = 0,
    sets: Sequence[ComponentSet] | None = None,
    frame: str | None = None,
    axes: str | None = None,
    extra_parts: Sequence[OperationalCoordinates] = (),
    orientation: bool = False,
    starts: Sequence[np.ndarray] = (),
    n_starts: int = 160,
    per_set: int = 3,
    improve: int = 6,
    iterations: int = 24,
    n_random: int | None = None,
    acceptable: float = 0.05,
    threshold: float = 1e-2,
) -> Advice:
    """Rank the candidate active-component sets of an arm and find, for each, a posture that stays regular.

    Args:
        robot: the arm and its passive joints.
        radius_rad: radius of the neighbourhood that must stay regular, in joint space [rad] (the size of the
            intended move).
        seed: the seed of every random draw (the advice is the same for the same seed).
        sets: the candidate sets (default :func:`~.candidates.candidate_sets` of the robot).
        frame: the tip frame (default: the robot's tip).
        axes: restrict the Cartesian axes of the default sets (e.g. ``"xz"``).
        extra_parts: more coordinates the default sets draw from (see :func:`~.candidates.candidate_sets`).
        orientation: also offer the tip's roll, pitch and yaw (:class:`~underactuated_os.coordinates.EulerAngles`,
            any subset of which is a valid coordinate; gimbal lock counts as singular) among the extra parts. Off
            by default: on a 6-joint arm it multiplies the candidate sets (and the advisor's time) several fold.
        starts: postures to start from besides the random ones, one coordinate per joint each (nv,).
        n_starts: number of random postures.
        per_set: postures per set whose neighbourhood is checked.
        improve: number of best sets improved by the local search.
        iterations: local-search steps per improved set.
        n_random: random directions of the neighbourhood samples (default: the number of joints).
        acceptable: margins at least this rank by the number of tip components before the margin.
        threshold: the controller's coupling threshold (the table warns when no margin reaches it).

    Returns:
        :class:`Advice`, its choices ranked best first.
    """
    t0 = time.perf_counter()
    check_number("radius_rad", radius_rad, low=0.0, unit="rad", fix="Pass e.g. 0.1.")
    if check_int("n_starts", n_starts, low=0) < 1 and not starts:
        raise InvalidArgument("n_starts", n_starts, "it must be >= 1 when no starts are given")
    rng = np.random.default_rng(seed)
    if orientation:
        extra_parts = (*extra_parts, EulerAngles(robot, frame))
    if sets is None:
        sets = candidate_sets(robot, frame=frame, axes=axes, extra_parts=extra_parts)
    pool = SetPool(robot, sets, frame=frame, extra_parts=extra_parts)
    lo, hi = joint_box(robot)
    nv = robot.nv
    search = _Search(pool, _ball(nv, radius_rad, nv if n_random is None else n_random, rng), lo, hi)

    # 1. every set at random postures (and the given starts)
    extra = [np.clip(np.asarray(s, dtype=float).reshape(nv), lo, hi) for s in starts]
    centres = np.vstack([rng.uniform(lo, hi, size=(n_starts, nv))] + ([np.array(extra)] if extra else []))
    kin, dyn = pool.at(centres)
    g = search.load(centres)  # with g_scale 1: the passive joints' gravity torques [N m]
    search.g_scale = np.full(robot.n_passive, max(float(g.max()), 1e-300)) if g.max() > 1e-9 else np.full(
        robot.n_passive, np.inf)
    load = search.load(centres)
    score = np.minimum(np.minimum(kin, dyn), _balance(load)[:, None])  # (K, S)

    # 2. the neighbourhood of each set's best postures
    S = pool.size
    best_score = np.full(S, -1.0)
    best = [None] * S
    wanted: dict[int, list[int]] = {}
    for s in range(S):
        for k in np.argsort(-score[:, s], kind="stable")[:per_set]:
            wanted.setdefault(int(k), []).append(s)
    for k, ss in sorted(wanted.items()):
        margin, meas, kn = search.margins(centres[k], ss)
        for i, s in enumerate(ss):
            if min(margin[i], _balance(load[k])) > best_score[s]:
                best_score[s] = min(margin[i], _balance(load[k]))
                best[s] = (centres[k].copy(), meas[i], kn[i], margin[i], load[k])

    def rank_key(s: int):
        m = best_score[s]
        return (-int(m >= acceptable), -len(pool.sets[s].tip + pool.sets[s].extra), -m, s)

    # 3. local search on the best sets
    for s in sorted(range(S), key=rank_key)[:improve]:
        a, meas, kn, margin, ld = best[s]
        step = 0.3
        for _ in range(iterations):
            trial = np.clip(a + step * rng.normal(size=nv), lo, hi)
            tm, tmeas, tk = search.margins(trial, [s])
            tl = float(search.load(trial)[0])
            if min(tm[0], _balance(tl)) > best_score[s]:
                a, meas, kn, margin, ld = trial, tmeas[0], tk[0], tm[0], tl
                best_score[s] = min(margin, _balance(ld))
            else:
                step *= 0.8
        best[s] = (a, meas, kn, margin, ld)

    choices = []
    for s in sorted(range(S), key=rank_key):
        a, meas, kn, margin, ld = best[s]
        cs = pool.sets[s]
        choices.append(Choice(cs, cs.coordinates(robot, frame, extra_parts), robot.configuration(a), a,
                              float(meas), float(kn), float(margin), float(ld)))
    return Advice(robot, choices, float(radius_rad), int(seed), float(threshold), time.perf_counter() - t0, pool)
