"""The closed-loop move of ``uos simulate``: one component of the tip stepped, on any arm, with a result record.

:func:`simulate_tip_move` is the body of ``uos simulate`` (the command only loads the robot, calls it, saves and
prints what it returns) and the unit of the acceptance sweep (:mod:`underactuated_os.studies.acceptance`), so both
run the same code. Without ``active`` and ``q0`` the advisor chooses the active components and the start posture:
its first choice (of its best :data:`ADVISOR_TRIES`) whose run, predicted on the model by
:func:`~underactuated_os.simulation.look_ahead`, stays regular and ends within 1e-4 of its target, else the regular one
that ends closest. When none stays regular and the singularity policy is ``"raise"``, a typed
:class:`~underactuated_os.exceptions.NoRegularChoice` says so and why, set by set (with another policy the run
goes on with the best-ranked). The first active component moves by ``step_m`` (a minimum-jerk reference in
0.5 s), the others hold.

When a passive joint has dry friction (``robot.dry_friction``) the move, its look-aheads and its run, is wrapped in
:class:`~underactuated_os.controllers.StuckPassiveSupervisor` with the ``"locked"`` policy (:data:`STUCK_POLICY`):
while the joint sticks the law takes it as locked instead of waiting for the integral to make up for it. It wraps
the whole move, the :class:`~underactuated_os.controllers.settle.SettlingSupervisor` included (once the settling
brakes hold the passive joints the detector rests and the locked arm's torque is the settling one).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..advisor import Choice, advise
from ..controllers import (
    FrictionCompensation,
    OperationalSpaceController,
    PIDGains,
    SampledDampingController,
    needs_sampled_damping,
)
from ..controllers.passive_stuck import StuckPassiveSupervisor
from ..controllers.settle import SettlingSupervisor
from ..controllers.supervisor import TrackingSupervisor
from ..coordinates import Cartesian, JointCoordinates, OperationalCoordinates, Stack
from ..exceptions import InvalidArgument, KinematicSingularityError, NoRegularChoice
from ..model import Robot
from ..simulation import MinimumJerk, SimulationLog, look_ahead, simulate
from ..singularity import typical_row_scale
from ..sizes import SizeLimits
from .arms import ArmScenario, arm_coordinates, with_orientation_components

__all__ = ["COMPENSATIONS", "DEFAULT_COMPENSATION", "STUCK_POLICY", "AdvisedChoice", "TipMove", "given_coords",
           "given_start", "move_compensation", "simulate_tip_move", "stuck_policy"]

COMPENSATIONS = ("none", "smooth", "breakaway")
"""The dry-friction compensations of a move (:func:`move_compensation`)."""

DEFAULT_COMPENSATION = "none"
"""The compensation ``uos simulate`` uses on an arm with dry friction (see :func:`move_compensation`)."""

ADVISOR_TRIES = 20
"""How many of the advisor's best choices a look-ahead on the model tries, in rank order, for one that converges."""

STUCK_POLICY = "locked"
"""The :class:`~underactuated_os.controllers.StuckPassiveSupervisor` policy of a move whose passive joints have dry
friction (see :func:`stuck_policy`)."""

CONVERGED_TOL = 1e-4
"""A run has converged when its active components end within this of their target [m or rad]."""


