"""Sparse probing and the coverage belief map (the paper's Sec. III-B and III-C): pure numpy.

Nothing here knows of radio maps or Gymnasium: the environment hands in which cell each
user is in and what the probed users report, and gets back which cells to probe, the
per-cell statistics and the belief map.
"""

from .belief import BeliefMap
from .cells import cell_of, occupied_cells
from .measure import CellReport, probe_users, report_cells
from .strategies import (
    STRATEGIES,
    EpsilonGreedyProbing,
    ProbingState,
    RandomProbing,
    UCBProbing,
    strategy_for,
    ucb_scores,
)

__all__ = [
    "BeliefMap",
    "cell_of",
    "occupied_cells",
    "CellReport",
    "probe_users",
    "report_cells",
    "STRATEGIES",
    "EpsilonGreedyProbing",
    "ProbingState",
    "RandomProbing",
    "UCBProbing",
    "strategy_for",
    "ucb_scores",
]
