"""Blind deployments fitted on training episodes, then flown without any feedback.

Both use nothing about the episode they are evaluated on but where their own UAVs start:
their positions are chosen on ``perfect_information.train_episodes`` other episodes of the
same city (seeds from ``perfect_information.train_seed``, never an evaluation's), the UAVs
are matched to them by the fewest steps needed
(:func:`~sparsepilot.studies.placements.assign_targets`), and each flies straight towards
its position at up to the movement limits.

- :func:`fixed_deployment_from_episodes`: the best fixed deployment of the
  perfect-information study (greedy and single swaps on the candidates' maps for the mean
  coverage over the training episodes); flown, it is that study's "best fixed deployment,
  flown within the limits".
- :func:`ring_from_episodes`: M positions evenly spaced on a circle about the region's
  centre, its radius and altitude the pair of ``planning.ring_radii_m`` x
  ``planning.ring_z_m`` whose flown deployment covers most on the first
  ``planning.ring_fit_episodes`` training episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from ..env.sparsepilot_env import unwrap
from ..env.view import NetworkView
from ..evaluation import oracle
from ..studies.placements import (
    assign_targets,
    candidate_positions,
    covers_per_episode,
    fly,
    read_episode,
)

__all__ = [
    "FlownDeployment",
    "fixed_deployment_from_episodes",
    "ring_from_episodes",
    "ring_positions",
]


@dataclass
class FlownDeployment:
    """A blind policy: ``targets`` ``[M, 3]`` [m], matched to the UAVs at reset and flown
    straight towards at up to the limits.

    Attributes
    ----------
    name
        The method's key.
    targets
        The deployment's positions [m], local ENU.
    fitted
        How it was chosen (its training mean coverage, its parameters), for the record.
    """

    name: str
    targets: np.ndarray
    fitted: dict[str, float] = field(default_factory=dict)
    _assigned: np.ndarray | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        self._assigned = assign_targets(view.uavs, self.targets, view.limits)

    @property
    def assigned(self) -> np.ndarray:  # [M, 3] [m]
        """UAV i's position, as matched at reset."""
        if self._assigned is None:
            raise RuntimeError("the policy is used before its reset()")
        return self._assigned

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        step = np.clip((self.assigned - view.uavs) / view.limits, -1.0, 1.0)
        return step.ravel().astype(np.float32)


def _training_seeds(env: gym.Env, count: int | None = None) -> list[int]:
    pi = unwrap(env).params.perfect_information
    n = pi.train_episodes if count is None else min(count, pi.train_episodes)
    return [pi.train_seed + k for k in range(n)]


def fixed_deployment_from_episodes(env: gym.Env, name: str = "fixed") -> FlownDeployment:
    """The best fixed deployment of ``env``'s city (module docstring), on the
    perfect-information study's candidates (``perfect_information.lattice_*_m``, else the
    UAV-map lattice) and training episodes."""
    core = unwrap(env)
    pi, radio = core.params.perfect_information, core.params.radio
    candidates = candidate_positions(
        env, pi.lattice_xy_m or radio.uav_lattice_xy_m, pi.lattice_z_m or radio.uav_lattice_z_m
    )
    training = [read_episode(env, s) for s in _training_seeds(env)]
    covers, _ = covers_per_episode(env, candidates, training)
    placement = oracle.fixed_placement(
        covers, [ep.base for ep in training], core.params.episode.n_uavs, swaps=True
    )
    return FlownDeployment(
        name, candidates[placement.indices], {"train_coverage": placement.coverage}
    )


def ring_positions(radius_m: float, z_m: float, m: int) -> np.ndarray:  # [m, 3]
    """``m`` positions evenly spaced on the circle of ``radius_m`` about the origin, the
    first on the +x axis, at ``z_m``."""
    phi = 2 * np.pi * np.arange(m) / m
    return np.column_stack([radius_m * np.cos(phi), radius_m * np.sin(phi), np.full(m, z_m)])


def ring_from_episodes(env: gym.Env, name: str = "ring") -> FlownDeployment:
    """The ring of ``env``'s city (module docstring): every (radius, altitude) pair flown
    on the first ``planning.ring_fit_episodes`` training episodes; the best mean final
    coverage wins, ties to the first pair in the grid's order."""
    core = unwrap(env)
    p, e = core.params, core.params.episode
    limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
    seeds = _training_seeds(env, p.planning.ring_fit_episodes)
    best: tuple[float, float, float] | None = None
    for radius in p.planning.ring_radii_m:
        for z in p.planning.ring_z_m:
            ring = ring_positions(radius, z, e.n_uavs)
            covered = []
            for seed in seeds:
                _, _ = env.reset(seed=seed)
                starts = core.network_view().uavs
                covered.append(fly(env, seed, assign_targets(starts, ring, limits)))
            mean = float(np.mean(covered))
            if best is None or mean > best[0] + 1e-12:
                best = (mean, radius, z)
    assert best is not None  # the grids are non-empty (their schema)
    mean, radius, z = best
    return FlownDeployment(
        name,
        ring_positions(radius, z, e.n_uavs),
        {"train_coverage": mean, "radius_m": radius, "z_m": z},
    )
