"""Figures of logs (matplotlib, headless, written atomically), each answering one question at a glance.

- :mod:`.style`: colours (active blue, passive orange, reference black dotted, nominal grey dashed), units from the
  component names (mm, rad, N m), brake shading, policy events on time axes, the plane of motion;
- :mod:`.time_series`: time responses (Fig. 6-7, ``uos simulate``), the point-to-point modes;
- :mod:`.arm`: stick drawings of the arm from the log's q (Fig. 8);
- :mod:`.path_figures`: path tracking with the arm along the motion (Fig. 10-12), the minimum initial speed;
- :mod:`.maps`: the dynamic-singular curves (Fig. 9).

Each ``*_figure`` function returns the matplotlib Figure; each ``plot_*`` writes it to a PNG and returns the path.
"""

from .arm import arm_points, plot_stick_diagram, stick_figure, tip_positions
from .maps import plot_singularity_curves, singularity_curves_figure
from .path_figures import SpeedRun, minimum_speed_figure, path_figure, plot_minimum_speed, plot_path_run
from .style import choose_plane, event_marks, unit_of
from .time_series import modes_figure, plot_modes, plot_response, response_figure

__all__ = [
    "SpeedRun",
    "arm_points",
    "choose_plane",
    "event_marks",
    "minimum_speed_figure",
    "modes_figure",
    "path_figure",
    "plot_minimum_speed",
    "plot_modes",
    "plot_path_run",
    "plot_response",
    "plot_singularity_curves",
    "plot_stick_diagram",
    "response_figure",
    "singularity_curves_figure",
    "stick_figure",
    "tip_positions",
    "unit_of",
]
