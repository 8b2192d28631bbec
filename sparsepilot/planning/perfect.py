"""The per-episode oracle within the movement limits, as a policy: it reads the episode's
true users at the start (privileged) and the twin's maps, assigns each UAV the candidate it
can reach in T steps that the greedy assignment (then single swaps) picks for the coverage
of those users, and flies there straight at up to the limits. It is the
perfect-information study's "oracle, reachable", flown, on any experiment's episodes: the
most a belief could be worth to a planner held to the limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from ..env.sparsepilot_env import unwrap
from ..env.view import NetworkView
from ..evaluation import oracle
from ..studies.placements import candidate_positions

__all__ = ["CityCovers", "city_covers_from_env", "ReachableOracle", "reachable_oracle_from_env"]


@dataclass(frozen=True)
class CityCovers:
    """Which map cells each candidate serves, bit-packed along the cells.

    Attributes
    ----------
    candidates
        ``[n_c, 3]`` valid UAV positions on the lattice [m].
    packed
        ``[n_c, ceil(n_cells / 8)]`` uint8: bit ``j`` of row i set where a UAV at candidate
        i serves map cell j (flat ``iy * n + ix``) at or above the threshold.
    """

    candidates: np.ndarray
    packed: np.ndarray

    def at_cells(self, cells: np.ndarray) -> np.ndarray:  # [n_c, len(cells)] bool
        cells = np.asarray(cells, np.int64)
        return ((self.packed[:, cells >> 3] >> (7 - (cells & 7)).astype(np.uint8)) & 1).astype(bool)


def city_covers_from_env(env: gym.Env) -> CityCovers:
    """The candidates of ``env``'s UAV-map lattice and every map cell each serves, each
    map read once through the environment's provider."""
    core = unwrap(env)
    p = core.params
    candidates = candidate_positions(env, p.radio.uav_lattice_xy_m, p.radio.uav_lattice_z_m)
    radio, threshold = core._radio, p.coverage.threshold_dbm
    cells = np.arange(radio.grid.n * radio.grid.n)
    provider = radio.provider
    kept, provider.memory_maps = provider.memory_maps, 64  # a sweep: keep memory flat
    packed = np.empty((len(candidates), (len(cells) + 7) // 8), np.uint8)
    for i, position in enumerate(candidates):
        packed[i] = np.packbits(provider.map_at(position).rss_at_cells(cells) >= threshold)
    provider.memory_maps = kept
    return CityCovers(candidates, packed)


@dataclass
class ReachableOracle:
    """The per-episode reachable oracle (module docstring) for one city.

    Attributes
    ----------
    name
        The method's key.
    city
        The city's candidates and their coverage of every map cell.
    cell_of
        Maps users ``[N_u, 2]`` [m] to their flat map cells (the environment's grid).
    base_at
        ``[N_u]`` bool of users the BSs serve, from their cells.
    horizon, max_dxy_m, max_dz_m, z_range_m
        T and the limits.
    """

    name: str
    city: CityCovers
    cell_of: Callable[[np.ndarray], np.ndarray]
    base_at: Callable[[np.ndarray], np.ndarray]
    horizon: int
    max_dxy_m: float
    max_dz_m: float
    z_range_m: tuple[float, float]
    _targets: np.ndarray | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator, view: NetworkView) -> None:
        cells = self.cell_of(view.users)
        covers = self.city.at_cells(cells)
        base = np.asarray(self.base_at(cells), bool)
        reach = oracle.reachable(
            self.city.candidates,
            view.uavs,
            self.horizon,
            self.max_dxy_m,
            self.max_dz_m,
            self.z_range_m,
        )
        indices, _ = oracle.greedy_assignment(covers, base, reach)
        indices = oracle.improve_by_swaps(covers, base, indices, allowed=reach)
        self._targets = np.where(
            indices[:, None] >= 0, self.city.candidates[np.maximum(indices, 0)], view.uavs
        )

    def act(self, observation: np.ndarray, view: NetworkView) -> np.ndarray:
        if self._targets is None:
            raise RuntimeError("the policy acts before its reset()")
        step = np.clip((self._targets - view.uavs) / view.limits, -1.0, 1.0)
        return step.ravel().astype(np.float32)


def reachable_oracle_from_env(env: gym.Env) -> ReachableOracle:
    """The reachable oracle of ``env``'s city."""
    core = unwrap(env)
    e, radio, threshold = core.params.episode, core._radio, core.params.coverage.threshold_dbm

    def base_at(cells: np.ndarray) -> np.ndarray:
        bs = np.array([m.rss_at_cells(cells) for m in radio.bs_maps]).reshape(-1, len(cells))
        return oracle.base_coverage(bs, len(cells), threshold)

    return ReachableOracle(
        "oracle-reach",
        city_covers_from_env(env),
        radio.grid.flat_index,
        base_at,
        e.horizon,
        e.max_dxy_m,
        e.max_dz_m,
        (float(e.uav_z_range_m[0]), float(e.uav_z_range_m[1])),
    )
