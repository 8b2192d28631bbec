"""The local metric frame: east, north, up [m], origin at a city's centre."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import shapely

__all__ = ["LocalFrame"]


@dataclass(frozen=True)
class LocalFrame:
    """A transverse Mercator projection centred on ``(lat0, lon0)`` with unit scale.

    Over a 2 km region it matches the true east-north tangent plane to millimetres, and
    unlike a plane tangent at the centre it maps polygons to polygons exactly.

    Parameters
    ----------
    lat0, lon0
        Origin [deg], WGS84.
    """

    lat0: float
    lon0: float

    @cached_property
    def _transformer(self) -> Any:
        from pyproj import Transformer

        return Transformer.from_crs("EPSG:4326", self.proj4, always_xy=True)

    @property
    def proj4(self) -> str:
        return (
            f"+proj=tmerc +lat_0={self.lat0!r} +lon_0={self.lon0!r} +k=1 +x_0=0 +y_0=0 "
            f"+ellps=WGS84 +units=m +no_defs"
        )

    def to_local(self, geometry: Any) -> Any:
        """Project shapely geometry (or an array of it) from (lon, lat) [deg] to (x, y) [m]."""

        def project(coords: np.ndarray) -> np.ndarray:  # [n, 2]
            x, y = self._transformer.transform(coords[:, 0], coords[:, 1])
            return np.column_stack([x, y])

        return shapely.transform(geometry, project)

    def bounds_to_local(
        self, bounds: tuple[float, float, float, float]
    ) -> tuple[float, float, float, float]:
        """Local ``(xmin, ymin, xmax, ymax)`` [m] of a lon/lat box [deg] (its projected hull)."""
        lon_min, lat_min, lon_max, lat_max = bounds
        lon = np.array([lon_min, lon_max, lon_max, lon_min])
        lat = np.array([lat_min, lat_min, lat_max, lat_max])
        x, y = self._transformer.transform(lon, lat)
        return float(x.min()), float(y.min()), float(x.max()), float(y.max())

    def bounds_to_lonlat(
        self, bounds: tuple[float, float, float, float]
    ) -> tuple[float, float, float, float]:
        """``(lon_min, lat_min, lon_max, lat_max)`` [deg] of a local box [m]."""
        xmin, ymin, xmax, ymax = bounds
        x = np.array([xmin, xmax, xmax, xmin])
        y = np.array([ymin, ymin, ymax, ymax])
        lon, lat = self._transformer.transform(x, y, direction="INVERSE")
        return float(lon.min()), float(lat.min()), float(lon.max()), float(lat.max())
