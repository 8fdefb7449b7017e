r"""Operational-space control of a manipulator with passive joints, paper Sec. II-B, eq. (9)-(11).

The r active components x of the operational coordinates follow a reference through PID feedback, eq. (9):

.. math::

    \ddot x_c = \ddot x_d + K_v(\dot x_d - \dot x) + K_p(x_d - x) + K_i \int (x_d - x)\,dt,

and the torque of the r motors is the one that, with zero torque on the passive joints, produces
:math:`\ddot x = \ddot x_c`. The paper writes it with :math:`H = J^{-1}` (eq. (11)):

.. math::

    \tau = \{M_a - M_a H_p (M_p H_p)^{-1} M_p\}(H_a \ddot x_c - H \dot J \dot q) + b_a
           - M_a H_p (M_p H_p)^{-1} b_p.

The torque comes from the square-system form of :mod:`.law` (the one law of the package), which is singular
exactly at the dynamic singularities :math:`\det(M_p H_p) = 0` of Sec. II-D. The singularity measure reported
with every command is the coupling measure of :func:`underactuated_os.singularity.coupling_measure`,
:math:`\sigma_{\min}(\hat M_p N)` with N a basis of the null space of :math:`J_x`: free of units, in [0, 1], and 0
exactly at a dynamic singularity.

**Locked joints.** :attr:`OperationalSpaceController.locked_joints` names passive joints that do not move (held by
their dry friction, see :mod:`.passive_stuck`). While it is not empty the law drops their columns (they do not
accelerate): the unknowns are the accelerations :math:`\ddot q_{ns}` of the other joints, the equations
:math:`J_x[:, ns]\,\ddot q_{ns} = \ddot x_c - (\dot J v)_x` and, for the passive joints still free,
:math:`M[fp, ns]\,\ddot q_{ns} + b_{fp} = 0`; :math:`\tau = M[a, ns]\,\ddot q_{ns} + b_a` (the same
:func:`~.law.square_system` on the sliced matrices; the fast path is off meanwhile). The measures are those of the
sliced system (the coupling measure is 1 when no passive joint is free).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ..advisor import SetPool, regular_sets
from ..checks import check_number
from ..coordinates.base import OperationalCoordinates
from ..exceptions import (
    CoordinateError,
    DynamicSingularityError,
    InvalidArgument,
    InvalidArgumentType,
    KinematicSingularityError,
    UnderactuatedError,
)
from ..model import Robot, Terms
from ..singularity import coupling_measure, singularity_measures, typical_row_scale
from .fast import LeanLaw
from .friction_compensation import FrictionCompensation
from .gains import PID, PIDGains
from .law import eq11_torque, square_system

__all__ = ["ControlCommand", "OperationalSpaceController"]

DEFAULT_POLE_RAD_S = 20.0
"""Default triple pole of the active components' error dynamics [rad/s]."""


_NEW_TUPLE = tuple.__new__


class ControlCommand(NamedTuple):
    """One control step's result."""

    tau: np.ndarray
    """Torques of the active joints [N m or N], shape (r,)."""
    qdd: np.ndarray
    """Joint accelerations the torque produces on the model, shape (nv,)."""
    xdd_cmd: np.ndarray
    """Commanded acceleration of the active components, eq. (9), shape (r,)."""
    p: np.ndarray
    """All operational components at the measured state, shape (k,)."""
    error: np.ndarray
    """Tracking error x_d - x of the active components, shape (r,)."""
    measure: float
    """Dynamic-singularity measure in [0, 1] (0 at a singularity)."""


