"""The paper's experimental setup (Sec. V) in one place, and the playback writer the experiment modules share.

Every study that reproduces or perturbs the paper's runs (the experiments, the path tracking, the robustness
campaign, the benchmarks) takes its numbers from here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...model import Robot
from ...simulation import SimulationLog

__all__ = ["CONTROL_DT_S", "ELBOW_GUESS", "LAUNCH_S", "PATH_SPEED_M_S", "PAYLOAD_KG", "POLE_RAD_S", "START_XY_M",
           "write_html"]

POLE_RAD_S = 10.0
"""Triple pole of the active components' error dynamics [rad/s] (not given in the paper)."""
CONTROL_DT_S = 0.002
"""Sampling interval, as in the paper [s]."""
START_XY_M = (0.4, 0.0)
"""Initial tip position of Fig. 6 and start of the paths of Fig. 10-11 [m]."""
ELBOW_GUESS = np.array([-0.84, 1.68])
"""Initial guess that picks the elbow branch (theta2 > 0) of the inverse kinematics [rad]."""
PAYLOAD_KG = 0.5
"""The unmodeled tip weight of Sec. V-D [kg]."""
LAUNCH_S = 0.3
"""Braked acceleration phase before release (Fig. 8, Fig. 10-12) [s]."""
PATH_SPEED_M_S = 0.7
"""Initial speed along the path, as in the paper (y0' = 0.7 m/s) [m/s]."""


def write_html(robot: Robot, log: SimulationLog, path: Path, **kwargs) -> str | None:
    """The run's self-contained 3-D playback (meshcat) beside its plot; None when meshcat is not installed."""
    try:
        from ...viz import record_experiment_html
    except ImportError:  # pragma: no cover - meshcat is a dependency
        return None
    record_experiment_html(robot, log, path, **kwargs)
    return path.name
