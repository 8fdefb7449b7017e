r"""``simulate_batch``: N plants that differ in their parameters, references, sensor draws and initial states,
stepped together in numpy, each plant's log equal to its own :func:`~underactuated_os.simulation.simulate`.

Per control period, for every plant at once: the joint-limit reports, the sensors (noise drawn from each plant's
own generator, as the scalar run draws it), the reference, the controller's law on the nominal model at the plant's
measured state (:class:`~.law.BatchLaw`), the torque limit, the log row; then the stiffness re-checks of each
plant's :class:`~underactuated_os.simulation.StepControl` (called for the plants that are due), the period by
classical RK4 on the taped dynamics (:class:`~.symbolic.TapedPlants`, the stage values of
:class:`~underactuated_os.simulation.integrators.FreeRK4`) and the per-period energy guard.

The batch runs what it can run exactly; a plant whose run leaves that envelope during the run (the controller would
raise at a singularity, the guard would reject a period, the automatic substeps would grow, the state is no longer
finite, a threshold is met within round-off) is run again from the start by ``simulate`` itself, so every plant's
log and error are the scalar run's (:attr:`BatchResult.rerun` says which and why). What the batch does not run at
all (brakes, launches, the brake and switch policies, path tracking and point-to-point supervisors, the adaptive
controller, other engines, branched arms, other joints, plants with dry friction, a controller with dry-friction
compensation or locked passive joints) is refused up front with
:class:`~underactuated_os.exceptions.BatchUnsupported`, which names what to use instead.
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..controllers.operational_space import OperationalSpaceController
from ..controllers.supervisor import TrackingSupervisor
from ..exceptions import BatchUnsupported, StiffnessError, UnderactuatedError
from ..model import Robot
from ..simulation import Sensor, SimulationLog, StepControl, simulate
from ..simulation.limits import LimitMonitor, effort_limits
from ..simulation.run_size import check_run_size
from ..simulation.simulator import prepare_run
from ..sizes import SizeLimits
from .compiled import require_numba, run_group_compiled
from .dynamics import check_kinematics, joint_axes
from .law import BatchLaw
from .logs import closed_loop_poles, plant_log
from .sensing import BatchSensors
from .symbolic import TapedPlants

__all__ = ["BatchResult", "simulate_batch"]

RUN_ERRORS = (UnderactuatedError, np.linalg.LinAlgError, FloatingPointError)
"""The errors of a plant's run that :class:`BatchResult` holds (others propagate)."""

_ENERGY_REL, _ENERGY_ABS = 0.05, 1e-10  # the guard of simulation/stiffness.py
_GUARD_MARGIN = 1e-12  # relative: a period this close to the guard's bound is left to the scalar run
_SCREEN_MARGIN = 1e-3  # relative: a stiffness screen this close to its bound is left to the scalar run


@dataclass
class BatchResult:
    """The runs of a batch, in the plants' order.

    Attributes:
        logs: each plant's :class:`SimulationLog` (for a failed run, the log so far, as ``error.log``, or None).
        errors: the exception each plant's run raised (a ``simulate`` error), or None.
        rerun: ``{plant index: reason}`` of the plants run again by ``simulate`` (see the module doc).
    """

    logs: list[SimulationLog | None]
    errors: list[Exception | None]
    rerun: dict[int, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.logs)


def _supervisor_of(controller, reference, i: int):
    if isinstance(controller, OperationalSpaceController):
        return controller, (reference[i] if isinstance(reference, Sequence) else reference)
    return controller, None


def _check_supervisor(sup) -> None:
    if type(sup) is not TrackingSupervisor:
        raise BatchUnsupported("controller", type(sup).__name__, "an OperationalSpaceController with a reference, or "
                               "a TrackingSupervisor (the batch runs operational-space tracking only)",
                               "Run path tracking, point-to-point and other supervisors with simulate(...) per plant.")
    for name, value, what in (("launch", sup.launch, "a braked launch"), ("stop_when", sup.stop_when, "stop_when"),
                              ("policy", None if sup.policy == "raise" else sup.policy, "the brake/switch policy")):
        if value is not None:
            raise BatchUnsupported(name, value, f"no {what} in a batch (policy 'raise', no launch, no stop_when)",
                                   "Run it with simulate(...) per plant.")


