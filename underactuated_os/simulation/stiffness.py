r"""The integration step of a run's plant, chosen from the plant's stiffness, and the guard against numerical blow-up.

**Stiffness.** Over a control period the torque is held (zero-order hold), so the integrator sees only the plant
:math:`\dot q = v,\ \dot v = a(q, v) = M^{-1}(u - b(q, v) - D v)`. Its stiffness at a state is the spectral radius
:math:`\rho` of the linearization :math:`A = [[0, I], [\partial a/\partial q, \partial a/\partial v]]`
(:func:`linearized_dynamics`): it contains the viscous decay rates (the eigenvalues of :math:`M^{-1}D`, the
fastest mode of most stiff arms), the gravity and Coriolis rates, and nothing of the controller (the feedback acts
once per period, through the hold; its poles bound ``control_dt``, not the substep: :func:`closed_loop_pole`).

**The step.** Classical RK4 is stable for :math:`h\lambda` in a region whose boundary crosses the negative real
axis at :data:`RK4_REAL_LIMIT` = 2.785 and lies at radius >= 2.616 everywhere in the left half-plane. The
automatic choice keeps :math:`h\rho \le` :data:`H_LAMBDA_MAX` = 2.0 (a margin of 28 % on the real axis, 23 % in the
worst direction) and never takes fewer than :data:`DEFAULT_SUBSTEPS` = 4 steps per period (the package's fixed
choice before, so non-stiff arms give the same numbers): ``substeps = max(4, ceil(control_dt * rho / 2.0))``
(:meth:`Stiffness.substeps_for`).

**Over the run.** :class:`StepControl` estimates :math:`\rho` at the first state and looks again every
``recheck_periods`` periods: a new estimate when the configuration moved by more than ``recheck_rad`` since the
last one (M changed), when the margin is thin, or every fifth look; the number of substeps only grows.

**The guard.** Every period is checked against the work-energy balance of the held torque: with
:math:`D \succeq 0`, :math:`E(t_1) - E(t_0) = \tau^T (q_a(t_1) - q_a(t_0)) - \int v^T D v\,dt \le \tau^T \Delta q_a`
exactly (E the mechanical energy, rotor inertia included). A numerically unstable step breaks this by orders of
magnitude within a period. The automatic mode then estimates the stiffness at the period's start again and redoes
the period with the substeps it needs; when the current step already resolves it, the step is not the cause and
the run stops with the other causes named (see the simulator). An explicit ``substeps`` raises
:class:`~underactuated_os.exceptions.StiffnessError` naming the stiffness, :math:`h\lambda` and the substeps that
would do, before the controller sees the state. An explicit step at which RK4 makes a mode that decays in the plant
grow (:meth:`Stiffness.stable_at`) is refused at once, at the start or at a later estimate: a closed loop may feed
such a mode through its torque, where the energy balance cannot tell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidArgument, SimulationError, StiffnessError
from ..model import Robot

__all__ = [
    "DEFAULT_SUBSTEPS",
    "H_LAMBDA_MAX",
    "MAX_SUBSTEPS",
    "RK4_REAL_LIMIT",
    "StepControl",
    "Stiffness",
    "closed_loop_pole",
    "linearized_dynamics",
    "rk4_amplification",
    "stiffness",
]

RK4_REAL_LIMIT = 2.785293563405282
"""RK4's stability limit on the negative real axis: :math:`|R(-x)| = 1` at this x (R the RK4 polynomial)."""

H_LAMBDA_MAX = 2.0
r"""The automatic step keeps :math:`h\rho` at or below this."""

DEFAULT_SUBSTEPS = 4
"""The fewest RK4 steps per control period the automatic choice takes (the fixed default of earlier versions)."""

MAX_SUBSTEPS = 4096
"""The most RK4 steps per period the automatic choice takes before it gives up with an error."""

_ENERGY_REL = 0.05   # energy gained beyond the torque's work, as a fraction of the kinetic energy, that is a blow-up
_ENERGY_ABS = 1e-10  # [J per J of |E|]: the round-off floor of the energy balance
_mechanical_energy = pin.computeMechanicalEnergy  # returns data.mechanical_energy


