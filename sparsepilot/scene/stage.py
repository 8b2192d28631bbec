"""The scene stage as the CLI and DVC run it: fetch, build, import, each to artifacts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..cities import Place
from ..config import SceneParams
from ..errors import OSMUnavailableError
from .build import (
    Scene,
    clip_raw_to_fetch_area,
    scene_from_raw,
    scene_from_scene_xml,
    scene_params_for,
)
from .export import read_raw_buildings, write_raw_buildings, write_scene
from .frame import LocalFrame
from .osm import (
    OSM_DIR_ENV,
    RawBuildings,
    osm_file_for_city,
    raw_buildings_from_file,
    raw_buildings_from_osmnx,
)

__all__ = ["ArtifactLayout", "fetch_osm", "build_scene", "import_scene"]

Report = Callable[[str], None]


def _silent(_: str) -> None:
    pass


@dataclass(frozen=True)
class ArtifactLayout:
    """Where the scene stage keeps its artifacts under an ``artifacts/`` root."""

    root: Path

    def osm(self, name: str) -> Path:
        return self.root / "osm" / name

    def scene(self, name: str) -> Path:
        return self.root / "scenes" / name


def _raw_for(place: Place, params: SceneParams, osm_file: Path | None, osm_dir: Path | None,
             report: Report) -> RawBuildings:
    path = osm_file or osm_file_for_city(place.name, osm_dir)
    if path is not None:
        report(f"reading {path}")
        return raw_buildings_from_file(path)
    reach = params.region_half_size_m + params.fetch_margin_m
    report(f"downloading OSM buildings around {place.center} (osmnx, Overpass)")
    try:
        return raw_buildings_from_osmnx(*place.center, reach, params.overpass_date)
    except OSMUnavailableError as exc:
        hint = "" if osm_dir is None else f" (${OSM_DIR_ENV}={osm_dir} has no {place.name}.*)"
        raise OSMUnavailableError(f"{exc}{hint}") from exc


def fetch_osm(place: Place, params: SceneParams, layout: ArtifactLayout, *,
              osm_file: Path | None = None, osm_dir: Path | None = None,
              report: Report = _silent) -> dict[str, Any]:
    """Get the place's OSM buildings (file, directory, or Overpass) and cache them.

    Returns the manifest of ``artifacts/osm/<name>/``.
    """
    params = scene_params_for(place, params)
    raw = clip_raw_to_fetch_area(_raw_for(place, params, osm_file, osm_dir, report), place,
                                 params)
    query = {"center": list(place.center), "region_half_size_m": params.region_half_size_m,
             "fetch_margin_m": params.fetch_margin_m, "overpass_date": params.overpass_date,
             "frame": LocalFrame(*place.center).proj4}
    return write_raw_buildings(raw, layout.osm(place.name), query)


def build_scene(place: Place, params: SceneParams, layout: ArtifactLayout, *,
                osm_file: Path | None = None, osm_dir: Path | None = None,
                refetch: bool = False, report: Report = _silent) -> tuple[Scene, dict[str, Any]]:
    """OSM buildings to scene artifacts, fetching first unless a cached fetch exists.

    A given ``osm_file`` or ``refetch`` always fetches again.
    """
    cached = layout.osm(place.name)
    if refetch or osm_file is not None or not (cached / "manifest.json").is_file():
        fetch_osm(place, params, layout, osm_file=osm_file, osm_dir=osm_dir, report=report)
    else:
        report(f"using the cached OSM fetch in {cached}")
    raw = read_raw_buildings(cached)
    report("cleaning footprints and extruding")
    scene = scene_from_raw(raw, place, params)
    from ..artifacts import sha256_file

    inputs = {"osm_raw_sha256": sha256_file(cached / "buildings_raw.parquet")}
    report(f"writing {layout.scene(place.name)}")
    return scene, write_scene(scene, layout.scene(place.name), inputs)


def import_scene(place: Place, params: SceneParams, layout: ArtifactLayout, xml_path: Path,
                 *, report: Report = _silent) -> tuple[Scene, dict[str, Any]]:
    """An existing Sionna/Mitsuba scene to scene artifacts."""
    report(f"importing {xml_path}")
    scene = scene_from_scene_xml(xml_path, place, params)
    report(f"writing {layout.scene(place.name)}")
    return scene, write_scene(scene, layout.scene(place.name), {})

