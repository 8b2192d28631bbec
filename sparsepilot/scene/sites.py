"""Base-station sites: on a roof where one stands, else on a ground mast."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..cities import BSSite
from ..config import SceneParams
from ..errors import SceneError
from .footprints import Footprints

__all__ = ["BaseStation", "resolve_bs_sites", "auto_bs_sites"]

# The rule that chose the registry's sites (pipeline/cities.yaml), reused for new places.
_ROOF_RANGE_M = (15.0, 60.0)
_MIN_ROOF_AREA_M2 = 300.0
_ANCHOR_RADIUS = 0.45  # share of the region's half side


@dataclass(frozen=True)
class BaseStation:
    """A resolved base station, local ENU [m].

    Attributes
    ----------
    roof_part
        ``part_id`` of the roof it stands on, or -1 for a ground mast.
    """

    name: str
    x_m: float
    y_m: float
    z_m: float
    roof_part: int
    ref: str = ""

    @property
    def position(self) -> tuple[float, float, float]:
        return (self.x_m, self.y_m, self.z_m)


def resolve_bs_sites(
    sites: tuple[BSSite, ...], footprints: Footprints, params: SceneParams
) -> tuple[BaseStation, ...]:
    """Put each site's antenna ``bs_mast_height_m`` above the highest roof at (x, y)."""
    lo, hi = -params.region_half_size_m, params.region_half_size_m
    polygons = footprints.polygons()
    tree = shapely.STRtree(polygons)
    stations = []
    for site in sites:
        if not (lo < site.x_m < hi and lo < site.y_m < hi):
            raise SceneError(
                f"base station {site.name!r} at ({site.x_m}, {site.y_m}) m lies "
                f"outside the region [{lo}, {hi}] m; fix its site in the registry."
            )
        hits = tree.query(shapely.Point(site.x_m, site.y_m), predicate="within")
        if len(hits):
            top = hits[np.argmax(footprints.parts["height_m"].to_numpy()[hits])]
            z = float(footprints.parts["height_m"].iloc[top]) + params.bs_mast_height_m
            part = int(footprints.parts["part_id"].iloc[top])
        else:
            z, part = params.bs_ground_mast_height_m, -1
        stations.append(BaseStation(site.name, site.x_m, site.y_m, z, part, site.ref))
    return tuple(stations)


def auto_bs_sites(footprints: Footprints, half_size_m: float, n: int = 2) -> tuple[BSSite, ...]:
    """Sites for a place outside the registry, by the registry's own rule.

    Anchors at (-0.45 h, -0.35 h) and (0.45 h, 0.35 h) for a region of half side h (one
    BS: the centre); at each, the tallest roof of 15-60 m with at least 300 m^2 not under
    a taller part, within 0.45 h; a ground mast at the anchor where there is none.
    """
    anchors = [(0.0, 0.0)] if n == 1 else [(-0.45, -0.35), (0.45, 0.35)][:n]
    parts = footprints.parts
    height = parts["height_m"].to_numpy()
    ok = (
        (height >= _ROOF_RANGE_M[0])
        & (height <= _ROOF_RANGE_M[1])
        & (parts["area_m2"].to_numpy() >= _MIN_ROOF_AREA_M2)
    )
    polygons = footprints.polygons()
    tree = shapely.STRtree(polygons)
    points = shapely.get_coordinates(shapely.point_on_surface(polygons))
    sites = []
    for k, (ax, ay) in enumerate(anchors):
        anchor = np.array([ax, ay]) * half_size_m
        near = np.flatnonzero(ok & (np.hypot(*(points - anchor).T) < _ANCHOR_RADIUS * half_size_m))
        site = None
        for i in near[np.argsort(-height[near], kind="stable")]:
            # The antenna stands on the highest roof at its point: a point of this roof
            # under a taller part (a tower on a podium) would put it on the tower instead.
            over = [j for j in tree.query(polygons[i]) if height[j] > height[i]]
            free = (
                shapely.difference(polygons[i], shapely.union_all(polygons[over]))
                if over
                else polygons[i]
            )
            if free.area >= _MIN_ROOF_AREA_M2:
                x, y = shapely.get_coordinates(shapely.point_on_surface(free))[0]
                site = (x, y), f"roof of {height[i]:.1f} m"
                break
        (x, y), ref = site or (anchor, "ground mast")
        sites.append(BSSite(f"bs{k + 1}", round(float(x), 1), round(float(y), 1), ref))
    return tuple(sites)
