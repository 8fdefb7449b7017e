r"""Closed-loop simulation of an arm with passive joints and holding brakes.

The plant obeys eq. (1) with :math:`u = [\tau; 0]` and viscous friction on every joint. The controller's torque is
held constant over each control period (zero-order hold) and the state is integrated by classical RK4 at
``control_dt / substeps``. A passive joint whose brake is engaged is locked: its velocity is zero and the other
joints obey the reduced dynamics :math:`M_{ff}\ddot q_f + b_f = u_f`. Engaging a brake on a moving joint is an
inelastic impact that conserves the generalized momentum of the free joints,
:math:`v^+ = v - M^{-1}S^T(S M^{-1} S^T)^{-1} S v` with S selecting the passive joints.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..controllers.operational_space import OperationalSpaceController
from ..controllers.supervisor import Supervisor, TrackingSupervisor
from ..exceptions import DynamicSingularityError, SimulationError, UnderactuatedError
from ..kinematics import Launch
from ..model import Robot
from .log import SimulationLog

__all__ = ["Brakes", "Sensor", "control_step", "prepare_run", "simulate"]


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


@dataclass(frozen=True)
class Sensor:
    """Encoders and noise between the plant and the controller.

    Attributes:
        counts_per_rev: encoder resolution (counts per revolution, or per metre for prismatic joints); None for
            exact positions. With encoders the velocity is the backward difference of the quantized positions.
        position_noise_std: Gaussian noise on each joint position [rad or m].
        velocity_noise_std: Gaussian noise on each joint velocity [rad/s or m/s].
        seed: seed of the noise generator (runs are reproducible).
    """

    counts_per_rev: int | None = None
    position_noise_std: float = 0.0
    velocity_noise_std: float = 0.0
    seed: int = 0


class _SensorState:
    def __init__(self, sensor: Sensor | None, robot: Robot, dt: float):
        self.sensor = sensor
        self.robot = robot
        self.dt = dt
        self.rng = np.random.default_rng(None if sensor is None else sensor.seed)
        self.prev: np.ndarray | None = None
        m = robot.model
        self._prismatic = robot.prismatic
        self._continuous = np.array([m.joints[i].nq == 2 for i in range(1, m.njoints)])

    def _steps(self, counts: float) -> np.ndarray:
        """Encoder resolution per joint: 2 pi / counts [rad] for revolute joints, 1 / counts [m] for prismatic."""
        return np.where(self._prismatic, 1.0 / counts, 2 * np.pi / counts)

    def measure(self, q, v):
        s = self.sensor
        if s is None or (s.counts_per_rev is None and s.position_noise_std == 0 and s.velocity_noise_std == 0):
            return q, v
        r = self.robot
        ang = r.angles(q)
        vm = np.array(v, dtype=float)
        if s.position_noise_std:
            ang = ang + self.rng.normal(0.0, s.position_noise_std, ang.shape)
        if s.counts_per_rev is not None:
            step = self._steps(s.counts_per_rev)
            ang = np.round(ang / step) * step
            if self.prev is not None:
                d = ang - self.prev
                d[self._continuous] = (d[self._continuous] + np.pi) % (2 * np.pi) - np.pi  # no jump across pi
                vm = d / self.dt
            self.prev = ang.copy()
        if s.velocity_noise_std:
            vm = vm + self.rng.normal(0.0, s.velocity_noise_std, vm.shape)
        return r.configuration(ang), vm


def _locked_accelerations(robot: Robot, q, v, u):
    """Joint accelerations with the passive joints locked: the free (active) rows of eq. (1), zero elsewhere."""
    f = robot.active_idx
    terms = robot.terms(q, v)
    a = np.zeros(robot.nv)
    a[f] = np.linalg.solve(terms.M[np.ix_(f, f)], u[f] - terms.b[f])
    return a


def _rk4(robot: Robot, q, v, u, h: float, locked: bool):
    m = robot.model
    if not locked:
        # the free plant: ABA with the viscous friction moved to the right-hand side
        data, D = robot.data, robot.damping

        def acc(qq, vv):
            return pin.aba(m, data, qq, vv, u - D * vv)
    else:
        def acc(qq, vv):
            return _locked_accelerations(robot, qq, vv, u)
    if robot.nq == robot.nv:  # revolute/prismatic joints: q integrates like a vector
        def step(qq, dq):
            return qq + dq
    else:
        def step(qq, dq):
            return pin.integrate(m, qq, dq)
    return rk4_step(acc, step, q, v, h)


def rk4_step(acc, step, q, v, h: float):
    """One classical RK4 step of q' = v, v' = acc(q, v); ``step(q, dq)`` moves q by dq (a sum, or
    ``pin.integrate``). Only + and * on the values: numpy arrays and CasADi expressions alike.
    """
    k1v = acc(q, v)
    v2 = v + 0.5 * h * k1v
    k2v = acc(step(q, 0.5 * h * v), v2)
    v3 = v + 0.5 * h * k2v
    k3v = acc(step(q, 0.5 * h * v2), v3)
    v4 = v + h * k3v
    k4v = acc(step(q, h * v3), v4)
    return step(q, (h / 6.0) * (v + 2 * v2 + 2 * v3 + v4)), v + (h / 6.0) * (k1v + 2 * k2v + 2 * k3v + k4v)


class _FreeRK4:
    r"""Classical RK4 of the free plant (every joint with nq = nv) over one control period in few calls: per RK4
    step, 4 ABA calls and 5 matrix-vector products.

    With :math:`S = [q; v; a_1; a_2; a_3; a_4; \tau]` (:math:`\tau` the r active torques), each stage's arguments
    (q_s, v_s, u - D v_s) are a fixed linear combination of S, as is the result. The stage values are those of
    :func:`_rk4` (``q_3 = q + h/2 v_2`` with ``v_2 = v + h/2 a_1`` is ``q + h/2 v + h^2/4 a_1``), the final ones
    :math:`q^+ = q + h v + h^2/6 (a_1 + a_2 + a_3)` and :math:`v^+ = v + h/6 (a_1 + 2 a_2 + 2 a_3 + a_4)`. The
    plant (its model and friction) is taken as it is when this is built, for the run.
    """

    def __init__(self, robot: Robot, h: float, substeps: int):
        n, r = robot.nv, robot.n_active
        self.model, self.data, self.n, self.substeps = robot.model, robot.data, n, int(substeps)
        eye, minus_d = np.eye(n), -np.diag(np.array(robot.damping, dtype=float))
        select = np.zeros((n, r))
        select[robot.active_idx, np.arange(r)] = 1.0
        q_, v_, a1, a2, a3, a4 = range(6)
        width = 6 * n + r

        def block(W, rows, slot, c):
            W[rows, slot * n:(slot + 1) * n] += c

        def stage(cq: dict, cv: dict) -> np.ndarray:
            W = np.zeros((3 * n, width))
            for slot, c in cq.items():
                block(W, slice(0, n), slot, c * eye)
            for slot, c in cv.items():
                block(W, slice(n, 2 * n), slot, c * eye)
                block(W, slice(2 * n, 3 * n), slot, c * minus_d)
            W[2 * n:, 6 * n:] = select
            return W

        hh = 0.5 * h
        self.stages = [stage({q_: 1.0}, {v_: 1.0}),
                       stage({q_: 1.0, v_: hh}, {v_: 1.0, a1: hh}),
                       stage({q_: 1.0, v_: hh, a1: hh * hh}, {v_: 1.0, a2: hh}),
                       stage({q_: 1.0, v_: h, a2: h * hh}, {v_: 1.0, a3: h})]
        W = np.zeros((2 * n, width))
        block(W, slice(0, n), q_, eye)
        block(W, slice(0, n), v_, h * eye)
        for slot in (a1, a2, a3):
            block(W, slice(0, n), slot, h * h / 6.0 * eye)
        block(W, slice(n, 2 * n), v_, eye)
        for slot, c in ((a1, 1.0), (a2, 2.0), (a3, 2.0), (a4, 1.0)):
            block(W, slice(n, 2 * n), slot, h / 6.0 * c * eye)
        self.final = W
        self.S = np.zeros(width)
        self.q, self.v, self.tau = self.S[:n], self.S[n:2 * n], self.S[6 * n:]
        self.qv = self.S[:2 * n]
        self.acc = [self.S[(2 + k) * n:(3 + k) * n] for k in range(4)]
        self.Y = np.zeros(3 * n)
        self.args = (self.Y[:n], self.Y[n:2 * n], self.Y[2 * n:])
        self.out = np.zeros(2 * n)

    def period(self, q, v, tau) -> tuple[np.ndarray, np.ndarray] | None:
        """The state one control period later under the active torques tau (r,); None when it is not finite."""
        m, data, S, Y, out, qv = self.model, self.data, self.S, self.Y, self.out, self.qv
        self.q[:] = q
        self.v[:] = v
        self.tau[:] = tau
        aba, dot = pin.aba, np.dot
        yq, yv, yu = self.args
        (W1, W2, W3, W4), (a1, a2, a3, a4), final = self.stages, self.acc, self.final
        for _ in range(self.substeps):
            dot(W1, S, out=Y)
            a1[:] = aba(m, data, yq, yv, yu)
            dot(W2, S, out=Y)
            a2[:] = aba(m, data, yq, yv, yu)
            dot(W3, S, out=Y)
            a3[:] = aba(m, data, yq, yv, yu)
            dot(W4, S, out=Y)
            a4[:] = aba(m, data, yq, yv, yu)
            dot(final, S, out=out)
            qv[:] = out
        if not np.isfinite(out).all():
            return None
        n = self.n
        return out[:n].copy(), out[n:].copy()


def lock_impact(robot: Robot, q, v) -> np.ndarray:
    r"""Velocities just after the passive joints lock: :math:`v^+ = v - M^{-1}S^T(SM^{-1}S^T)^{-1}Sv`."""
    M = robot.terms(q, np.zeros(robot.nv)).M
    S = np.zeros((robot.n_passive, robot.nv))
    S[np.arange(robot.n_passive), robot.passive_idx] = 1.0
    Minv_St = np.linalg.solve(M, S.T)
    v_new = v - Minv_St @ np.linalg.solve(S @ Minv_St, S @ v)
    v_new[robot.passive_idx] = 0.0
    return v_new


def _check_compatible(plant: Robot, model: Robot) -> None:
    if plant.joint_names != model.joint_names or plant.passive_joints != model.passive_joints:
        raise UnderactuatedError(
            f"plant ({plant.name}: joints {list(plant.joint_names)}, passive {list(plant.passive_joints)}) and "
            f"controller model ({model.name}: joints {list(model.joint_names)}, passive "
            f"{list(model.passive_joints)}) must have the same joints and passive joints"
        )


def prepare_run(plant: Robot, controller, q0, v0, duration: float, control_dt: float, substeps: int, *,
                reference=None, launch=None, stop_when=None, policy: str = "raise", switch_to=None,
                torque_limit=None):
    """Validate a run's arguments and wrap a bare controller in its supervisor (shared by the engines).

    Returns:
        (supervisor, q0, v0, torque limit array or None, number of control periods, substeps as an int).
    """
    if isinstance(controller, OperationalSpaceController):
        if reference is None:
            raise ValueError("an OperationalSpaceController needs reference=... (e.g. Step(target))")
        controller.dt = float(control_dt)
        sup: Supervisor = TrackingSupervisor(controller, reference, launch=launch, stop_when=stop_when,
                                             policy=policy, switch_to=switch_to)
    else:
        sup = controller
        if any(x is not None for x in (reference, launch, stop_when, switch_to)) or policy != "raise":
            raise ValueError("reference, launch, stop_when and the policy belong to the supervisor when a "
                             "supervisor is passed")
        if hasattr(sup, "set_control_dt"):
            sup.set_control_dt(float(control_dt))
    _check_compatible(plant, sup.robot)
    if not (np.isfinite(control_dt) and control_dt > 0) or int(substeps) != substeps or substeps < 1:
        raise ValueError("control_dt must be positive [s] and substeps an integer >= 1")
    if not (np.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be a finite number of seconds >= 0, got {duration}")
    q = plant.check_q(np.array(q0, dtype=float))
    v = plant.check_v(np.zeros(plant.nv) if v0 is None else np.array(v0, dtype=float), "v0")
    limit = None
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (plant.n_active,))
    return sup, q, v, limit, int(round(duration / control_dt)), int(substeps)


def control_step(sup, log: SimulationLog, i: int, t: float, q, v, q_meas, v_meas, engaged: bool, limit):
    """One supervisor step on the measured state, the torque limited, its events and row logged (all engines).

    Returns:
        (the supervisor's output, the applied torque).
    """
    out = sup.step(t, q_meas, v_meas, engaged)
    tau = np.asarray(out.tau, dtype=float)
    if limit is not None:
        tau = np.clip(tau, -limit, limit)
    for e in out.events:
        log.events.append({"t": t, **e})
    log.record(i, t, q, v, tau, out, engaged)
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
    substeps: int = 4,
    brakes: Brakes | None = None,
    launch: Launch | None = None,
    sensor: Sensor | None = None,
    torque_limit: float | Sequence[float] | None = None,
    stop_when: Callable | None = None,
    policy: str = "raise",
    switch_to: Sequence[str] | None = None,
    plant_backend: str = "pinocchio",
) -> SimulationLog:
    """Run a closed loop and return its log.

    Args:
        plant: the simulated arm (it may carry a payload the controller does not know).
        controller: an :class:`OperationalSpaceController` (with ``reference``) or a supervisor.
        q0: initial configuration, shape (nq,); v0: initial velocities (default zero), shape (nv,).
        duration: simulated time [s].
        control_dt: control period, zero-order hold [s]; the controller's integrator uses it.
        reference: ``reference(t) -> (x_d, xd_d, xdd_d)`` when ``controller`` is an operational-space controller.
        substeps: RK4 steps per control period.
        brakes: brake state and schedule (default: released; with a launch, here or in the supervisor: engaged,
            released at its end).
        launch: a braked acceleration phase (Sec. II-C); ``q0`` should then be ``launch.q_start``.
        sensor: encoder quantization and noise (default: exact measurements).
        torque_limit: symmetric limit on each active torque [N m], a number or shape (r,).
        stop_when: ``stop_when(t, q, v, output) -> str | None`` that ends the run early with a reason.
        policy: what to do near a dynamic singularity: ``"raise"``, ``"brake"`` or ``"switch"`` (to the components
            ``switch_to``); see :class:`~underactuated_os.controllers.supervisor.TrackingSupervisor`.
        switch_to: the components the ``"switch"`` policy makes active.
        plant_backend: ``"pinocchio"`` (RK4 on ``pin.aba``) or ``"compiled"``: the plant's free control period
            generated to C by :func:`underactuated_os.engines.compiled.compile_plant` (CasADi and a C compiler needed;
            compiled once and cached), several times faster and equal to round-off; braked periods stay in Python.

    Returns:
        The :class:`SimulationLog`.

    Raises:
        DynamicSingularityError: the controller met a singularity (its ``log`` attribute holds the run so far).
        SimulationError: the state became non-finite (its ``log`` attribute holds the run so far).
    """
    sup, q, v, limit, n_steps, substeps = prepare_run(
        plant, controller, q0, v0, duration, control_dt, substeps, reference=reference, launch=launch,
        stop_when=stop_when, policy=policy, switch_to=switch_to, torque_limit=torque_limit)
    if brakes is None:
        plan = launch if launch is not None else getattr(sup, "launch", None)
        brakes = Brakes(engaged=True, release_at=plan.t_release) if plan is not None else Brakes()
    N = n_steps + 1
    log = SimulationLog.empty(plant, sup, N, {"control_dt_s": control_dt, "substeps": substeps,
                                              "duration_s": duration,
                                              "engine": "pinocchio" if plant_backend == "pinocchio" else
                                              "pinocchio, compiled plant"})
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
    sensor_state = _SensorState(sensor, plant, control_dt)
    sup.reset()
    h = control_dt / substeps
    # the free plant's control period, chosen once: generated C, the matrix form of RK4, or (continuous joints)
    # the stage-by-stage RK4 below
    if plant_backend == "compiled":
        from ..engines.compiled import compile_plant

        free_period = compile_plant(plant, control_dt, substeps).period
    elif plant_backend != "pinocchio":
        raise ValueError(f"plant_backend must be 'pinocchio' or 'compiled', got {plant_backend!r}")
    else:
        free_period = _FreeRK4(plant, h, substeps).period if plant.nq == plant.nv else None
    eps = 1e-9 * control_dt
    count = 0

    def _command(t_cmd: float, engage: bool, source: str):
        delay = brakes.engage_delay if engage else brakes.release_delay
        # a new command supersedes pending ones of the other kind (engage after release: the brake stays engaged)
        pending[:] = [item for item in pending if item[1] == engage]
        pending.append((t_cmd + delay, engage))
        log.events.append({"t": t_cmd, "kind": "brake_command", "engage": engage, "source": source})

    try:
        for i in range(N):
            t = i * control_dt
            while commands and commands[0][0] <= t + eps:
                tc, eng = commands.pop(0)
                _command(tc, eng, "schedule")
            for item in sorted(pending):
                if item[0] <= t + eps:
                    pending.remove(item)
                    if item[1] != engaged:
                        engaged = item[1]
                        if engaged:
                            v = lock_impact(plant, q, v)
                        log.events.append({"t": t, "kind": "brake", "engaged": engaged})
            q_m, v_m = sensor_state.measure(q, v)
            # The last sample is evaluated like the others (for its log row); its torque is never applied.
            out, tau = control_step(sup, log, i, t, q, v, q_m, v_m, engaged, limit)
            if out.brake_command is not None and i < n_steps:
                _command(t, bool(out.brake_command), "controller")
            count = i + 1
            if i == n_steps:
                break
            if out.stop:
                log.events.append({"t": t, "kind": "stop", "reason": out.stop})
                break
            if free_period is not None and not engaged:
                state = free_period(q, v, tau)
            else:
                u = plant.actuate(tau)
                for _ in range(substeps):
                    q, v = _rk4(plant, q, v, u, h, engaged)
                state = (q, v) if np.isfinite(q).all() and np.isfinite(v).all() else None
            if state is None:
                raise SimulationError(f"the state became non-finite at t = {t + control_dt:.4f} s")
            q, v = state
    except (DynamicSingularityError, SimulationError) as e:
        log.attach_to(e, float(i * control_dt), count)
        raise
    return log.truncated(count) if count < N else log