def rk4_amplification(z) -> np.ndarray:
    r"""RK4's amplification :math:`|1 + z + z^2/2 + z^3/6 + z^4/24|` of one step on :math:`\dot y = \lambda y`,
    :math:`z = h\lambda` (a number or an array, complex allowed); stable where it is <= 1.
    """
    z = np.asarray(z, dtype=complex)
    return np.abs(1 + z * (1 + z * (0.5 + z * (1 / 6 + z / 24))))


def _linearization(robot: Robot, q, v, u, data=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, M^-1 D) at (q, v, u); ``data`` a Pinocchio data of the robot's model to reuse (or None)."""
    n = robot.nv
    u = np.zeros(n) if u is None else np.asarray(u, dtype=float)
    D = np.asarray(robot.damping, dtype=float)
    if data is None:
        data = robot.model.createData()  # alive while its arrays are read: Pinocchio returns views into it
    da_dq, da_dv, minv = (np.array(x) for x in pin.computeABADerivatives(robot.model, data, q, v, u - D * v))
    if not (minv == minv.T).all():  # some Pinocchio versions fill only the upper triangle (np.array_equal's
        minv = np.triu(minv) + np.triu(minv, 1).T  # verdict, without its Python-level checks)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:].flat[:: n + 1] = 1.0  # the identity block
    A[n:, :n] = da_dq
    A[n:, n:] = da_dv - minv * D  # d(u - D v)/dv = -D: the columns of M^-1 scaled by D
    return A, minv * D


def linearized_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
    r"""The Jacobian of the free plant's state derivative, :math:`A = [[0, I], [\partial a/\partial q,
    \partial a/\partial v]]`, shape (2 nv, 2 nv), with :math:`a = M^{-1}(u - b - D v)` (viscous friction D
    included; q enters through the tangent space for continuous joints).

    Args:
        robot: the plant.
        q: configuration (nq,); v: velocities (nv,) [rad/s or m/s]; u: generalized forces (nv,) [N m or N]
            (default zero).
    """
    return _linearization(robot, np.asarray(q, dtype=float), np.asarray(v, dtype=float), u)[0]


@dataclass(frozen=True)
class Stiffness:
    """The plant's stiffness at one state.

    Attributes:
        rate_1_s: spectral radius of :func:`linearized_dynamics` [1/s], the fastest mode RK4 must resolve.
        damping_rate_1_s: the largest eigenvalue of :math:`M^{-1}D` [1/s] (the viscous decay rate alone).
        q: the configuration, shape (nq,).
        eigenvalues: the eigenvalues of the linearization [1/s], shape (2 nv,) complex.
    """

    rate_1_s: float
    damping_rate_1_s: float
    q: np.ndarray
    eigenvalues: np.ndarray

    def stable_at(self, h_s: float) -> bool:
        """Whether RK4 at the step h_s [s] keeps every mode that decays in the plant (Re lambda < 0) from growing:
        :func:`rk4_amplification` <= 1 for each. The modes that grow in the plant itself are not the step's fault.
        """
        decaying = self.eigenvalues[self.eigenvalues.real < 0]
        return bool(np.all(rk4_amplification(h_s * decaying) <= 1.0 + 1e-12))

    def h_lambda(self, h_s: float) -> float:
        """The step's h * rate for a step of h_s [s]."""
        return float(h_s * self.rate_1_s)

    def substeps_for(self, control_dt: float, *, h_lambda: float = H_LAMBDA_MAX,
                     minimum: int = DEFAULT_SUBSTEPS) -> int:
        """The fewest RK4 steps per period of control_dt [s] (at least ``minimum``) with h * rate <= h_lambda."""
        need = math.ceil(control_dt * self.rate_1_s / h_lambda * (1 - 1e-12)) if self.rate_1_s > 0 else 1
        return max(int(minimum), need)


