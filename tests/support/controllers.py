"""The paper's arm at its start pose: the tip position the experiments start from and the controller they use."""

from __future__ import annotations

import underactuated_os as uos

START = (0.4, 0.0)
"""The tip position [m] of the paper's experiments at t = 0 (the arm's pose there is the ``q_start`` fixture)."""


def cartesian_controller(robot, active, omega=10.0, **kw):
    """An operational-space controller of the tip's (x, y) with ``active`` components, triple pole at ``omega``
    [rad/s]; ``kw`` goes to :class:`OperationalSpaceController`.
    """
    return uos.OperationalSpaceController(robot, uos.Cartesian(robot), active, uos.PIDGains.triple_pole(omega), **kw)
