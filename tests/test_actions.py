"""The learned policies' action gain (``sac.action_gain``): training's wrapper and
evaluation's scaling give the environment the same displacement."""

import numpy as np
import pytest

from sparsepilot.agents.actions import ActionGain, scaled_action
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.evaluation.methods import LearnedPolicy


def test_scaled_action_multiplies_then_clips():
    got = scaled_action(np.array([0.2, -0.6, 0.9, -0.1]), 2.0)
    np.testing.assert_allclose(got, [0.4, -1.0, 1.0, -0.2], rtol=1e-6)
    assert got.dtype == np.float32


def test_the_wrapper_moves_the_uavs_as_the_scaled_action(town, small):
    raw = SparsePilotEnv(town, small)
    wrapped = ActionGain(SparsePilotEnv(town, small), 2.5)
    raw.reset(seed=3)
    wrapped.reset(seed=3)
    action = np.random.default_rng(0).uniform(-0.5, 0.5, 3 * small.episode.n_uavs)
    _, r_raw, *_ = raw.step(np.clip(2.5 * action, -1, 1))
    _, r_wrapped, *_ = wrapped.step(action)
    np.testing.assert_allclose(wrapped.unwrapped._uavs, raw._uavs)
    assert r_wrapped == pytest.approx(r_raw)


class _Fixed:
    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.array([0.3, -0.8], np.float32), None


def test_a_learned_policy_scales_its_action_by_its_gain():
    np.testing.assert_allclose(LearnedPolicy("x", _Fixed()).act(np.zeros(1), None), [0.3, -0.8])
    np.testing.assert_allclose(
        LearnedPolicy("x", _Fixed(), 2.0).act(np.zeros(1), None), [0.6, -1.0], rtol=1e-6
    )
