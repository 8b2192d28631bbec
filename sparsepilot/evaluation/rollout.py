"""One evaluation episode, recorded step by step (what the metrics and the MCAP logs read)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from ..agents.baselines import Policy, ReportReader
from ..env.sparsepilot_env import unwrap
from ..methods import Method
from ..records import EpisodeRecord, StepRecord

__all__ = ["run_episode"]


def run_episode(env: gym.Env, method: Method, policy: Policy, seed: int) -> EpisodeRecord:
    """Run ``policy`` for one episode of ``env`` from ``reset(seed=seed)``.

    Parameters
    ----------
    env
        ``SparsePilot-v0`` as :func:`gymnasium.make` gives it, under any further wrappers
        that leave its observations, rewards and ``info`` keys in place (the raw
        :class:`~sparsepilot.env.sparsepilot_env.SparsePilotEnv` too). The policy sees what
        ``reset`` and ``step`` return; the record's privileged state (the hidden network
        state, the belief map, the users and UAVs) is read from ``env.unwrapped``.
    method
        The method that ``policy`` runs (its name goes into the record).
    policy
        ``reset(rng, view)`` and ``act(observation, view)`` (:mod:`sparsepilot.agents`);
        one that reads reports (:class:`~sparsepilot.agents.baselines.ReportReader`) is
        given each probe's ``info`` before the decision it belongs to.
    seed
        The episode's seed.

    Notes
    -----
    The probe that ``reset`` (or the previous ``step``) made belongs to the decision that
    follows it, as in Algorithm 1. The policy's own randomness (Random, k-means seeding)
    comes from a generator seeded by ``seed`` too, separate from the environment's, so that
    every method meets the same users and start for the same seed.
    """
    core = unwrap(env)
    observation, info = env.reset(seed=seed)
    state = core.hidden_state
    initial = (
        core.network_view().uavs,
        state.best_rss_dbm.copy(),
        state.serving.copy(),
        state.coverage,
    )
    policy.reset(np.random.default_rng([seed, 1]), core.network_view())
    steps: list[StepRecord] = []
    done, probe = False, info
    while not done:
        belief = core.belief_map
        if isinstance(policy, ReportReader):
            policy.observe(probe)
        action = np.asarray(policy.act(observation, core.network_view()), np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        state = core.hidden_state
        steps.append(
            StepRecord(
                len(steps) + 1,
                action,
                core.network_view().uavs,
                tuple(probe["probed_cells"]),
                tuple(probe["probed_users"]),
                tuple(probe["reported_rss_dbm"]),
                int(probe["distinct_cells"]),
                belief,
                state.best_rss_dbm.copy(),
                state.serving.copy(),
                state.coverage,
                float(reward),
                {k: float(v) for k, v in info["reward_terms"].items()},
                int(info["invalid"]),
            )
        )
        probe = info
    return EpisodeRecord(
        method.name,
        seed,
        core.users,
        *initial,
        len(state.loads),
        int(info["measurements"]),
        tuple(steps),
    )
