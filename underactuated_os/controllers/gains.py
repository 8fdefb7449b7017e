"""PID gains of the active components, eq. (9)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .law import pid_acceleration


@dataclass(frozen=True)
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

    @classmethod
    def triple_pole(cls, omega: float) -> PIDGains:
        r"""Gains that put the error dynamics' three poles at :math:`s = -\omega` (the paper's "triple root").

        :math:`(s + \omega)^3 = s^3 + 3\omega s^2 + 3\omega^2 s + \omega^3`, so :math:`K_v = 3\omega`,
        :math:`K_p = 3\omega^2`, :math:`K_i = \omega^3`.

        Args:
            omega: the pole's magnitude [rad/s], > 0.
        """
        omega = float(omega)
        if not np.isfinite(omega) or omega <= 0:
            raise ValueError(f"omega must be a positive pole magnitude [rad/s], got {omega}")
        return cls(kp=3 * omega**2, kv=3 * omega, ki=omega**3)

    @classmethod
    def double_pole(cls, omega: float) -> PIDGains:
        r"""PD gains (no integral) with a double pole at :math:`s = -\omega`.

        :math:`K_v = 2\omega`, :math:`K_p = \omega^2`.
        """
        omega = float(omega)
        if not np.isfinite(omega) or omega <= 0:
            raise ValueError(f"omega must be a positive pole magnitude [rad/s], got {omega}")
        return cls(kp=omega**2, kv=2 * omega, ki=0.0)

    def arrays(self, r: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gains as three arrays of shape (r,); raises ``ValueError`` on a wrong shape or a negative gain."""
        out = []
        for name in ("kp", "kv", "ki"):
            g = np.asarray(getattr(self, name), dtype=float)
            try:
                g = np.broadcast_to(g, (r,)).copy()
            except ValueError:
                raise ValueError(f"gain {name} must be a number or have shape ({r},), got shape {g.shape}") from None
            if not np.all(np.isfinite(g)) or np.any(g < 0):
                raise ValueError(f"gain {name} must be finite and >= 0, got {g}")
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
