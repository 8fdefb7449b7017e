"""Typed errors of underactuated_os.

Every error the package raises on bad input derives from :class:`UnderactuatedError`, carries the data a caller
needs, and says in its message how to fix the problem.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path

import numpy as np


class UnderactuatedError(Exception):
    """Base class of every error raised by underactuated_os."""


def _listing(names: Iterable[str], limit: int = 120) -> str:
    names = list(names)
    shown = ", ".join(repr(n) for n in names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown


class RobotNotFound(UnderactuatedError, LookupError):
    """The robot source is neither a bundled arm, an existing URDF file, nor an example-robot-data name."""

    def __init__(self, source: str, bundled: Iterable[str], erd: Iterable[str], reason: str | None = None):
        self.source = source
        self.bundled = sorted(bundled)
        self.example_robot_data = sorted(erd)
        if reason is not None:
            super().__init__(f"Unknown robot {source!r}: {reason}. Check the path, or pass a bundled arm "
                             f"({_listing(self.bundled)}) or an example-robot-data name (see `uos list`).")
            return
        close = difflib.get_close_matches(str(source), self.bundled + self.example_robot_data, n=3)
        maybe = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        super().__init__(
            f"Unknown robot {source!r}: it is not a bundled arm, not an existing URDF file and not an "
            f"example-robot-data name.{maybe} Bundled arms: {_listing(self.bundled)}. "
            f"example-robot-data robots: {_listing(self.example_robot_data)}. "
            "Pass one of these names or the path of a .urdf file."
        )


class NameNotFound(UnderactuatedError, KeyError):
    """A joint, frame or component name does not exist; the valid names are listed."""

    kind = "name"

    def __init__(self, name: str, valid: Iterable[str], hint: str = ""):
        self.name = name
        self.valid = list(valid)
        close = difflib.get_close_matches(str(name), [str(v) for v in self.valid], n=3)
        maybe = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        self.message = f"Unknown {self.kind} {name!r}.{maybe} Valid {self.kind}s: {_listing(self.valid)}.{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.message


class JointNotFound(NameNotFound):
    """A joint name is not a movable joint of the model."""

    kind = "joint"


class FrameNotFound(NameNotFound):
    """A frame name is not a frame of the model."""

    kind = "frame"


class ComponentNotFound(NameNotFound):
    """A component name is not among the operational coordinates' components."""

    kind = "component"


def _shown(value, limit: int = 80) -> str:
    """A short repr of a value for a message (arrays on one line, long ones cut)."""
    if isinstance(value, list | tuple) and value and all(isinstance(x, int | float | np.number) for x in value):
        value = np.asarray(value, dtype=float)
    if isinstance(value, np.ndarray):
        text = np.array2string(value, precision=6, threshold=12, max_line_width=10_000)
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InvalidArgument(UnderactuatedError, ValueError):
    """An argument is outside its domain: not finite, of the wrong sign, out of range, of the wrong shape.

    Attributes:
        field: the argument (or attribute, or file entry) at fault, e.g. ``"torque_limit"`` or ``"Brakes.release_at"``.
        value: the value it was given.
        expected: what it must be (with its unit).
        fix: how to fix the call.
    """

    def __init__(self, field: str, value, expected: str, fix: str = ""):
        self.field = field
        self.value = value
        self.expected = expected
        self.fix = fix
        super().__init__(f"{field} = {_shown(value)} is invalid: {expected}." + (f" {fix}" if fix else ""))


class InvalidArgumentType(InvalidArgument, TypeError):
    """An argument is of the wrong type (a number where a list is expected, a string where a Payload is ...)."""


