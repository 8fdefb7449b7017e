r"""Path-tracking control of an arm with passive joints (paper Sec. IV).

The normal components x of the path coordinates are active and held at zero by the PID law of eq. (22),
:math:`\ddot x_c = -K_v\dot x + K_p(x_d - x) + K_i\int(x_d - x)dt` with :math:`x_d = 0`; the component s along the
path is passive and moves as the dynamics dictate. The torque is that of the operational-space law (eq. (23),
the same square-system form, see :mod:`~underactuated_os.controllers.operational_space`). The progress
:math:`\lambda = (s - s_0)/(s_f - s_0)` (eq. (29)) is monitored and the run stops when :math:`\lambda > 1`.

**Velocity along the path** (Sec. IV-C). On the path (x = 0, :math:`\dot x = \ddot x = 0`) the state is fixed by
s and :math:`\dot s`: :math:`\theta(s)` by inverse kinematics of the path point, :math:`\dot\theta = H_p \dot s`. The
passive rows then give :math:`\ddot s` (eq. (24)), which we evaluate exactly by solving the control law's square
system with :math:`\ddot x = 0`. Without friction on the passive joints, :math:`\ddot s = f(s)\dot s^2 + g(s)`
(eq. (25)) with :math:`g(s) = \ddot s(s, 0)` and :math:`f(s) = \ddot s(s, 1) - g(s)`, and
:math:`w = \dot s^2` obeys the linear equation :math:`dw/ds = 2 f w + 2 g` (eq. (26)), solved by eq. (27); the
minimum initial speed follows from eq. (28). We integrate :math:`dw/ds = 2\ddot s(s, \sqrt w)`, which is eq. (26)
when the passive joints have no friction and remains exact when they do.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..checks import check_number
from ..coordinates import Cartesian
from ..coordinates.path import PathCoordinates
from ..exceptions import CoordinateError, KinematicSingularityError, PathError
from ..kinematics import Launch, inverse_kinematics, launch_from_release
from ..model import Robot
from ..paths.base import Path
from ..singularity import damped_pinv
from .gains import PIDGains
from .law import square_system
from .operational_space import OperationalSpaceController
from .references import Constant
from .supervisor import TrackingSupervisor

__all__ = ["PathTrackingController", "SpeedProfile", "minimum_initial_speed", "velocity_along_path"]


class PathTrackingController:
    """Keep a frame on a path with the normal components active and the arc length s passive (eq. (22)-(23)).

    Args:
        robot: the controller's model; it needs as many motors as the path has normal components (d - 1).
        path: the desired path.
        frame: the tracked frame (default: the tip).
        gains: PID gains of the normal components (default: triple pole at 10 rad/s).
        axes: world axes of the path's plane or space (default ``"xy"`` / ``"xyz"``).
        dt: control period [s].
        singularity_threshold: see :class:`OperationalSpaceController`.

    Raises:
        CoordinateError: the number of motors differs from the number of normal components.
    """

    def __init__(self, robot: Robot, path: Path, frame: str | None = None, gains: PIDGains | None = None, *,
                 axes: str | None = None, dt: float = 0.002, singularity_threshold: float = 1e-2):
        self.robot = robot
        self.path = path
        self.coords = PathCoordinates(robot, path, frame, axes)
        axes = "".join("xyz"[i] for i in self.coords.axis_indices)
        self.cartesian = Cartesian(robot, frame=self.coords.frame, axes=axes)
        normal = list(path.normal_names)
        if len(normal) != robot.n_active:
            raise CoordinateError(
                f"a {path.dim}-D path has {len(normal)} normal component(s) {normal}: the arm needs that many "
                f"motors, {robot.name} has {robot.n_active}")
        self.controller = OperationalSpaceController(
            robot, self.coords, normal, gains if gains is not None else PIDGains.triple_pole(10.0), dt=dt,
            singularity_threshold=singularity_threshold)
        self.active = tuple(normal)

    # ------------------------------------------------------------------ progress and closed loop
    def progress(self, s: float) -> float:
        """Lambda = (s - s0) / (sf - s0), eq. (29)."""
        return float(s / self.path.length)

    def _stop(self, t, q, v, out):
        if out.mode != "operational" and out.mode != "switched":
            return None
        lam = self.progress(out.p[-1])
        if lam > 1.0:
            return "lambda > 1: end of the path reached"
        if lam < -0.05:
            return "lambda < 0: the motion along the path reversed past its start"
        return None

    def supervisor(self, launch: Launch | None = None, **kwargs) -> TrackingSupervisor:
        """A supervisor that holds the normal components at zero and stops when lambda > 1 (or the motion reverses
        past the start); ``launch`` is the braked acceleration phase (:meth:`plan_launch`).
        """
        self.coords.reset_hint()
        return TrackingSupervisor(self.controller, Constant(np.zeros(len(self.active))), launch=launch,
                                  stop_when=self._stop, **kwargs)

    # ------------------------------------------------------------------ initial conditions (Sec. IV-B)
    def release_configuration(self, offset: Sequence[float] | None = None, q_guess: np.ndarray | None = None,
                              s: float = 0.0) -> np.ndarray:
        """Configuration with the frame at the path point of arc length s, shifted by ``offset`` (normal
        components [m]); raises :class:`PathError` when the arm cannot reach it.
        """
        p = np.zeros(self.path.dim)
        p[-1] = s
        if offset is not None:
            p[:-1] = np.asarray(offset, dtype=float).reshape(-1)
        point = self.path.to_operational(p)
        guess = self.robot.configuration(np.full(self.robot.nv, 0.5)) if q_guess is None else q_guess
        try:
            return inverse_kinematics(self.cartesian, point, guess)
        except KinematicSingularityError as e:
            raise PathError(f"the path's start {point} is out of reach of {self.robot.name}: {e}") from e

    def plan_launch(self, speed: float, duration: float, *, offset: Sequence[float] | None = None,
                    q_guess: np.ndarray | None = None) -> Launch:
        r"""The braked acceleration that brings the frame to the path start with ``speed`` [m/s] along its tangent.

        With the passive joints locked only the active joints move, so the tip velocity at release must lie in
        the range of the active columns of the Jacobian there (Sec. IV-B).

        Raises:
            PathError: the start is out of reach, or the start direction cannot be produced with the passive
                joints locked (the message says which directions can).
        """
        r = self.robot
        if r.nq != r.nv:
            raise CoordinateError("launch plans need revolute/prismatic joints (nq == nv)")
        q_rel = self.release_configuration(offset, q_guess)
        J2 = self.cartesian.jacobian(q_rel)
        Ja = J2[:, r.active_idx]
        target = speed * self.path.tangent(0.0)
        qa_dot, *_ = np.linalg.lstsq(Ja, target, rcond=None)
        residual = float(np.linalg.norm(Ja @ qa_dot - target))
        if residual > 1e-6 * max(abs(speed), 1e-12):
            U = np.linalg.svd(Ja)[0][:, : np.linalg.matrix_rank(Ja)]
            raise PathError(
                f"the path's start direction {self.path.tangent(0.0).round(4).tolist()} cannot be produced with "
                f"the passive joints {list(r.passive_joints)} locked: with the brakes on the tip can only move "
                f"along {U.T.round(4).tolist()} there (residual {residual:.3g} m/s). Start the path in one of "
                "those directions, or from another point")
        v_rel = np.zeros(r.nv)
        v_rel[r.active_idx] = qa_dot
        # End the launch with the acceleration that keeps the normal components still (x'' = 0) with the passive
        # joints locked, so that releasing the brake starts the tracking without a transient.
        st = self.coords.evaluate(q_rel, v_rel)
        rows = self.controller.active_rows
        # (damped least squares on the block scaled by the full rows' norm: where the locked arm cannot act on a
        # normal component at all, leave it be rather than ask for an unbounded acceleration)
        scale = max(float(np.linalg.norm(st.jacobian[rows], 2)), 1e-300)
        block = st.jacobian[np.ix_(rows, r.active_idx)] / scale
        a_rel = damped_pinv(block, epsilon=1e-3, lambda_max=1e-3) @ (-st.bias[rows] / scale)
        return launch_from_release(q_rel, v_rel, r.active_idx, duration, a_rel)

    # ------------------------------------------------------------------ velocity along the path (Sec. IV-C)
    def on_path_state(self, s: float, sdot: float, q_guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(theta(s), theta_dot) on the path with speed sdot [m/s]: theta_dot = H_p sdot."""
        if self.robot.nv != self.path.dim:
            raise CoordinateError(
                f"the velocity along the path is defined by s alone only when the arm has as many joints as the "
                f"path's dimension ({self.path.dim}); {self.robot.name} has {self.robot.nv}")
        q = self.release_configuration(None, q_guess, s)
        with self.coords.hinted(s):
            J = self.coords.jacobian(q)
        e_s = np.zeros(self.path.dim)
        e_s[-1] = sdot
        return q, np.linalg.solve(J, e_s)

    def path_acceleration(self, s: float, sdot: float, q_guess: np.ndarray) -> tuple[float, np.ndarray]:
        r""":math:`\ddot s` on the path at (s, sdot), eq. (24); also returns theta(s) for warm starts."""
        q, v = self.on_path_state(s, sdot, q_guess)
        with self.coords.hinted(s):
            st = self.coords.evaluate(q, v)
        terms = self.robot.terms(q, v)
        rows = self.controller.active_rows
        _, qdd = square_system(st.jacobian[rows], st.bias[rows], terms.M_a, terms.b_a, terms.M_p, terms.b_p,
                               np.zeros(len(rows)))  # on the path: x'' = 0
        return float(st.jacobian[-1] @ qdd + st.bias[-1]), q

    def f_g(self, s: float, q_guess: np.ndarray) -> tuple[float, float, np.ndarray]:
        r"""f(s) and g(s) of eq. (25): :math:`\ddot s = f\dot s^2 + g` (exact without passive-joint friction)."""
        g, q = self.path_acceleration(s, 0.0, q_guess)
        a1, _ = self.path_acceleration(s, 1.0, q)
        return a1 - g, g, q