def _gc_paused(f):
    """``f`` with the cyclic garbage collector paused during the call (the batch allocates many small objects and
    no cycles: the collections it would trigger traverse the whole heap, numba's included, some 5 % of a run).
    """
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        enabled = gc.isenabled()
        gc.disable()
        try:
            return f(*args, **kwargs)
        finally:
            if enabled:
                gc.enable()
    return wrapper


@_gc_paused
def simulate_batch(
    plants: Sequence[Robot],
    controller: OperationalSpaceController | TrackingSupervisor,
    q0,
    v0=None,
    duration: float = 1.0,
    control_dt: float = 0.002,
    *,
    reference: Callable | Sequence[Callable] | None = None,
    substeps: int | None = None,
    sensor: Sensor | Sequence[Sensor | None] | None = None,
    torque_limit=None,
    limits: SizeLimits | None = None,
    jit: bool = False,
) -> BatchResult:
    """Run N closed loops at once, each as ``simulate(plants[i], controller, q0[i], v0[i], duration, control_dt,
    reference=..., substeps=..., sensor=..., torque_limit=...)`` would (engine ``"pinocchio"``).

    Args:
        plants: the N simulated arms: one serial arm of revolute and prismatic joints, its plants differing in
            inertial parameters, payloads, rotor inertia and viscous friction (:meth:`Robot.perturbed`,
            ``with_payload``; dry friction is refused).
        controller: an :class:`OperationalSpaceController` on the nominal model (each plant gets its own integral)
            with ``reference``, or a :class:`TrackingSupervisor` (policy ``"raise"``, no launch, no stop_when).
        q0: initial configuration, shape (nq,) for all or (N, nq); v0: initial velocities, (nv,) or (N, nv).
        duration, control_dt, substeps, limits: as for ``simulate`` (one value for every plant).
        reference: ``reference(t) -> (x_d, xd_d, xdd_d)``, one for all or a sequence of N.
        sensor: a :class:`Sensor` for all, or a sequence of N (``None`` entries: exact measurements).
        torque_limit: as for ``simulate``, for all, or a list of N of them (``None`` entries: the URDF's).
        jit: run the whole loop compiled with numba (:mod:`.compiled`, the ``batch-jit`` extra; or ``"jit"``):
            the periods, sensors, law, guards and logging of every plant in one compiled function, the same
            arithmetic (each log still equal to its own ``simulate``); the compilation (some 10 to 60 s per arm and
            coordinate set) is cached on disk, later processes load it in well under a second. False: numpy only.

    Returns:
        A :class:`BatchResult`: each plant's log and error as its own ``simulate`` gives them.

    Raises:
        BatchUnsupported: what the batch does not run (see the module doc); the message names what to use.
        InvalidArgument, DurationMismatch, ResourceLimitError: as ``simulate`` for any plant's arguments.
    """
    plants = list(plants)
    if jit:
        require_numba()
    if not plants:
        raise BatchUnsupported("plants", plants, "at least one plant", "Pass a list of Robot objects.")
    N = len(plants)
    q0 = np.asarray(q0, dtype=float)
    q0s = q0 if q0.ndim == 2 else np.broadcast_to(q0, (N, q0.size))
    v0s = None if v0 is None else np.broadcast_to(np.asarray(v0, dtype=float), (N, plants[0].nv))
    sensors = list(sensor) if isinstance(sensor, list | tuple) else [sensor] * N
    tlimits = list(torque_limit) if isinstance(torque_limit, list) else [torque_limit] * N
    if len(q0s) != N or len(sensors) != N or len(tlimits) != N:
        raise BatchUnsupported("q0/sensor/torque_limit", f"{len(q0s)}/{len(sensors)}/{len(tlimits)} entries",
                               f"one for all plants or one per plant ({N})", "Pass arrays of N rows or lists of N.")
    if isinstance(reference, Sequence) and len(reference) != N:
        raise BatchUnsupported("reference", f"{len(reference)} references", f"one or {N}", "Pass one per plant.")
    runs = []
    for i, plant in enumerate(plants):
        if plant.dry_friction is not None:
            raise BatchUnsupported("plants", plant.name, "plants without dry friction (the batch integrates viscous "
                                   "friction only; stick-slip is event-exact in simulate)",
                                   "Run plants with dry friction with simulate(...) per plant.")
        ctrl, ref = _supervisor_of(controller, reference, i)
        sup, q, v, limit, n_steps, _ = prepare_run(plant, ctrl, q0s[i], None if v0s is None else v0s[i], duration,
                                                   control_dt, substeps, reference=ref, torque_limit=tlimits[i],
                                                   limits=limits)
        _check_supervisor(sup)
        source = None if limit is None else "torque_limit"
        if limit is None:
            limit = effort_limits(plant)
            source = None if limit is None else "urdf effort"
        runs.append({"sup": sup, "q": q, "v": v, "limit": limit, "source": source, "ref": ref})
    closed_loop_poles(runs)
    law = BatchLaw(runs[0]["sup"].controller)
    joint_axes(plants[0])  # refuses the joints and trees the batch does not take, before anything runs
    check_kinematics(plants)
    result = BatchResult([None] * N, [None] * N, {})
    steps: list[StepControl | None] = []
    for i, plant in enumerate(plants):
        step = StepControl(plant, control_dt, substeps, engine="pinocchio")
        try:
            step.start(runs[i]["q"], runs[i]["v"])
            if substeps is None and step.substeps > 4:
                check_run_size(plant, len(runs[i]["sup"].coords.names), n_steps, step.substeps, limits,
                               value=duration)
        except StiffnessError:
            result.rerun[i] = "the explicit substeps are unstable for this plant"
            step = None
        steps.append(step)
    groups: dict[int, list[int]] = {}
    for i, step in enumerate(steps):
        if step is not None:
            groups.setdefault(step.substeps, []).append(i)
    for m, idx in groups.items():
        _run_group(plants, runs, steps, idx, m, law, sensors, n_steps, float(control_dt), result,
                   {"control_dt_s": control_dt, "substeps": substeps, "duration_s": duration}, jit)
    for i in sorted(result.rerun):
        ctrl, ref = _supervisor_of(controller, reference, i)
        try:
            result.logs[i] = simulate(plants[i], ctrl, q0s[i], None if v0s is None else v0s[i], duration, control_dt,
                                      reference=ref, substeps=substeps, sensor=sensors[i], torque_limit=tlimits[i],
                                      limits=limits)
        except RUN_ERRORS as e:
            result.errors[i] = e
            result.logs[i] = getattr(e, "log", None)
    return result