def stiffness(robot: Robot, q: np.ndarray, v: np.ndarray | None = None, u: np.ndarray | None = None, *,
              damping: bool = True, data=None) -> Stiffness:
    """The plant's :class:`Stiffness` at the state (q, v) under the generalized forces u (default zero, rest).

    Args:
        damping: also compute ``damping_rate_1_s`` (else it is NaN).
        data: a Pinocchio data of ``robot.model`` to work in (default a new one).
    """
    q = np.asarray(q, dtype=float)
    v = np.zeros(robot.nv) if v is None else np.asarray(v, dtype=float)
    return _from_linearization(robot, q, *_linearization(robot, q, v, u, data), damping)


def _from_linearization(robot: Robot, q, A, minv_d, damping: bool) -> Stiffness:
    eigenvalues = np.linalg.eigvals(A)
    rate = float(np.abs(eigenvalues).max())
    if not damping:
        damping_rate = float("nan")
    elif np.any(robot.damping):  # M^-1 D is similar to D^1/2 M^-1 D^1/2: real eigenvalues >= 0
        damping_rate = max(float(np.linalg.eigvals(minv_d).real.max()), 0.0)
    else:
        damping_rate = 0.0
    return Stiffness(rate, damping_rate, q.copy(), eigenvalues)


def closed_loop_pole(pid) -> float:
    r"""The fastest pole [rad/s] of the PID error dynamics :math:`s^3 + K_v s^2 + K_p s + K_i` over the components
    (``pid`` has ``kp``, ``kv``, ``ki`` arrays, e.g. a controller's ``pid``); 0 for zero gains.

    The torque is held over a control period, so this pole is resolved by the sampling at ``control_dt`` (it
    should satisfy pole * control_dt << 1), not by the integrator's substeps.
    """
    fastest = 0.0
    for kp, kv, ki in zip(np.atleast_1d(pid.kp), np.atleast_1d(pid.kv), np.atleast_1d(pid.ki), strict=True):
        roots = np.roots([1.0, float(kv), float(kp), float(ki)])
        fastest = max(fastest, float(np.abs(roots).max()) if roots.size else 0.0)
    return fastest


