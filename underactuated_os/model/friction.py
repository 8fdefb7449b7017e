r"""Dry (Coulomb and static) friction per joint: the model the simulator makes stick and slip, and the smooth
form a controller's model uses.

Per joint i (all levels >= 0, in [N m] for revolute joints, [N] for prismatic ones):

- ``coulomb_N_m[i]``: the sliding (kinetic) friction level :math:`F_c`;
- ``static_N_m[i]``: the breakaway level :math:`F_s \ge F_c`: a joint at rest stays at rest while the torque it
  feels (everything but its friction) is at most :math:`F_s`;
- ``stribeck_rad_s[i]``: the Stribeck velocity :math:`v_s` (0: none). The sliding level is

  .. math:: F(v) = F_c + (F_s - F_c)\, e^{-(v / v_s)^2}

  (with :math:`v_s = 0`, :math:`F(v) = F_c` whenever the joint moves: a level that drops from :math:`F_s` to
  :math:`F_c` at breakaway);
- ``smoothing_rad_s[i]``: the velocity :math:`v_\epsilon > 0` of the controller's smooth model
  :math:`\tau_f(v) = F(v) \tanh(v / v_\epsilon)` (:meth:`DryFriction.torque`), a function of the measured velocity
  that :meth:`~underactuated_os.model.Robot.terms` adds to ``b`` when asked (``dry_friction=True``).

The simulator (:mod:`underactuated_os.simulation.stick_slip`) does not smooth: it sticks a joint exactly (zero
velocity) and applies :math:`-\operatorname{sign}(v) F(v)` while it slides (:meth:`DryFriction.sliding_level`).

A :class:`~underactuated_os.model.Robot` carries one in ``robot.dry_friction`` (None when every level is zero);
:func:`~underactuated_os.model.load_robot` reads it from the URDF's ``<dynamics friction="...">`` (the Coulomb
level), the sidecar's ``[friction]``, ``[static_friction]``, ``[stribeck_velocity]`` and ``[friction_smoothing]``
tables, and its ``friction=``, ``static_friction=`` and ``stribeck_velocity=`` arguments.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..checks import check_vector
from ..exceptions import InvalidArgument

__all__ = ["DEFAULT_SMOOTHING_RAD_S", "DryFriction"]

DEFAULT_SMOOTHING_RAD_S = 0.01
r"""The smooth model's default :math:`v_\epsilon` [rad/s or m/s]: 95 % of the level is reached at 0.018 rad/s."""


