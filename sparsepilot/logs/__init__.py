"""MCAP episode logs: one file per evaluation run, readable in Foxglove and replayable.

:class:`EpisodeLogWriter` records episodes (:mod:`sparsepilot.records`) with Foxglove views
of the scene, the network and the belief map; :func:`read_log` rebuilds the records
(:mod:`sparsepilot.evaluation.replay` recomputes the metrics from them);
:func:`layout_path` is the Foxglove layout that opens the views.
"""

from .layout import layout_path
from .reader import EpisodeLog, log_channels, read_log
from .writer import EpisodeLogWriter

__all__ = ["EpisodeLogWriter", "EpisodeLog", "read_log", "log_channels", "layout_path"]