@dataclass(frozen=True)
class AdvisedChoice:
    """What the advisor chose for a run without ``active`` and ``q0``."""

    choice: Choice
    """The choice taken (components, coordinates, posture, measures)."""
    rank: int
    """Its rank among the advisor's choices, from 1."""
    verified: bool
    """Whether a look-ahead on the model predicted its run regular (else: no tried choice was, this is the best)."""
    radius_rad: float
    """The advisor's neighbourhood radius [rad]."""
    rejected: tuple[tuple[tuple[str, ...], str, str], ...] = ()
    """The choices tried and not taken, best-ranked first: (components, kind, why), kind ``"dynamic"``,
    ``"kinematic"``, ``"diverged"`` or ``"unsettled"`` (see :class:`~underactuated_os.exceptions.NoRegularChoice`)."""
    converges: bool = True
    """Whether its predicted run ends within :data:`CONVERGED_TOL` of the target (when verified)."""
    closest: float | None = None
    """When it does not converge: where its predicted run ends, from the target [m or rad]."""
    settle: bool = False
    """Whether the move ends with the passive brakes engaged (:class:`~underactuated_os.controllers.settle.
    SettlingSupervisor`): no choice's run settled with the brakes released (the passive joints keep swinging)."""

    def describe(self, robot_name: str, passive: Sequence[str] = ()) -> str:
        """The line ``uos simulate`` prints about the choice (``passive``: the run's passive joints, for the
        ``uos advise`` command it points to).
        """
        c = self.choice
        how = ("no choice's run was predicted regular on the model: this is the best-ranked" if not self.verified
               else "its run predicted regular on the model" + ("" if self.converges else
                                                               f", though it ends {self.closest:.2e} from "
                                                               "the target"))
        settle = ("; the passive brakes engage at the first turning point of the passive joints after the move, and "
                  "the locked arm holds the components (with the brakes released no tried choice settles: the "
                  "passive joints keep swinging)" if self.settle else "")
        return (f"advisor's choice #{self.rank} (no --active/--q0): active {list(c.components)} at q0 = "
                f"[{', '.join(f'{a:.4f}' for a in c.angles)}] rad (coupling measure {c.measure:.3f}, margin "
                f"{c.margin:.3f} over a {self.radius_rad:g} rad ball; {how}{settle}; see `uos advise {robot_name}"
                f"{' --passive ' + ' '.join(passive) if passive else ''}`)")


@dataclass(frozen=True)
class TipMove:
    """The result of :func:`simulate_tip_move`."""

    robot: Robot
    coords: OperationalCoordinates
    """The operational coordinates the controller read (the active components among them)."""
    active: tuple[str, ...]
    """The active components."""
    active_rows: np.ndarray
    """Their rows in ``coords``."""
    q0: np.ndarray
    """The start configuration, shape (nq,)."""
    goal: np.ndarray
    """The target of the active components at the end of the move [m or rad], shape (r,)."""
    log: SimulationLog
    engine: str
    advised: AdvisedChoice | None = None
    """The advisor's choice, when it chose (no ``active`` and no ``q0``)."""
    meta: dict = field(default_factory=dict)

    @property
    def final_error(self) -> float:
        """Largest distance of an active component from its target at the log's last state [m or rad].

        Computed from the logged joint state through the coordinates (not from the controller's own error
        record): ``inf`` when that state is not finite.
        """
        return component_error(self.coords, self.active_rows, self.goal, self.log.q[-1])

    @property
    def finite(self) -> bool:
        """Whether every logged state, torque and error is finite."""
        return all(np.isfinite(a).all() for a in (self.log.q, self.log.v, self.log.tau, self.log.error))

    def summary(self, duration_s: float) -> str:
        """The line ``uos simulate`` prints at the end (before the files it wrote)."""
        return (f"{self.robot.name} on {self.engine}: passive {list(self.robot.passive_joints)}, active components "
                f"{list(self.active)}; final error {np.abs(self.log.error[-1]).max():.3e} after {duration_s} s "
                f"({self.log.meta['substeps']} integration substeps per period, {self.log.meta['substeps_mode']})"
                + (f"; the law's model takes the viscous friction over the {CONTROL_DT_S * 1e3:g} ms period "
                   "(SampledDampingController: the damped modes are fast against it)"
                   if self.meta.get("controller") == "SampledDampingController" else ""))


def check_reach(robot: Robot, name: str | None, q_start: np.ndarray | None, step_m: float) -> None:
    """Refuse a tip step that no posture reaches, before any run: a step longer than the arm's span (two tip
    points are at most ``2 robot.reach()`` apart) when the component is not chosen yet (``name`` None), or, for the
    tip's ``x``, ``y`` or ``z`` from ``q_start``, a target farther from the base than ``robot.reach()``. Arms with a
    prismatic joint are not checked (their reach is not bounded by the neutral posture's).

    Raises:
        InvalidArgument: the target is out of reach (the message gives the reach and the largest step that fits).
    """
    if robot.prismatic.any() or (name is not None and name not in ("x", "y", "z")):
        return
    reach = robot.reach()
    fix = "Pass a smaller --step (step_m) [m]; to move a joint instead, name it with --active JOINT."
    if name is None:
        if abs(step_m) > 2.0 * reach:
            raise InvalidArgument("step_m (--step)", step_m, f"a tip move of {abs(step_m):g} m is out of reach: two "
                                  f"tip points of {robot.name} are at most 2 x its reach = {2 * reach:.4g} m apart",
                                  fix)
        return
    tip = robot.frame_placement(q_start).translation
    target = tip.copy()
    target["xyz".index(name)] += step_m
    if np.linalg.norm(target) > reach * (1.0 + 1e-9):
        raise InvalidArgument("step_m (--step)", step_m, f"the tip's target {name} = {target['xyz'.index(name)]:.4g} "
                              f"m (at {np.array2string(target, precision=4)} m) lies {np.linalg.norm(target):.4g} m "
                              f"from the base, beyond the reach of {robot.name} ({reach:.4g} m)", fix)


