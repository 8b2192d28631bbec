"""How a learned policy reads its observation (``sac.features``): the belief map through a
CNN reads exactly the map's entries as a [3, N_g, N_g] image, and a CNN model trains,
saves and loads like the flat one."""

from __future__ import annotations

import io

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sparsepilot.agents.features import BeliefCNN, policy_kwargs


def _space(n: int) -> gym.spaces.Box:
    return gym.spaces.Box(-1.0, 1.0, (n,), np.float32)


def test_the_cnn_reads_the_last_entries_as_the_belief_image_and_keeps_the_rest():
    g, rest = 4, 7
    cnn = BeliefCNN(_space(rest + 3 * g * g), grid_size=g)
    seen: list[th.Tensor] = []
    cnn.cnn.register_forward_hook(lambda module, args, out: seen.append(args[0]))
    belief = np.arange(3 * g * g, dtype=np.float32).reshape(g, g, 3)  # [y, x, channel]
    obs = th.as_tensor(np.concatenate([np.full(rest, -0.5, np.float32), belief.ravel()]))[None]
    features = cnn(obs)
    assert features.shape == (1, cnn.features_dim) and cnn.features_dim == rest + 128
    np.testing.assert_array_equal(features[0, :rest].detach().numpy(), -0.5)
    image = seen[0][0].numpy()  # [channel, y, x]
    np.testing.assert_array_equal(image, belief.transpose(2, 0, 1))


def test_the_cnn_refuses_an_observation_without_a_belief_map():
    with pytest.raises(ValueError, match="sac.features=cnn needs the belief observation"):
        BeliefCNN(_space(20), grid_size=10)
    with pytest.raises(ValueError, match="unknown features 'rnn'"):
        policy_kwargs("rnn", [8], 10)
    assert policy_kwargs("flat", [8], 10) == {"net_arch": [8]}


def test_a_cnn_model_trains_saves_and_loads(town, small):
    from stable_baselines3 import SAC

    from sparsepilot.agents.sac import _new_model
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv

    p = small.replace("sac", features="cnn")
    env = SparsePilotEnv(town, p)
    model = _new_model(env, p.sac, 0, 200)
    assert isinstance(model.actor.features_extractor, BeliefCNN)
    model.learning_starts = 10
    model.learn(30)
    buffer = io.BytesIO()
    model.save(buffer)
    loaded = SAC.load(io.BytesIO(buffer.getvalue()), device="cpu")
    obs, _ = env.reset(seed=4)
    np.testing.assert_allclose(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
