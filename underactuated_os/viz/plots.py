"""Plots of simulation logs: the names of :mod:`underactuated_os.viz.figures`, where the figures live (kept so
that ``from underactuated_os.viz.plots import plot_response`` goes on working).
"""

from .figures import (
                      SpeedRun,
                      minimum_speed_figure,
                      modes_figure,
                      path_figure,
                      plot_minimum_speed,
                      plot_modes,
                      plot_path_run,
                      plot_response,
                      plot_singularity_curves,
                      plot_stick_diagram,
                      response_figure,
                      singularity_curves_figure,
                      stick_figure,
)

__all__ = ["SpeedRun", "minimum_speed_figure", "modes_figure", "path_figure", "plot_minimum_speed", "plot_modes",
           "plot_path_run", "plot_response", "plot_singularity_curves", "plot_stick_diagram", "response_figure",
           "singularity_curves_figure", "stick_figure"]