class DurationMismatch(InvalidArgument):
    """A run's ``duration`` is not a whole number of control periods ``control_dt``; the nearest valid ones are given.

    Attributes: ``duration`` and ``control_dt`` [s], ``shorter`` and ``longer`` (the two nearest valid durations [s]);
    ``field`` is ``"duration"``.
    """

    def __init__(self, duration: float, control_dt: float, shorter: float, longer: float):
        self.duration = float(duration)
        self.control_dt = float(control_dt)
        self.shorter = float(shorter)
        self.longer = float(longer)
        super().__init__(
            "duration", duration, f"it must be a whole number of control periods (control_dt = {control_dt:g} s), "
            f"so that the run can end at it; it is {duration / control_dt:.6g} periods",
            f"Pass duration={shorter:.6g} or {longer:.6g}, or a control_dt that divides it.")


class URDFError(UnderactuatedError, ValueError):
    """The URDF file could not be parsed, or one of its values is unusable; the reason (and the fix) is attached.

    Attributes:
        path: the file.
        reason: what is wrong (the element, its value).
        fix: how to fix the file.
    """

    def __init__(self, path: str, reason: str, fix: str = "Fix the file (it must be valid URDF XML)."):
        self.path = str(path)
        self.reason = reason.strip()
        self.fix = fix
        super().__init__(f"Could not parse URDF {self.path!r}: {self.reason}. {fix}")


class SpecError(UnderactuatedError, ValueError):
    """A sidecar spec (NAME.toml beside a URDF) is malformed; the file and the problem are named."""

    def __init__(self, path: str, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"Sidecar spec {path!r}: {reason}. Fix the file (keys: description, passive = [...], tip, "
                         "plane, lock, gravity = [gx, gy, gz], and per joint [armature], [damping], [friction], "
                         "[static_friction], [stribeck_velocity], [friction_smoothing]).")


class NonPhysicalModel(UnderactuatedError, ValueError):
    """A model parameter is not physical: an inertial (mass <= 0, inertia not positive, triangle inequality broken,
    absurd sizes), a joint's damping or limits, or a joint that moves no mass (``what`` says "Link" or "Joint").
    """

    def __init__(self, link: str, reason: str, fix: str | None = None, *, what: str = "Link"):
        self.link = link
        self.reason = reason
        self.fix = fix if fix is not None else (
            "Give the link a positive mass and an inertia tensor whose principal moments are non-negative and "
            "satisfy I1 + I2 >= I3, or remove the <inertial> element for a massless frame link.")
        kind = "inertial parameters" if what == "Link" else "parameters"
        super().__init__(f"{what} {link!r} has non-physical {kind}: {reason}. {self.fix}")


class UnsupportedJoint(UnderactuatedError, ValueError):
    """The model has a joint type outside the package's scope (floating, planar, spherical)."""


class ActuationError(UnderactuatedError, ValueError):
    """The choice of passive/active joints is invalid (none passive, none active, ...)."""


class CoordinateError(UnderactuatedError, ValueError):
    """Operational coordinates or active components are inconsistent with the robot."""


class DynamicSingularityError(UnderactuatedError, RuntimeError):
    r"""The controller is at (or near) a dynamic singularity, :math:`\det(M_p H_p) \approx 0` (paper Sec. II-D).

    Attributes:
        q: joint positions at the event, shape (nq,).
        v: joint velocities at the event [rad/s or m/s], shape (nv,).
        measure: the scale-free singularity measure (0 at the singularity, 1 at best).
        threshold: the threshold it fell below.
        regular: the candidate active-component sets that are regular at q (the advisor's
            :func:`~underactuated_os.advisor.regular_sets`), best first, each a tuple of component names; None
            when they were not evaluated.
        regular_measures: their coupling measures at q, in the same order (None when not evaluated).
    """

    def __init__(self, q: np.ndarray, v: np.ndarray, measure: float, threshold: float, t: float | None = None,
                 regular: Iterable[tuple[Iterable[str], float]] | None = None):
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)
        self.measure = float(measure)
        self.threshold = float(threshold)
        self.t = t
        pairs = None if regular is None else [(tuple(c), float(m)) for c, m in regular]
        self.regular = None if pairs is None else tuple(c for c, _ in pairs)
        self.regular_measures = None if pairs is None else tuple(m for _, m in pairs)
        when = f" at t = {t:.4f} s" if t is not None else ""
        if pairs is None:
            advice = "Choose other active components"
        elif pairs:
            listed = "; ".join(f"[{', '.join(c)}] (measure {m:.3f})" for c, m in pairs)
            advice = f"Active-component sets regular at this state: {listed}. Choose one of these"
        else:
            advice = ("No candidate active-component set is regular at this state (see `uos advise`). Choose "
                      "other passive joints")
        super().__init__(
            f"Dynamic singularity{when}: measure {self.measure:.3e} < threshold {self.threshold:.3e} at "
            f"q = {np.array2string(self.q, precision=4)}. The passive components cannot produce the commanded "
            f"acceleration here. {advice}, a reference that avoids this configuration, or a singularity policy "
            "other than 'raise'."
        )