def step_reference(x0: np.ndarray, step_m: float, duration_s: float) -> MinimumJerk:
    """The run's reference: the first active component moves by ``step_m`` (minimum jerk in 0.5 s, or less)."""
    goal = np.array(x0, dtype=float).copy()
    goal[0] += step_m
    return MinimumJerk(np.array(x0, dtype=float), goal, min(0.5, duration_s))


def component_error(coords: OperationalCoordinates, rows: np.ndarray, goal: np.ndarray, q: np.ndarray) -> float:
    """Largest distance of the components ``rows`` of ``coords`` at q from ``goal`` [m or rad] (inf if q is not
    finite), through the coordinates' own error (an orientation's is not a plain difference).
    """
    if not np.isfinite(q).all():
        return float("inf")
    value = coords.value(q)
    desired = value.copy()
    desired[rows] = goal
    return float(np.abs(coords.error(desired, value)[rows]).max())


CONTROL_DT_S = 0.002
"""The control period of the move [s] (``simulate``'s default)."""


def controller_class(robot: Robot, q: np.ndarray) -> type[OperationalSpaceController]:
    """:class:`~underactuated_os.controllers.SampledDampingController` when the arm's viscous friction is fast
    against the control period at ``q`` (the held torque's mean acceleration differs from the law's; see
    :mod:`underactuated_os.controllers.sampled`), else the plain controller.
    """
    return SampledDampingController if needs_sampled_damping(robot, q, CONTROL_DT_S) else OperationalSpaceController


def stuck_policy(robot: Robot) -> str | None:
    """:data:`STUCK_POLICY` when a passive joint of ``robot`` has dry friction (a breakaway level > 0), else None."""
    fr = robot.dry_friction
    if fr is None or robot.n_passive == 0:
        return None
    return STUCK_POLICY if bool(np.any(np.asarray(fr.static_N_m)[robot.passive_idx] > 0)) else None


def move_compensation(robot: Robot, kind: str) -> FrictionCompensation | None:
    """The controller's dry-friction compensation of a move: ``"none"`` (None), ``"smooth"``
    (:class:`~underactuated_os.controllers.FrictionCompensation`'s tanh form on the active and the passive joints) or
    ``"breakaway"`` (the same with the active joints' static level at rest, ``breakaway=True``); None whatever
    ``kind`` when the robot has no dry friction. A new object per controller (the breakaway's state is its own).
    """
    if kind not in COMPENSATIONS:
        raise InvalidArgument("compensation", kind, f"it must be one of {list(COMPENSATIONS)}",
                              "Pass compensation='none', 'smooth' or 'breakaway'.")
    if kind == "none" or robot.dry_friction is None:
        return None
    return FrictionCompensation(robot, breakaway=kind == "breakaway")


