r"""On-line identification of an unknown payload from the passive joints' equation of motion.

The passive joints have no motor, so their rows of eq. (1) read :math:`M_p(q)\ddot q + b_p(q, \dot q) = 0` on the
real arm. A point mass m rigidly attached at a frame enters the rigid-body dynamics linearly:

.. math::

    \mathrm{RNEA}_{\text{model} + m}(q, \dot q, \ddot q)
        = \mathrm{RNEA}_{\text{model}}(q, \dot q, \ddot q) + m\,\varphi(q, \dot q, \ddot q),

where :math:`\varphi` is the RNEA of a model whose only inertia is a unit point mass at the frame (armature and
friction removed, gravity kept): the joint forces needed to move 1 kg along the frame's trajectory. The passive
rows therefore give the linear regression

.. math::

    y = \varphi_p\, m, \qquad y = -\left(\mathrm{RNEA}_{\text{nominal}}(q, \dot q, \ddot q) + \Gamma\dot q\right)_p,

with the acceleration :math:`\ddot q` estimated from successive velocity measurements (the backward difference
over one control period, with the regression evaluated at the middle of the period, so the error is
:math:`O(\Delta t^2)`). :class:`PayloadEstimatingController` solves it by recursive least squares with exponential
forgetting, optionally low-pass filtering :math:`y` and :math:`\varphi` alike (a linear filter keeps the
relation :math:`y = \varphi_p m` exact for a constant m while it removes the noise of the differentiated encoder
signal). After every update the law of eq. (11) uses the model with the estimate, whose terms are, by the same
linearity, :math:`M = M_{\text{nominal}} + \hat m M_{\text{unit}}` and :math:`b = b_{\text{nominal}} + \hat m
b_{\text{unit}}` (:meth:`PayloadEstimatingController.model_terms`); the robot itself is never modified.

The commanded accelerations of the controller cannot serve as the measurement: they satisfy the passive rows of the
*nominal* model by construction and would always identify m = 0.

**Momentum form** (``method="momentum"``), which needs no acceleration. With the generalized momentum
:math:`P = M\dot q` and :math:`\dot M = C + C^T`, the passive rows of eq. (1) read
:math:`\frac{d}{dt}P_p = (C^T\dot q - g - \Gamma\dot q)_p =: B_p`. Both P and B are linear in m as above. The
low-pass filter :math:`H(s) = \lambda / (s + \lambda)` turns the derivative into
:math:`H[\dot P] = \lambda (P - H[P])`; applied twice (so that the velocity noise in P is filtered as well),
to P and B of the nominal and of the unit-mass models,

.. math::

    y = -\left(\lambda (H[P] - H^2[P]) - H^2[B]\right)_{\text{nominal}}, \qquad
    \varphi_p = \left(\lambda (H[P] - H^2[P]) - H^2[B]\right)_{\text{unit}}, \qquad y = \varphi_p\, m,

from positions and velocities only: encoder quantization and velocity noise enter once, not differentiated
(the acceleration form collapses to m = 0 with encoders: its regressor is dominated by the noise of the second
difference, the errors-in-variables bias of least squares).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..coordinates.base import OperationalCoordinates
from ..exceptions import EstimatorError
from ..model import Robot, Terms
from .gains import PIDGains
from .operational_space import ControlCommand, OperationalSpaceController

__all__ = ["MOMENTUM_CUTOFF_HZ", "EstimatorError", "PayloadEstimatingController", "payload_regressor"]


MOMENTUM_CUTOFF_HZ = 1.0
"""Default cut-off of the momentum form's filter [Hz]. On the Fig. 6(a) step with 0.5 kg at the tip: within 1 %
noiseless, 3 % with 2^16-count encoders, 1 % with 1e-4 rad / 1e-3 rad/s noise after 1 s (0.5 Hz: slower and
noisier; 2 Hz: 6 % with the encoders)."""


def _lowpass(state, x, alpha: float):
    """One step of the first-order low-pass filter: the state moves a fraction ``alpha`` towards x."""
    return state + alpha * (x - state)


def _point_mass_model(model: pin.Model, frame_id: int, com: np.ndarray) -> pin.Model:
    """A copy of ``model`` whose only inertia is 1 kg at ``com`` in the frame's axes; no armature."""
    unit = pin.Model(model)
    for i in range(unit.njoints):
        unit.inertias[i] = pin.Inertia.Zero()
    unit.armature = np.zeros(model.nv)
    f = model.frames[frame_id]
    unit.inertias[f.parentJoint] = f.placement.act(pin.Inertia(1.0, com, np.zeros((3, 3))))
    return unit