class KinematicSingularityError(UnderactuatedError, RuntimeError):
    """The operational-coordinate Jacobian is singular where an inverse is required.

    Attributes:
        q: the configuration, when known (else None).
        measure: the kinematic measure that fell below its threshold, when known (else None).
    """

    def __init__(self, message: str, q: np.ndarray | None = None, measure: float | None = None):
        self.q = None if q is None else np.array(q, dtype=float)
        self.measure = measure
        super().__init__(message)


class PathError(UnderactuatedError, ValueError):
    """A path is malformed, or a point is too far from it to have path coordinates."""


class SimulationError(UnderactuatedError, RuntimeError):
    """The simulation could not go on (non-finite state, failed integration)."""


class StiffnessError(SimulationError):
    r"""The integration step is too large for the plant's stiffness: RK4 blew up (numerically, not physically).

    Attributes:
        stiffness_1_s: the fastest mode of the plant's linearization at the period's start [1/s].
        damping_rate_1_s: the largest eigenvalue of :math:`M^{-1}D` there [1/s].
        step_s: the step h that blew up [s]; substeps: the steps per control period it came from.
        h_lambda: h * stiffness (RK4 is stable up to 2.785 on the real axis).
        substeps_needed: the fewest substeps that keep h * stiffness <= 2.0.
        predicted: True when the step was refused before it blew up (RK4 would make a decaying mode grow).
        t: the time [s], when known (set by the simulator).
    """

    def __init__(self, stiffness_1_s: float, damping_rate_1_s: float, step_s: float, substeps: int,
                 substeps_needed: int, *, engine: str = "pinocchio", automatic: bool = False, predicted: bool = False,
                 t: float | None = None):
        self.stiffness_1_s = float(stiffness_1_s)
        self.damping_rate_1_s = float(damping_rate_1_s)
        self.step_s = float(step_s)
        self.substeps = int(substeps)
        self.h_lambda = self.step_s * self.stiffness_1_s
        self.substeps_needed = int(substeps_needed)
        self.engine = engine
        self.automatic = automatic
        self.predicted = predicted
        self.t = t
        when = f" at t = {t:.4f} s" if t is not None else ""
        how = f"{substeps} substeps, the automatic choice's cap" if automatic else f"substeps={substeps}"
        what = (f"The {engine} plant would blow up numerically (refused{when}, before it does)" if predicted
                else f"Numerical blow-up{when} ({engine} plant)")
        super().__init__(
            f"{what}: the integration step h = {self.step_s * 1e3:.4g} ms "
            f"({how}) is too large for the plant's stiffness: its fastest mode is {self.stiffness_1_s:.4g} 1/s "
            f"(viscous decay rate of M^-1 D: {self.damping_rate_1_s:.4g} 1/s), so h*lambda = {self.h_lambda:.3g}, "
            f"beyond RK4's stability limit (2.785 on the real axis). Pass substeps={self.substeps_needed} or more "
            f"(h*lambda <= 2.0; --substeps {self.substeps_needed} on the command line), leave substeps=None (the "
            "default) to let the simulator choose, or add rotor inertia (armature) to the light links."
        )

    def at(self, t: float) -> StiffnessError:
        """The same error, with the time of the blow-up in its message."""
        return StiffnessError(self.stiffness_1_s, self.damping_rate_1_s, self.step_s, self.substeps,
                              self.substeps_needed, engine=self.engine, automatic=self.automatic,
                              predicted=self.predicted, t=t)