def move_supervisor(robot: Robot, coords: OperationalCoordinates, names: Sequence[str], q: np.ndarray,
                    reference, pole_rad_s: float, *, settle: bool, policy: str = "raise",
                    switch_to: Sequence[str] | None = None, stuck: str | None = None, compensation: str = "none",
                    controller: OperationalSpaceController | None = None):
    """The move's controller (:func:`controller_class`), wrapped in a
    :class:`~underactuated_os.controllers.settle.SettlingSupervisor` when ``settle``, and that (or the tracking
    supervisor) in a :class:`~underactuated_os.controllers.StuckPassiveSupervisor` of policy ``stuck`` when it is
    given; returns (controller, what ``simulate`` runs: the controller itself when neither wraps it, then
    ``simulate`` needs the reference and the policy, else a supervisor that holds them). ``controller``: wrap this
    one instead (e.g. a robustness campaign's adaptive controller on the same coordinates and components).
    """
    if controller is None:
        ctrl = controller_class(robot, q)(robot, coords, list(names), PIDGains.triple_pole(pole_rad_s),
                                          friction_compensation=move_compensation(robot, compensation))
        ctrl.dt = CONTROL_DT_S
    else:
        ctrl = controller
    if not settle and stuck is None:
        return ctrl, ctrl
    run = TrackingSupervisor(ctrl, reference, policy=policy, switch_to=switch_to)
    if settle:
        run = SettlingSupervisor(run, reference.t0 + reference.duration)
    if stuck is not None:
        run = StuckPassiveSupervisor(run, policy=stuck)
    return ctrl, run


def advised_choice(robot: Robot, *, axes: str | None, starts: Sequence[np.ndarray], step_m: float, duration_s: float,
                   pole_rad_s: float, tries: int = ADVISOR_TRIES, tolerance: float = CONVERGED_TOL,
                   brakes: bool = True, orientation: bool = False, compensation: str = "none") -> AdvisedChoice:
    """The advisor's first choice (of its ``tries`` best) whose run, predicted on the model by a look-ahead, stays
    regular and ends within ``tolerance`` of its target (``verified`` and ``converges``); else, when the engine
    has brakes (``brakes``), the first whose run does so ending with the passive brakes engaged once the move is
    done (``settle``: the passive joints keep swinging with them released); else the regular one that ends closest
    (``converges`` False); else (``verified`` False) its best.
    """
    advice = advise(robot, axes=axes, starts=starts, orientation=orientation)
    rejected, regular = [], None
    stuck = stuck_policy(robot)
    for k, c in enumerate(advice.choices[:tries], 1):
        reference = step_reference(c.coords.value(c.q), step_m, duration_s)
        ctrl, run = move_supervisor(robot, c.coords, c.components, c.q, reference, pole_rad_s, settle=False,
                                    stuck=stuck, compensation=compensation)
        try:
            pred = look_ahead(run, c.q, None, duration_s, reference=reference if run is ctrl else None,
                              on_crossing="ignore")
        except KinematicSingularityError as e:  # raised by the controller itself: the simulator gives it no log
            rejected.append((tuple(c.components), "kinematic", f"meets a kinematic singularity (measure "
                                                               f"{e.measure:.2e})" if e.measure is not None else
                             "meets a kinematic singularity"))
            continue
        if not pred.ok:
            kind = pred.kind or "diverged"
            what = "diverges" if kind == "diverged" else f"meets a {kind} singularity"
            rejected.append((tuple(c.components), kind, f"{what} at t = {pred.t:.3f} s"))
            continue
        err = component_error(c.coords, np.array(ctrl.active_rows), reference.goal, pred.log.q[-1])
        if err <= tolerance:
            return AdvisedChoice(c, k, True, advice.radius_rad, tuple(rejected))
        rejected.append((tuple(c.components), "unsettled",
                         f"stays regular but ends {err:.2e} from its target"))
        if np.isfinite(err) and (regular is None or err < regular[2]):
            regular = (c, k, err)
    if brakes:
        settled = _settled_choice(robot, advice, rejected, step_m, duration_s, pole_rad_s, tries, tolerance,
                                  compensation)
        if settled is not None:
            return settled
    if regular is not None:  # regular, but it does not settle within the tolerance: the closest
        return AdvisedChoice(regular[0], regular[1], True, advice.radius_rad, tuple(rejected), converges=False,
                             closest=regular[2])
    return AdvisedChoice(advice.best, 1, False, advice.radius_rad, tuple(rejected))


