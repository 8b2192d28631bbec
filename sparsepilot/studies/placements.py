"""The perfect-information study's view of the environment: the candidate UAV positions,
each episode's hidden state at the start, and deployments flown within the limits.

Every function takes the environment as :func:`gymnasium.make` gives ``SparsePilot-v0``
and reads its privileged state (users, maps, obstacles) through ``env.unwrapped``
(:func:`~sparsepilot.env.sparsepilot_env.unwrap`).
Positions are [m] in the scene's local ENU frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from ..config import Params
from ..env.episode import invalid_placements
from ..env.sparsepilot_env import unwrap
from ..evaluation import oracle

__all__ = [
    "Episode",
    "candidate_positions",
    "read_episode",
    "covers_per_episode",
    "fly",
    "assign_targets",
    "depot_centres",
]


@dataclass(frozen=True)
class Episode:
    """One episode's hidden state at the start: what the oracles are given."""

    seed: int
    users: np.ndarray  # [N_u, 2] [m]
    cells: np.ndarray  # [N_u] flat map cells
    starts: np.ndarray  # [M, 3] [m]
    base: np.ndarray  # [N_u] bool, covered by the BSs
    static: float  # coverage of the initial deployment (the environment's own)


def candidate_positions(env: gym.Env, xy_m: float, z_m: float) -> np.ndarray:
    """``[n_c, 3]`` positions [m]: the lattice at ``xy_m`` over the region and at ``z_m``
    inside the altitude range, invalid placements left out."""
    core = unwrap(env)
    e, half = core.params.episode, core.half
    xs = np.arange(-np.floor(half / xy_m), np.floor(half / xy_m) + 1) * xy_m
    lo, hi = e.uav_z_range_m
    zs = np.arange(np.ceil(lo / z_m), np.floor(hi / z_m) + 1) * z_m
    grid = np.array([(x, y, z) for x in xs for y in xs for z in zs], float)
    return grid[~invalid_placements(grid, core.obstacles, e)]


def read_episode(env: gym.Env, seed: int) -> Episode:
    """The users, their map cells, the start and the BSs' coverage after ``reset(seed)``."""
    _, info = env.reset(seed=seed)
    core = unwrap(env)
    view = core.network_view()
    radio, threshold = core._radio, core.params.coverage.threshold_dbm  # the env's own maps
    cells = radio.grid.flat_index(view.users)
    bs = np.array([m.rss_at_cells(cells) for m in radio.bs_maps]).reshape(-1, len(cells))
    return Episode(
        seed,
        view.users,
        cells,
        view.uavs,
        oracle.base_coverage(bs, len(cells), threshold),
        float(info["coverage"]),
    )


def covers_per_episode(
    env: gym.Env, candidates: np.ndarray, episodes: list[Episode]
) -> tuple[list[np.ndarray], dict[str, int]]:
    """Each candidate's map read once (through the environment's provider) at every
    episode's users: ``[n_c, N_u]`` bool per episode, and how many maps were read and how
    many of them were computed (not in the memo)."""
    core = unwrap(env)
    provider, threshold = core._radio.provider, core.params.coverage.threshold_dbm
    provider.memory_maps = 64  # a sweep, not a rollout: keep memory flat
    cells = np.concatenate([ep.cells for ep in episodes])
    covers = np.empty((len(candidates), len(cells)), bool)
    before, computed = provider.misses, 0
    for c, position in enumerate(candidates):
        radio_map = provider.map_at(position)
        computed += not radio_map.metadata.get("cached", False)
        covers[c] = radio_map.rss_at_cells(cells) >= threshold
    bounds = np.cumsum([0] + [len(ep.cells) for ep in episodes])
    split = [covers[:, a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    return split, {"maps": provider.misses - before, "computed": computed}


def fly(env: gym.Env, seed: int, targets: np.ndarray) -> float:
    """Drive each UAV towards its row of ``targets`` ``[M, 3]`` within the limits for T
    steps from ``reset(seed)``; the final coverage the environment reports (NaN where a
    target is missing)."""
    if np.any(np.isnan(targets)):
        return float("nan")
    env.reset(seed=seed)
    core = unwrap(env)
    e = core.params.episode
    limits = np.array([e.max_dxy_m, e.max_dxy_m, e.max_dz_m])
    info: dict[str, Any] = {}
    for _ in range(e.horizon):
        action = np.clip((targets - core.network_view().uavs) / limits, -1.0, 1.0)
        _, _, _, _, info = env.step(action.ravel())
    return float(info["coverage"])


def assign_targets(starts: np.ndarray, targets: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """``[M, 3]`` the targets reordered so that UAV i flies to row i: the assignment with
    the fewest steps needed in all (per-axis distance over the per-step ``limits``, the
    largest axis), ties by distance. Blind: it uses only the UAVs' own positions."""
    from scipy.optimize import linear_sum_assignment

    d = np.abs(starts[:, None, :] - targets[None, :, :])  # [M, M, 3]
    cost = np.ceil((d / limits).max(axis=2) - 1e-9) + 1e-6 * np.linalg.norm(d, axis=2)
    rows, cols = linear_sum_assignment(cost)
    return targets[cols[np.argsort(rows)]]


def depot_centres(params: Params, angles: int = 720) -> np.ndarray:
    """``[angles, 3]`` depot centres [m] on the start circle (bearings 0, 90, 180 and 270
    degrees among them), at the middle of the start altitudes."""
    e = params.episode
    phi = np.arange(angles) * 2 * np.pi / angles
    z = np.full(angles, np.mean(e.initial_z_m))
    return np.column_stack(
        [e.initial_depot_radius_m * np.cos(phi), e.initial_depot_radius_m * np.sin(phi), z]
    )
