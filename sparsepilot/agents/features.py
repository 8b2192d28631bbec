"""How a learned policy reads its observation (``sac.features``).

- ``flat`` (the paper's): SB3's ``MlpPolicy`` on the whole observation vector.
- ``cnn`` (ours): the belief map, the observation's last ``3 N_g^2`` entries
  (``[N_g, N_g, 3]``: outage, deficiency, uncertainty; the prior for a policy without
  reports), read as a 3-channel image by a small CNN, whose features are concatenated with
  the observation's other entries (positions, base stations, scene features, time) before
  the policy's MLP. The spatial structure of the map is then built into the network rather
  than left for an MLP to learn from 300 unordered inputs.

The environment's observation stays the flat vector either way, so that every wrapper,
baseline, log and check reads the same thing; the CNN is the policy's features extractor.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

__all__ = ["FEATURES", "BeliefCNN", "policy_kwargs"]

#: The ways a policy reads its observation (``sac.features``).
FEATURES = ("flat", "cnn")

#: The CNN's convolution channels and the width of its output layer.
_CHANNELS = (16, 32)
_IMAGE_FEATURES = 128


class BeliefCNN(BaseFeaturesExtractor):
    """The belief map of ``[n, d]`` observations through a small CNN, beside the rest of
    the observation (module docstring); ``grid_size`` is N_g."""

    def __init__(self, observation_space: gym.spaces.Box, grid_size: int) -> None:
        g = int(grid_size)
        n_rest = int(observation_space.shape[0]) - 3 * g * g
        if n_rest < 0:
            raise ValueError(
                f"an observation of {observation_space.shape[0]} entries holds no "
                f"{g} x {g} x 3 belief map: sac.features=cnn needs the belief observation "
                "(or the prior's), not the full one"
            )
        super().__init__(observation_space, n_rest + _IMAGE_FEATURES)
        self.grid_size, self.n_rest = g, n_rest
        first, second = _CHANNELS
        self.cnn = nn.Sequential(
            nn.Conv2d(3, first, kernel_size=3, padding=1),
            nn.ReLU(),
            nn.Conv2d(first, second, kernel_size=3, stride=2, padding=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        with th.no_grad():
            width = int(self.cnn(th.zeros(1, 3, g, g)).shape[1])
        self.head = nn.Sequential(nn.Linear(width, _IMAGE_FEATURES), nn.ReLU())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        g = self.grid_size
        rest, belief = observations[:, : self.n_rest], observations[:, self.n_rest :]
        image = belief.reshape(-1, g, g, 3).permute(0, 3, 1, 2)  # [n, 3, N_g, N_g]
        return th.cat([rest, self.head(self.cnn(image))], dim=1)


def policy_kwargs(features: str, net_arch: list[int], grid_size: int) -> dict[str, Any]:
    """SB3's ``policy_kwargs`` for ``sac.features`` = ``features``: the MLP's ``net_arch``
    and, for ``cnn``, the belief CNN over a ``grid_size`` x ``grid_size`` map."""
    if features not in FEATURES:
        raise ValueError(f"unknown features {features!r}; known: {', '.join(FEATURES)}")
    kwargs: dict[str, Any] = {"net_arch": net_arch}
    if features == "cnn":
        kwargs["features_extractor_class"] = BeliefCNN
        kwargs["features_extractor_kwargs"] = {"grid_size": grid_size}
    return kwargs