def _run_group(plants, runs, steps, idx, m: int, law: BatchLaw, sensors, n_steps: int, dt: float,
               result: BatchResult, meta0: dict, jit: bool = False) -> None:
    """The plants ``idx`` (all with ``m`` substeps) stepped together; their logs, or their reruns, into result."""
    G = len(idx)
    group = [plants[i] for i in idx]
    if jit:
        run_group_compiled(plants, runs, steps, idx, m, law, sensors, n_steps, dt, result, meta0)
        return
    dyn = TapedPlants(group)
    ref_plant = group[0]
    n, r = ref_plant.nv, ref_plant.n_active
    rows = n_steps + 1
    q = np.array([runs[i]["q"] for i in idx])
    v = np.array([runs[i]["v"] for i in idx])
    limit = np.array([np.full(r, np.inf) if runs[i]["limit"] is None else runs[i]["limit"] for i in idx])
    has_limit = np.array([runs[i]["limit"] is not None for i in idx])
    monitors = [LimitMonitor(p) for p in group]
    watch = any(mon.active for mon in monitors)
    v_lim = np.array([mon.v_limit for mon in monitors])
    q_lo, q_hi = _position_bounds(monitors, ref_plant.nq)
    sensing = BatchSensors([sensors[i] for i in idx], group, dt, rows)
    refs: dict[int, tuple[Callable, list[int]]] = {}
    for k, i in enumerate(idx):
        ref = runs[i]["sup"].reference
        refs.setdefault(id(ref), (ref, []))[1].append(k)
    k_comp = law.k
    log_q, log_v, log_tau = np.zeros((rows, G, n)), np.zeros((rows, G, n)), np.zeros((rows, G, r))
    log_p, log_e, log_meas = np.zeros((rows, G, k_comp)), np.zeros((rows, G, r)), np.zeros((rows, G))
    log_xd, log_xdd, log_sat = np.zeros((rows, G, r)), np.zeros((rows, G, r)), np.zeros((rows, G), dtype=bool)
    ok = np.ones(G, dtype=bool)
    reasons: dict[int, str] = {}

    def drop(mask, why: str):
        for k in np.flatnonzero(mask & ok):
            reasons.setdefault(k, why)
        ok[mask] = False

    law.reset(G)
    active = ref_plant.active_idx
    q_checked, estimated_at = q.copy(), np.zeros(G, dtype=int)
    h = dt / m
    hh = 0.5 * h
    energy = None  # (E, T) at the current state, from the period's first stage
    pending = None  # (E0, T0, q0, tau) of the last period, checked at the next first stage
    with np.errstate(all="ignore"):
        for i in range(rows):
            t = i * dt
            if watch:
                over = np.abs(v) > v_lim
                flag = over.any(axis=1) | (q < q_lo).any(axis=1) | (q > q_hi).any(axis=1)
                for k in np.flatnonzero(flag & ok):
                    monitors[k].check(t, q[k], v[k])
            q_m, v_m = sensing.measure(i, q, v)
            x_des, xd_des, xdd_des = (np.zeros((G, r)) for _ in range(3))
            for ref, ks in refs.values():
                vals = [np.asarray(a, dtype=float).reshape(-1) for a in ref(t)]
                for arr, val in zip((x_des, xd_des, xdd_des), vals, strict=True):
                    arr[ks] = val
            finite = np.isfinite(x_des).all(1) & np.isfinite(xd_des).all(1) & np.isfinite(xdd_des).all(1)
            drop(~finite, "a reference that is not finite")
            tau, p, e, measure, good = law.step(q_m, v_m, x_des, xd_des, xdd_des, dt, ok)
            drop(~good, "the controller meets a singularity threshold")
            clipped = np.clip(tau, -limit, limit)
            log_sat[i] = has_limit & np.any(clipped != tau, axis=1)
            tau = clipped
            log_q[i], log_v[i], log_tau[i], log_p[i], log_e[i], log_meas[i] = q, v, tau, p, e, measure
            log_xd[i], log_xdd[i] = x_des, xd_des
            if i == n_steps:
                break
            u = np.zeros((G, n))
            u[:, active] = tau
            if i and i % steps[idx[0]].recheck_periods == 0:
                _recheck(dyn, steps, idx, q, v, u, i, q_checked, estimated_at, ok, drop, h)
            q0_, v0_ = q, v
            for s in range(m):
                a1, kin, pot = dyn.forward(q, v, u)
                if s == 0:
                    energy = (kin + pot, kin)
                    if pending is not None:
                        drop(_rejected(pending, energy, q0_, active), "the energy guard would reject a period")
                    pending = (energy[0], energy[1], q0_, tau)
                a2 = dyn.forward(q + hh * v, v + hh * a1, u)[0]
                a3 = dyn.forward(q + hh * v + hh * hh * a1, v + hh * a2, u)[0]
                a4 = dyn.forward(q + h * v + h * hh * a2, v + h * a3, u)[0]
                q, v = q + h * v + (h * h / 6.0) * (a1 + a2 + a3), v + (h / 6.0) * (a1 + 2 * a2 + 2 * a3 + a4)
            bad = ~(np.isfinite(q).all(1) & np.isfinite(v).all(1))
            drop(bad, "the state is no longer finite")
            q[bad], v[bad] = q0_[bad], v0_[bad]
        if pending is not None and n_steps > 0:
            _, kin, pot = dyn.forward(q, v, np.zeros_like(v))
            drop(_rejected(pending, (kin + pot, kin), q, active), "the energy guard would reject a period")
    for k, i in enumerate(idx):
        if not ok[k]:
            result.rerun[i] = reasons.get(k, "left the batch")
            continue
        steps[i].period = n_steps
        result.logs[i] = plant_log(plants[i], runs[i], steps[i], monitors[k], dt, meta0, {
            "q": log_q[:, k], "v": log_v[:, k], "tau": log_tau[:, k], "p": log_p[:, k], "x_des": log_xd[:, k],
            "xd_des": log_xdd[:, k], "error": log_e[:, k], "measure": log_meas[:, k], "saturated": log_sat[:, k]})


