r"""Closed-loop simulation of an arm with passive joints and holding brakes: one loop for every engine.

The plant obeys eq. (1) with :math:`u = [\tau; 0]` and viscous friction on every joint. The controller's torque is
held constant over each control period (zero-order hold); the engine (:mod:`.plant`) advances the state over the
period (the Pinocchio engine by classical RK4 at ``control_dt / substeps``, see :mod:`.integrators`; the substeps
chosen from the plant's stiffness unless given, see :mod:`.stiffness`). The loop here is the same for every engine:
the brake schedule and its delays, the sensors, the hardware between the controller and the plant (``hardware=``:
motors, encoders, delays, :mod:`.hardware`), the supervisor and its singularity policies, the torque limit
(``torque_limit=``, else the URDF's effort limits), the joint-limit reports (:mod:`.limits`), the events and the
log. When the plant's state diverges, the error names the cause (:func:`divergence_cause`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..controllers.operational_space import OperationalSpaceController
from ..controllers.supervisor import POLICIES, Supervisor, TrackingSupervisor, start_run
from ..exceptions import (
    DynamicSingularityError,
    EngineError,
    InvalidArgument,
    SimulationError,
    StiffnessError,
    UnderactuatedError,
)
from ..kinematics import Launch
from ..model import Robot
from ..sizes import SizeLimits
from .arguments import check_brakes, check_run
from .disturbance import Disturbance, Wrench
from .hardware import Hardware
from .hardware_run import hardware_plant, start_hardware
from .limits import LimitMonitor, TorqueLimit, effort_limits
from .log import SimulationLog
from .plant import Plant
from .run_size import check_run_size
from .sensors import Sensor, SensorState
from .stiffness import closed_loop_pole

__all__ = ["Brakes", "control_step", "divergence_cause", "prepare_run", "simulate"]

_F64 = np.dtype(np.float64)


@dataclass(frozen=True)
class Brakes:
    """Holding brakes of the passive joints: initial state, scheduled commands and actuation delays.

    Attributes:
        engaged: whether the brakes hold at t = 0.
        release_at: time of the release command [s] (None: never).
        engage_at: time of the engage command [s] (None: never).
        release_delay: delay between a release command and the joints coming free [s].
        engage_delay: delay between an engage command and the joints locking [s].
    """

    engaged: bool = False
    release_at: float | None = None
    engage_at: float | None = None
    release_delay: float = 0.0
    engage_delay: float = 0.0

    def __post_init__(self):
        check_brakes(self)  # InvalidArgument: a time or delay that is NaN, negative, ...


def _check_compatible(plant: Robot, model: Robot) -> None:
    if plant.joint_names != model.joint_names or plant.passive_joints != model.passive_joints:
        raise UnderactuatedError(
            f"plant ({plant.name}: joints {list(plant.joint_names)}, passive {list(plant.passive_joints)}) and "
            f"controller model ({model.name}: joints {list(model.joint_names)}, passive "
            f"{list(model.passive_joints)}) must have the same joints and passive joints"
        )


def prepare_run(plant: Robot, controller, q0, v0, duration: float, control_dt: float, substeps: int | None, *,
                reference=None, launch=None, stop_when=None, policy: str = "raise", switch_to=None,
                torque_limit=None, limits=None):
    """Validate a run's arguments and wrap a bare controller in its supervisor (shared by the engines).

    ``duration`` must be a whole number of ``control_dt`` and the run's size must fit ``limits``
    (:mod:`.run_size`).

    Returns:
        (supervisor, q0, v0, torque limit array or None, number of control periods, substeps as an int or None
        for the automatic choice).

    Raises:
        InvalidArgument: a setting out of its domain (:func:`.arguments.check_run`); DurationMismatch (one) when
            the duration is not a whole number of periods.
        ResourceLimitError: the run would need more memory or time than ``limits`` allow.
    """
    duration, control_dt, substeps, limit, n_steps = check_run(duration, control_dt, substeps, torque_limit,
                                                               plant.n_active, policy, POLICIES)
    if isinstance(controller, OperationalSpaceController):
        if reference is None:
            raise InvalidArgument("reference", None, "an OperationalSpaceController needs a reference",
                                  "Pass reference=... (e.g. Step(target)).")
        controller.dt = float(control_dt)
        sup: Supervisor = TrackingSupervisor(controller, reference, launch=launch, stop_when=stop_when,
                                             policy=policy, switch_to=switch_to)
    else:
        sup = controller
        if any(x is not None for x in (reference, launch, stop_when, switch_to)) or policy != "raise":
            given = [(n, x) for n, x in (("reference", reference), ("launch", launch), ("stop_when", stop_when),
                                         ("switch_to", switch_to)) if x is not None] or [("policy", policy)]
            raise InvalidArgument(*given[0], "reference, launch, stop_when and the policy belong to the supervisor "
                                  "when a supervisor is passed", "Give them to the supervisor instead.")
        if hasattr(sup, "set_control_dt"):
            sup.set_control_dt(float(control_dt))
    _check_compatible(plant, sup.robot)
    q = np.array(plant.check_q(q0, "q0"), dtype=float)
    v = np.zeros(plant.nv) if v0 is None else np.array(plant.check_v(v0, "v0"), dtype=float)
    check_run_size(plant, len(sup.coords.names), n_steps, 4 if substeps is None else int(substeps), limits,
                   value=duration)
    return sup, q, v, limit, n_steps, substeps


def control_step(sup, log: SimulationLog, i: int, t: float, q, v, q_meas, v_meas, engaged: bool, limit):
    """One supervisor step on the measured state, the torque limited (``limit``: a :class:`~.limits.TorqueLimit`,
    an array of shape (r,), inf where none, or None), its events and row logged (all engines).

    Returns:
        (the supervisor's output, the applied torque).
    """
    out = sup.step(t, q_meas, v_meas, engaged)
    tau = out.tau
    if type(tau) is not np.ndarray or tau.dtype is not _F64:  # np.asarray returns a float64 array as it is
        tau = np.asarray(tau, dtype=float)
    saturated = False
    if limit is not None:
        tau, saturated = (limit if isinstance(limit, TorqueLimit) else TorqueLimit(limit)).apply(tau)
    if out.events:
        log.events.extend({"t": t, **e} for e in out.events)
    log.record(i, t, q, v, tau, out, engaged, saturated)
    return out, tau


def simulate(
    plant: Robot,
    controller: OperationalSpaceController | Supervisor,
    q0: np.ndarray,
    v0: np.ndarray | None = None,
    duration: float = 1.0,
    control_dt: float = 0.002,
    *,
    reference: Callable | None = None,
    substeps: int | None = None,
    brakes: Brakes | None = None,
    launch: Launch | None = None,
    sensor: Sensor | None = None,
    torque_limit: float | Sequence[float] | None = None,
    stop_when: Callable | None = None,
    policy: str = "raise",
    switch_to: Sequence[str] | None = None,
    engine: str | Plant = "pinocchio",
    limits: SizeLimits | None = None,
    disturbance: Callable | Wrench | Sequence[Wrench] | None = None,
    hardware: Hardware | None = None,
) -> SimulationLog:
    """Run a closed loop and return its log.

    Args:
        plant: the simulated arm (it may carry a payload the controller does not know).
        controller: an :class:`OperationalSpaceController` (with ``reference``) or a supervisor; the run starts
            it afresh (:func:`~underactuated_os.controllers.supervisor.start_run`: its PID integrals cleared,
            a breakaway hysteresis disengaged, an on-line estimate back to its initial value), so an integral
            set beforehand is not kept.
        q0: initial configuration, shape (nq,); v0: initial velocities (default zero), shape (nv,).
        duration: simulated time [s], a whole number of control periods.
        control_dt: control period, zero-order hold [s]; the controller's integrator uses it (the run sets the
            controllers' ``dt`` to it).
        reference: ``reference(t) -> (x_d, xd_d, xdd_d)`` when ``controller`` is an operational-space controller.
        substeps: integration steps per control period (RK4 steps for the Pinocchio and compiled engines, MuJoCo
            steps for MuJoCo); None (default) chooses them from the plant's stiffness: 4, or more for a stiff plant
            (h times its fastest mode <= 2.0, re-checked along the run; :mod:`underactuated_os.simulation.stiffness`).
            ``log.meta`` records the choice (``substeps``, ``substeps_mode``, ``substeps_history``) and the
            stiffness met (``stiffness_1_s``, ``damping_rate_1_s``, ``h_lambda``).
        brakes: brake state and schedule (default: released; with a launch, here or in the supervisor: engaged,
            released at its end).
        launch: a braked acceleration phase (Sec. II-C); ``q0`` should then be ``launch.q_start``.
        sensor: encoder quantization and noise (default: exact measurements).
        torque_limit: symmetric limit on each active torque [N m], a number or shape (r,). Default: the URDF's
            effort limits of the active joints (``robot.model.effortLimit``; ``+inf`` or ``0`` means none).
        stop_when: ``stop_when(t, q, v, output) -> str | None`` that ends the run early with a reason.
        policy: what to do near a dynamic singularity: ``"raise"``, ``"brake"`` or ``"switch"`` (to the components
            ``switch_to``); see :class:`~underactuated_os.controllers.supervisor.TrackingSupervisor`.
        switch_to: the components the ``"switch"`` policy makes active.
        engine: the plant's physics: ``"pinocchio"`` (RK4 on ``pin.aba``), ``"compiled"`` (the same RK4 period
            generated to C by :func:`underactuated_os.engines.compiled.compile_plant`: CasADi and a C compiler
            needed, compiled once and cached; braked periods stay in Python), ``"mujoco"`` (MuJoCo built from the
            same URDF, :mod:`underactuated_os.engines.mujoco`; no brakes), another registered engine's name, or a
            :class:`~underactuated_os.simulation.plant.Plant` object.
        limits: the most memory and time the run may need (:class:`~underactuated_os.sizes.SizeLimits`; default
            2 GB and a day; ``UNLIMITED`` lifts them), checked before the log is allocated.
        disturbance: ``disturbance(t, q, v) -> (nv,)`` generalized forces [N m or N] on every joint added to the
            plant's, evaluated at each period's start on the plant's state and held over the period
            (:mod:`underactuated_os.simulation.disturbance`; engines ``"pinocchio"`` and ``"mujoco"``). Or a wrench at
            a frame: ``Wrench(frame, force_N, torque_N_m, t_start_s, t_end_s)`` (world axes, entering as ``J^T w``),
            a list of them, or ``f(t, q, v) -> Wrench``.
        hardware: motors (torque limit, lag, noise, rotor inertia), encoders and delays per joint
            (:class:`~underactuated_os.simulation.hardware.Hardware`; default None, the ideal). ``log.meta
            ["hardware"]`` records it, ``log.tau_applied`` the torque the plant got.

    Returns:
        The :class:`SimulationLog`; ``log.meta["engine"]`` names the engine, ``log.meta["torque_limit_source"]``
        where the torque limit came from (``"torque_limit"``, ``"urdf effort"`` or None).

    Raises:
        DynamicSingularityError: the controller met a singularity (its ``log`` attribute holds the run so far).
        StiffnessError: the integration blew up because the step is too large for the plant's stiffness (an
            explicit ``substeps``); the message gives the stiffness, h*lambda and the substeps that would do.
        SimulationError: the state became non-finite or diverged for another cause (named: the torque, a
            singularity, the closed loop's gains), or a supervisor commanded brakes an engine does not model (its
            ``log`` attribute holds the run so far).
        EngineError: an unknown engine, or a brake schedule, braked launch or 'brake' policy for an engine
            without brakes.
        DurationMismatch: ``duration`` is not a whole number of ``control_dt``.
        ResourceLimitError: the run would need more memory or time than ``limits`` allow.
    """
    sup, q, v, limit, n_steps, substeps = prepare_run(
        plant, controller, q0, v0, duration, control_dt, substeps, reference=reference, launch=launch,
        stop_when=stop_when, policy=policy, switch_to=switch_to, torque_limit=torque_limit, limits=limits)
    limit_source = None if limit is None else "torque_limit"
    if limit is None:
        limit = effort_limits(plant)
        limit_source = None if limit is None else "urdf effort"
    if brakes is not None and not isinstance(brakes, Brakes):
        raise InvalidArgument("brakes", brakes, "it must be a Brakes object or None",
                              "Pass brakes=Brakes(engaged=..., release_at=..., engage_at=...).")
    hw = start_hardware(hardware, plant, control_dt, substeps, sensor)  # None: ideal, the run without hardware
    if hw is not None and hw.holds > 1:  # the engine steps through every hold of a period: its time, again
        check_run_size(plant, len(sup.coords.names), n_steps, hw.holds * (hw.substeps or 4), limits, value=duration)
    physics = hardware_plant(hw, engine, plant, control_dt, substeps)
    pushed = None if disturbance is None else Disturbance(disturbance, plant, physics)
    if not physics.has_brakes:
        _refuse_brakes(physics.engine, brakes, launch if launch is not None else getattr(sup, "launch", None), policy)
    if brakes is None:
        plan = launch if launch is not None else getattr(sup, "launch", None)
        brakes = Brakes(engaged=True, release_at=plan.t_release) if plan is not None else Brakes()
    N = n_steps + 1
    poles = [closed_loop_pole(c.pid) for c in _controllers(sup) if getattr(c, "pid", None) is not None]
    log = SimulationLog.empty(plant, sup, N, {
        "control_dt_s": control_dt, "substeps": substeps, "duration_s": duration, "engine": physics.engine,
        "closed_loop_pole_rad_s": max(poles) if poles else None,
        "gravity_m_s2": [float(g) for g in plant.model.gravity.linear],
        "torque_limit_source": limit_source,
        "torque_limit_N_m": None if limit is None else [float(x) if np.isfinite(x) else None for x in limit],
        **physics.meta, **({} if pushed is None else {"disturbance": "held over each control period"})})
    if hw is not None:  # its log.meta["hardware"] is written at the end, with the holds its motor limits clipped
        log.tau_applied = np.full((N, plant.n_active), np.nan)
    elif hardware is not None:  # ideal as given: recorded all the same, and said so
        log.meta["hardware"] = {**hardware.to_json(plant), "ideal": True}
    monitor = LimitMonitor(plant)
    clip = None if limit is None else TorqueLimit(limit)
    engaged = bool(brakes.engaged)
    if engaged and plant.n_passive:
        v[plant.passive_idx] = 0.0
    pending: list[tuple[float, bool]] = []  # (effective time, engaged)
    commands: list[tuple[float, bool]] = []
    if brakes.release_at is not None:
        commands.append((float(brakes.release_at), False))
    if brakes.engage_at is not None:
        commands.append((float(brakes.engage_at), True))
    commands.sort()
    sensor_state = SensorState(sensor, plant, control_dt)
    start_run(sup)  # the supervisor reset, the controllers' on-line estimates back to their initial values
    eps = 1e-9 * control_dt
    count = 0

    def _command(t_cmd: float, engage: bool, source: str):
        delay = brakes.engage_delay if engage else brakes.release_delay
        # a new command supersedes pending ones of the other kind (engage after release: the brake stays engaged)
        pending[:] = [item for item in pending if item[1] == engage]
        pending.append((t_cmd + delay, engage))
        log.events.append({"t": t_cmd, "kind": "brake_command", "engage": engage, "source": source})

    i = 0
    try:
        try:
            physics.reset(q, v)  # the automatic substeps are chosen here; an unstable explicit step is refused
        except StiffnessError as e:
            raise e.at(0.0) from e
        chosen = getattr(physics, "substeps", None)
        if substeps is None and isinstance(chosen, int) and chosen > 4:  # a stiff plant: its time, re-estimated
            check_run_size(plant, len(sup.coords.names), n_steps, chosen, limits, value=duration)
        # the per-period calls hoisted (no attribute look-ups in the loop); the exact sensor and the monitor of an
        # arm without limits are skipped (their calls return the state as it is, and no events)
        state, check, measure, advance = physics.state, monitor.check, sensor_state.measure, physics.advance
        has_brakes, events, exact, watch = physics.has_brakes, log.events, sensor_state.exact, monitor.active
        for i in range(N):
            t = i * control_dt
            while commands and commands[0][0] <= t + eps:
                tc, eng = commands.pop(0)
                _command(tc, eng, "schedule")
            if pending:
                for item in sorted(pending):
                    if item[0] <= t + eps:
                        pending.remove(item)
                        if item[1] != engaged:
                            engaged = item[1]
                            if engaged:
                                physics.lock()
                            events.append({"t": t, "kind": "brake", "engaged": engaged})
            q, v = state()
            if watch:
                new = check(t, q, v)
                if new:
                    events += new
            q_m, v_m = (q, v) if exact else measure(q, v)
            if hw is not None:
                q_m, v_m = hw.measure(q_m, v_m)
            # The last sample is evaluated like the others (for its log row); its torque is never applied.
            out, tau = control_step(sup, log, i, t, q, v, q_m, v_m, engaged, clip)
            command = out.brake_command
            if command is not None:
                if command and not has_brakes:
                    raise SimulationError(
                        f"the supervisor commanded the brakes at t = {t:.4f} s, and the {physics.engine} engine has "
                        "no brakes; use engine='pinocchio' for this run")
                if i < n_steps:
                    _command(t, bool(command), "controller")
            count = i + 1
            if i == n_steps:
                break
            if out.stop:
                events.append({"t": t, "kind": "stop", "reason": out.stop})
                break
            if pushed is not None:
                pushed.apply(t, q, v)
            try:
                if hw is None:
                    advance(tau, engaged)
                else:
                    log.tau_applied[i] = hw.advance(physics, tau, engaged, t)
            except StiffnessError as e:
                raise e.at(t + control_dt) from e
            except SimulationError as e:
                raise SimulationError(f"The run diverged at t = {t + control_dt:.4f} s: {e}; "
                                      f"{divergence_cause(plant, sup, tau, out, control_dt, _pushes(hw, pushed))}"
                                      ) from e
    except (DynamicSingularityError, SimulationError) as e:
        _finish_meta(log, monitor, count, physics, hw)
        log.attach_to(e, float(i * control_dt), count)
        raise
    _finish_meta(log, monitor, count, physics, hw)
    return log.truncated(count) if count < N else log


def _finish_meta(log: SimulationLog, monitor: LimitMonitor, count: int, physics: Plant, hw) -> None:
    """The engine's settings (the substeps it chose), the counts of saturated samples (the command's limit) and of
    samples beyond a velocity or position limit, and the holds each motor's own limit clipped, into ``log.meta``.
    """
    log.meta.update(physics.meta)
    log.meta["saturated_samples"] = int(np.count_nonzero(log.saturated[:count]))
    log.meta.update(monitor.meta())
    if hw is not None:
        log.meta["hardware"] = hw.meta()


def _controllers(sup) -> list:
    return list(sup.controllers()) if hasattr(sup, "controllers") else []


def _pushes(hw, pushed) -> list[str]:
    """The inputs of a run that act on the plant beside the controller's torque, named for a divergence's fix."""
    out = []
    if hw is not None and hw.noise_std.any():
        out.append(f"the motors' torque noise (std {float(hw.noise_std.max()):.4g} N m)")
    if hw is not None and hw.perturbation is not None:
        out.append("the hardware's torque_perturbation")
    if pushed is not None:
        out.append("the disturbance")
    return out


def divergence_cause(plant: Robot, sup, tau, out, control_dt: float, pushes: list[str] | None = None) -> str:
    """What a diverging run's last period says of its cause, with the fix: the torque applied (against the URDF
    effort limits), the coupling measure (against the threshold), the closed loop's fastest pole (against the
    control period), and the run's inputs that push the plant beside the controller (``pushes``: a torque noise,
    a perturbation, a disturbance), named first.
    """
    tau = np.asarray(tau, dtype=float)
    parts = []
    if tau.size and np.isfinite(tau).all():
        k = int(np.abs(tau).argmax())
        joint = plant.active_joints[k]
        effort = float(plant.model.effortLimit[plant.active_idx[k]])
        over = 0 < effort < 1e30 and abs(tau[k]) > effort
        limit = f" (URDF effort limit {effort:.4g} N m)" if 0 < effort < 1e30 else ""
        parts.append(f"the torque held over the last period was {tau[k]:.4g} N m on {joint}{limit}")
        fix = ["limit the torque (torque_limit=...)"] if over else []
    else:
        parts.append("the torque held over the last period was not finite")
        fix = ["find where the controller's torque became NaN or inf (a custom controller or supervisor, a reference "
               "or a sensor reading that is not finite; the run's log holds the states up to here)"]
    ctrls = _controllers(sup)
    measure = float(getattr(out, "measure", np.nan))
    threshold = ctrls[0].singularity_threshold if ctrls and hasattr(ctrls[0], "singularity_threshold") else None
    if np.isfinite(measure) and threshold is not None:
        near = measure < 10 * threshold
        parts.append(f"the coupling measure was {measure:.3g} (threshold {threshold:.3g}"
                     f"{', near a dynamic singularity, where the torque grows like 1 / measure' if near else ''})")
        if near:
            fix.append("choose other active components, a reference that avoids this posture, or the 'brake' or "
                       "'switch' policy")
    poles = [closed_loop_pole(c.pid) for c in ctrls if getattr(c, "pid", None) is not None]
    if poles and max(poles) * control_dt > 0.5:
        parts.append(f"the closed loop's fastest pole {max(poles):.4g} rad/s is fast for the control period "
                     f"(pole * control_dt = {max(poles) * control_dt:.3g} > 0.5)")
        fix.append("lower the gains or the control period")
    if pushes:
        fix.insert(0, f"check {' and '.join(pushes)}: they act on the plant beside the controller's torque")
    if not fix:
        fix.append("check the reference and the gains; the error's .log attribute holds the run up to here")
    return "; ".join(parts) + ". Fix: " + "; or ".join(fix) + "."


def _refuse_brakes(engine: str, brakes: Brakes | None, launch, policy: str) -> None:
    """An engine without brakes takes no brake schedule, no braked launch and no 'brake' policy."""
    asked = [what for what, given in (("a brake schedule (brakes=...)", brakes is not None),
                                      ("a braked launch", launch is not None),
                                      ("the 'brake' policy", policy == "brake")) if given]
    if asked:
        raise EngineError(
            f"the {engine} engine does not model the passive joints' holding brakes, so it cannot run {asked[0]}: "
            "the brakes are never engaged there. Use engine='pinocchio' for runs with brakes or a braked launch.")
