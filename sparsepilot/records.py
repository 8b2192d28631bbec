"""Episode records: what happened at every decision of an evaluation episode.

The rollout (:mod:`sparsepilot.evaluation.rollout`) writes them, the metrics and the MCAP
logs read them; they hold values only and import nothing of the toolkit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StepRecord", "EpisodeRecord"]


@dataclass(frozen=True)
class StepRecord:
    """Decision ``t`` (1..T) in Algorithm 1's order: the probe of the deployment it found,
    the belief its observation held, its action, and the state after the move. Positions
    local ENU [m]."""

    t: int
    action: np.ndarray  # [3M] in [-1, 1]
    uavs: np.ndarray  # [M, 3] [m], after the move
    probed_cells: tuple[int, ...]  # probing-grid cells, row-major, probed before the action
    probed_users: tuple[int, ...]  # user indices that reported
    reported_rss_dbm: tuple[float, ...]  # what they reported (noise, delay included) [dBm]
    distinct_cells: int  # cells probed at least once in the episode, this probe included
    belief: np.ndarray  # [N_g, N_g, 3] the belief after this probe (what a belief observation
    #                     shows the action; a blind one shows the prior instead)
    best_rss_dbm: np.ndarray  # [N_u] hidden best RSS [dBm]
    serving: np.ndarray  # [N_u] index of the serving transmitter (UAVs, then BSs)
    coverage: float
    reward: float
    reward_terms: dict[str, float]
    invalid: int


@dataclass(frozen=True)
class EpisodeRecord:
    """An episode of one method from one seed."""

    method: str
    seed: int
    users: np.ndarray  # [N_u, 2] [m]
    initial_uavs: np.ndarray  # [M, 3] [m]
    initial_best_rss_dbm: np.ndarray  # [N_u] [dBm]
    initial_serving: np.ndarray  # [N_u]
    initial_coverage: float
    n_transmitters: int  # M UAVs + the city's BSs
    probing_measurements: int  # users that reported over the episode
    steps: tuple[StepRecord, ...]