class EngineError(UnderactuatedError, ValueError):
    """A simulation engine cannot run what was asked: an unknown engine, or brakes it does not model."""


class BatchUnsupported(InvalidArgument):
    """``simulate_batch`` cannot run what was asked exactly (a joint type, a supervisor, brakes, a policy ...); the
    message names the field, the value and what to use instead (``simulate`` per plant, for most).
    """


class CompiledBackendError(UnderactuatedError, RuntimeError):
    """The compiled backend cannot handle this robot or coordinate set, or no compiler is available."""


class EstimatorError(UnderactuatedError, ValueError):
    """The payload estimator's settings are invalid (forgetting factor, covariance, bounds, frame)."""


class PerturbationError(UnderactuatedError, ValueError):
    """A perturbation axis is unknown or its size is out of range."""


class CampaignError(UnderactuatedError, RuntimeError):
    """A campaign could not run (bad arguments, a failing task, an unreadable results directory)."""


class CampaignMismatch(CampaignError):
    """``results_path`` holds the results of another campaign (other robot, scenario, perturbations, n or seed)."""

    def __init__(self, path: Path, expected: str, found: str):
        self.path = path
        self.expected = expected
        self.found = found
        super().__init__(
            f"{path} holds the results of another campaign (fingerprint {found[:12]}, this one is "
            f"{expected[:12]}): the robot, scenario, perturbations, n or seed differ. Resume with the same "
            "arguments, or give another results directory."
        )


class LogFileError(UnderactuatedError, ValueError):
    """A saved log cannot be read: missing, truncated, not an ``.npz``, or not a log."""

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"Log {self.path!r}: {reason}. Give a .npz written by SimulationLog.save_npz (or run again "
                         "to write it).")


class VisualizationError(UnderactuatedError, ValueError):
    """The inputs of a view are inconsistent (log and robot do not match, malformed path points, no URDF)."""


class ViewerServerError(UnderactuatedError, RuntimeError):
    """The local meshcat server could not be started or does not answer."""


class TipError(UnderactuatedError, ValueError):
    """No end-effector frame was chosen and none follows from the URDF (its movable joints branch into a tree)."""


class SizeError(UnderactuatedError, ValueError):
    """A size or a size limit is not valid (see :mod:`underactuated_os.sizes`)."""


class ResourceLimitError(SizeError):
    """A size (duration, fps, runs, links, grid points) would need more memory or time than its limit allows.

    Raised before the work starts. Attributes: ``field`` and ``value`` (what was asked), ``memory_bytes`` and
    ``seconds`` (the estimate), ``limit`` (what it exceeds, e.g. ``"max_memory_gb = 2"``) and ``override`` (how to
    lift the limit).
    """

    def __init__(self, field: str, value, *, memory_bytes: float, seconds: float, limit: str, override: str,
                 detail: str = ""):
        self.field = field
        self.value = value
        self.memory_bytes = float(memory_bytes)
        self.seconds = float(seconds)
        self.limit = limit
        self.override = override
        more = f" ({detail})" if detail else ""
        super().__init__(
            f"{field} = {value!r} is too large: it needs about {_gigabytes(memory_bytes)} of memory and "
            f"{_duration(seconds)}{more}, past the limit {limit}. Ask for less, or lift the limit: {override}."
        )


def _gigabytes(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.3g} GB" if n_bytes >= 1e7 else f"{n_bytes / 1e6:.3g} MB"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 2 * 3600:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


