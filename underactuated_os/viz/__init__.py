"""What a reader sees: plots of logs and 3-D playback in meshcat (live or as a self-contained HTML file).

- :mod:`.scene`: what a meshcat scene of a run holds (actors, colours, each robot's content), :mod:`.camera`: how
  it is framed;
- :mod:`.playback`: live playback in a meshcat window; :mod:`.html`: the self-contained HTML export; :mod:`.page`:
  what both pages add to meshcat's (the controls open, a time readout, how to replay);
- :mod:`.server`: the local-only meshcat server in a child process;
- :mod:`.figures`: matplotlib figures of logs (time responses, path figures with the arm, the minimum speed,
  singularity maps); :mod:`.plots` keeps their old import path.

Meshcat is imported lazily: ``import underactuated_os.viz`` works without it.
"""

from ..exceptions import ViewerServerError, VisualizationError
from .camera import default_camera, run_camera, scene_camera, set_camera
from .figures import SpeedRun, minimum_speed_figure, path_figure, plot_minimum_speed, response_figure
from .html import record_experiment_html, record_html, scene_commands
from .playback import play
from .plots import plot_modes, plot_path_run, plot_response, plot_singularity_curves, plot_stick_diagram
from .scene import Actor, robot_for_log
from .server import MeshcatServer, start_viewer, stop_viewer, viewer_server

__all__ = [
    "Actor",
    "MeshcatServer",
    "SpeedRun",
    "ViewerServerError",
    "VisualizationError",
    "default_camera",
    "minimum_speed_figure",
    "path_figure",
    "play",
    "plot_minimum_speed",
    "plot_modes",
    "plot_path_run",
    "plot_response",
    "plot_singularity_curves",
    "plot_stick_diagram",
    "record_experiment_html",
    "record_html",
    "response_figure",
    "robot_for_log",
    "run_camera",
    "scene_camera",
    "scene_commands",
    "set_camera",
    "start_viewer",
    "stop_viewer",
    "viewer_server",
]
