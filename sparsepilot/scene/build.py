"""The scene stage: a place and its buildings (from OSM or an existing scene) to a Scene."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import shapely

from ..cities import Place
from ..config import SceneParams
from ..errors import OSMFileError
from ..frame import LocalFrame
from .features import scene_features
from .footprints import Footprints, footprints_from_raw
from .importer import OriginalSurfaces, footprints_from_scene_xml, surfaces_from_scene_xml
from .mesh import SceneMesh, mesh_from_parts
from .osm import RawBuildings
from .sites import BaseStation, auto_bs_sites, resolve_bs_sites

__all__ = [
    "Scene",
    "scene_params_for",
    "clip_raw_to_fetch_area",
    "scene_from_raw",
    "scene_from_scene_xml",
]


@dataclass(frozen=True)
class Scene:
    """A city scene in the local ENU frame [m], ready to be written as artifacts.

    Attributes
    ----------
    place
        The place it shows.
    params
        The scene parameters it was built with (region size included).
    footprints
        Building parts with heights and their sources.
    base_stations
        Resolved BS antennas.
    source
        Provenance: ``{"kind": "osm" | "import", ...}`` with the inputs' details.
    counts
        Repairs and drops, from every step.
    surfaces
        For a scene imported with ``scene.surfaces: original``: the XML's own surfaces,
        which the mesh then is (the radio engines trace them; the footprints, extruded
        from the same XML, still give the buildings). None: the mesh is the footprints'
        extrusion.
    """

    place: Place
    params: SceneParams
    footprints: Footprints
    base_stations: tuple[BaseStation, ...]
    source: dict[str, Any] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    surfaces: OriginalSurfaces | None = None

    @property
    def half_size_m(self) -> float:
        return self.params.region_half_size_m

    @cached_property
    def radio_materials(self) -> tuple[tuple[str, float], ...]:
        """The scene's radio materials ``(itu name, slab thickness [m])``, the index of
        :attr:`SceneMesh.radio`: the ground's, ``scene.building_material``, then every
        other material of a wall or roof, sorted. Every building material has the slab
        thickness ``scene.building_thickness_m``. With original surfaces, theirs."""
        if self.surfaces is not None:
            return self.surfaces.materials
        p, parts = self.params, self.footprints.parts
        used = set(parts["wall_material"]) | set(parts["roof_material"])
        others = sorted(used - {p.building_material})
        return (
            (p.ground_material, p.ground_thickness_m),
            *((m, p.building_thickness_m) for m in [p.building_material, *others]),
        )

    @cached_property
    def mesh(self) -> SceneMesh:
        """What the radio engines trace: the original surfaces, else the extrusion of the
        footprints on a ground plane over the region."""
        if self.surfaces is not None:
            return self.surfaces.mesh
        parts = self.footprints.parts
        index = {name: i for i, (name, _) in enumerate(self.radio_materials)}
        return mesh_from_parts(
            self.footprints.polygons(),
            parts["base_m"].to_numpy(),
            parts["height_m"].to_numpy(),
            self.params.region_bounds,
            parts["wall_material"].map(index).to_numpy(),
            parts["roof_material"].map(index).to_numpy(),
        )

    @cached_property
    def features(self) -> dict[str, Any]:
        return scene_features(self.footprints, self.half_size_m)

    @property
    def summary(self) -> dict[str, Any]:
        """Counts for the manifest and ``scenes show``; ``radio_materials``, the table
        the mesh's per-face ``radio_material`` indexes; ``materials``, parts per wall
        and per roof material."""
        parts = self.footprints.parts
        return {
            "buildings": self.footprints.n_buildings,
            "parts": len(parts),
            "height_sources": self.footprints.height_sources,
            "built_up_ratio": self.features["built_up_ratio"],
            "surfaces": "extruded" if self.surfaces is None else "original",
            "triangles": self.mesh.n_triangles,
            "base_stations": len(self.base_stations),
            "counts": self.counts,
            "radio_materials": [{"name": n, "thickness_m": t} for n, t in self.radio_materials],
            "materials": {
                surface: {
                    k: int(v)
                    for k, v in sorted(parts[f"{surface}_material"].value_counts().items())
                }
                for surface in ("wall", "roof")
            },
        }


def scene_params_for(place: Place, params: SceneParams) -> SceneParams:
    """The scene parameters with the place's own region size, where it has one (``--bbox``).

    That size is used as the place gives it: ``sparsepilot scenes build`` has rounded it to
    whole radio cells (:func:`sparsepilot.cities.snap_region`); from Python, make the place
    with ``custom_place(..., cell_size_m=params.radio.cell_size_m)`` for the same.
    """
    if place.region_half_size_m is None:
        return params
    return replace(params, region_half_size_m=place.region_half_size_m)


def _with_sites(
    place: Place, params: SceneParams, footprints: Footprints
) -> tuple[BaseStation, ...]:
    sites = place.base_stations or auto_bs_sites(footprints, params.region_half_size_m)
    return resolve_bs_sites(sites, footprints, params)


def clip_raw_to_fetch_area(raw: RawBuildings, place: Place, params: SceneParams) -> RawBuildings:
    """Keep the elements that reach into the region plus the fetch margin.

    Raises
    ------
    OSMFileError
        If the data covers less than ``scene.min_osm_coverage`` of the region; the
        message shows the data's own extent and how to build the place it does cover.
    """
    frame = LocalFrame(*place.center)
    coverage = raw.coverage_of(frame, params.region_half_size_m)
    if coverage < params.min_osm_coverage:
        extent = raw.extent
        shown = (
            "no building geometry"
            if extent is None
            else (f"lat {extent[1]:.5f}..{extent[3]:.5f}, lon {extent[0]:.5f}..{extent[2]:.5f}")
        )
        centre = "" if extent is None else _covered_area_hint(extent, params.min_osm_coverage)
        raise OSMFileError(
            f"the OSM data ({raw.source.get('path', raw.source.get('kind'))}) covers "
            f"{coverage:.0%} of the {2 * params.region_half_size_m:.0f} m region around "
            f"{place.center} of '{place.name}' (at least {params.min_osm_coverage:.0%} "
            f"needed); its buildings span {shown}.{centre}"
        )
    reach = params.region_half_size_m + params.fetch_margin_m
    box = shapely.box(*frame.bounds_to_lonlat((-reach, -reach, reach, reach)))
    keep = [i for i, g in enumerate(raw.geometry) if g is None or g.intersects(box)]
    counts = {
        **raw.counts,
        "outside_fetch_area": len(raw) - len(keep),
        "region_coverage_permille": int(round(coverage * 1000)),
    }
    return RawBuildings(
        tuple(raw.osm_type[i] for i in keep),
        tuple(raw.osm_id[i] for i in keep),
        tuple(raw.tags[i] for i in keep),
        tuple(raw.geometry[i] for i in keep),
        raw.source,
        counts,
    )


def _covered_area_hint(extent: tuple[float, float, float, float], min_coverage: float) -> str:
    """How to build the area the data covers: a ``--bbox`` of its extent, rounded outward
    to 1e-5 deg (about a metre); the scene stage makes the region of a box a square of
    whole radio cells around it (:func:`sparsepilot.cities.snap_region`), so the
    suggestion leads to a scene that also has radio maps."""
    import math

    lon_min, lat_min, lon_max, lat_max = extent
    south, west = math.floor(lat_min * 1e5) / 1e5, math.floor(lon_min * 1e5) / 1e5
    north, east = math.ceil(lat_max * 1e5) / 1e5, math.ceil(lon_max * 1e5) / 1e5
    north, east = max(north, south + 1e-5), max(east, west + 1e-5)
    hint = (
        f" To build the area it does cover: --name NAME --bbox "
        f"{south:.5f},{west:.5f},{north:.5f},{east:.5f}"
    )
    x0, y0, x1, y1 = LocalFrame((south + north) / 2, (west + east) / 2).bounds_to_local(
        (west, south, east, north)
    )
    share = (x1 - x0) * (y1 - y0) / max(x1 - x0, y1 - y0) ** 2  # of the square around it
    if share < min_coverage:
        # Below the share with a margin: rounding the region to whole cells grows it.
        lower = max(math.floor(share * 800) / 1000, 0.001)
        hint += (
            f" with --set scene.min_osm_coverage={lower:g} (the buildings span a "
            f"strip, {share:.0%} of the square region around it)"
        )
    return hint + "."


def scene_from_raw(raw: RawBuildings, place: Place, params: SceneParams) -> Scene:
    """Build a scene from OSM buildings: project, clean, resolve heights, place BSs."""
    params = scene_params_for(place, params)
    footprints = footprints_from_raw(
        raw, LocalFrame(*place.center), params, place.default_building_height_m
    )
    return Scene(
        place,
        params,
        footprints,
        _with_sites(place, params, footprints),
        {"kind": "osm", "fetch": raw.source},
        footprints.counts,
    )


def scene_from_scene_xml(xml_path: str | Path, place: Place, params: SceneParams) -> Scene:
    """Import an existing Sionna/Mitsuba scene of the place (see :mod:`.importer`)."""
    params = scene_params_for(place, params)
    imported = footprints_from_scene_xml(xml_path, params, place.default_building_height_m)
    source = {
        "kind": "import",
        "xml": str(Path(xml_path).resolve()),
        "origin": place.scene.origin if place.scene else "user-supplied scene",
        "shift_m": [round(v, 3) for v in imported.shift_m],
        "had_ground_plane": imported.has_ground,
        "inputs_sha256": imported.inputs,
    }
    footprints = imported.footprints
    # The XML's own surfaces are a twin only where they stand on flat ground at z = 0, where
    # users (at radio.rx_height_m) and UAV altitudes are measured: a scene on terrain has
    # its buildings metres above that plane, with no ground under them.
    flat = imported.ground_p90_m <= params.original_max_ground_m
    source["ground_p90_m"] = round(imported.ground_p90_m, 2)
    source["surfaces"] = "original" if params.surfaces == "original" and flat else "extruded"
    surfaces = (
        surfaces_from_scene_xml(xml_path, imported.shift_m, params)
        if source["surfaces"] == "original"
        else None
    )
    return Scene(
        place,
        params,
        footprints,
        _with_sites(place, params, footprints),
        source,
        imported.counts,
        surfaces,
    )
