"""PID gains of the active components, eq. (9)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import check_number
from ..exceptions import InvalidArgument
from .law import pid_acceleration


@dataclass(frozen=True, eq=False)
class PIDGains:
    r"""Diagonal PID gains of eq. (9): :math:`\ddot x_c = \ddot x_d + K_v \dot e + K_p e + K_i \int e\,dt`.

    Each gain is a number (the same for every active component) or an array of shape (r,).
    Zero gains give pure feedforward.

    Attributes:
        kp: proportional gain [1/s^2].
        kv: derivative (velocity) gain [1/s].
        ki: integral gain [1/s^3].
    """

    kp: float | np.ndarray = 0.0
    kv: float | np.ndarray = 0.0
    ki: float | np.ndarray = 0.0

    def __post_init__(self):
        for name in ("kp", "kv", "ki"):
            value = getattr(self, name)
            try:
                g = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                g = np.array(np.nan)
            if g.ndim > 1 or not np.all(np.isfinite(g)) or np.any(g < 0):
                raise InvalidArgument(f"PIDGains.{name}", value, "it must be a finite number >= 0 or a 1-D array "
                                      "of them (one per active component)",
                                      "Use PIDGains.triple_pole(omega) for a stable choice.")

    def key(self) -> tuple:
        """The gains as a hashable value: (shape, numbers) of kp, kv and ki."""
        return tuple((np.shape(g), tuple(np.asarray(g, dtype=float).ravel().tolist()))
                     for g in (self.kp, self.kv, self.ki))

    def __eq__(self, other) -> bool:
        """Equal gains: the same numbers, given as the same shapes (arrays compared element by element)."""
        if not isinstance(other, PIDGains):
            return NotImplemented
        return self.key() == other.key()

    def __hash__(self) -> int:
        return hash(self.key())

    @classmethod
    def triple_pole(cls, omega: float) -> PIDGains:
        r"""Gains that put the error dynamics' three poles at :math:`s = -\omega` (the paper's "triple root").

        :math:`(s + \omega)^3 = s^3 + 3\omega s^2 + 3\omega^2 s + \omega^3`, so :math:`K_v = 3\omega`,
        :math:`K_p = 3\omega^2`, :math:`K_i = \omega^3`.

        Args:
            omega: the pole's magnitude [rad/s], > 0.
        """
        omega = check_number("omega", omega, low=0.0, low_open=True, high=1e6, unit="rad/s",
                             fix="Pass a positive pole magnitude, e.g. 10.")
        return cls(kp=3 * omega**2, kv=3 * omega, ki=omega**3)

    @classmethod
    def double_pole(cls, omega: float) -> PIDGains:
        r"""PD gains (no integral) with a double pole at :math:`s = -\omega`.

        :math:`K_v = 2\omega`, :math:`K_p = \omega^2`.
        """
        omega = check_number("omega", omega, low=0.0, low_open=True, high=1e6, unit="rad/s",
                             fix="Pass a positive pole magnitude, e.g. 40.")
        return cls(kp=omega**2, kv=2 * omega, ki=0.0)

    def arrays(self, r: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gains as three arrays of shape (r,); :class:`InvalidArgument` on a wrong shape or a negative gain."""
        out = []
        for name in ("kp", "kv", "ki"):
            g = np.asarray(getattr(self, name), dtype=float)
            try:
                g = np.broadcast_to(g, (r,)).copy()
            except ValueError:
                raise InvalidArgument(f"PIDGains.{name}", g, f"it must be a number or have shape ({r},) (one per "
                                      "active component)") from None
            if not np.all(np.isfinite(g)) or np.any(g < 0):
                raise InvalidArgument(f"PIDGains.{name}", g, "every gain must be finite and >= 0")
            out.append(g)
        return out[0], out[1], out[2]


class PID:
    r"""Eq. (9) for r active components: the gains as arrays and the integrated error, the loop's only state.

    The controller that owns it advances the integral only for commands it issues; the fast paths and the
    compiled law read the gains and update :attr:`integral` in place through this object.

    Attributes:
        gains: the :class:`PIDGains` it was built from.
        kp, kv, ki: the gains per component, read-only arrays of shape (r,).
        integral: :math:`\int (x_d - x)\,dt` of each component [m s or rad s], shape (r,).
    """

    def __init__(self, gains: PIDGains, r: int):
        self.gains = gains
        self.kp, self.kv, self.ki = gains.arrays(r)
        for g in (self.kp, self.kv, self.ki):
            g.setflags(write=False)
        self.integral = np.zeros(r)

    def reset(self) -> None:
        """Clear the integral."""
        self.integral[:] = 0.0

    def acceleration(self, xdd_des: np.ndarray, e: np.ndarray, ed: np.ndarray, dt: float) -> np.ndarray:
        r"""Advance the integral by :math:`e\,\Delta t` and return :math:`\ddot x_c` of eq. (9), shape (r,)."""
        self.integral += e * dt
        return pid_acceleration(xdd_des, e, ed, self.integral, self.kp, self.kv, self.ki)
