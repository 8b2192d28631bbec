"""What a learned policy's action means: the map from its output in ``[-1, 1]^(3M)`` to
the environment's action, a displacement of each UAV within the movement limits.

- ``displacement`` (the paper's): the output is the displacement itself, times
  ``sac.action_gain`` and clipped. A squashed Gaussian policy (SAC's) rarely commands the
  ends of [-1, 1], so a gain above 1 lets it reach the limits before it saturates.
- ``target`` (ours): the output is each UAV's target position, scaled to the region
  (x and y over ``[-half, half]``, z over ``episode.uav_z_range_m``), and the UAV flies
  straight towards it at up to the limits. A policy that holds a position then needs only
  a constant output, and full speed is the default rather than the edge of the range.

Training wraps the environment in :class:`PolicyAction`; evaluation maps a learned
policy's output with :meth:`ActionMap.apply`, so both give the environment the same
displacements.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import gymnasium as gym
import numpy as np

from ..config.schema import SACParams
from ..env.view import NetworkView

__all__ = ["ACTIONS", "ActionMap", "PAPER_ACTION", "PolicyAction", "scaled_action"]

#: The meanings of a learned policy's action (``sac.action``).
ACTIONS = ("displacement", "target")


def scaled_action(action: np.ndarray, gain: float) -> np.ndarray:
    """``clip(gain * action, -1, 1)``, float32 as the environment's action space."""
    return np.clip(gain * np.asarray(action, np.float32), -1.0, 1.0).astype(np.float32)


@dataclass(frozen=True)
class ActionMap:
    """A policy's output to the environment's action (module docstring).

    Attributes
    ----------
    kind
        ``displacement`` or ``target`` (``sac.action``).
    gain
        [1] the output is multiplied by this, then clipped to [-1, 1], before it is read
        (``sac.action_gain``).
    """

    kind: Literal["displacement", "target"] = "displacement"
    gain: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ACTIONS:
            raise ValueError(f"unknown action {self.kind!r}; known: {', '.join(ACTIONS)}")

    @classmethod
    def from_params(cls, sac: SACParams) -> ActionMap:
        """The map that ``sac.action`` and ``sac.action_gain`` set."""
        return cls(sac.action, float(sac.action_gain))

    @property
    def identity(self) -> bool:
        """Whether the environment gets the policy's output as it is (the paper's)."""
        return self.kind == "displacement" and self.gain == 1.0

    def apply(self, action: np.ndarray, view: NetworkView) -> np.ndarray:
        """``[3M]`` float32: the environment's action for the policy's output ``action``
        ``[3M]``, where the UAVs are as ``view`` gives them."""
        scaled = scaled_action(action, self.gain)
        if self.kind == "displacement":
            return scaled
        a = scaled.reshape(-1, 3).astype(float)
        low, high = view.z_range_m
        target = np.column_stack(
            [a[:, :2] * view.half_m, low + (a[:, 2] + 1.0) / 2.0 * (high - low)]
        )  # [M, 3] local ENU [m]
        step = np.clip((target - view.uavs) / view.limits, -1.0, 1.0)
        return step.ravel().astype(np.float32)

    def output_for(self, step: np.ndarray, targets: np.ndarray, view: NetworkView) -> np.ndarray:
        """``[3M]`` float32: an output that this map turns into the environment's action
        ``step`` ``[3M]`` of a policy flying towards ``targets`` ``[M, 3]`` [m] (a
        displacement divided by the gain; a target scaled to the region), clipped to
        [-1, 1]."""
        if self.kind == "displacement":
            output = np.asarray(step, float) / self.gain
        else:
            low, high = view.z_range_m
            t = np.asarray(targets, float)
            output = (
                np.column_stack(
                    [t[:, :2] / view.half_m, 2.0 * (t[:, 2] - low) / (high - low) - 1.0]
                ).ravel()
                / self.gain
            )
        return np.clip(output, -1.0, 1.0).astype(np.float32)


#: The paper's: the policy's output is the displacement.
PAPER_ACTION = ActionMap()


class PolicyAction(gym.ActionWrapper):
    """The environment as a learned policy sees it: its output mapped by ``action_map``,
    reading where the UAVs are from the unwrapped environment."""

    def __init__(self, env: gym.Env, action_map: ActionMap) -> None:
        super().__init__(env)
        self.action_map = action_map

    def action(self, action: np.ndarray) -> np.ndarray:
        return self.action_map.apply(action, self.env.unwrapped.network_view())  # type: ignore[attr-defined]