class StepControl:
    """The integration step of one run's plant, for any engine: explicit or automatic substeps, their re-checks
    along the run, and the per-period energy guard (see the module doc).

    Args:
        robot: the simulated arm.
        control_dt: control period [s].
        substeps: integration steps per period, or None for the automatic choice.
        h_lambda: the automatic choice keeps h * stiffness at or below this (> 0, < RK4_REAL_LIMIT).
        recheck_periods: every this many periods (automatic mode) the stiffness is estimated again when a joint
            moved by more than ``recheck_rad`` [rad or m] since the last estimate, when h * stiffness is above
            half of ``h_lambda``, or when the last estimate is 5 look-ups old.

    Attributes:
        substeps: the current steps per period; automatic: whether they are chosen here.
        estimate: the last :class:`Stiffness`; rate_max_1_s, damping_max_1_s: the largest rate and viscous decay
            rate computed [1/s] (a re-check that a norm bound of the linearization clears computes neither).
        history: ``[(period index, substeps)]`` of every choice (automatic mode).
    """

    def __init__(self, robot: Robot, control_dt: float, substeps: int | None, *, h_lambda: float = H_LAMBDA_MAX,
                 recheck_periods: int = 10, recheck_rad: float = 0.1, engine: str = "pinocchio"):
        if not (0 < h_lambda < RK4_REAL_LIMIT):
            raise InvalidArgument("h_lambda", h_lambda, f"it must lie in (0, {RK4_REAL_LIMIT:.3f}), RK4's stability "
                                  "limit on the real axis", f"Pass h_lambda={H_LAMBDA_MAX} (the default).")
        self.robot = robot
        self.engine = engine
        self.control_dt = float(control_dt)
        self.automatic = substeps is None
        self.substeps = DEFAULT_SUBSTEPS if substeps is None else int(substeps)
        self.h_lambda_max = float(h_lambda)
        self.recheck_periods = int(recheck_periods)
        self.recheck_rad = float(recheck_rad)
        self.estimate: Stiffness | None = None
        self.rate_max_1_s = 0.0
        self.damping_max_1_s = 0.0
        self.history: list[tuple[int, int]] = []
        self.period = 0
        self._model = robot.model
        self._data = robot.model.createData()
        self._lin_data = robot.model.createData()
        self._active = robot.active_idx
        self._energy: tuple[float, float] | None = None  # (E, T) [J] of the current state, None when unknown
        self._next_check = 0
        self._estimated_at = 0
        self._q_checked: np.ndarray | None = None
        self._active_list = [int(i) for i in robot.active_idx]
        self._vector_q = robot.nq == robot.nv

    @property
    def h(self) -> float:
        """The current integration step [s]."""
        return self.control_dt / self.substeps

    # ------------------------------------------------------------------------------------------- the choice
    def _estimate(self, q, v, tau=None, *, screen: bool = False) -> Stiffness | None:
        """The stiffness at (q, v) under tau; with ``screen``, None when a norm bound on it already clears the
        step with a factor 2 (no eigenvalues computed, the viscous rate is not computed either).
        """
        u = None if tau is None else self.robot.actuate(tau)
        A, minv_d = _linearization(self.robot, q, v, u, self._lin_data)
        self._q_checked = np.array(q, dtype=float)
        self._next_check = self.period + self.recheck_periods
        self._estimated_at = self.period
        if screen and np.abs(A).sum(axis=1).max() * self.h <= 0.5 * self.h_lambda_max:  # ||A||_inf >= rho
            return None
        if not np.isfinite(A).all():  # a NaN torque (or state): no stiffness, and no period to integrate
            raise SimulationError(f"the plant's dynamics are not finite at this period's start (the held active "
                                  f"torques tau = {np.asarray(tau, dtype=float).tolist() if tau is not None else None} "
                                  "[N m or N], or the state, are not finite), so no step can integrate it")
        est = _from_linearization(self.robot, np.asarray(q, dtype=float), A, minv_d, damping=not screen)
        self.estimate = est
        self.rate_max_1_s = max(self.rate_max_1_s, est.rate_1_s)
        if not screen:
            self.damping_max_1_s = max(self.damping_max_1_s, est.damping_rate_1_s)
        return est

    def start(self, q, v) -> bool:
        """The run (re)starts at (q, v): estimate the stiffness, choose the substeps (automatic mode).

        Returns:
            whether the substeps changed.

        Raises:
            StiffnessError: an explicit step at which RK4 makes a decaying mode of the plant grow (the run would
                blow up).
        """
        self._energy = None
        est = self._estimate(q, v)
        if not self.automatic:
            self._refuse_unstable(est)
            return False
        return self._grow(est.substeps_for(self.control_dt, h_lambda=self.h_lambda_max), force=not self.history)

    def _refuse_unstable(self, est: Stiffness) -> None:
        """An explicit step at which RK4 makes a decaying mode of the plant grow: the run would blow up."""
        if not est.stable_at(self.h):
            need = est.substeps_for(self.control_dt, h_lambda=self.h_lambda_max, minimum=1)
            raise StiffnessError(est.rate_1_s, est.damping_rate_1_s, self.h, self.substeps, need,
                                 engine=self.engine, predicted=True)

    def state_changed(self) -> None:
        """The state was changed by something else than a period (a brake's impact): forget its energy."""
        self._energy = None

    def before_period(self, q, v, tau) -> bool:
        """Before a period from (q, v) under the held active torques tau: re-estimate when due.

        Returns:
            whether the substeps grew (automatic mode).

        Raises:
            StiffnessError: an explicit step at which RK4 would make a decaying mode of the plant grow.
        """
        if self.period < self._next_check:
            return False
        self._next_check = self.period + self.recheck_periods
        # a fresh estimate when the joints moved, when the margin is thin, or every 5 look-ups
        moved = np.abs(q - self._q_checked).max() > self.recheck_rad
        thin = self.rate_max_1_s * self.h > 0.5 * self.h_lambda_max
        if not (moved or thin or self.period >= self._estimated_at + 5 * self.recheck_periods):
            return False
        est = self._estimate(q, v, tau, screen=True)
        if est is None:
            return False
        if not self.automatic:
            self._refuse_unstable(est)
            return False
        return self._grow(est.substeps_for(self.control_dt, h_lambda=self.h_lambda_max))

    def _grow(self, substeps: int, force: bool = False) -> bool:
        if substeps <= self.substeps and not force:
            return False
        self.substeps = max(self.substeps, int(substeps)) if not force else int(substeps)
        self.history.append((self.period, self.substeps))
        return True

    # -------------------------------------------------------------------------------------------- the guard
    def _energies(self, q, v) -> tuple[float, float]:
        pin.computeMechanicalEnergy(self.robot.model, self._data, q, v)
        return self._data.mechanical_energy, self._data.kinetic_energy

    def accept(self, q0, v0, q1, v1, tau, disturbance=None) -> bool:
        """Whether the period from (q0, v0) to (q1, v1) under the held active torques tau is physical: finite, and
        its energy gain within the torque's work (see the module doc), and the held ``disturbance``'s (nv,
        generalized forces, or None). On True the period is counted.
        """
        energy = self._energy
        if energy is None:
            energy = self._energies(q0, v0)
        e0, t0 = energy
        data = self._data
        e1 = _mechanical_energy(self._model, data, q1, v1)  # data.mechanical_energy; NaN for a non-finite state
        t1 = data.kinetic_energy
        if self._vector_q:  # the torque's work tau . (q1 - q0)_active, in Python floats: a few active joints
            a1, a0, work = q1.tolist(), q0.tolist(), 0.0
            for k, i in enumerate(self._active_list):
                work += tau[k] * (a1[i] - a0[i])
        else:
            work = float(np.dot(tau, pin.difference(self.robot.model, q0, q1)[self._active]))
        if disturbance is not None:
            work += float(np.dot(disturbance, q1 - q0 if self._vector_q else pin.difference(self.robot.model, q0, q1)))
        excess = e1 - e0 - work
        if not excess <= _ENERGY_REL * (t0 + t1) + _ENERGY_ABS * (1.0 + abs(e0)):  # also False on NaN
            self._energy = energy
            return False
        self._energy = (e1, t1)
        self.period += 1
        return True

    def refine(self, q0, v0, tau) -> bool:
        """After a rejected period from (q0, v0) under tau (automatic mode): the substeps the stiffness there
        needs, when they are more than the current ones (the step was the cause).

        Returns:
            True when the period should be redone; False when explicit, when the current step already resolves
            the stiffness there (the step is not the cause), or at :data:`MAX_SUBSTEPS`.
        """
        if not self.automatic or self.substeps >= MAX_SUBSTEPS:
            return False
        est = self._estimate(q0, v0, tau)
        return self._grow(min(est.substeps_for(self.control_dt, h_lambda=self.h_lambda_max), MAX_SUBSTEPS))

    def error(self, q0, v0, tau, engine: str) -> SimulationError:
        """The error of a period that could not be integrated from (q0, v0) under tau: a :class:`StiffnessError`
        when the step is beyond :data:`H_LAMBDA_MAX` for the stiffness there, else a :class:`SimulationError`
        that says the step was not the cause.
        """
        est = self._estimate(q0, v0, tau)
        hl = est.h_lambda(self.h)
        if hl > self.h_lambda_max:
            need = est.substeps_for(self.control_dt, h_lambda=self.h_lambda_max, minimum=1)
            return StiffnessError(est.rate_1_s, est.damping_rate_1_s, self.h, self.substeps, need, engine=engine,
                                  automatic=self.automatic)
        how = "chosen automatically" if self.automatic else "explicit"
        return SimulationError(
            f"the {engine} plant's state diverged within a control period although its step h = {self.h * 1e3:.4g} "
            f"ms ({self.substeps} substeps, {how}) resolves the plant's fastest mode at the period's start "
            f"({est.rate_1_s:.4g} 1/s, h*lambda = {hl:.3g} <= {self.h_lambda_max}): the step is not the cause")

    @property
    def meta(self) -> dict:
        """What a log records of the step: the substeps, their mode and history, the stiffness met."""
        return {"substeps": self.substeps, "substeps_mode": "automatic" if self.automatic else "explicit",
                "substeps_history": [list(item) for item in self.history],
                "stiffness_1_s": self.rate_max_1_s, "damping_rate_1_s": self.damping_max_1_s,
                "h_lambda": self.rate_max_1_s * self.h, "h_lambda_max": self.h_lambda_max}