def _position_bounds(monitors, nq: int) -> tuple[np.ndarray, np.ndarray]:
    """The position limits each plant's LimitMonitor watches, (G, nq) each, -inf / inf where it watches none."""
    lo, hi = np.full((len(monitors), nq), -np.inf), np.full((len(monitors), nq), np.inf)
    for k, mon in enumerate(monitors):
        lo[k, mon.idx_q], hi[k, mon.idx_q] = mon.lower, mon.upper
    return lo, hi


def _recheck(dyn, steps, idx, q, v, u, period, q_checked, estimated_at, ok, drop, h) -> None:
    """The stiffness re-checks of :meth:`StepControl.before_period` that are due at ``period``, mirrored: its cheap
    tests vectorized, then its screen (the linearization's infinity norm, which bounds the stiffness, clears the step
    with a factor 2) on the batched dynamics, the derivatives by central differences. A plant whose screen does not
    clear by a wide margin (where the scalar run would estimate the stiffness again, and might change its substeps)
    is left to ``simulate``; a cleared screen changes nothing but the mirrored state.
    """
    s0 = steps[idx[0]]
    rate = np.array([steps[i].rate_max_1_s for i in idx])
    moved = np.abs(q - q_checked).max(axis=1) > s0.recheck_rad
    thin = rate * h > 0.5 * s0.h_lambda_max
    old = period >= estimated_at + 5 * s0.recheck_periods
    due = (moved | thin | old) & ok
    if not due.any():
        return
    k = np.flatnonzero(due)
    norm = _linearization_norm(dyn, q[k], v[k], u[k], k)
    clear = norm * h <= 0.5 * s0.h_lambda_max * (1.0 - _SCREEN_MARGIN)
    q_checked[k] = q[k]
    estimated_at[k] = period
    bad = np.zeros(len(idx), dtype=bool)
    bad[k[~clear]] = True
    drop(bad, "the stiffness re-check would estimate the stiffness again")