class OperationalSpaceController:
    r"""PID + computed torque through the dynamic coupling, eq. (9)-(11), in the square-system form.

    Args:
        robot: the controller's model of the arm (it may differ from the simulated plant).
        coords: operational coordinates; they may have more components than the active ones (the rest are the
            passive components y, logged but not needed by the law).
        active: names of the active components x, as many as the robot has motors.
        gains: :class:`PIDGains` (default: a triple pole at ``DEFAULT_POLE_RAD_S``).
        dt: control period [s], the integrator's step.
        singularity_threshold: the controller raises :class:`DynamicSingularityError` when the coupling measure
            (in [0, 1]) falls below this. The torque grows like 1 / measure near a singularity; at the default
            0.01 it is already some 20 times its typical size.
        kinematic_threshold: it raises :class:`KinematicSingularityError` when the smallest singular value of the
            active Jacobian, each row divided by its typical norm over the workspace, falls below this (the active
            components cannot all be moved).
        friction_compensation: the model's dry friction added to the law's bias at the measured velocity
            (:class:`~.friction_compensation.FrictionCompensation` of the active joints' friction and of the
            passive joints' in the passive rows), ``True`` for its defaults on ``robot.dry_friction``, or None
            (default: no compensation, the law as without dry friction). The fast path includes it.

    Raises:
        ComponentNotFound: an active name is not a component (the valid names are listed).
        CoordinateError: the number of active components differs from the number of motors, the coordinates
            belong to another robot, or the active components are not valid together
            (:meth:`~underactuated_os.coordinates.OperationalCoordinates.check_active`: for instance a proper subset
            of an :class:`~underactuated_os.coordinates.Orientation`'s ``rx, ry, rz``).
    """

    def __init__(
        self,
        robot: Robot,
        coords: OperationalCoordinates,
        active: Sequence[str] | str,
        gains: PIDGains | None = None,
        *,
        dt: float = 0.002,
        singularity_threshold: float = 1e-2,
        kinematic_threshold: float = 1e-3,
        friction_compensation: FrictionCompensation | bool | None = None,
    ):
        if isinstance(active, str):
            active = [active]
        active = list(active)
        if coords.robot is not robot:
            raise CoordinateError("coords must be built on the same Robot object as the controller")
        self.robot = robot
        self.coords = coords
        self.active = tuple(active)
        self.active_rows = coords.index(active)
        coords.check_active(self.active)  # e.g. a subset of a rotation vector's components is refused
        r = robot.n_active
        if len(active) != r:
            raise CoordinateError(
                f"{len(active)} active components {active} for {r} motor(s) ({list(robot.active_joints)}): "
                f"choose exactly {r} of {list(coords.names)}"
            )
        if gains is not None and not isinstance(gains, PIDGains):
            raise InvalidArgumentType("gains", gains, f"it must be PIDGains, not a {type(gains).__name__}",
                                      "Pass e.g. gains=PIDGains.triple_pole(10.0).")
        self.pid = PID(gains if gains is not None else PIDGains.triple_pole(DEFAULT_POLE_RAD_S), r)
        """The PID of eq. (9): gains and the integral, which only the issued commands advance."""
        self.dt = check_number("dt", dt, low=0.0, low_open=True, unit="s",
                               fix="Pass the control period in seconds, e.g. dt=0.002.")
        self.singularity_threshold = check_number(
            "singularity_threshold", singularity_threshold, low=0.0, high=1.0, high_open=True,
            fix="The coupling measure lies in [0, 1]; pass e.g. 0.01.")
        self.kinematic_threshold = check_number(
            "kinematic_threshold", kinematic_threshold, low=0.0, high=1.0, high_open=True,
            fix="The scaled smallest singular value lies in [0, 1]; pass e.g. 1e-3.")
        if friction_compensation is True:
            friction_compensation = FrictionCompensation(robot)
        elif friction_compensation is False:
            friction_compensation = None
        if friction_compensation is not None and (not isinstance(friction_compensation, FrictionCompensation)
                                                  or friction_compensation.robot.joint_names != robot.joint_names
                                                  or friction_compensation.robot.passive_joints
                                                  != robot.passive_joints):
            raise InvalidArgumentType("friction_compensation", friction_compensation, "it must be a "
                                      "FrictionCompensation of the controller's robot, True or None",
                                      "Pass friction_compensation=FrictionCompensation(robot) or True.")
        self.friction_compensation: FrictionCompensation | None = friction_compensation
        """The dry-friction compensation the law adds to its bias (None: none)."""
        self.row_scale = typical_row_scale(coords, self.active_rows)
        """Typical norm of each active Jacobian row over the workspace (the kinematic measure's scale), or None."""
        self._set_pool: SetPool | None = None  # the advisor's candidate sets, built at the first singularity
        self._locked: tuple[str, ...] = ()
        self._locked_slices: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (locked, ns, free passive rows)
        self.fast = self._build_fast()
        """The lean evaluation of the law for the common coordinates (:class:`~.fast.LeanLaw`), or None."""

    def _build_fast(self) -> LeanLaw | None:
        """The fast path of :meth:`command` (None: every command takes the general path). It reads the robot's own
        dynamics, so a controller that overrides :meth:`model_terms` gets none.
        """
        if type(self).model_terms is not OperationalSpaceController.model_terms:
            return None
        return LeanLaw.build(self)

    @property
    def locked_joints(self) -> tuple[str, ...]:
        """Passive joints the law takes as not moving (module doc, "Locked joints"); empty: the normal law.

        Set it to a sequence of passive joint names (empty to release them); while it is not empty every command
        takes the general path.
        """
        return self._locked

    @locked_joints.setter
    def locked_joints(self, joints) -> None:
        names = tuple(joints) if joints is not None else ()
        if names == self._locked:
            return
        robot = self.robot
        bad = [n for n in names if n not in robot.passive_joints]
        if bad or len(set(names)) != len(names):
            raise InvalidArgument("locked_joints", list(names), f"every locked joint must be one passive joint of "
                                  f"{robot.name} ({list(robot.passive_joints)}), once",
                                  "Pass passive joint names, e.g. the stuck ones a PassiveStuckDetector reports.")
        self._locked = names
        if not names:
            self._locked_slices = None
            return
        passive = [str(n) for n in robot.passive_joints]
        locked = np.array([robot.passive_idx[passive.index(n)] for n in names], dtype=int)
        ns = np.setdiff1d(np.arange(robot.nv), locked)
        fp = np.array([k for k, j in enumerate(robot.passive_idx) if j not in locked], dtype=int)
        self._locked_slices = (np.sort(locked), ns, fp)

    @property
    def gains(self) -> PIDGains:
        """The PID gains of eq. (9) (those of :attr:`pid`, which the law and the fast path read)."""
        return self.pid.gains

    @property
    def n_active(self) -> int:
        """Number of active components r."""
        return len(self.active)

    @property
    def integral(self) -> np.ndarray:
        """The integrated error of the active components [m s or rad s], shape (r,) (a copy)."""
        return self.pid.integral.copy()

    def reset(self) -> None:
        """Clear the integrator (and the coordinates' memory, such as a path's last arc length)."""
        self.pid.reset()
        self.coords.reset_hint()
        if self.friction_compensation is not None:
            self.friction_compensation.reset()

    def model_terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        """The dynamics terms of the controller's model at a validated state (q, v); the law uses these.

        Controllers whose model changes while they run (an identified payload) override this, so the robot
        itself is never modified.
        """
        return self.robot.terms(q, v, check=False)

    def law_terms(self, q: np.ndarray, v: np.ndarray) -> Terms:
        """The terms the law uses at a validated state: :meth:`model_terms` with the friction compensation (if any)
        at v added to b (the law's accelerations are M^-1 ([tau; 0] - b) with these).
        """
        terms = self.model_terms(q, v)
        comp = self.friction_compensation
        return terms if comp is None else comp.apply(terms, v)

    def _reference(self, x_des, xd_des, xdd_des):
        r = self.n_active
        out = []
        for name, val in (("x_des", x_des), ("xd_des", xd_des), ("xdd_des", xdd_des)):
            if val is None:
                out.append(np.zeros(r))
                continue
            a = np.asarray(val, dtype=float)
            if a.shape != (r,):
                a = a.reshape(-1)
                if a.shape != (r,):
                    raise InvalidArgument(name, val, f"it must have shape ({r},) (one per active component "
                                          f"{list(self.active)}), got shape {np.shape(val)}")
            out.append(a)
        if not np.isfinite(out[0].sum() + out[1].sum() + out[2].sum()):
            bad = next(n for n, a in zip(("x_des", "xd_des", "xdd_des"), out, strict=True) if not np.isfinite(a).all())
            raise InvalidArgument(bad, out[("x_des", "xd_des", "xdd_des").index(bad)], f"{bad} must be finite",
                                  "Check the reference: it returned a NaN or an infinity.")
        return out

    def command(self, q, v, x_des, xd_des=None, xdd_des=None, *, t: float | None = None) -> ControlCommand:
        """One control step at the measured state (q, v) for the reference (x_d, xd_d, xdd_d) of the active components.

        Args:
            q: measured configuration, shape (nq,).
            v: measured joint velocities, shape (nv,).
            x_des, xd_des, xdd_des: reference position, velocity, acceleration of the active components,
                shape (r,) each (velocity and acceleration default to zero).
            t: time [s], only used in error messages.

        Returns:
            :class:`ControlCommand`.

        Raises:
            DynamicSingularityError: the measure is below ``singularity_threshold``.
        """
        fast = self.fast
        cmd = None
        if fast is not None and not self._locked:
            step = fast.tip_step  # the paper's case as one closure (see LeanLaw), else the lean law
            if step is None:
                lean = fast(self, q, v, x_des, xd_des, xdd_des)
            else:
                lean = step(self, q, v, x_des, xd_des, xdd_des)
            if lean is not None:
                cmd = _NEW_TUPLE(ControlCommand, lean)  # ControlCommand(*lean), without its __new__ call
        if cmd is None:
            cmd = self._command(q, v, x_des, xd_des, xdd_des, t)
        comp = self.friction_compensation
        if comp is not None and comp.breakaway is not None:  # after the law: it changes tau only (breakaway.py)
            cmd = cmd._replace(tau=cmd.tau + comp.breakaway_torque(v, cmd.qdd)[self.robot.active_idx])
        return cmd

    def _command(self, q, v, x_des, xd_des, xdd_des, t) -> ControlCommand:
        """The general path of :meth:`command`: every input validated, any coordinates, the typed errors."""
        x_des, xd_des, xdd_des = self._reference(x_des, xd_des, xdd_des)
        state = self.coords.evaluate(q, v)  # validates q and v
        terms = self.law_terms(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
        rows = self.active_rows
        desired = state.value.copy()
        desired[rows] = x_des
        e = self.coords.error(desired, state.value)[rows]
        ed = xd_des - state.velocity[rows]
        J_x = state.jacobian[rows]
        M_a, M_p, b_p = terms.M_a, terms.M_p, terms.b_p
        sliced = self._locked_slices
        if sliced is not None:  # locked joints: their columns out, their passive rows out (module doc)
            _, ns, fp = sliced
            J_x, M_a, M_p, b_p = J_x[:, ns], M_a[:, ns], M_p[np.ix_(fp, ns)], b_p[fp]
        kinematic, measure = _measures(J_x, M_p, self.row_scale)
        if kinematic < self.kinematic_threshold or kinematic == 0.0:
            raise KinematicSingularityError(
                f"the active components {list(self.active)} are kinematically singular (measure {kinematic:.3e} < "
                f"{self.kinematic_threshold:.1e}) at q = {np.array2string(np.asarray(q), precision=4)}"
                + (f", t = {t:.4f} s" if t is not None else "")
                + ": no joint motion moves them all independently; choose other active components or avoid "
                "this configuration", q=q, measure=kinematic)
        if measure < self.singularity_threshold or measure == 0.0:
            raise DynamicSingularityError(q, v, measure, self.singularity_threshold, t,
                                          regular=self.regular_sets(q, terms.M_p))
        xdd_cmd = self.pid.acceleration(xdd_des, e, ed, self.dt)  # only commands that are issued advance it
        tau, qdd = square_system(J_x, state.bias[rows], M_a, terms.b_a, M_p, b_p, xdd_cmd)
        if sliced is not None:
            full = np.zeros(self.robot.nv)
            full[sliced[1]] = qdd
            qdd = full
        return ControlCommand(tau, qdd, xdd_cmd, state.value, e, measure)

    def torque(self, q, v, x_des, xd_des=None, xdd_des=None) -> np.ndarray:
        """Torques of the active joints [N m], shape (r,): ``command(...).tau``."""
        return self.command(q, v, x_des, xd_des, xdd_des).tau

    def measures(self, q) -> tuple[float, float]:
        """(kinematic, dynamic) singularity measures at configuration q (they do not depend on the velocity)."""
        zero = np.zeros(self.robot.nv)
        state = self.coords.evaluate(q, zero)
        M_p = self.model_terms(np.asarray(q, dtype=float), zero).M_p
        return singularity_measures(state.jacobian[self.active_rows], M_p, self.row_scale)

    def measure(self, q) -> float:
        """Dynamic-singularity (coupling) measure at configuration q (it does not depend on the velocity)."""
        zero = np.zeros(self.robot.nv)
        state = self.coords.evaluate(q, zero)
        M_p = self.model_terms(np.asarray(q, dtype=float), zero).M_p
        return coupling_measure(state.jacobian[self.active_rows], M_p)

    def regular_sets(self, q, M_p: np.ndarray | None = None) -> list[tuple[tuple[str, ...], float]] | None:
        """The advisor's candidate active-component sets that are regular at configuration q, best first.

        ``[(components, coupling measure)]`` with this controller's thresholds, on the controller's model (or the
        passive inertia rows ``M_p`` given); None when the candidates cannot be evaluated for this robot. Every
        :class:`DynamicSingularityError` the controller raises carries them.
        """
        try:
            if self._set_pool is None:
                self._set_pool = SetPool(self.robot)
            if M_p is None:
                M_p = self.model_terms(np.asarray(q, dtype=float), np.zeros(self.robot.nv)).M_p
            return regular_sets(self.robot, q, threshold=self.singularity_threshold,
                                kinematic_threshold=self.kinematic_threshold, pool=self._set_pool, M_p=M_p)
        except (UnderactuatedError, ValueError):  # an arm the candidates do not cover: the error says less
            return None

    def eq11(self, q, v, xdd: np.ndarray) -> np.ndarray:
        """The literal eq. (11) torque for the commanded acceleration ``xdd`` (needs n components for n joints)."""
        state = self.coords.evaluate(q, v)
        if state.jacobian.shape[0] != self.robot.nv:
            raise CoordinateError("eq. (11) needs as many operational components as joints")
        if abs(np.linalg.det(state.jacobian)) < 1e-14:
            raise KinematicSingularityError("J is singular: eq. (11) needs H = J^-1")
        terms = self.law_terms(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
        return eq11_torque(terms, state.jacobian, state.bias, self.active_rows, xdd)

    def __repr__(self) -> str:
        return (f"OperationalSpaceController({self.robot.name!r}, coords={list(self.coords.names)}, "
                f"active={list(self.active)})")


def _measures(J_x: np.ndarray, M_p: np.ndarray, row_scale) -> tuple[float, float]:
    """:func:`~underactuated_os.singularity.singularity_measures`, with a coupling measure of 1 when no passive row
    is left (every passive joint locked: the sliced system is the fully actuated arm's).
    """
    if M_p.shape[0]:
        return singularity_measures(J_x, M_p, row_scale)
    if not J_x.size:
        return 1.0, 1.0
    scaled = J_x / (row_scale[:, None] if row_scale is not None else np.maximum(np.linalg.norm(J_x, axis=1),
                                                                                 1e-300)[:, None])
    return float(np.linalg.svd(scaled, compute_uv=False)[-1]), 1.0
