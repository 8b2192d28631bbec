"""Building footprints in the local frame: OSM elements to clean, extrudable parts.

A *part* is one prism: a valid polygon (holes kept) with a base and a top. A *building*
groups parts (an OSM outline and its ``building:part`` pieces, or the roof levels of one
imported mesh). Both the OSM path and the scene importer end in :class:`Footprints`, so
the mesh, the features and the invalid-placement checks treat every city alike.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import shapely
from shapely.geometry import Polygon
from shapely.strtree import STRtree

from ..config import SceneParams
from ..errors import NoBuildingsError
from ..frame import LocalFrame
from ..itu import osm_material
from .heights import HeightResult, height_from_tags
from .osm import RawBuildings

__all__ = ["REPAIR_PREFIXES", "PART_COLUMNS", "Footprints", "clean_parts", "footprints_from_raw"]

#: Prefixes of the ``counts`` keys that report a repair or a drop (the rest is information).
REPAIR_PREFIXES = (
    "repaired_",
    "dropped_",
    "clipped_",
    "exploded_",
    "outlines_replaced",
    "unclosed_",
    "missing_",
    "unassembled_",
)

#: Columns of the parts table, in ``buildings.parquet`` order.
PART_COLUMNS = (
    "part_id",
    "building_id",
    "ref",
    "is_part",
    "footprint",
    "base_m",
    "height_m",
    "height_source",
    "area_m2",
    "source_material",
    "wall_material",
    "roof_material",
)


@dataclass(frozen=True)
class Footprints:
    """The cleaned parts of a scene, local ENU [m].

    Attributes
    ----------
    parts
        One row per prism, columns :data:`PART_COLUMNS`; ``footprint`` holds shapely
        Polygons, ``height_m``/``base_m`` are above ground [m]; ``wall_material`` and
        ``roof_material`` are the ITU materials of its walls and of its roof (and floor),
        ``itu_<kind>``; ``source_material`` is what the input said.
    counts
        What cleaning did: repairs, drops and their reasons.
    """

    parts: pd.DataFrame
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def n_buildings(self) -> int:
        return int(self.parts["building_id"].nunique())

    @property
    def height_sources(self) -> dict[str, int]:
        """Parts per height source (``height``, ``levels``, ``default``, ``mesh``, ...)."""
        return {k: int(v) for k, v in sorted(Counter(self.parts["height_source"]).items())}

    def polygons(self) -> np.ndarray:  # [n_parts] of shapely Polygon
        return np.asarray(self.parts["footprint"].to_numpy(), dtype=object)


def _polygons_of(geom: Any) -> list[Polygon]:
    """The polygons of any geometry (GeometryCollections from make_valid included)."""
    if geom is None or geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [p for g in getattr(geom, "geoms", []) for p in _polygons_of(g)]


def clean_parts(records: list[dict[str, Any]], params: SceneParams) -> Footprints:
    """Repair, clip to the region, explode, drop slivers; number parts and buildings.

    Parameters
    ----------
    records
        Dicts with keys ``building_key`` (any sortable id of the building), ``ref``,
        ``is_part``, ``geometry`` (local ENU [m]), ``base_m``, ``height_m``,
        ``height_source``, ``source_material``, and optionally ``wall_material`` and
        ``roof_material`` (``itu_<kind>``; missing or None: ``params.building_material``).
    params
        The scene section (region, sliver thresholds).

    Raises
    ------
    NoBuildingsError
        If no part survives.
    """
    counts: Counter[str] = Counter()
    region = shapely.box(*params.region_bounds)
    rows: list[dict[str, Any]] = []
    for rec in records:
        geom = rec["geometry"]
        if geom is None or geom.is_empty:
            counts["dropped_no_geometry"] += 1
            continue
        if not geom.is_valid:
            geom = shapely.make_valid(geom)
            counts["repaired_invalid_geometry"] += 1
        # Snapping away float noise keeps coincident edges coincident after clipping.
        geom = shapely.set_precision(geom, 0.001)
        if geom.is_empty:  # thinner than the grid
            counts["dropped_slivers"] += 1
            continue
        if not geom.intersects(region):
            counts["dropped_outside_region"] += 1
            continue
        if not region.contains(geom):
            geom = geom.intersection(region)
            counts["clipped_at_region_edge"] += 1
        pieces = _polygons_of(geom)
        if len(pieces) > 1:
            counts["exploded_multipolygons"] += 1
        for piece in pieces:
            rows.append({**rec, "geometry": shapely.orient_polygons(piece)})

    if rows:
        geoms = np.array([r["geometry"] for r in rows], dtype=object)
        area = shapely.area(geoms)
        thin = shapely.is_empty(shapely.buffer(geoms, -params.min_footprint_width_m / 2))
        keep = (area >= params.min_footprint_area_m2) & ~thin
        counts["dropped_slivers"] += int((~keep).sum())
        rows = [r for r, k in zip(rows, keep) if k]
    if not rows:
        raise NoBuildingsError(
            "no building footprint remains inside the region after "
            "cleaning; check the centre, the region size or the input file."
        )

    rows.sort(key=lambda r: (str(r["building_key"]), r["base_m"], r["geometry"].wkb))
    building_ids = {
        key: i for i, key in enumerate(dict.fromkeys(str(r["building_key"]) for r in rows))
    }
    parts = pd.DataFrame(
        {
            "part_id": np.arange(len(rows), dtype=np.int64),
            "building_id": np.array(
                [building_ids[str(r["building_key"])] for r in rows], dtype=np.int64
            ),
            "ref": [str(r["ref"]) for r in rows],
            "is_part": np.array([bool(r["is_part"]) for r in rows]),
            "footprint": [r["geometry"] for r in rows],
            "base_m": np.array([r["base_m"] for r in rows], dtype=np.float64),
            "height_m": np.array([r["height_m"] for r in rows], dtype=np.float64),
            "height_source": [str(r["height_source"]) for r in rows],
            "area_m2": shapely.area(np.array([r["geometry"] for r in rows], dtype=object)),
            "source_material": [str(r["source_material"]) for r in rows],
            "wall_material": [
                str(r.get("wall_material") or params.building_material) for r in rows
            ],
            "roof_material": [
                str(r.get("roof_material") or params.building_material) for r in rows
            ],
        },
        columns=list(PART_COLUMNS),
    )
    return Footprints(parts, dict(sorted(counts.items())))


def footprints_from_raw(
    raw: RawBuildings, frame: LocalFrame, params: SceneParams, default_height_m: float
) -> Footprints:
    """Clean OSM buildings into parts: heights, ``building:part`` resolution, cleaning.

    An outline that has ``building:part`` pieces inside it is replaced by them (the
    Simple 3D Buildings rule), so no volume is counted twice; what of the outline the
    parts leave uncovered is kept at the outline's height. Parts without a height of
    their own take their outline's.

    Walls get the ITU material of ``building:material`` where it is one
    (:data:`sparsepilot.itu.OSM_MATERIALS`), roofs that of ``roof:material``, else the
    walls'; a part without a tag of its own takes its outline's; the rest get
    ``params.building_material``. ``counts`` has ``material_tag_itu`` (walls from a tag),
    ``material_tag_not_itu`` (a tag with no ITU counterpart) and ``material_untagged``,
    per part kept.
    """
    counts: Counter[str] = Counter(raw.counts)
    local = frame.to_local(np.array(raw.geometry, dtype=object))
    outlines: list[int] = []
    parts: list[int] = []
    for i, tags in enumerate(raw.tags):
        is_outline = tags.get("building", "no") != "no" and tags.get("building:part", "no") == "no"
        (outlines if is_outline else parts).append(i)

    def ref(i: int) -> str:
        return f"{raw.osm_type[i]}/{raw.osm_id[i]}"

    def heights(i: int, parent: float | None = None) -> HeightResult:
        result = height_from_tags(
            raw.tags[i],
            level_height_m=params.level_height_m,
            default_height_m=default_height_m,
            max_height_m=params.max_building_height_m,
            parent_height_m=parent,
        )
        counts.update(f"repaired_tag_{key}" for key in result.repaired)
        return result

    def materials(i: int, parent: dict[str, Any] | None = None) -> dict[str, Any]:
        """Walls' and roof's materials from the tags (a part's, else its outline's)."""
        tags, parent = raw.tags[i], parent or {}
        tag = tags.get("building:material") or parent.get("tag")
        roof_tag = tags.get("roof:material") or parent.get("roof_tag")
        walls = osm_material(tag)
        return {
            "tag": tag,
            "roof_tag": roof_tag,
            "source_material": f"osm:{tag}" if tag else "osm",
            "wall_material": walls,
            "roof_material": osm_material(roof_tag) or walls,
        }

    def usable(geom: Any) -> bool:
        return geom is not None and not geom.is_empty

    valid_outlines = [i for i in outlines if usable(local[i])]
    outline_geoms = [shapely.make_valid(local[i]) for i in valid_outlines]
    tree = STRtree(outline_geoms) if outline_geoms else None
    parent_of: dict[int, int] = {}
    for i in parts:
        if tree is None or not usable(local[i]):
            continue
        point = shapely.make_valid(local[i]).representative_point()
        hits = [h for h in tree.query(point, predicate="within")]
        if hits:
            # The smallest enclosing outline is the part's own building.
            parent_of[i] = valid_outlines[min(hits, key=lambda h: outline_geoms[h].area)]
    children: dict[int, list[int]] = {}
    for part, parent in parent_of.items():
        children.setdefault(parent, []).append(part)

    records: list[dict[str, Any]] = []
    for i in outlines:
        h = heights(i)
        m = materials(i)
        if i in children:
            counts["outlines_replaced_by_parts"] += 1
            covered = shapely.union_all([shapely.make_valid(local[c]) for c in children[i]])
            geom = shapely.make_valid(local[i]).difference(covered)
        else:
            geom = local[i]
        # An outline its parts cover entirely leaves only float noise: nothing to keep.
        if i not in children or geom.area >= params.min_footprint_area_m2:
            records.append(
                {
                    "building_key": ref(i),
                    "ref": ref(i),
                    "is_part": False,
                    "geometry": geom,
                    "base_m": h.base_m,
                    "height_m": h.height_m,
                    "height_source": h.source,
                    **m,
                }
            )
        for c in children.get(i, []):
            parent_height = h.height_m if h.source != "default" else None
            hc = heights(c, parent_height)
            records.append(
                {
                    "building_key": ref(i),
                    "ref": ref(c),
                    "is_part": True,
                    "geometry": local[c],
                    "base_m": hc.base_m,
                    "height_m": hc.height_m,
                    "height_source": hc.source,
                    **materials(c, m),
                }
            )
    for i in parts:
        if i not in parent_of:
            h = heights(i)
            records.append(
                {
                    "building_key": ref(i),
                    "ref": ref(i),
                    "is_part": True,
                    "geometry": local[i],
                    "base_m": h.base_m,
                    "height_m": h.height_m,
                    "height_source": h.source,
                    **materials(i),
                }
            )
    cleaned = clean_parts(records, params)
    counts.update(cleaned.counts)
    source = cleaned.parts["source_material"]
    tagged = source != "osm"
    itu = tagged & source.str.removeprefix("osm:").map(lambda v: osm_material(v) is not None)
    counts["material_tag_itu"] = int(itu.sum())
    counts["material_tag_not_itu"] = int((tagged & ~itu).sum())
    counts["material_untagged"] = int((~tagged).sum())
    return Footprints(cleaned.parts, dict(sorted(counts.items())))
