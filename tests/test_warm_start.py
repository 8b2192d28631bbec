"""The warm start (``sac.warm_start: fixed``): behaviour cloning from the best fixed
deployment into the actor, its flights into the replay buffer."""

import numpy as np
import pytest


@pytest.mark.parametrize("action", ["displacement", "target", "residual"])
def test_the_warm_start_clones_the_fixed_deployment_into_the_actor(town, small, tmp_path, action):
    """Behaviour cloning: after the warm start, the actor's deterministic output is the
    demonstrations' (far closer than before it), and every demonstration is in the
    replay buffer."""
    import torch as th

    from sparsepilot.agents.actions import ActionMap, PolicyAction
    from sparsepilot.agents.sac import _new_model
    from sparsepilot.agents.warm_start import _demonstrations, warm_start
    from sparsepilot.env.sparsepilot_env import SparsePilotEnv

    p = small.replace("radio", uav_lattice_xy_m=250.0, uav_lattice_z_m=80.0)
    p = p.replace("perfect_information", train_episodes=2)
    p = p.replace(
        "sac", action=action, warm_start="fixed", warm_start_episodes=3, warm_start_steps=300
    )
    env = PolicyAction(SparsePilotEnv(town, p, uav_cache_dir=str(tmp_path)), ActionMap(action))
    demos = _demonstrations(env, ActionMap(action), 3, seed=0)
    model = _new_model(env, p.sac, 0, 200)
    obs = th.as_tensor(demos["obs"], dtype=th.float32)
    target = th.as_tensor(np.clip(demos["action"], -0.97, 0.97))

    def error():
        with th.no_grad():
            return float(th.mean((model.actor(obs, deterministic=True) - target) ** 2))

    before = error()
    done = warm_start(model, env, p.sac, seed=0)
    assert done["demonstrations"] == 3 * p.episode.horizon == model.replay_buffer.size()
    assert error() < 0.2 * before
    np.testing.assert_allclose(model.replay_buffer.actions[: len(obs), 0], demos["action"])
