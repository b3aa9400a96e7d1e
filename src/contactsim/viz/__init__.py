"""Viewing results: Rerun logging and blueprints, matplotlib figures (imported lazily).

Nothing here imports rerun or matplotlib at import time.
"""

from ._blueprint import default_blueprint
from ._plots import campbell_figure, campbell_png, plot_campbell, plot_green
from ._rerun import LogStats, campbell_data, frame_indices, log_result, pick_nodes
from ._viewer import check_rrd_file, display_available, no_display_message, viewer_command

__all__ = [
    "LogStats",
    "campbell_data",
    "campbell_figure",
    "campbell_png",
    "check_rrd_file",
    "default_blueprint",
    "display_available",
    "frame_indices",
    "log_result",
    "no_display_message",
    "pick_nodes",
    "plot_campbell",
    "plot_green",
    "viewer_command",
]