def _linearization_norm(dyn, q, v, u, rows) -> np.ndarray:
    r"""The infinity norm of :math:`A = [[0, I], [\partial a/\partial q, \partial a/\partial v]]` of the plants
    ``rows`` at (q, v, u), by central differences (a relative error of some 1e-8, far inside the screen's margin).
    """
    n = q.shape[1]
    sub = dyn.subset(rows)
    row_sums = np.zeros((len(q), n))
    for X, other, first in ((q, v, True), (v, q, False)):
        for j in range(n):
            eps = 1e-6 * np.maximum(1.0, np.abs(X[:, j]))
            Xp, Xm = X.copy(), X.copy()
            Xp[:, j] += eps
            Xm[:, j] -= eps
            ap = sub.forward(Xp, other, u)[0] if first else sub.forward(other, Xp, u)[0]
            am = sub.forward(Xm, other, u)[0] if first else sub.forward(other, Xm, u)[0]
            row_sums += np.abs((ap - am) / (2 * eps)[:, None])
    return np.maximum(1.0, row_sums.max(axis=1))


def _rejected(pending, energy, q1, active) -> np.ndarray:
    """Where the energy guard would reject the last period, or is too close to its bound to tell."""
    e0, t0, q0, tau = pending
    e1, t1 = energy
    work = np.einsum("ni,ni->n", tau, (q1 - q0)[:, active])
    excess = e1 - e0 - work
    bound = _ENERGY_REL * (t0 + t1) + _ENERGY_ABS * (1.0 + np.abs(e0))
    margin = _GUARD_MARGIN * (1.0 + np.abs(e0) + np.abs(e1) + t0 + t1 + np.abs(work))
    return ~(excess <= bound - margin)
