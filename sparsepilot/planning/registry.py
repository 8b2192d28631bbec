"""The planners by name: each builds its policy for the city of an environment, fitting
what it needs there (the fixed deployments on training episodes, the belief planner's
maps), before the evaluation's episodes."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from ..agents.baselines import Policy
from ..env.sparsepilot_env import unwrap
from .city import city_maps_from_env
from .fitted import fixed_deployment_from_episodes, ring_from_episodes
from .perfect import reachable_oracle_from_env
from .planner import BeliefPlanner

__all__ = ["PLANNERS", "planner_for"]


def _planner(informed: bool) -> Callable[[gym.Env], Policy]:
    def build(env: gym.Env) -> Policy:
        core = unwrap(env)
        city = city_maps_from_env(env, core.params.planning.support_m)
        name = "belief-planner" if informed else "belief-planner-blind"
        return BeliefPlanner(name, city, core.params, informed)

    return build


#: Builders by the key of :attr:`sparsepilot.methods.Method.baseline`.
PLANNERS: dict[str, Callable[[gym.Env], Policy]] = {
    "fixed": fixed_deployment_from_episodes,
    "ring": ring_from_episodes,
    "belief-planner": _planner(True),
    "belief-planner-blind": _planner(False),
    "oracle-reach": reachable_oracle_from_env,
}


def planner_for(key: str, env: gym.Env) -> Policy:
    """The planner ``key`` fitted to ``env``'s city; a KeyError names the known ones."""
    if key not in PLANNERS:
        raise KeyError(f"unknown planner {key!r}; known: {', '.join(PLANNERS)}")
    return PLANNERS[key](env)
