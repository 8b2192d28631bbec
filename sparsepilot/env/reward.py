"""The paper's reward (Sec. III-D), term by term.

``R_t = w_c dC + w_p dp + w_mu dr + w_C C + w_P (p - r_tar) - w_L L - w_M M - w_I I``
with C the coverage ratio, p the k-th percentile and r the mean of the best RSS [dBm],
differences against the previous step, L the load variance over serving transmitters
(loads counted in users, or as shares of the users: ``reward.load_unit``),
M the movement cost and I the number of invalid placements.
"""

from __future__ import annotations

import numpy as np

from ..config import CoverageParams, EpisodeParams, RewardParams
from .network import NetworkState

__all__ = ["movement_cost", "reward_terms"]


def movement_cost(displacement: np.ndarray, episode: EpisodeParams) -> float:
    """M_t (ours): mean over UAVs of the displacement's norm, each axis divided by its
    limit, over sqrt(3), so that 0 is standing still and 1 every UAV at every limit."""
    limits = np.array([episode.max_dxy_m, episode.max_dxy_m, episode.max_dz_m])
    scaled = np.asarray(displacement, float) / limits  # [M, 3]
    return float(np.mean(np.linalg.norm(scaled, axis=1)) / np.sqrt(3))


def _load_variance(state: NetworkState, unit: str) -> float:
    """L_t: [users^2] for loads counted in users, [1] for loads as shares of the users."""
    if unit == "share":
        return state.load_variance / max(len(state.best_rss_dbm), 1) ** 2
    return state.load_variance


def reward_terms(
    previous: NetworkState,
    current: NetworkState,
    movement: float,
    invalid: int,
    weights: RewardParams,
    coverage: CoverageParams,
) -> dict[str, float]:
    """Every weighted term (positive for the rewards, negative for the costs) and the total."""
    w = weights
    terms = {
        "coverage_gain": w.w_coverage_gain * (current.coverage - previous.coverage),
        "percentile_gain": w.w_percentile_gain * (current.percentile_dbm - previous.percentile_dbm),
        "mean_gain": w.w_mean_gain * (current.mean_rss_dbm - previous.mean_rss_dbm),
        "coverage": w.w_coverage * current.coverage,
        "percentile": w.w_percentile * (current.percentile_dbm - coverage.target_rss_dbm),
        "load": -w.w_load * _load_variance(current, w.load_unit),
        "movement": -w.w_movement * movement,
        "invalid": -w.w_invalid * invalid,
    }
    terms["total"] = float(sum(terms.values()))
    return terms
