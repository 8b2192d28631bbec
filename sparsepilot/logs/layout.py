"""The Foxglove layout that opens an episode log's views (``docs/logs.md``).

``foxglove_layout.json`` is a layout as Foxglove's "Import from file..." reads it: a 3D panel
of the scene in the ``enu`` frame (buildings, users coloured by coverage, the UAVs, the belief
map over the ground and a 200 m grid over the paper's 2 km region), a top-down 3D panel of
the belief map (its outage channel, in [0, 1]), plots of ``/step.coverage`` (share of the
users) and of ``/step.reports`` and ``/step.distinct_cells`` against the log's synthetic time
(one step a second), and the current episode's metrics (``/episode.metrics``).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["LAYOUT_FILE", "layout_path"]

LAYOUT_FILE = "foxglove_layout.json"


def layout_path() -> Path:
    """The packaged Foxglove layout (JSON)."""
    return Path(__file__).with_name(LAYOUT_FILE)