def _settled_choice(robot: Robot, advice, rejected: list, step_m: float, duration_s: float, pole_rad_s: float,
                    tries: int, tolerance: float, compensation: str = "none") -> AdvisedChoice | None:
    """The first of the advisor's ``tries`` best choices whose predicted run converges when the passive brakes
    engage after the move (:class:`~underactuated_os.controllers.settle.SettlingSupervisor`), or None.
    """
    if robot.n_passive == 0:
        return None
    for k, c in enumerate(advice.choices[:tries], 1):
        if any(tuple(c.components) == comp and kind in ("dynamic", "kinematic") for comp, kind, _ in rejected):
            continue  # singular before the move ends: the brakes come too late
        reference = step_reference(c.coords.value(c.q), step_m, duration_s)
        ctrl, sup = move_supervisor(robot, c.coords, c.components, c.q, reference, pole_rad_s, settle=True,
                                    stuck=stuck_policy(robot), compensation=compensation)
        try:
            pred = look_ahead(sup, c.q, None, duration_s, on_crossing="ignore")
        except KinematicSingularityError:
            continue
        if pred.ok and component_error(c.coords, np.array(ctrl.active_rows), reference.goal,
                                       pred.log.q[-1]) <= tolerance:
            return AdvisedChoice(c, k, True, advice.radius_rad, tuple(rejected), settle=True)
    return None


def default_coords(robot: Robot, axes: str | None = None) -> OperationalCoordinates:
    """Cartesian coordinates of the tip: ``axes``, else the axes it can move along (all three, or the arm's)."""
    if axes:
        return Cartesian(robot, axes=axes)
    full = Cartesian(robot, axes="xyz")
    scale = typical_row_scale(full, [0, 1, 2])
    movable = "".join(a for a, sc in zip("xyz", scale if scale is not None else [1, 1, 1], strict=True) if sc > 1e-9)
    coords = Cartesian(robot, axes=movable) if len(movable) >= robot.n_active or len(movable) < 3 else None
    return coords if coords is not None else arm_coordinates(robot)


def given_coords(robot: Robot, axes: str | None, active: Sequence[str] | None,
                 switch_to: Sequence[str] | None = None) -> tuple[OperationalCoordinates, list[str]]:
    """(coordinates, active component names) of a move whose ``active`` or ``q0`` the user gave: the tip's
    :func:`default_coords`, stacked with the last active joints' angles when there are more motors than components
    and no ``active``, or with the partial-orientation coordinates ``active`` (and ``switch_to``) name; the names are
    ``active``, else the first r components.
    """
    coords = default_coords(robot, axes)
    extra = robot.n_active - coords.size
    if extra > 0 and not active:
        # more motors than components: the last active joints join as joint coordinates
        coords = Stack(coords, JointCoordinates(robot, list(robot.active_joints[-extra:])))
    if active:  # partial orientation by name (roll, pitch, yaw, xaxis_x, ...): coordinates, not rx, ry, rz
        coords = with_orientation_components(robot, coords, list(active) + list(switch_to or []))
    names = list(active) if active else list(coords.names[: robot.n_active])
    return coords, names


def given_start(robot: Robot, q0: Sequence[float] | None, scenario_q0: Sequence[float] | None = None) -> np.ndarray:
    """The start configuration (nq,) of a move given ``active`` or ``q0``: ``q0`` (one angle per joint [rad]), else
    the arm scenario's posture, else 0.4 rad on every joint (the all-zero pose is singular for most arms).
    """
    if q0 is not None:
        return robot.configuration(np.array(q0, dtype=float))
    if scenario_q0 is not None:
        return robot.configuration(np.array(scenario_q0))
    return robot.configuration(np.full(robot.nv, 0.4))


