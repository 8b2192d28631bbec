"""What a learned policy's action means: the map from its output in ``[-1, 1]^(3M)`` to
the environment's action, a displacement of each UAV within the movement limits.

- ``displacement`` (the paper's): the output is the displacement itself, times
  ``sac.action_gain`` and clipped. A squashed Gaussian policy (SAC's) rarely commands the
  ends of [-1, 1], so a gain above 1 lets it reach the limits before it saturates.
- ``target`` (ours): the output is each UAV's target position, scaled to the region
  (x and y over ``[-half, half]``, z over ``episode.uav_z_range_m``), and the UAV flies
  straight towards it at up to the limits. A policy that holds a position then needs only
  a constant output, and full speed is the default rather than the edge of the range.
- ``residual`` (ours): the output is each UAV's target as an offset from its *anchor*, the
  position the city's best fixed deployment
  (:func:`~sparsepilot.planning.registry.fixed_deployment_for`) assigns it at reset,
  scaled by ``sac.residual_reach_m`` and clipped to the region; the UAV flies towards it
  as for ``target``. An output of zero flies the fixed deployment, so the policy only has
  to learn where the reports say to deviate from it, and cannot stray further than the
  reach.

Training wraps the environment in :class:`PolicyAction`; evaluation maps a learned
policy's output with :meth:`ActionMap.apply`, so both give the environment the same
displacements. A residual policy is anchored in the city it flies in: training's and each
evaluation city's own fixed deployment.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol

import gymnasium as gym
import numpy as np

from ..config.schema import SACParams
from ..env.view import NetworkView

__all__ = [
    "ACTIONS",
    "ActionMap",
    "Anchor",
    "PAPER_ACTION",
    "PolicyAction",
    "anchor_for",
    "scaled_action",
]

#: The meanings of a learned policy's action (``sac.action``).
ACTIONS = ("displacement", "target", "residual")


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
    reach_m
        [m] (x, y, z) a ``residual`` output of 1 moves the target this far from the anchor
        (``sac.residual_reach_m``); an axis of reach 0 holds the anchor's coordinate, and the
        output along it is ignored. Unused by the other kinds.
    """

    kind: Literal["displacement", "target", "residual"] = "displacement"
    gain: float = 1.0
    reach_m: tuple[float, float, float] = (250.0, 250.0, 80.0)

    def __post_init__(self) -> None:
        if self.kind not in ACTIONS:
            raise ValueError(f"unknown action {self.kind!r}; known: {', '.join(ACTIONS)}")

    @classmethod
    def from_params(cls, sac: SACParams) -> ActionMap:
        """The map that ``sac.action``, ``sac.action_gain`` and ``sac.residual_reach_m``
        set."""
        x, y, z = (float(r) for r in sac.residual_reach_m)
        return cls(sac.action, float(sac.action_gain), (x, y, z))

    @property
    def identity(self) -> bool:
        """Whether the environment gets the policy's output as it is (the paper's)."""
        return self.kind == "displacement" and self.gain == 1.0

    @property
    def anchored(self) -> bool:
        """Whether the map reads an anchor (``residual``): the fixed deployment's positions."""
        return self.kind == "residual"

    def _anchor(self, anchor: np.ndarray | None) -> np.ndarray:
        if anchor is None:
            raise TypeError(
                "a residual action needs the anchor: the UAVs' positions in the city's "
                "fixed deployment (PolicyAction and LearnedPolicy fit it at reset)"
            )
        return np.asarray(anchor, float)

    def apply(
        self, action: np.ndarray, view: NetworkView, anchor: np.ndarray | None = None
    ) -> np.ndarray:
        """``[3M]`` float32: the environment's action for the policy's output ``action``
        ``[3M]``, where the UAVs are as ``view`` gives them; ``anchor`` ``[M, 3]`` [m],
        local ENU, is each UAV's position in the fixed deployment (``residual`` only)."""
        scaled = scaled_action(action, self.gain)
        if self.kind == "displacement":
            return scaled
        a = scaled.reshape(-1, 3).astype(float)
        low, high = view.z_range_m
        if self.kind == "target":
            target = np.column_stack(
                [a[:, :2] * view.half_m, low + (a[:, 2] + 1.0) / 2.0 * (high - low)]
            )  # [M, 3] local ENU [m]
        else:
            target = self._anchor(anchor) + a * np.asarray(self.reach_m)
            target[:, :2] = np.clip(target[:, :2], -view.half_m, view.half_m)
            target[:, 2] = np.clip(target[:, 2], low, high)
        step = np.clip((target - view.uavs) / view.limits, -1.0, 1.0)
        return step.ravel().astype(np.float32)

    def output_for(
        self,
        step: np.ndarray,
        targets: np.ndarray,
        view: NetworkView,
        anchor: np.ndarray | None = None,
    ) -> np.ndarray:
        """``[3M]`` float32: an output that this map turns into the environment's action
        ``step`` ``[3M]`` of a policy flying towards ``targets`` ``[M, 3]`` [m] (a
        displacement divided by the gain; a target scaled to the region; a target's offset
        from ``anchor`` divided by the reach), clipped to [-1, 1]."""
        t = np.asarray(targets, float)
        if self.kind == "displacement":
            output = np.asarray(step, float) / self.gain
        elif self.kind == "target":
            low, high = view.z_range_m
            output = (
                np.column_stack(
                    [t[:, :2] / view.half_m, 2.0 * (t[:, 2] - low) / (high - low) - 1.0]
                ).ravel()
                / self.gain
            )
        else:
            reach = np.broadcast_to(np.asarray(self.reach_m), t.shape)
            offset = t - self._anchor(anchor)
            # An axis of no reach holds the anchor: no output reaches an offset along it.
            output = np.divide(offset, reach, out=np.zeros_like(offset), where=reach > 0)
            output = output.ravel() / self.gain
        return np.clip(output, -1.0, 1.0).astype(np.float32)


class Anchor(Protocol):
    """Where a residual action is anchored: a deployment matched to the UAVs at reset (a
    :class:`~sparsepilot.planning.fitted.FlownDeployment`)."""

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None: ...

    @property
    def assigned(self) -> np.ndarray:  # [M, 3] [m], local ENU
        """Each UAV's position in the deployment, as matched at the last reset."""
        ...


def anchor_for(env: gym.Env) -> Anchor:
    """The anchor of a residual action in ``env``'s city: its best fixed deployment
    (a :class:`~sparsepilot.planning.fitted.FlownDeployment`; fitted once per city and
    parameters, then read from the city's fit memo)."""
    from ..planning.registry import fixed_deployment_for

    return fixed_deployment_for(env)


#: The paper's: the policy's output is the displacement.
PAPER_ACTION = ActionMap()


class PolicyAction(gym.ActionWrapper):
    """The environment as a learned policy sees it: its output mapped by ``action_map``,
    reading where the UAVs are from the unwrapped environment. A residual map's anchor is
    the city's fixed deployment (:func:`anchor_for`, fitted here), matched to the UAVs at
    every reset."""

    def __init__(self, env: gym.Env, action_map: ActionMap) -> None:
        super().__init__(env)
        self.action_map = action_map
        self.anchor: Anchor | None = anchor_for(env) if action_map.anchored else None

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        if self.anchor is not None:
            self.anchor.reset(self.np_random, self.env.unwrapped.network_view())  # type: ignore[attr-defined]
        return observation, info

    def action(self, action: np.ndarray) -> np.ndarray:
        view = self.env.unwrapped.network_view()  # type: ignore[attr-defined]
        anchor = self.anchor.assigned if self.anchor is not None else None
        return self.action_map.apply(action, view, anchor)
