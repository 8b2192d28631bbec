"""Policies of the evaluated methods: a baseline, or a trained SAC model loaded per seed.

The methods themselves (what each observes and consumes) are :mod:`sparsepilot.methods`.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from ..agents.actions import PAPER_ACTION, ActionMap, Anchor, anchor_for
from ..agents.baselines import BASELINES, Policy
from ..artifacts import ArtifactLayout, train_command
from ..env.view import NetworkView
from ..errors import ArtifactError
from ..methods import PLANNED, Method

__all__ = ["Predictor", "LearnedPolicy", "policy_for", "policy_from_model"]


class Predictor(Protocol):
    """What a policy needs of a trained model: SB3's ``predict`` (an SB3 ``SAC`` has it)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass
class LearnedPolicy:
    """A trained SB3 SAC model acting deterministically on the observation alone, its output
    mapped to the environment's action as in its training (``sac.action``,
    ``sac.action_gain``); a residual one's ``anchor`` is the fixed deployment of the city it
    flies in, matched to the UAVs at reset."""

    name: str
    model: Predictor
    action_map: ActionMap = PAPER_ACTION
    anchor: Anchor | None = None

    def __post_init__(self) -> None:
        if self.action_map.anchored and self.anchor is None:
            raise TypeError(f"{self.name!r} has a residual action: pass its city's anchor")

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        if self.anchor is not None:
            self.anchor.reset(rng, view)

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        action, _ = self.model.predict(observation, deterministic=True)
        if self.action_map.identity:
            return action
        anchor = self.anchor.assigned if self.anchor is not None else None
        return self.action_map.apply(action, view, anchor)


def policy_for(
    method: Method, artifacts: Path | None, seed: int, action_map: ActionMap = PAPER_ACTION
) -> Policy:
    """A fresh policy for ``method``; a learned one loads its model for training seed
    ``seed`` from ``artifacts`` (the root; unused by a baseline) and maps its output by
    ``action_map`` (its training's)."""
    if method.name in PLANNED:
        raise TypeError(f"method {method.name!r} is fitted to a city: use policy_from_model")
    if method.baseline is not None:
        return BASELINES[method.baseline]()
    if artifacts is None:
        raise TypeError(
            f"method {method.name!r} loads its model from an artifacts folder; none was given"
        )
    path = ArtifactLayout(artifacts).require_model(
        method.trained_model, seed, needed_by=f"method {method.name!r}"
    )
    return policy_from_model(method, path.read_bytes(), seed, str(path), action_map)


def policy_from_model(
    method: Method,
    model: bytes | None,
    seed: int,
    source: str,
    action_map: ActionMap = PAPER_ACTION,
    env: gym.Env | None = None,
) -> Policy:
    """A fresh policy for ``method`` from its model's bytes (``model.zip``, as a stage's
    driver sends them to its tasks; None for a baseline); ``source`` names the file in
    an error; a learned policy's output is mapped by ``action_map`` (its training's). A
    planner (:data:`~sparsepilot.methods.PLANNED`), and a residual policy's anchor, are
    fitted to the city of ``env``."""
    if method.name in PLANNED:
        if env is None:
            raise TypeError(f"method {method.name!r} is fitted to a city: pass its env")
        from ..planning.registry import planner_for

        return planner_for(method.baseline or method.name, env)
    if method.baseline is not None:
        return BASELINES[method.baseline]()
    from stable_baselines3 import SAC

    try:
        # No bytes fail to load as an empty file does.
        loaded = SAC.load(io.BytesIO(model or b""), device="cpu")
    except Exception as exc:  # SB3, zipfile and torch raise their own types for a bad file
        raise ArtifactError(
            f"cannot load the model {source!r}: it is damaged or not a "
            f"SAC model ({type(exc).__name__}); train it again: "
            f"{train_command(method.trained_model, seed)}"
        ) from None
    anchor: Anchor | None = None
    if action_map.anchored:
        if env is None:
            raise TypeError(f"method {method.name!r} has a residual action: pass its city's env")
        anchor = anchor_for(env)
    return LearnedPolicy(method.name, loaded, action_map, anchor)