class ResourcePathError(UnderactuatedError, ValueError):
    """A resource (mesh) path in a URDF points outside the folders it may be read from.

    Attributes: ``path`` (as written in the URDF), ``resolved`` (where it leads, or None), ``urdf`` (the file) and
    ``roots`` (the allowed folders).
    """

    def __init__(self, path: str, urdf: str, roots, rule: str, resolved: str | None = None):
        self.path = path
        self.urdf = str(urdf)
        self.roots = [str(r) for r in roots]
        self.resolved = resolved
        self.rule = rule
        where = f" (it resolves to {resolved})" if resolved else ""
        super().__init__(
            f"URDF {self.urdf!r} names the resource {path!r}{where}: {rule}. Resources are read only from the "
            f"URDF's folder and the declared package roots ({', '.join(self.roots) or 'none'}); move the file "
            "there and name it by a relative path or package://, or declare its package folder in "
            "robot.package_dirs."
        )


class NoRegularChoice(UnderactuatedError, ValueError):
    """No active-component set the advisor offers keeps a move regular and settles, for these passive joints.

    Raised by :func:`~underactuated_os.studies.tip_move.simulate_tip_move` (``uos simulate`` without ``--active``
    and ``--q0``, singularity policy ``raise``) when the run of each of the advisor's best choices, predicted on the
    model, meets a singularity, diverges, or stays regular but does not end within the tolerance of its target.

    Attributes:
        robot: the arm's name.
        passive: its passive joints.
        tried: the choices tried, best-ranked first: (active components, kind, why its predicted run was refused),
            kind one of ``"dynamic"``, ``"kinematic"`` (a singularity met), ``"diverged"``, ``"unsettled"``
            (regular, but not within the tolerance at the end).
        closest: the smallest final distance from the target among the predicted runs that stayed regular [m or
            rad] (None when none did).
        tolerance: the distance a run must end within [m or rad]; duration_s: the run's duration [s].
    """

    _KINDS = {"dynamic": "meet a dynamic singularity", "kinematic": "a kinematic singularity", "diverged": "diverge",
              "unsettled": "stay regular but do not settle"}

    def __init__(self, robot: str, passive: Iterable[str], tried: Iterable[tuple[Iterable[str], str, str]], *,
                 closest: float | None = None, tolerance: float = 1e-4, duration_s: float | None = None):
        self.robot = robot
        self.passive = tuple(passive)
        self.tried = tuple((tuple(c), str(kind), str(why)) for c, kind, why in tried)
        self.closest = None if closest is None else float(closest)
        self.tolerance = float(tolerance)
        self.duration_s = duration_s
        within = f" in {duration_s:g} s" if duration_s is not None else ""
        counts = self.counts()
        why = ", ".join(f"{counts[k]} {what}" for k, what in self._KINDS.items() if counts.get(k))
        closest = "" if closest is None else f"; the closest regular one ends {closest:.2e} from its target"
        shown = "; ".join(f"[{', '.join(c)}] {why_}" for c, _, why_ in self.tried[:3])
        more = f" (and {len(self.tried) - 3} more)" if len(self.tried) > 3 else ""
        super().__init__(
            f"No regular choice for {robot} with passive joints {list(self.passive)}: none of the advisor's "
            f"{len(self.tried)} best active-component sets, each at its best posture, has a predicted run on the "
            f"model that stays regular and ends within {self.tolerance:g} of its target{within} ({why}{closest}). "
            f"Best-ranked: {shown}{more}. Choose other passive joints, a longer --duration or a smaller --step, "
            "give --active and --q0 yourself (see `uos advise`), or a singularity policy other than 'raise'."
        )

    def counts(self) -> dict[str, int]:
        """How many tried choices were refused, per kind (``dynamic``, ``kinematic``, ``diverged``, ``unsettled``)."""
        out: dict[str, int] = {}
        for _, kind, _ in self.tried:
            out[kind] = out.get(kind, 0) + 1
        return out


class VirtualArmError(UnderactuatedError, RuntimeError):
    """The virtual arm (``uos virtual-arm``) did not start, did not answer, or serves another robot."""
