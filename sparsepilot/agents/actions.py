"""The learned policies' action scale: a squashed Gaussian policy (SAC's) rarely commands
the ends of [-1, 1], so a gain above 1 lets it reach the movement limits before it
saturates (``sac.action_gain``; 1: the action as the policy gives it, the paper's).

Training wraps the environment in :class:`ActionGain`; evaluation scales a learned
policy's action with :func:`scaled_action`, so that both see the same displacements.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["ActionGain", "scaled_action"]


def scaled_action(action: np.ndarray, gain: float) -> np.ndarray:
    """``clip(gain * action, -1, 1)``, float32 as the environment's action space."""
    return np.clip(gain * np.asarray(action, np.float32), -1.0, 1.0).astype(np.float32)


class ActionGain(gym.ActionWrapper):
    """The environment as the policy sees it: its action times ``gain``, clipped to the
    action space [-1, 1]."""

    def __init__(self, env: gym.Env, gain: float) -> None:
        super().__init__(env)
        self.gain = float(gain)

    def action(self, action: np.ndarray) -> np.ndarray:
        return scaled_action(action, self.gain)
