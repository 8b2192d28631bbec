"""Short SAC runs learn an easy configuration: they beat Random on held-out seeds.

Easy: every user in one hotspot at the centre of the test town, the UAVs starting 400 m
away, so flying towards the centre is what pays. The load term is off here: with loads as
numbers of users, one hotspot shared by several UAVs makes a large load variance, and a
short SAC run can learn to pay for it with coverage (a higher return than Random's at a
fraction of its coverage), which is the reward's optimum, not a failure to learn.
A short run's outcome depends on its training seed (and, seed for seed, on the CPU: SAC is
deterministic on one machine, not across them), so the verdict is the mean over three
training seeds, not one run. Slow (a few minutes): marked ``slow``.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from sparsepilot.agents.sac import train_sac
from sparsepilot.env import ENV_ID
from sparsepilot.evaluation.methods import LearnedPolicy, policy_for
from sparsepilot.evaluation.rollout import run_episode
from sparsepilot.methods import METHODS

pytestmark = pytest.mark.slow


def _mean_return(env, method, policy, seeds) -> tuple[float, float]:
    records = [run_episode(env, method, policy, s) for s in seeds]
    return (
        float(np.mean([sum(st.reward for st in r.steps) for r in records])),
        float(np.mean([r.steps[-1].coverage for r in records])),
    )


def test_short_sac_training_beats_random_on_an_easy_configuration(town, small, tmp_path):
    easy = small.replace(
        "episode",
        n_hotspots=1,
        hotspot_extent_m=0.0,
        hotspot_share=1.0,
        hotspot_std_m=80.0,
        initial_depot_radius_m=400.0,
    )
    easy = easy.replace("reward", w_load=0.0)
    env = gymnasium.make(ENV_ID, scene=town, params=easy, cache_dir=str(tmp_path / "radiomaps"))
    seeds = range(10_000, 10_010)
    returns, coverages = [], []
    for train_seed in (0, 1, 2):
        model, curves = train_sac(env, easy.sac, steps=1500, seed=train_seed)
        sac_return, sac_coverage = _mean_return(
            env, METHODS["sparsepilot"], LearnedPolicy("sparsepilot", model), seeds
        )
        returns.append(sac_return)
        coverages.append(sac_coverage)
        # The curves are recorded: every episode's return, and SAC's entropy coefficient
        # falling as the policy grows surer. (The training returns themselves, under
        # stochastic actions with a std of ~15 per episode, do not rise measurably in
        # 1,500 steps, while the deterministic policy beats Random below.)
        assert len(curves.episodes) == 1500 // easy.episode.horizon
        ent = curves.updates["ent_coef"]
        assert ent.tail(50).mean() < ent.head(50).mean(), (train_seed, ent.head(50).mean())
    random = policy_for(METHODS["random"], tmp_path, -1)
    random_return, random_coverage = _mean_return(env, METHODS["random"], random, seeds)
    assert np.mean(returns) > random_return + 5.0, (returns, random_return)
    assert np.mean(coverages) > random_coverage, (coverages, random_coverage)