@dataclass(frozen=True)
class SpeedProfile:
    """Predicted motion along a path, from eq. (24)."""

    s: np.ndarray
    """Arc lengths [m], shape (N,)."""
    sdot: np.ndarray
    """Speed along the path at s [m/s], shape (N,)."""
    t: np.ndarray
    """Time at which s is reached [s], shape (N,)."""
    reached_end: bool
    """Whether the end of the path is reached."""
    s_reversal: float | None
    """Where the speed falls to zero (the motion reverses), if it does [m]."""

    @property
    def end_speed(self) -> float:
        """Speed at the end of the path [m/s] (0 when it is not reached)."""
        return float(self.sdot[-1]) if self.reached_end else 0.0

    @property
    def travel_time(self) -> float:
        """Time to travel the whole path [s] (inf when it is not reached)."""
        return float(self.t[-1]) if self.reached_end else float("inf")


def _guess(tracker: PathTrackingController, q_guess):
    return tracker.release_configuration(None, q_guess, 0.0)


def velocity_along_path(tracker: PathTrackingController, sdot0: float, *, s_start: float = 0.0,
                        s_end: float | None = None, q_guess: np.ndarray | None = None,
                        steps: int = 400) -> SpeedProfile:
    r"""Integrate eq. (24) along the path: the speed profile :math:`\dot s(s)` and the travel time.

    Integrates :math:`dw/ds = 2\ddot s(s, \sqrt{w})` for :math:`w = \dot s^2` by RK4 in s (backwards when
    ``s_end < s_start``), and :math:`t = \int ds / \dot s`.

    Args:
        tracker: the path tracker (its model and path).
        sdot0: speed at ``s_start`` [m/s], > 0.
        s_start, s_end: the interval [m] (default: the whole path).
        q_guess: configuration that picks the inverse-kinematics branch at the start.
        steps: RK4 steps.
    """
    s_end = tracker.path.length if s_end is None else float(s_end)
    check_number("sdot0", sdot0, low=0.0, low_open=True, unit="m/s", fix="Pass a positive speed along the path.")
    q = tracker.release_configuration(None, q_guess, s_start)
    h = (s_end - s_start) / steps
    sign = 1.0 if h > 0 else -1.0

    def F(s, w, q):
        a, q = tracker.path_acceleration(s, np.sqrt(max(w, 0.0)), q)
        return 2.0 * a, q

    s_list, w_list = [s_start], [sdot0**2]
    w = sdot0**2
    s = s_start
    reversal = None
    for _ in range(steps):
        k1, q = F(s, w, q)
        k2, _ = F(s + h / 2, w + h / 2 * k1, q)
        k3, _ = F(s + h / 2, w + h / 2 * k2, q)
        k4, q = F(s + h, w + h * k3, q)
        w_new = w + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if w_new <= 0:
            # linear interpolation of w to its zero
            reversal = s + h * w / (w - w_new)
            s_list.append(reversal)
            w_list.append(0.0)
            break
        s, w = s + h, w_new
        s_list.append(s)
        w_list.append(w)
    s_arr = np.array(s_list)
    sdot = np.sqrt(np.maximum(np.array(w_list), 0.0))
    # t = int ds / sdot: trapezoid on 1/sdot, but with sdot -> 0 at a reversal use the exact local form
    inv = np.where(sdot > 0, 1.0 / np.where(sdot > 0, sdot, 1.0), 0.0)
    dt = sign * 0.5 * (inv[1:] + inv[:-1]) * np.diff(s_arr)
    if reversal is not None and len(dt):
        ds = abs(s_arr[-1] - s_arr[-2])
        dt[-1] = 2.0 * ds / max(sdot[-2], 1e-300)  # w linear in s near its zero: t = 2 ds / sdot
    t = np.concatenate(([0.0], np.cumsum(dt)))
    return SpeedProfile(s_arr, sdot * sign, t, reversal is None, reversal)