@dataclass(frozen=True, eq=False)
class DryFriction:
    r"""Per-joint dry friction (see the module doc); arrays of shape (nv,) in the model's joint order.

    Build it with :meth:`from_levels` (numbers or arrays, checked); the constructor checks too.

    Attributes:
        coulomb_N_m: sliding level :math:`F_c` [N m or N].
        static_N_m: breakaway level :math:`F_s \ge F_c` [N m or N].
        stribeck_rad_s: Stribeck velocity :math:`v_s` [rad/s or m/s]; 0 where none.
        smoothing_rad_s: the smooth model's :math:`v_\epsilon > 0` [rad/s or m/s].
    """

    coulomb_N_m: np.ndarray
    static_N_m: np.ndarray
    stribeck_rad_s: np.ndarray
    smoothing_rad_s: np.ndarray

    def __post_init__(self):
        fix = "Dry friction levels are finite and >= 0, with static >= Coulomb per joint."
        fc = check_vector("coulomb_N_m", self.coulomb_N_m, low=0.0, unit="N m", fix=fix)
        n = fc.shape
        fs = check_vector("static_N_m", self.static_N_m, n, low=0.0, unit="N m", fix=fix)
        vs = check_vector("stribeck_rad_s", self.stribeck_rad_s, n, low=0.0, unit="rad/s",
                          fix="Pass a Stribeck velocity > 0, or 0 for none.")
        ve = check_vector("smoothing_rad_s", self.smoothing_rad_s, n, low=0.0, low_open=True, unit="rad/s",
                          fix=f"Pass a smoothing velocity > 0 (default {DEFAULT_SMOOTHING_RAD_S} rad/s).")
        bad = np.flatnonzero(fs < fc)
        if bad.size:
            i = int(bad[0])
            raise InvalidArgument(f"static_N_m[{i}]", float(fs[i]), f"the breakaway level must be >= the Coulomb "
                                  f"level {fc[i]:.6g} N m of that joint", "Raise the static friction to at least "
                                  "the Coulomb friction (or lower the Coulomb friction).")
        for name, a in (("coulomb_N_m", fc), ("static_N_m", fs), ("stribeck_rad_s", vs), ("smoothing_rad_s", ve)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_levels(cls, nv: int, coulomb=0.0, static=None, stribeck=0.0,
                    smoothing=DEFAULT_SMOOTHING_RAD_S) -> DryFriction:
        """Levels as numbers (every joint) or arrays of shape (nv,); ``static`` defaults to ``coulomb``."""
        fc = check_vector("coulomb", coulomb, (nv,), low=0.0, broadcast=True, unit="N m",
                          fix="Pass one Coulomb friction >= 0 per joint, or one number.")
        fs = fc.copy() if static is None else check_vector(
            "static", static, (nv,), low=0.0, broadcast=True, unit="N m",
            fix="Pass one static friction >= the Coulomb friction per joint, or one number.")
        return cls(fc, fs,
                   check_vector("stribeck", stribeck, (nv,), low=0.0, broadcast=True, unit="rad/s"),
                   check_vector("smoothing", smoothing, (nv,), low=0.0, low_open=True, broadcast=True,
                                unit="rad/s"))

    @property
    def nv(self) -> int:
        """Number of joints it is given for."""
        return int(self.coulomb_N_m.shape[0])

    @property
    def joints(self) -> np.ndarray:
        """Indices into v of the joints with any dry friction (a static level > 0), int array."""
        return np.flatnonzero(self.static_N_m > 0)

    def is_zero(self) -> bool:
        """Whether no joint has dry friction."""
        return not bool(np.any(self.static_N_m > 0))

    def with_levels(self, **levels) -> DryFriction:
        """A copy with some of ``coulomb_N_m``, ``static_N_m``, ``stribeck_rad_s``, ``smoothing_rad_s`` replaced
        (the robustness campaign's perturbed friction).
        """
        unknown = sorted(set(levels) - {"coulomb_N_m", "static_N_m", "stribeck_rad_s", "smoothing_rad_s"})
        if unknown:
            raise InvalidArgument(unknown[0], levels[unknown[0]], "it is not a dry-friction field",
                                  "Pass coulomb_N_m, static_N_m, stribeck_rad_s or smoothing_rad_s.")
        fields = {k: getattr(self, k) for k in ("coulomb_N_m", "static_N_m", "stribeck_rad_s", "smoothing_rad_s")}
        fields.update({k: np.broadcast_to(np.asarray(v, dtype=float), (self.nv,)).copy() for k, v in levels.items()})
        return DryFriction(**fields)

    def take(self, idx: Sequence[int]) -> DryFriction:
        """The friction of the joints ``idx`` (in that order)."""
        idx = np.asarray(idx, dtype=int)
        return DryFriction(self.coulomb_N_m[idx], self.static_N_m[idx], self.stribeck_rad_s[idx],
                           self.smoothing_rad_s[idx])

    # ------------------------------------------------------------------ torques
    def sliding_level(self, v: np.ndarray) -> np.ndarray:
        r"""The sliding level :math:`F(v) = F_c + (F_s - F_c) e^{-(v/v_s)^2}` [N m], shape (nv,) (:math:`F_c`
        where :math:`v_s = 0`); a smooth function of v, even.
        """
        v = np.asarray(v, dtype=float)
        fc, fs, vs = self.coulomb_N_m, self.static_N_m, self.stribeck_rad_s
        with np.errstate(divide="ignore", invalid="ignore"):
            decay = np.where(vs > 0, np.exp(-np.square(v / np.where(vs > 0, vs, 1.0))), 0.0)
        return fc + (fs - fc) * decay

    def torque(self, v: np.ndarray) -> np.ndarray:
        r"""The smooth model's friction torque :math:`F(v)\tanh(v / v_\epsilon)` [N m], shape (nv,): the torque the
        joints' friction takes from the motion (it enters ``b`` like the viscous term: ``M a + b = u``).
        """
        v = np.asarray(v, dtype=float)
        return self.sliding_level(v) * np.tanh(v / self.smoothing_rad_s)

    # ------------------------------------------------------------------ identity and reports
    def tobytes(self) -> bytes:
        """Every level as bytes (for a robot's fingerprint)."""
        return b"".join(np.ascontiguousarray(a, dtype=float).tobytes() for a in
                        (self.coulomb_N_m, self.static_N_m, self.stribeck_rad_s, self.smoothing_rad_s))

    def __eq__(self, other) -> bool:
        return isinstance(other, DryFriction) and self.tobytes() == other.tobytes()

    def __hash__(self) -> int:
        return hash(self.tobytes())

    def summary_lines(self, joint_names: Sequence[str]) -> list[str]:
        """Lines for :meth:`Robot.summary`: one per joint with dry friction."""
        lines = [f"  dry friction: {'joint':<24}{'Coulomb':>10}{'static':>10}{'Stribeck':>10}{'smoothing':>11}"]
        for i in self.joints:
            lines.append(f"  {'':<14}{joint_names[i]:<24}{self.coulomb_N_m[i]:>10.4g}{self.static_N_m[i]:>10.4g}"
                         f"{self.stribeck_rad_s[i]:>10.4g}{self.smoothing_rad_s[i]:>11.4g}")
        lines.append("  units: Coulomb and static [N m] ([N] on a prismatic joint), Stribeck and smoothing velocities "
                     "[rad/s] ([m/s]) (0: no Stribeck)")
        return lines

    def __repr__(self) -> str:
        return (f"DryFriction(coulomb_N_m={self.coulomb_N_m.tolist()}, static_N_m={self.static_N_m.tolist()}, "
                f"stribeck_rad_s={self.stribeck_rad_s.tolist()}, smoothing_rad_s={self.smoothing_rad_s.tolist()})")
