"""The planners by name: each builds its policy for the city of an environment, fitting
what it needs there (the fixed deployments on training episodes, the belief planner's
maps), before the evaluation's episodes.

A fitted deployment is kept beside the city's UAV-map memo (``fits/<name>-<key>.json``),
keyed by the scene's content and every parameter section its fit reads, so that studies
and experiments that differ elsewhere (the reward, the training) fit it once. Like the
maps, it is content-addressed: a worker that cannot read it fits again, which changes no
result."""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from ..agents.baselines import Policy
from ..artifacts import json_bytes, sha256_bytes
from ..env.sparsepilot_env import unwrap
from .city import city_maps_from_env
from .fitted import FlownDeployment, fixed_deployment_from_episodes, ring_from_episodes
from .perfect import reachable_oracle_from_env
from .planner import BeliefPlanner

__all__ = ["PLANNERS", "fixed_deployment_for", "planner_for"]


def _planner(informed: bool) -> Callable[[gym.Env], Policy]:
    def build(env: gym.Env) -> Policy:
        core = unwrap(env)
        city = city_maps_from_env(env, core.params.planning.support_m)
        name = "belief-planner" if informed else "belief-planner-blind"
        return BeliefPlanner(name, city, core.params, informed)

    return build


#: The parameter sections each fitted deployment's fit reads.
_FIT_SECTIONS = ("episode", "radio", "coverage", "perfect_information", "planning")


def _memoised(
    name: str, fit: Callable[[gym.Env, str], FlownDeployment]
) -> Callable[[gym.Env], FlownDeployment]:
    """``fit`` for ``name``, read from the city's fit memo where it was fitted before on the
    same scene and parameters (module docstring)."""

    def build(env: gym.Env) -> FlownDeployment:
        core = unwrap(env)
        cache = core._radio.provider.cache
        if cache is None:
            return fit(env, name)
        key = sha256_bytes(
            json_bytes(
                {
                    "method": name,
                    "scene": core.scene.content_hash,
                    **{s: dataclasses.asdict(getattr(core.params, s)) for s in _FIT_SECTIONS},
                }
            )
        )
        path = Path(cache.directory) / "fits" / f"{name}-{key[:32]}.json"
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
            return FlownDeployment(name, np.asarray(record["targets"], float), record["fitted"])
        except (OSError, ValueError, KeyError):
            pass
        policy = fit(env, name)
        path.parent.mkdir(parents=True, exist_ok=True)
        record = {"targets": policy.targets.tolist(), "fitted": policy.fitted}
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False) as out:
            json.dump(record, out)
        os.replace(out.name, path)
        return policy

    return build


#: The best fixed deployment of an environment's city, read from its fit memo where it was
#: fitted before (:func:`~sparsepilot.planning.fitted.fixed_deployment_from_episodes`).
fixed_deployment_for = _memoised("fixed", fixed_deployment_from_episodes)

#: Builders by the key of :attr:`sparsepilot.methods.Method.baseline`.
PLANNERS: dict[str, Callable[[gym.Env], Policy]] = {
    "fixed": fixed_deployment_for,
    "ring": _memoised("ring", ring_from_episodes),
    "belief-planner": _planner(True),
    "belief-planner-blind": _planner(False),
    "oracle-reach": reachable_oracle_from_env,
}


def planner_for(key: str, env: gym.Env) -> Policy:
    """The planner ``key`` fitted to ``env``'s city; a KeyError names the known ones."""
    if key not in PLANNERS:
        raise KeyError(f"unknown planner {key!r}; known: {', '.join(PLANNERS)}")
    return PLANNERS[key](env)
