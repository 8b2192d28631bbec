"""MCAP episode logs: one file per evaluation run, readable in Foxglove and replayable.

:class:`EpisodeLogWriter` records episodes (:mod:`sparsepilot.evaluation.rollout`) with
Foxglove views of the scene, the network and the belief map; :func:`read_log` rebuilds the
records, and :func:`replay_metrics` / :func:`check_replay` recompute the metrics from them and
compare them with the eval table.
"""

from .reader import EpisodeLog, check_replay, log_channels, read_log, replay_metrics
from .writer import EpisodeLogWriter

__all__ = ["EpisodeLogWriter", "EpisodeLog", "read_log", "log_channels", "replay_metrics",
           "check_replay"]
