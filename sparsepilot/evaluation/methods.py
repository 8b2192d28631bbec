"""Policies of the evaluated methods: a baseline, or a trained SAC model loaded per seed.

The methods themselves (what each observes and consumes) are :mod:`sparsepilot.methods`.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..agents.baselines import BASELINES
from ..artifacts import ArtifactLayout, train_command
from ..env.view import NetworkView
from ..errors import ArtifactError
from ..methods import Method

__all__ = ["LearnedPolicy", "policy_for", "policy_from_model"]


@dataclass
class LearnedPolicy:
    """A trained SB3 SAC model acting deterministically on the observation alone."""

    name: str
    model: object

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        pass

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        action, _ = self.model.predict(observation, deterministic=True)
        return action


def policy_for(method: Method, artifacts: Path, seed: int):
    """A fresh policy for ``method``; a learned one loads its model for training seed
    ``seed`` from ``artifacts`` (the root; unused by a baseline)."""
    if method.baseline is not None:
        return BASELINES[method.baseline]()
    path = ArtifactLayout(artifacts).require_model(method.model, seed,
                                                   needed_by=f"method {method.name!r}")
    return policy_from_model(method, path.read_bytes(), seed, str(path))


def policy_from_model(method: Method, model: bytes | None, seed: int, source: str):
    """A fresh policy for ``method`` from its model's bytes (``model.zip``, as a stage's
    driver sends them to its tasks; None for a baseline); ``source`` names the file in
    an error."""
    if method.baseline is not None:
        return BASELINES[method.baseline]()
    from stable_baselines3 import SAC

    try:
        loaded = SAC.load(io.BytesIO(model), device="cpu")
    except Exception as exc:  # SB3, zipfile and torch raise their own types for a bad file
        raise ArtifactError(f"cannot load the model {source!r}: it is damaged or not a "
                            f"SAC model ({type(exc).__name__}); train it again: "
                            f"{train_command(method.model, seed)}") from None
    return LearnedPolicy(method.name, loaded)
