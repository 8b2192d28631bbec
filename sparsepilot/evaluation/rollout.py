"""One evaluation episode, recorded step by step (what the metrics and the MCAP logs read)."""

from __future__ import annotations

import numpy as np

from ..methods import Method
from ..records import EpisodeRecord, StepRecord

__all__ = ["run_episode"]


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
