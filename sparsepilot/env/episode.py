"""What an episode starts from: ground users, the UAVs' initial deployment, validity.

All randomness comes from the ``numpy.random.Generator`` passed in (the environment's
``np_random``), so the same seed gives the same users and start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..config import EpisodeParams
from ..errors import SceneError

__all__ = ["Obstacles", "sample_users", "initial_deployment", "invalid_placements"]


@dataclass(frozen=True)
class Obstacles:
    """Building footprints with their tops, for outdoor tests and invalid placements.

    Attributes
    ----------
    footprints
        ``[n]`` shapely Polygons, local ENU [m].
    heights_m
        ``[n]`` tops above ground [m].
    """

    footprints: np.ndarray
    heights_m: np.ndarray

    @classmethod
    def from_parts(cls, parts) -> Obstacles:
        """From a scene's parts table (``buildings.parquet``)."""
        return cls(
            np.asarray(parts["footprint"].to_numpy(), dtype=object),
            parts["height_m"].to_numpy(dtype=float),
        )

    def _tree(self) -> shapely.STRtree:
        return shapely.STRtree(self.footprints)

    def roof_at(self, xy: np.ndarray) -> np.ndarray:  # [m] [m], 0 outside every footprint
        """Height of the highest footprint containing each point."""
        xy = np.asarray(xy, float)
        top = np.zeros(len(xy))
        if len(self.footprints) == 0 or len(xy) == 0:
            return top
        point, part = self._tree().query(shapely.points(xy[:, :2]), predicate="within")
        np.maximum.at(top, point, self.heights_m[part])
        return top

    def indoor(self, xy: np.ndarray) -> np.ndarray:  # [m] bool
        xy = np.asarray(xy, float)
        inside = np.zeros(len(xy), bool)
        if len(self.footprints) and len(xy):
            point, _ = self._tree().query(shapely.points(xy[:, :2]), predicate="within")
            inside[point] = True
        return inside


def sample_users(
    rng: np.random.Generator,
    obstacles: Obstacles,
    half_size_m: float,
    params: EpisodeParams,
    max_rounds: int = 100,
) -> np.ndarray:  # [N_u, 2]
    """Outdoor ground users [m]: a hotspot share around Gaussian hotspots, the rest uniform.

    The layout (ours): ``n_hotspots`` centres uniform in ``|x|, |y| <= hotspot_extent_m``;
    each user is a hotspot user with probability ``hotspot_share`` (normal around a random
    hotspot, ``hotspot_std_m``) or uniform over the region; points inside a footprint or
    outside the region are drawn again.
    """
    h = half_size_m
    centres = rng.uniform(
        -params.hotspot_extent_m, params.hotspot_extent_m, size=(params.n_hotspots, 2)
    )
    users = np.zeros((0, 2))
    for _ in range(max_rounds):
        need = params.n_users - len(users)
        if need <= 0:
            break
        hot = rng.random(need) < params.hotspot_share
        draw = rng.uniform(-h, h, size=(need, 2))
        which = rng.integers(0, params.n_hotspots, size=need)
        draw[hot] = centres[which[hot]] + rng.normal(
            0, params.hotspot_std_m, size=(int(hot.sum()), 2)
        )
        keep = np.all(np.abs(draw) <= h, axis=1)
        keep[keep] = ~obstacles.indoor(draw[keep])
        users = np.concatenate([users, draw[keep]])
    if len(users) < params.n_users:
        raise SceneError(
            f"could not place {params.n_users} outdoor users in {max_rounds} "
            f"rounds: the region is almost all buildings; pick a larger region "
            f"(--bbox) or lower episode.n_users."
        )
    return users[: params.n_users]


def initial_deployment(
    rng: np.random.Generator, half_size_m: float, params: EpisodeParams
) -> np.ndarray:  # [M, 3]
    """The UAVs' start (ours): clustered low around a depot at the region's edge.

    The depot is ``initial_depot_radius_m`` from the centre in a random direction; each UAV
    is within ``initial_spread_m`` of it at a height in ``initial_z_m``. Far from most
    users and low, the network starts degraded, which is what coverage restoration needs.
    """
    angle = rng.uniform(0, 2 * np.pi)
    depot = params.initial_depot_radius_m * np.array([np.cos(angle), np.sin(angle)])
    r = params.initial_spread_m * np.sqrt(rng.random(params.n_uavs))
    phi = rng.uniform(0, 2 * np.pi, size=params.n_uavs)
    xy = depot + np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    xy = np.clip(xy, -half_size_m, half_size_m)
    z = rng.uniform(*params.initial_z_m, size=params.n_uavs)
    return np.column_stack([xy, z])


def invalid_placements(
    positions: np.ndarray, obstacles: Obstacles, params: EpisodeParams
) -> np.ndarray:  # [M] bool
    """Inside a footprint and below its top plus the safety margin (the paper's Sec. III-A)."""
    positions = np.asarray(positions, float)
    roof = obstacles.roof_at(positions[:, :2])
    return (roof > 0) & (positions[:, 2] < roof + params.safety_margin_m)
