"""SAC training with stable-baselines3, exactly as SPEC section 5 sets it.

Methods: ``sparsepilot`` (belief observation, UCB probing), ``sparsepilot-random``
(belief observation, random probing: SparsePilot w/o UCB) and ``raw-sac`` (the full
per-user observation, no belief map).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..config import SACParams
from ..methods import trained_method

__all__ = ["env_kwargs_for", "TrainingCurves", "train_sac"]


def env_kwargs_for(method: str) -> dict[str, str]:
    """The environment a trained method learns in (:data:`sparsepilot.methods.TRAINED`)."""
    m = trained_method(method)
    return {"observation": m.observation, "probing": m.probing}


@dataclass(frozen=True)
class TrainingCurves:
    """Per-episode returns and per-update losses, as recorded during training."""

    episodes: pd.DataFrame  # step, episode_reward, coverage, measurements
    updates: pd.DataFrame  # step, actor_loss, critic_loss, ent_coef


def _callback(progress: Callable[[int], None]):
    from stable_baselines3.common.callbacks import BaseCallback

    class Recorder(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.episodes: list[dict[str, Any]] = []
            self.updates: list[dict[str, Any]] = []
            self._return = 0.0

        def _on_step(self) -> bool:
            reward, done = float(self.locals["rewards"][0]), bool(self.locals["dones"][0])
            self._return += reward
            if done:
                info = self.locals["infos"][0]
                self.episodes.append({"step": self.num_timesteps,
                                      "episode_reward": self._return,
                                      "coverage": info["coverage"],
                                      "measurements": info["measurements"]})
                self._return = 0.0
            values = self.model.logger.name_to_value
            if "train/actor_loss" in values:
                self.updates.append({"step": self.num_timesteps,
                                     "actor_loss": values["train/actor_loss"],
                                     "critic_loss": values["train/critic_loss"],
                                     "ent_coef": values.get("train/ent_coef", np.nan)})
            progress(self.num_timesteps)
            return True

    return Recorder()


def train_sac(env, sac: SACParams, seed: int, steps: int | None = None,
              progress: Callable[[int], None] = lambda step: None):
    """Train SAC on ``env`` with ``seed`` (networks, replay sampling, and the environment's
    episodes through SB3's seeding); return the model and its curves.

    The replay buffer holds ``min(sac.buffer_size, steps)`` transitions: with 20,000 steps
    the paper's 1e6 buffer never fills, so this is the same algorithm without allocating
    gigabytes of unused buffer.
    """
    from stable_baselines3 import SAC

    steps = steps or sac.total_steps
    model = SAC("MlpPolicy", env, learning_rate=sac.learning_rate,
                buffer_size=min(sac.buffer_size, steps), batch_size=sac.batch_size,
                tau=sac.tau, gamma=sac.gamma, ent_coef=sac.ent_coef,
                policy_kwargs={"net_arch": list(sac.net_arch)},
                seed=seed, device="cpu", verbose=0)
    recorder = _callback(progress)
    model.learn(total_timesteps=steps, callback=recorder)
    updates = pd.DataFrame(recorder.updates).drop_duplicates("step") if recorder.updates \
        else pd.DataFrame(columns=["step", "actor_loss", "critic_loss", "ent_coef"])
    return model, TrainingCurves(pd.DataFrame(recorder.episodes), updates)