def minimum_initial_speed(tracker: PathTrackingController, *, q_guess: np.ndarray | None = None,
                          steps: int = 400) -> float:
    r"""The smallest initial speed along the path that reaches its end, eq. (28) [m/s].

    :math:`\dot s_0^2 > \max_s \left(-\int_{s_0}^{s} 2g(\zeta) e^{-\int_{s_0}^{\zeta} 2f}\,d\zeta\right)`, with f
    and g of eq. (25) evaluated on ``steps`` intervals (trapezoid rule). Zero when g >= 0 all along.
    """
    s = np.linspace(0.0, tracker.path.length, steps + 1)
    f = np.empty_like(s)
    g = np.empty_like(s)
    q = _guess(tracker, q_guess)
    for i, si in enumerate(s):
        f[i], g[i], q = tracker.f_g(si, q)
    F = np.concatenate(([0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s))))  # int_0^s f
    integrand = 2.0 * g * np.exp(-2.0 * F)
    I = np.concatenate(([0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(s))))
    return float(np.sqrt(max(0.0, float(np.max(-I)))))


def initial_speed_for(tracker: PathTrackingController, s_target: float, sdot_target: float, *,
                      q_guess: np.ndarray | None = None, steps: int = 400) -> float:
    """The initial speed that gives ``sdot_target`` [m/s] at ``s_target`` [m], by backward integration of eq. (24).

    Raises:
        PathError: no initial speed gives it (the backward integration meets zero speed).
    """
    guess = tracker.release_configuration(None, q_guess, 0.0)
    q_t = tracker.release_configuration(None, guess, s_target)
    prof = velocity_along_path(tracker, sdot_target, s_start=s_target, s_end=0.0, q_guess=q_t, steps=steps)
    if not prof.reached_end:
        raise PathError(f"no initial speed gives {sdot_target} m/s at s = {s_target} m: integrating backwards, "
                        f"the speed vanishes at s = {prof.s_reversal:.4g} m")
    return float(abs(prof.sdot[-1]))