def payload_regressor(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, frame: str | None = None,
                      com: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    r"""Joint forces per kilogram of a point mass at ``frame``: :math:`\varphi(q, \dot q, \ddot q)` [N m/kg].

    Equal to the difference of the RNEA of the model with and without a unit point mass at the frame.

    Args:
        robot: the arm (its model gives the kinematics and the gravity).
        q: configuration, shape (nq,).
        v: joint velocities [rad/s or m/s], shape (nv,).
        a: joint accelerations [rad/s^2 or m/s^2], shape (nv,).
        frame: the frame the mass is attached to (default: the tip).
        com: the mass's position in the frame's axes [m], shape (3,).

    Returns:
        :math:`\varphi`, shape (nv,).
    """
    unit = _point_mass_model(robot.model, robot.frame_id(frame), np.asarray(com, dtype=float).reshape(3))
    return pin.rnea(unit, unit.createData(), robot.check_q(q), robot.check_v(v), robot.check_v(a, "a")).copy()


class PayloadEstimatingController(OperationalSpaceController):
    r"""Operational-space control (eq. (9)-(11)) that identifies an unknown point mass at a frame on line.

    Each call of :meth:`command` first updates the estimate :math:`\hat m` from the passive rows (see the module
    docstring), then computes the torque with the model that carries :math:`\hat m` at the frame
    (:meth:`model_terms`; ``robot`` is not modified). :meth:`reset_estimate` goes back to ``initial_mass``.
    :meth:`reset` (called by the simulator at the start of a run and by the supervisor when the brakes are
    released) clears the integrator and the finite-difference memory but keeps the estimate, so a braked launch
    does not lose what was learnt; a new run (``simulate``, ``ControlLoop``) starts from ``initial_mass`` again
    (:func:`~underactuated_os.controllers.supervisor.start_run` calls :meth:`reset_estimate`; to carry an estimate
    into the next run, set ``initial_mass`` to it).

    Args:
        robot: the controller's model, without the payload.
        coords: operational coordinates built on ``robot``.
        active: the active components.
        gains: PID gains (default: see :class:`OperationalSpaceController`).
        frame: the frame the unknown mass is attached to (default ``"tip"``: the robot's tip frame).
        com: the mass's position in the frame's axes [m] (a point mass there).
        forgetting: exponential forgetting factor of the least squares, in (0, 1] (1: no forgetting). With
            :math:`\lambda < 1` the estimate's memory is about :math:`\Delta t / (1 - \lambda)` seconds.
        initial_mass: the estimate before any data [kg].
        initial_std: the prior's standard deviation [kg]; the initial covariance is its square.
        max_covariance: cap of the covariance [kg^2] (stops it growing without excitation when
            ``forgetting < 1``); default ``initial_std**2``.
        mass_bounds: the estimate is kept within these [kg] (the lower bound >= 0 keeps the model physical).
        cutoff_hz: cut-off of a first-order low-pass filter applied to the regression's both sides [Hz]; None for
            none (exact measurements need none; encoders and noise do). The momentum form always filters: its
            default is ``MOMENTUM_CUTOFF_HZ``.
        method: ``"acceleration"`` (the finite-difference regression: within 5 % some 50 ms into a move on exact
            signals, but biased towards 0 with encoders or noise) or ``"momentum"`` (the momentum form: no
            differentiated velocity, so it holds with measured signals, but its filter delays it by some 0.3 s).
        **kwargs: ``dt``, ``singularity_threshold``, ``kinematic_threshold`` of :class:`OperationalSpaceController`.

    Attributes:
        mass: the current estimate [kg].
        covariance: its covariance [kg^2].
        history: ``(t [s], estimate [kg])`` after each update (t is None when the caller gives no time).

    Raises:
        EstimatorError: invalid settings, or a frame fixed to the base (a mass there has no effect).
    """

    def __init__(
        self,
        robot: Robot,
        coords: OperationalCoordinates,
        active: Sequence[str] | str,
        gains: PIDGains | None = None,
        *,
        frame: str = "tip",
        com: Sequence[float] = (0.0, 0.0, 0.0),
        forgetting: float = 1.0,
        initial_mass: float = 0.0,
        initial_std: float = 1000.0,
        max_covariance: float | None = None,
        mass_bounds: tuple[float, float] = (0.0, 100.0),
        cutoff_hz: float | None = None,
        method: str = "acceleration",
        **kwargs,
    ):
        super().__init__(robot, coords, active, gains, **kwargs)
        if method not in ("acceleration", "momentum"):
            raise EstimatorError(f"method must be 'acceleration' or 'momentum', got {method!r}")
        self.method = method
        if method == "momentum" and cutoff_hz is None:
            cutoff_hz = MOMENTUM_CUTOFF_HZ
        if not (0.0 < forgetting <= 1.0):
            raise EstimatorError(f"forgetting must lie in (0, 1], got {forgetting}")
        if not (np.isfinite(initial_std) and initial_std > 0):
            raise EstimatorError(f"initial_std must be a positive number of kg, got {initial_std}")
        lo, hi = (float(b) for b in mass_bounds)
        if not (0.0 <= lo <= hi and np.isfinite(hi)):
            raise EstimatorError(f"mass_bounds must satisfy 0 <= low <= high < inf [kg], got {mass_bounds}")
        if not (lo <= initial_mass <= hi):
            raise EstimatorError(f"initial_mass {initial_mass} kg lies outside mass_bounds {mass_bounds}")
        if cutoff_hz is not None and not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise EstimatorError(f"cutoff_hz must be a positive frequency [Hz] or None, got {cutoff_hz}")
        frame_name = robot.tip if frame == "tip" and not robot.has_frame("tip") else frame
        self.frame = frame_name
        fid = robot.frame_id(frame_name)
        if int(robot.model.frames[fid].parentJoint) == 0:
            raise EstimatorError(f"frame {frame_name!r} is fixed to the base: a payload there cannot be identified")
        self.com = np.asarray(com, dtype=float).reshape(3)
        self.forgetting = float(forgetting)
        self.initial_mass = float(initial_mass)
        self.initial_covariance = float(initial_std) ** 2
        self.max_covariance = self.initial_covariance if max_covariance is None else float(max_covariance)
        self.mass_bounds = (lo, hi)
        self.cutoff_hz = cutoff_hz
        # the nominal model (the regression's left-hand side) and the unit point-mass model (its regressor)
        self._nominal = robot.model
        self._nominal_data = robot.model.createData()
        self._unit = _point_mass_model(robot.model, fid, self.com)
        self._unit_data = self._unit.createData()
        self._terms_data = self._unit.createData()
        self.reset_estimate()

    def model_terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        r"""The terms of the model with the estimated point mass: :math:`M + \hat m M_1`, :math:`b + \hat m b_1`,
        with :math:`(M_1, b_1)` those of the unit point mass alone (exact: the dynamics are linear in the mass).
        """
        nominal = self.robot.terms(q, v, check=False)
        if self.mass == 0.0:
            return nominal
        unit, data = self._unit, self._terms_data
        M = nominal.M + self.mass * pin.crba(unit, data, q)
        b = nominal.b + self.mass * pin.nonLinearEffects(unit, data, q, v)
        M.setflags(write=False)
        b.setflags(write=False)
        return Terms(M=M, b=b, active_idx=nominal.active_idx, passive_idx=nominal.passive_idx)

    # ------------------------------------------------------------------ estimate
    def reset_estimate(self) -> None:
        """Forget every measurement: the estimate is ``initial_mass`` again and the model is set accordingly."""
        self.mass = self.initial_mass
        self.covariance = self.initial_covariance
        self.history: list[tuple[float | None, float]] = []
        self._filtered: tuple[np.ndarray, np.ndarray] | None = None
        self._prev: tuple[np.ndarray, np.ndarray, float | None] | None = None
        self._momentum: tuple[np.ndarray, ...] | None = None

    def reset(self) -> None:
        """Clear the integrator and the finite-difference memory (the estimate is kept: see :meth:`reset_estimate`)."""
        super().reset()
        self._prev = None
        self._filtered = None
        self._momentum = None

    def regression(self, q_prev, v_prev, q, v) -> tuple[np.ndarray, np.ndarray]:
        r"""The passive rows' regression :math:`(y, \varphi_p)` over one control period from (q, v) at its ends.

        The acceleration is :math:`(v - v_{prev}) / \Delta t`; the state is the period's middle.

        Returns:
            (y [N m], phi [N m/kg]), each shape (nv - r,).
        """
        dt = self.dt
        a = (np.asarray(v, dtype=float) - np.asarray(v_prev, dtype=float)) / dt
        q_mid = pin.interpolate(self._nominal, np.asarray(q_prev, dtype=float), np.asarray(q, dtype=float), 0.5)
        v_mid = 0.5 * (np.asarray(v_prev, dtype=float) + np.asarray(v, dtype=float))
        p = self.robot.passive_idx
        tau_nom = pin.rnea(self._nominal, self._nominal_data, q_mid, v_mid, a) + self.robot.damping * v_mid
        phi = pin.rnea(self._unit, self._unit_data, q_mid, v_mid, a)
        return -tau_nom[p].copy(), phi[p].copy()

    def momentum_terms(self, q, v) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""The passive rows of :math:`P = M\dot q` and :math:`B = C^T\dot q - g - \Gamma\dot q` of the nominal
        model and of the unit point mass (no friction there): ``(P_nom, B_nom, P_unit, B_unit)``, each (nv - r,).
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        p = self.robot.passive_idx
        out = []
        for model, data, friction in ((self._nominal, self._nominal_data, self.robot.damping * v),
                                      (self._unit, self._unit_data, 0.0)):
            P = pin.crba(model, data, q) @ v
            B = pin.computeCoriolisMatrix(model, data, q, v).T @ v - pin.computeGeneralizedGravity(model, data, q)
            out += [P[p], (B - friction)[p]]
        return out[0], out[1], out[2], out[3]

    def _momentum_regression(self, q, v, alpha: float) -> tuple[np.ndarray, np.ndarray] | None:
        r"""Filter the momentum terms one period further (filter gain ``alpha``); (y, phi), or None at the first
        sample.

        Two passes of the filter: :math:`H^2[\dot P] = \lambda (H[P] - H^2[P])`, so that the noise of the
        measured velocity in P reaches y and phi low-passed too (one pass leaves it unfiltered in
        :math:`\lambda P`; an encoder's count steps then read as large negative masses).
        """
        terms = self.momentum_terms(q, v)
        if self._momentum is None:  # H[P](0) = H2[P](0) = P(0) and H[B](0) = H2[B](0) = 0, as for the derivative
            self._momentum = tuple((P, P, np.zeros_like(B), np.zeros_like(B), B) for P, B in (terms[:2], terms[2:]))
            return None
        lam = 2.0 * np.pi * self.cutoff_hz
        new, out = [], []
        for (P, B), (hP, hhP, hB, hhB, B0) in zip((terms[:2], terms[2:]), self._momentum, strict=True):
            hP = _lowpass(hP, P, alpha)
            hhP = _lowpass(hhP, hP, alpha)
            hB = _lowpass(hB, 0.5 * (B + B0), alpha)  # B averaged over the period
            hhB = _lowpass(hhB, hB, alpha)
            new.append((hP, hhP, hB, hhB, B))
            out.append(lam * (hP - hhP) - hhB)
        self._momentum = tuple(new)
        return -out[0], out[1]

    def update(self, q, v, t: float | None = None) -> float:
        """Take one measurement (q, v) at time t [s] and update the estimate.

        The acceleration is estimated from the previous measurement, which must be one control period ``dt`` older
        (when both times are known and they are not, the measurement only starts a new difference).

        Returns:
            The estimate [kg].
        """
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        prev, self._prev = self._prev, (q, v, t)
        if prev is not None and t is not None and prev[2] is not None and abs(t - prev[2] - self.dt) > 1e-6 * self.dt:
            self._momentum = None  # not one period apart (a pause in the calls): start the filters again
            prev = None
        alpha = None if self.cutoff_hz is None else 1.0 - np.exp(-2.0 * np.pi * self.cutoff_hz * self.dt)
        if self.method == "momentum":
            reg = self._momentum_regression(q, v, alpha)
            if reg is None:
                return self.mass
            y, phi = reg
        elif prev is None:
            return self.mass
        else:
            y, phi = self.regression(prev[0], prev[1], q, v)
            if alpha is not None:
                if self._filtered is not None:
                    y, phi = _lowpass(self._filtered[0], y, alpha), _lowpass(self._filtered[1], phi, alpha)
                self._filtered = (y, phi)
        # scalar-parameter RLS with a vector measurement: K = P phi^T (lambda I + phi P phi^T)^-1
        lam = self.forgetting
        P = self.covariance
        S = lam * np.eye(len(phi)) + P * np.outer(phi, phi)
        K = P * np.linalg.solve(S, phi)
        self.mass = float(np.clip(self.mass + K @ (y - phi * self.mass), *self.mass_bounds))
        self.covariance = float(min(max((P - P * (K @ phi)) / lam, 0.0), self.max_covariance))
        self.history.append((t, self.mass))
        return self.mass

    def command(self, q, v, x_des, xd_des=None, xdd_des=None, *, t: float | None = None) -> ControlCommand:
        """Update the payload estimate from (q, v), then the operational-space command with the updated model.

        See :meth:`OperationalSpaceController.command` for the arguments and the result.
        """
        self.update(self.robot.check_q(q), self.robot.check_v(v), t)  # a bad state changes no estimate
        return super().command(q, v, x_des, xd_des, xdd_des, t=t)

    def __repr__(self) -> str:
        return (f"PayloadEstimatingController({self.robot.name!r}, active={list(self.active)}, frame={self.frame!r}, "
                f"mass={self.mass:.4g} kg)")