def simulate_tip_move(
    robot: Robot,
    *,
    scenario: ArmScenario | None = None,
    axes: str | None = None,
    active: Sequence[str] | None = None,
    switch_to: Sequence[str] | None = None,
    q0: Sequence[float] | None = None,
    step_m: float = 0.01,
    duration_s: float = 2.0,
    pole_rad_s: float = 10.0,
    policy: str = "raise",
    engine: str = "pinocchio",
    substeps: int | None = None,
    on_advice: Callable[[AdvisedChoice], None] | None = None,
    limits: SizeLimits | None = None,
    orientation: bool = False,
    compensation: str | None = None,
) -> TipMove:
    """Step the first active component of an arm by ``step_m`` and hold: what ``uos simulate`` runs.

    Args:
        robot: the arm and its passive joints.
        scenario: the arm's scenario (:data:`~underactuated_os.studies.arms.ARM_SCENARIOS`), if it has one: its
            posture is a start of the advisor's search when its passive joints are the robot's, and the start
            posture with ``active`` and no ``q0``.
        axes: Cartesian components of the tip (default: those it can move along).
        active: the active components (default, with no ``q0`` either: the advisor's choice).
        switch_to: the components the ``"switch"`` policy makes active.
        q0: the start posture, one angle per joint [rad] (default: the advisor's, or the scenario's, or 0.4 each).
        step_m: the move of the first active component [m or rad].
        duration_s: simulated time [s].
        pole_rad_s: the triple pole of the gains [rad/s].
        policy: near a dynamic singularity: ``"raise"``, ``"brake"`` or ``"switch"``.
        engine: the simulation engine.
        substeps: integration steps per control period (default: chosen from the plant's stiffness).
        on_advice: called with the advisor's choice before the run starts (``uos simulate`` prints it there, so
            that it is shown even when the run then fails).
        limits: the most memory and time the run may need (:class:`~underactuated_os.sizes.SizeLimits`).
        orientation: let the advisor also offer the tip's roll, pitch and yaw (see
            :func:`~underactuated_os.advisor.advise`).
        compensation: the controller's dry-friction compensation (:func:`move_compensation`; default
            :data:`DEFAULT_COMPENSATION`), in the advisor's look-aheads too; nothing on an arm without dry friction.

    Returns:
        :class:`TipMove`.

    Raises:
        NoRegularChoice: the advisor chose, ``policy`` is ``"raise"`` and the predicted run of each of its best
            choices meets a singularity or diverges.
        what :func:`~underactuated_os.simulation.simulate` raises (a singularity, a divergence), and
        :class:`~underactuated_os.exceptions.CoordinateError` for active components that do not exist or cannot be
        active together.
    """
    compensation = DEFAULT_COMPENSATION if compensation is None else compensation
    move_compensation(robot, compensation)  # checks the name before any work
    scenario_start = scenario is not None and list(scenario.passive) == list(robot.passive_joints)
    advised = None
    if not active and q0 is None:  # the advisor chooses the active components and the start posture
        check_reach(robot, None, None, step_m)
        starts = [np.array(scenario.q0)] if scenario_start else []
        advised = advised_choice(robot, axes=axes, starts=starts, step_m=step_m, duration_s=duration_s,
                                 pole_rad_s=pole_rad_s, brakes=engine != "mujoco", orientation=orientation,
                                 compensation=compensation)
        if policy == "raise" and not advised.verified:
            # the model predicts that every tried choice's run stops at a singularity or diverges: say so, set by set
            raise NoRegularChoice(robot.name, robot.passive_joints, advised.rejected, tolerance=CONVERGED_TOL,
                                  duration_s=duration_s)
        if on_advice is not None:
            on_advice(advised)
        coords, names, q_start = advised.choice.coords, list(advised.choice.components), advised.choice.q
    else:
        coords, names = given_coords(robot, axes, active, switch_to)
        q_start = given_start(robot, q0, scenario.q0 if scenario_start else None)
    settle = advised is not None and advised.settle
    rows = coords.index(names)  # the controller's active_rows
    if advised is None and isinstance(coords, Cartesian | Stack):
        check_reach(robot, names[0], q_start, step_m)
    reference = step_reference(coords.value(q_start)[rows], step_m, duration_s)
    stuck = stuck_policy(robot)
    ctrl, run = move_supervisor(robot, coords, names, q_start, reference, pole_rad_s, settle=settle, policy=policy,
                                switch_to=switch_to, stuck=stuck, compensation=compensation)
    bare = run is ctrl  # else the supervisor holds the reference and the policy
    # "compiled": the plant's period in C, the loop (singularity checks and policies included) in Python
    log = simulate(robot, run, q_start, None, duration_s, CONTROL_DT_S, reference=reference if bare else None,
                   policy=policy if bare else "raise", switch_to=switch_to if bare else None, engine=engine,
                   substeps=substeps, limits=limits)
    return TipMove(robot, coords, tuple(names), np.array(ctrl.active_rows), q_start, reference.goal.copy(), log,
                   engine, advised, meta={"controller": type(ctrl).__name__, "stuck_policy": stuck,
                                          "compensation": compensation if ctrl.friction_compensation else "none"})
