"""Scene features phi_scene (the paper's Sec. III-D): the morphology a policy sees of a city.

Raw values go to ``features.json`` with units; :data:`FEATURE_NAMES` and
:func:`normalised_features` give the fixed-size vector of the observation. The scales
are ours: they map typical downtowns (Raleigh to Manhattan) to about [0, 1].
"""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from .footprints import Footprints

__all__ = ["FEATURE_NAMES", "scene_features", "normalised_features"]

#: Feature name -> scale; the observation holds value / scale.
_SCALES = {
    "building_density_per_km2": 1000.0,
    "built_up_ratio": 1.0,
    "footprint_area_mean_m2": 2000.0,
    "footprint_area_median_m2": 2000.0,
    "footprint_area_std_m2": 5000.0,
    "footprint_area_p90_m2": 5000.0,
    "height_mean_m": 100.0,
    "height_median_m": 100.0,
    "height_std_m": 100.0,
    "height_p90_m": 200.0,
    "height_max_m": 400.0,
    "height_area_weighted_mean_m": 100.0,
}
FEATURE_NAMES = tuple(_SCALES)


def scene_features(footprints: Footprints, half_size_m: float) -> dict[str, Any]:
    """Morphology of the region ``[-h, h]^2``.

    Footprint statistics are per building (the union of its parts, [m^2]); height
    statistics per building (its tallest part, [m]); the built-up ratio is the share of
    the region's ground covered by any footprint, overlaps counted once.
    """
    parts = footprints.parts
    region_area = (2 * half_size_m) ** 2
    by_building = parts.groupby("building_id", sort=True)
    building_area = (
        by_building["footprint"]
        .agg(lambda geoms: shapely.union_all(np.asarray(geoms, dtype=object)).area)
        .to_numpy()
    )
    building_height = by_building["height_m"].max().to_numpy()
    built = shapely.union_all(footprints.polygons()).area
    features = {
        "building_density_per_km2": len(building_area) / (region_area / 1e6),
        "built_up_ratio": built / region_area,
        "footprint_area_mean_m2": float(building_area.mean()),
        "footprint_area_median_m2": float(np.median(building_area)),
        "footprint_area_std_m2": float(building_area.std()),
        "footprint_area_p90_m2": float(np.percentile(building_area, 90)),
        "height_mean_m": float(building_height.mean()),
        "height_median_m": float(np.median(building_height)),
        "height_std_m": float(building_height.std()),
        "height_p90_m": float(np.percentile(building_height, 90)),
        "height_max_m": float(building_height.max()),
        "height_area_weighted_mean_m": float(
            np.average(parts["height_m"], weights=parts["area_m2"])
        ),
    }
    return {k: round(float(v), 6) for k, v in features.items()}


def normalised_features(features: dict[str, Any]) -> np.ndarray:  # [len(FEATURE_NAMES)]
    """The feature vector of the observation, in :data:`FEATURE_NAMES` order."""
    return np.array([features[name] / _SCALES[name] for name in FEATURE_NAMES], dtype=np.float32)
