"""The scene stage as the CLI and DVC run it: fetch, build, import, each to artifacts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..artifacts import (
    MANIFEST,
    ArtifactLayout,
    atomic_directory,
    read_manifest,
    sha256_file,
    write_manifest,
)
from ..cities import Place
from ..config import SceneParams
from ..errors import OSMUnavailableError, SceneImportError
from ..frame import LocalFrame
from .build import (
    Scene,
    clip_raw_to_fetch_area,
    scene_from_raw,
    scene_from_scene_xml,
    scene_params_for,
)
from .export import read_raw_buildings, read_scene, write_raw_buildings, write_scene
from .footprints import REPAIR_PREFIXES
from .osm import (
    OSM_DIR_ENV,
    RawBuildings,
    osm_file_for_city,
    raw_buildings_from_file,
    raw_buildings_from_osmnx,
)
from .sites import BaseStation

__all__ = [
    "SOURCES",
    "fetch_osm",
    "fetched_elements",
    "record_scene_source",
    "build_scene",
    "import_scene",
    "SceneSummary",
    "scene_summary",
]

#: Where a scene comes from: an OSM download (osmnx), local OSM files, or an existing
#: Sionna/Mitsuba scene.
SOURCES = ("osm", "local", "scene")
SCENE_SOURCE_STAGE = "scene-source"

Report = Callable[[str], None]


def _silent(_: str) -> None:
    pass


def _raw_for(
    place: Place, params: SceneParams, osm_file: Path | None, osm_dir: Path | None, report: Report
) -> RawBuildings:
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


def fetch_osm(
    place: Place,
    params: SceneParams,
    layout: ArtifactLayout,
    *,
    osm_file: Path | None = None,
    osm_dir: Path | None = None,
    report: Report = _silent,
) -> dict[str, Any]:
    """Get the place's OSM buildings (file, directory, or Overpass) and cache them.

    Returns the manifest of ``artifacts/osm/<name>/``.
    """
    params = scene_params_for(place, params)
    raw = clip_raw_to_fetch_area(_raw_for(place, params, osm_file, osm_dir, report), place, params)
    query = {
        "center": list(place.center),
        "region_half_size_m": params.region_half_size_m,
        "fetch_margin_m": params.fetch_margin_m,
        "overpass_date": params.overpass_date,
        "frame": LocalFrame(*place.center).proj4,
    }
    return write_raw_buildings(raw, layout.osm(place.name), query)


def fetched_elements(manifest: dict[str, Any]) -> int:
    """The number of OSM elements a :func:`fetch_osm` manifest records."""
    return int(manifest["summary"]["elements"])


def _scene_files(xml_path: Path) -> dict[str, str]:
    """The scene XML and every file of its folder's meshes, by path relative to the XML's
    folder, with their SHA-256."""
    folder = xml_path.parent
    paths = [xml_path] + sorted(p for p in (folder / "meshes").rglob("*") if p.is_file())
    return {p.relative_to(folder).as_posix(): sha256_file(p) for p in paths}


def record_scene_source(place: Place, xml_path: Path, layout: ArtifactLayout) -> dict[str, Any]:
    """The fetch step for an existing scene: record which scene XML (and the hashes of it
    and its meshes) the build step imports, in ``artifacts/osm/<name>/``. Nothing is copied.
    """
    xml_path = Path(xml_path).resolve()
    if not xml_path.is_file():
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} does not exist; pass the scene folder with --scene-dir."
        )
    with atomic_directory(layout.osm(place.name)) as tmp:
        return write_manifest(
            tmp,
            stage=SCENE_SOURCE_STAGE,
            inputs={"scene_xml": str(xml_path), "files": _scene_files(xml_path)},
            params={},
            summary={"place": place.name},
        )


def _recorded_scene_xml(directory: Path) -> Path | None:
    """The scene XML a scene-source record names (its files verified), or None for an OSM
    fetch."""
    manifest = read_manifest(directory)
    if manifest.get("stage") != SCENE_SOURCE_STAGE:
        return None
    xml_path = Path(manifest["inputs"]["scene_xml"])
    if not xml_path.is_file() or _scene_files(xml_path) != manifest["inputs"]["files"]:
        raise SceneImportError(
            f"the scene recorded in {directory} ({xml_path}) is missing or "
            f"has changed since it was fetched; run 'sparsepilot scenes "
            f"fetch --source scene' again."
        )
    return xml_path


def build_scene(
    place: Place,
    params: SceneParams,
    layout: ArtifactLayout,
    *,
    osm_file: Path | None = None,
    osm_dir: Path | None = None,
    refetch: bool = False,
    report: Report = _silent,
) -> tuple[Scene, dict[str, Any]]:
    """OSM buildings to scene artifacts, fetching first unless a cached fetch exists.

    A given ``osm_file`` or ``refetch`` always fetches again. A cached fetch that records
    an existing scene (:func:`record_scene_source`) imports that scene.
    """
    cached = layout.osm(place.name)
    if not refetch and osm_file is None and (cached / MANIFEST).is_file():
        xml_path = _recorded_scene_xml(cached)
        if xml_path is not None:
            return import_scene(place, params, layout, xml_path, report=report)
    if refetch or osm_file is not None or not (cached / MANIFEST).is_file():
        fetch_osm(place, params, layout, osm_file=osm_file, osm_dir=osm_dir, report=report)
    else:
        report(f"using the cached OSM fetch in {cached}")
    raw = read_raw_buildings(cached)
    report("cleaning footprints and extruding")
    scene = scene_from_raw(raw, place, params)
    inputs = {"osm_raw_sha256": sha256_file(cached / "buildings_raw.parquet")}
    report(f"writing {layout.scene(place.name)}")
    return scene, write_scene(scene, layout.scene(place.name), inputs)


def import_scene(
    place: Place,
    params: SceneParams,
    layout: ArtifactLayout,
    xml_path: Path,
    *,
    report: Report = _silent,
) -> tuple[Scene, dict[str, Any]]:
    """An existing Sionna/Mitsuba scene to scene artifacts."""
    report(f"importing {xml_path}")
    scene = scene_from_scene_xml(xml_path, place, params)
    report(f"writing {layout.scene(place.name)}")
    return scene, write_scene(scene, layout.scene(place.name), {})


@dataclass(frozen=True)
class SceneSummary:
    """A built scene in a few numbers (``sparsepilot scenes show``).

    Attributes
    ----------
    name
        The scene's (the place's) name.
    source, origin
        Where its buildings came from (``osm``, ``file``, ``import``...) and what exactly:
        the scene XML imported, the OSM file read, or the Overpass download and its date.
    center, half_size_m
        The region: its centre (lat, lon) [deg] and half-size [m].
    buildings, parts, height_sources
        Building and part counts, and how many parts took their height from each source.
    built_up_ratio
        The share of the region under buildings.
    height_mean_m, height_p90_m, height_max_m
        Building heights [m].
    triangles
        Triangles of the mesh.
    surfaces
        What the radio engines trace: ``original`` (an imported scene's own surfaces) or
        ``extruded``, and why (an imported scene on terrain: how high its buildings stand).
    base_stations
        The resolved base stations.
    repairs
        The repairs and drops of the footprints that happened (count by kind).
    preview
        The preview picture.
    record
        The manifest's summary as written (what ``--json`` prints).
    """

    name: str
    source: str
    origin: str
    center: tuple[float, float]
    half_size_m: float
    buildings: int
    parts: int
    height_sources: dict[str, int]
    built_up_ratio: float
    height_mean_m: float
    height_p90_m: float
    height_max_m: float
    triangles: int
    surfaces: str
    base_stations: tuple[BaseStation, ...]
    repairs: dict[str, int]
    preview: Path
    record: dict[str, Any]


def scene_summary(directory: Path) -> SceneSummary:
    """The summary of the scene artifact in ``directory``, checked against its manifest.

    Raises
    ------
    ArtifactError
        If the scene is missing, damaged or stale (:func:`~.export.read_scene`).
    """
    scene = read_scene(directory)
    summary = scene.manifest["summary"]
    source = scene.manifest["inputs"]["source"]
    if source["kind"] == "import":
        origin = str(source["xml"])
    else:
        fetch = source["fetch"]
        origin = str(fetch.get("path") or f"Overpass, {fetch.get('downloaded')}")
    lat, lon = scene.manifest["params"]["place"]["center"]
    features = scene.features
    surfaces = str(summary.get("surfaces", "extruded"))
    if source["kind"] == "import" and surfaces == "extruded" and "ground_p90_m" in source:
        limit = scene.manifest["params"]["scene"]["original_max_ground_m"]
        surfaces += (
            f" (90 % of its buildings stand within {source['ground_p90_m']:g} m of z = 0; "
            f"original surfaces need {limit:g} m or less)"
        )
    return SceneSummary(
        name=scene.name,
        source=source["kind"],
        origin=origin,
        center=(lat, lon),
        half_size_m=scene.half_size_m,
        buildings=int(summary["buildings"]),
        parts=int(summary["parts"]),
        height_sources=dict(summary["height_sources"]),
        built_up_ratio=float(summary["built_up_ratio"]),
        height_mean_m=float(features["height_mean_m"]),
        height_p90_m=float(features["height_p90_m"]),
        height_max_m=float(features["height_max_m"]),
        triangles=int(summary["triangles"]),
        surfaces=surfaces,
        base_stations=scene.base_stations,
        repairs={k: v for k, v in summary["counts"].items() if v and k.startswith(REPAIR_PREFIXES)},
        preview=directory / "preview.png",
        record=summary,
    )
