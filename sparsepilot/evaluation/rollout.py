"""One evaluation episode, recorded step by step (what the metrics and the MCAP logs read)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..methods import Method

__all__ = ["StepRecord", "EpisodeRecord", "run_episode"]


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
    belief: np.ndarray  # [N_g, N_g, 3] the belief the action saw (after this probe)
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

    The probe that ``reset`` (or the previous ``step``) made belongs to the decision that
    follows it, as in Algorithm 1.

    The policy's own randomness (Random, k-means seeding) comes from a generator seeded by
    ``seed`` too, separate from the environment's, so that every method meets the same users
    and start for the same seed.
    """
    observation, info = env.reset(seed=seed)
    state = env.hidden_state
    initial = (env.network_view().uavs, state.best_rss_dbm.copy(), state.serving.copy(),
               state.coverage)
    policy.reset(np.random.default_rng([seed, 1]), env.network_view())
    steps, done, probe = [], False, info
    while not done:
        belief = env.belief_map
        action = np.asarray(policy.act(observation, env.network_view()), np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        state = env.hidden_state
        steps.append(StepRecord(
            len(steps) + 1, action, env.network_view().uavs, tuple(probe["probed_cells"]),
            tuple(probe["probed_users"]), tuple(probe["reported_rss_dbm"]),
            int(probe["distinct_cells"]), belief, state.best_rss_dbm.copy(),
            state.serving.copy(), state.coverage, float(reward),
            {k: float(v) for k, v in info["reward_terms"].items()}, int(info["invalid"])))
        probe = info
    return EpisodeRecord(method.name, seed, env.users, *initial, len(state.loads),
                         int(info["measurements"]), tuple(steps))
