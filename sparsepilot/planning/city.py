"""What a planner knows of a city before any episode: the candidate UAV positions (the
UAV-map lattice), a fixed set of outdoor support points, and which of them each candidate
and the BSs cover, read once through the environment's own map provider."""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from ..env.sparsepilot_env import unwrap
from ..probing.cells import cell_of
from ..studies.placements import candidate_positions

__all__ = ["CityMaps", "city_maps_from_env"]


@dataclass(frozen=True)
class CityMaps:
    """A city's candidates and support points (local ENU [m]).

    Attributes
    ----------
    candidates
        ``[n_c, 3]`` valid UAV positions on the lattice.
    support
        ``[n_s, 2]`` outdoor points on a square lattice over the region: where the
        expected coverage is evaluated.
    support_cells
        ``[n_s]`` each support point's probing cell.
    covers
        ``[n_c, n_s]`` bool: a UAV at candidate i serves support point j at or above the
        coverage threshold.
    base
        ``[n_s]`` bool: the BSs alone serve support point j.
    outdoor
        ``[N_g * N_g]`` each probing cell's outdoor share (of the support lattice's points).
    """

    candidates: np.ndarray
    support: np.ndarray
    support_cells: np.ndarray
    covers: np.ndarray
    base: np.ndarray
    outdoor: np.ndarray


def city_maps_from_env(env: gym.Env, support_m: float) -> CityMaps:
    """The city of ``env`` (``SparsePilot-v0``, any wrappers): candidates on the UAV-map
    lattice (``radio.uav_lattice_xy_m``, ``uav_lattice_z_m``), support points every
    ``support_m`` [m] (cell centres of that lattice), each candidate's map read once."""
    core = unwrap(env)
    p, half = core.params, core.half
    n = int(round(2 * half / support_m))
    axis = -half + (np.arange(n) + 0.5) * (2 * half / n)
    grid = np.array([(x, y) for y in axis for x in axis])  # [n * n, 2]
    indoor = core.obstacles.indoor(grid)
    g = p.probing.grid_size
    cells_all = cell_of(grid, half, g)
    outdoor = np.bincount(cells_all[~indoor], minlength=g * g) / np.maximum(
        np.bincount(cells_all, minlength=g * g), 1
    )
    support = grid[~indoor]
    candidates = candidate_positions(env, p.radio.uav_lattice_xy_m, p.radio.uav_lattice_z_m)
    radio, threshold = core._radio, p.coverage.threshold_dbm
    map_cells = radio.grid.flat_index(support)
    provider = radio.provider
    kept, provider.memory_maps = provider.memory_maps, 64  # a sweep: keep memory flat
    covers = np.empty((len(candidates), len(support)), bool)
    for i, position in enumerate(candidates):
        covers[i] = provider.map_at(position).rss_at_cells(map_cells) >= threshold
    provider.memory_maps = kept
    base = np.zeros(len(support), bool)
    for bs in radio.bs_maps:
        base |= bs.rss_at_cells(map_cells) >= threshold
    return CityMaps(candidates, support, cells_all[~indoor], covers, base, outdoor)
