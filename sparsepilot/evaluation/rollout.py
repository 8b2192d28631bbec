"""One evaluation episode, recorded step by step (what the metrics and the MCAP logs read)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .methods import Method

__all__ = ["StepRecord", "EpisodeRecord", "run_episode"]


@dataclass(frozen=True)
class StepRecord:
    """What happened at step ``t`` (1..T), after the move. Positions local ENU [m]."""

    t: int
    action: np.ndarray  # [3M] in [-1, 1]
    uavs: np.ndarray  # [M, 3] [m]
    probed_cells: tuple[int, ...]  # probing-grid cells, row-major
    probed_users: tuple[int, ...]  # user indices that reported
    reported_rss_dbm: tuple[float, ...]  # what they reported (noise, delay included) [dBm]
    belief: np.ndarray  # [N_g, N_g, 3] after this step's reports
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


def run_episode(env, method: Method, policy, seed: int) -> EpisodeRecord:
    """Run ``policy`` for one episode of ``env`` from ``reset(seed=seed)``.

    The policy's own randomness (Random, k-means seeding) comes from a generator seeded by
    ``seed`` too, separate from the environment's, so that every method meets the same users
    and start for the same seed.
    """
    observation, info = env.reset(seed=seed)
    state = env.hidden_state
    initial = (env.network_view().uavs, state.best_rss_dbm.copy(), state.serving.copy(),
               state.coverage)
    policy.reset(np.random.default_rng([seed, 1]), env.network_view())
    steps, done = [], False
    while not done:
        action = np.asarray(policy.act(observation, env.network_view()), np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        state = env.hidden_state
        steps.append(StepRecord(
            len(steps) + 1, action, env.network_view().uavs, tuple(info["probed_cells"]),
            tuple(info["probed_users"]), tuple(info["reported_rss_dbm"]), env.belief_map,
            state.best_rss_dbm.copy(), state.serving.copy(), state.coverage, float(reward),
            {k: float(v) for k, v in info["reward_terms"].items()}, int(info["invalid"])))
    return EpisodeRecord(method.name, seed, env.users, *initial, len(state.loads),
                         int(info["measurements"]), tuple(steps))
