"""Policies of the evaluated methods: a baseline, or a trained SAC model loaded per seed.

The methods themselves (what each observes and consumes) are :mod:`sparsepilot.methods`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..agents.baselines import BASELINES
from ..artifacts import model_dir
from ..env.view import NetworkView
from ..errors import ArtifactError
from ..methods import Method

__all__ = ["LearnedPolicy", "policy_for", "model_path", "require_model"]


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


def model_path(method: Method, artifacts: Path, seed: int) -> Path:
    """The trained model ``method`` runs for training seed ``seed``."""
    return model_dir(artifacts, method.model, seed) / "model.zip"


def require_model(method: Method, artifacts: Path, seed: int) -> Path:
    """:func:`model_path`, or an error naming the command that trains it."""
    path = model_path(method, artifacts, seed)
    if not path.is_file():
        raise ArtifactError(f"method {method.name!r} needs the trained model {path}: run "
                            f"'sparsepilot train --method {method.model} --seed {seed}' first.")
    return path


def policy_for(method: Method, artifacts: Path, seed: int):
    """A fresh policy for ``method``; a learned one loads its model for training seed
    ``seed`` from ``artifacts``."""
    if method.baseline is not None:
        return BASELINES[method.baseline]()
    path = require_model(method, artifacts, seed)
    from stable_baselines3 import SAC

    try:
        model = SAC.load(path, device="cpu")
    except Exception as exc:  # SB3, zipfile and torch raise their own types for a bad file
        raise ArtifactError(f"cannot load the model {str(path)!r}: it is damaged or not a "
                            f"SAC model ({type(exc).__name__}); train it again: sparsepilot "
                            f"train --method {method.model} --seed {seed}") from None
    return LearnedPolicy(method.name, model)
