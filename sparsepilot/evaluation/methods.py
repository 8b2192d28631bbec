"""The methods compared in evaluation (SPEC section 6), each with what it may observe.

A method is a policy (a baseline of :mod:`sparsepilot.agents.baselines`, or a trained SAC
model) together with the environment it runs in (belief or full observation, which probing)
and the feedback it consumes, which is what its measurement count charges:

- ``none``: nothing reported (Static, Random);
- ``probing``: the probed users only (the SparsePilot variants);
- ``initial``: every user once, at the start (Open-loop);
- ``full``: every user, every step (Greedy, Closed-loop, Raw SAC).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..agents.baselines import BASELINES, NetworkView
from ..artifacts import model_dir
from ..errors import ArtifactError

__all__ = ["Method", "METHODS", "SPEC_METHODS", "MAIN_METHODS", "MOTIVATION_METHODS",
           "LearnedPolicy", "policy_for", "model_path", "require_model", "check_methods"]

FEEDBACK = ("none", "probing", "initial", "full")


@dataclass(frozen=True)
class Method:
    """One evaluated method.

    Attributes
    ----------
    name, label
        Key and the name printed in tables.
    observation, probing
        The environment it runs in.
    baseline
        Key of :data:`~sparsepilot.agents.baselines.BASELINES`, or None for a learned one.
    model
        The trained method whose ``artifacts/models/<model>/seed-<s>/model.zip`` it runs,
        one evaluation per training seed.
    feedback
        What its measurement count charges (module docstring).
    """

    name: str
    label: str
    observation: str = "belief"
    probing: str = "ucb"
    baseline: str | None = None
    model: str | None = None
    feedback: str = "probing"

    @property
    def learned(self) -> bool:
        return self.model is not None

    def measurements(self, probed: int, n_users: int, steps: int) -> int:
        """Reports this method consumed in an episode of ``steps`` steps."""
        return {"none": 0, "probing": probed, "initial": n_users,
                "full": n_users * steps}[self.feedback]


_ALL = (
    Method("static", "Static", baseline="static", feedback="none"),
    Method("random", "Random", baseline="random", feedback="none"),
    Method("greedy", "Greedy", baseline="greedy", feedback="full"),
    Method("raw-sac", "Raw SAC", observation="full", model="raw-sac", feedback="full"),
    Method("sparsepilot-random", "SparsePilot w/o UCB", probing="random",
           model="sparsepilot-random"),
    Method("sparsepilot-epsilon", "SparsePilot w/ eps-greedy", probing="epsilon-greedy",
           model="sparsepilot"),
    Method("sparsepilot", "SparsePilot", model="sparsepilot"),
    # Ours, a diagnostic: the SparsePilot policy with its belief held at the prior, i.e.
    # what it achieves from positions, scene features and time alone.
    Method("sparsepilot-blind", "SparsePilot, no reports", observation="blind",
           model="sparsepilot", feedback="none"),
    Method("open-loop", "Open-loop", baseline="open-loop", feedback="initial"),
    Method("closed-loop", "Closed-loop", baseline="closed-loop", feedback="full"),
)
METHODS: dict[str, Method] = {m.name: m for m in _ALL}
#: The cross-city table's methods (SPEC section 6, without the motivation study's).
#: SPEC section 6's methods (the motivation study's aside).
SPEC_METHODS = ("static", "random", "greedy", "raw-sac", "sparsepilot-random",
                "sparsepilot-epsilon", "sparsepilot")
#: The cross-city table's methods: SPEC's, and what the belief is worth (no reports).
MAIN_METHODS = SPEC_METHODS + ("sparsepilot-blind",)
MOTIVATION_METHODS = ("static", "open-loop", "closed-loop")


def check_methods(names) -> tuple[Method, ...]:
    unknown = [n for n in names if n not in METHODS]
    if unknown:
        raise ValueError(f"unknown method(s) {', '.join(unknown)}; known: {', '.join(METHODS)}")
    return tuple(METHODS[n] for n in names)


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

    return LearnedPolicy(method.name, SAC.load(path, device="cpu"))
