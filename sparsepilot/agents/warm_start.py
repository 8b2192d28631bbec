"""A warm start for SAC: behaviour cloning from the best fixed deployment (``sac.warm_start:
fixed``), then SAC as usual.

Before the first step of training, the training city's best fixed deployment
(:func:`sparsepilot.planning.registry.fixed_deployment_for`, fitted on the
perfect-information study's training episodes) is flown for ``sac.warm_start_episodes``
episodes of the training environment. Each step gives a demonstration: the observation the
policy would see and the output that makes the environment do what the deployment does
(:meth:`~sparsepilot.agents.actions.ActionMap.output_for`). The actor's deterministic action
is then fitted to them by ``sac.warm_start_steps`` steps of its own optimiser (mean squared
error, minibatches of ``sac.batch_size``), and every demonstration goes into the replay
buffer, so that the critics learn from them too. A resumed training does not repeat it: its
checkpoint already holds the warm-started networks and buffer.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..config import SACParams
from .actions import ActionMap

__all__ = ["warm_start"]

#: Demonstrated outputs are kept this far inside [-1, 1], where tanh is invertible.
_EDGE = 0.97


def _demonstrations(
    env: gym.Env, action_map: ActionMap, episodes: int, seed: int
) -> dict[str, np.ndarray]:
    """The fixed deployment flown on ``episodes`` episodes of ``env`` (the training
    environment, its action the policy's output), from seeds drawn from ``seed``."""
    from ..planning.registry import fixed_deployment_for

    core = env.unwrapped
    deployment = fixed_deployment_for(env)
    rng = np.random.default_rng([seed, 2])
    seeds = rng.integers(0, 2**31 - 1, size=episodes)
    out: dict[str, list[Any]] = {k: [] for k in ("obs", "next_obs", "action", "reward", "done")}
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        deployment.reset(rng, core.network_view())  # type: ignore[attr-defined]
        done = False
        while not done:
            view = core.network_view()  # type: ignore[attr-defined]
            step = deployment.act(obs, view)
            # A residual map's anchor is this deployment: its demonstrations are zeros.
            output = action_map.output_for(
                step, deployment.assigned, view, anchor=deployment.assigned
            )
            next_obs, reward, terminated, truncated, _ = env.step(output)
            done = terminated or truncated
            for key, value in (
                ("obs", obs),
                ("next_obs", next_obs),
                ("action", output),
                ("reward", reward),
                ("done", terminated),
            ):
                out[key].append(value)
            obs = next_obs
    return {k: np.asarray(v) for k, v in out.items()}


def warm_start(model: Any, env: gym.Env, sac: SACParams, seed: int) -> dict[str, float]:
    """Clone the fixed deployment into ``model``'s actor and its flights into the replay
    buffer (module docstring); ``env`` is the training environment (the policy's outputs
    as its actions). Returns what it did: the demonstrations and the final loss."""
    import torch as th

    demos = _demonstrations(env, ActionMap.from_params(sac), sac.warm_start_episodes, seed)
    for i in range(len(demos["obs"])):
        model.replay_buffer.add(
            demos["obs"][i][None],
            demos["next_obs"][i][None],
            demos["action"][i][None],
            np.array([demos["reward"][i]]),
            np.array([demos["done"][i]]),
            [{}],
        )
    obs = th.as_tensor(demos["obs"], dtype=th.float32)
    target = th.as_tensor(np.clip(demos["action"], -_EDGE, _EDGE), dtype=th.float32)
    rng = np.random.default_rng([seed, 3])
    actor = model.actor
    loss = th.zeros(())
    for _ in range(sac.warm_start_steps):
        batch = th.as_tensor(rng.integers(0, len(obs), size=sac.batch_size))
        loss = th.mean((actor(obs[batch], deterministic=True) - target[batch]) ** 2)
        actor.optimizer.zero_grad()
        loss.backward()
        actor.optimizer.step()
    return {"demonstrations": float(len(obs)), "clone_loss": float(loss.detach())}
