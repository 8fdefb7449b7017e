"""What a reader sees: plots of logs and 3-D playback in meshcat (live or as a self-contained HTML file)."""

from .playback import (
    Actor,
    MeshcatServer,
    ViewerServerError,
    VisualizationError,
    default_camera,
    play,
    record_experiment_html,
    record_html,
    scene_commands,
    set_camera,
    start_viewer,
    stop_viewer,
    viewer_server,
)
from .plots import plot_modes, plot_path_run, plot_response, plot_singularity_curves, plot_stick_diagram

__all__ = [
    "Actor",
    "MeshcatServer",
    "ViewerServerError",
    "VisualizationError",
    "default_camera",
    "play",
    "plot_modes",
    "plot_path_run",
    "plot_response",
    "plot_singularity_curves",
    "plot_stick_diagram",
    "record_experiment_html",
    "record_html",
    "scene_commands",
    "set_camera",
    "start_viewer",
    "stop_viewer",
    "viewer_server",
]
