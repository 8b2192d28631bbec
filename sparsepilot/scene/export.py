"""Scene artifacts: write a Scene to ``artifacts/scenes/<name>/`` and read it back.

Layout::

    scene.ply          every triangle, with a face property ``material`` (0 ground, 1 wall, 2 roof)
    scene.xml          Mitsuba/Sionna RT scene over meshes/
    meshes/ground.ply  meshes/wall.ply  meshes/roof.ply
    buildings.parquet  one row per part: footprint (WKB, local ENU), base, height, source
    features.json      phi_scene, raw values with units
    base_stations.json resolved BS antennas
    preview.png        top-down view
    manifest.json      inputs' hashes, params, package version, counts, file hashes

and, for an OSM fetch, ``artifacts/osm/<name>/buildings_raw.parquet`` (GeoParquet, WGS84)
with its manifest (the query or the file's hash, the osmnx version, the download date).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import pandas as pd
import shapely

from ..artifacts import atomic_directory, json_bytes, verify_artifact, write_manifest
from ..config import SceneParams
from ..errors import ArtifactError
from .build import Scene
from .features import FEATURE_NAMES
from .footprints import PART_COLUMNS, Footprints
from .mesh import GROUND, MATERIAL_NAMES, ROOF, WALL, SceneMesh, ply_bytes, read_ply
from .osm import RawBuildings
from .preview import write_preview
from .sites import BaseStation

__all__ = ["SCENE_STAGE", "OSM_STAGE", "scene_xml", "write_scene", "SceneArtifact", "read_scene",
           "write_raw_buildings", "read_raw_buildings"]

SCENE_STAGE = "scene"


def scene_xml(params: SceneParams) -> str:
    """The Mitsuba 3 scene of Sionna RT (>= 1.0): ITU radio materials over the PLY meshes."""
    def material(mat: str, thickness: float) -> str:
        kind = mat.removeprefix("itu_")
        return (f'  <bsdf type="itu-radio-material" id={quoteattr("mat-" + mat)}>\n'
                f'    <string name="type" value={quoteattr(kind)}/>\n'
                f'    <float name="thickness" value="{thickness}"/>\n'
                f'  </bsdf>\n')

    def shape(name: str, mat: str) -> str:
        return (f'  <shape type="ply" id={quoteattr(name)}>\n'
                f'    <string name="filename" value={quoteattr(f"meshes/{name}.ply")}/>\n'
                f'    <boolean name="face_normals" value="true"/>\n'
                f'    <ref id={quoteattr("mat-" + mat)} name="bsdf"/>\n'
                f'  </shape>\n')

    building, ground = params.building_material, params.ground_material
    return ('<?xml version="1.0" encoding="utf-8"?>\n<scene version="2.1.0">\n'
            + material(building, params.building_thickness_m)
            + material(ground, params.ground_thickness_m)
            + shape(MATERIAL_NAMES[GROUND], ground)
            + shape(MATERIAL_NAMES[WALL], building)
            + shape(MATERIAL_NAMES[ROOF], building)
            + "</scene>\n")


def _parts_table(footprints: Footprints) -> Any:
    import pyarrow as pa

    parts = footprints.parts
    columns = {c: parts[c].to_numpy() for c in PART_COLUMNS if c != "footprint"}
    columns["footprint"] = shapely.to_wkb(footprints.polygons(), output_dimension=2)
    table = pa.table({c: columns[c] for c in PART_COLUMNS})
    # GeoParquet 1.1 metadata; crs null = an engineering frame (local ENU), not WGS84.
    geo = {"version": "1.1.0", "primary_column": "footprint",
           "columns": {"footprint": {"encoding": "WKB", "geometry_types": ["Polygon"],
                                     "crs": None,
                                     "bbox": [float(v) for v in
                                              shapely.total_bounds(footprints.polygons())]}}}
    return table.replace_schema_metadata({"geo": json.dumps(geo, sort_keys=True)})


def write_scene(scene: Scene, directory: str | Path, inputs: dict[str, Any]) -> dict[str, Any]:
    """Write every artifact of ``scene`` atomically into ``directory``; return the manifest.

    Parameters
    ----------
    inputs
        What the scene was built from, with hashes (recorded in the manifest).
    """
    import pyarrow.parquet as pq

    params = scene.params
    with atomic_directory(directory) as tmp:
        (tmp / "meshes").mkdir()
        mesh = scene.mesh
        (tmp / "scene.ply").write_bytes(ply_bytes(mesh, with_material=True))
        for material, name in MATERIAL_NAMES.items():
            (tmp / "meshes" / f"{name}.ply").write_bytes(
                ply_bytes(mesh.select(material), with_material=False))
        (tmp / "scene.xml").write_text(scene_xml(params), encoding="utf-8")
        pq.write_table(_parts_table(scene.footprints), tmp / "buildings.parquet",
                       compression="zstd")
        (tmp / "features.json").write_bytes(json_bytes(
            {"region_half_size_m": scene.half_size_m, "features": scene.features,
             "vector_names": list(FEATURE_NAMES)}))
        (tmp / "base_stations.json").write_bytes(json_bytes(
            [dataclasses.asdict(bs) for bs in scene.base_stations]))
        write_preview(scene, tmp / "preview.png")
        manifest = write_manifest(
            tmp, stage=SCENE_STAGE,
            inputs={"source": scene.source, **inputs},
            params={"scene": dataclasses.asdict(params),
                    "place": dataclasses.asdict(scene.place)},
            summary=scene.summary)
    return manifest


@dataclass(frozen=True)
class SceneArtifact:
    """A scene as later stages read it: footprints, features, BSs, mesh on demand."""

    directory: Path
    manifest: dict[str, Any]
    footprints: Footprints
    features: dict[str, Any]
    base_stations: tuple[BaseStation, ...]

    @property
    def name(self) -> str:
        return self.manifest["params"]["place"]["name"]

    @property
    def half_size_m(self) -> float:
        return float(self.features["region_half_size_m"])

    @property
    def content_hash(self) -> str:
        """One hash of the scene's geometry and sites, for downstream cache keys."""
        from ..artifacts import sha256_bytes

        files = self.manifest["files"]
        return sha256_bytes(json_bytes({k: files[k] for k in
                                        ("scene.ply", "buildings.parquet", "base_stations.json")}))

    def mesh(self) -> SceneMesh:
        return read_ply(self.directory / "scene.ply")


def read_scene(directory: str | Path) -> SceneArtifact:
    """Read and verify a scene artifact.

    Raises
    ------
    ArtifactError
        If it is missing, incomplete or corrupted (hash mismatch).
    """
    import pyarrow.parquet as pq

    directory = Path(directory)
    if not directory.is_dir():
        raise ArtifactError(f"no scene at {str(directory)!r}; build it first with "
                            f"'sparsepilot scenes build' or 'sparsepilot scenes import'.")
    manifest = verify_artifact(directory)
    if manifest.get("stage") != SCENE_STAGE:
        raise ArtifactError(f"{str(directory)!r} holds a {manifest.get('stage')!r} artifact, "
                            f"not a scene.")
    table = pq.read_table(directory / "buildings.parquet").to_pandas()
    table["footprint"] = list(shapely.from_wkb(table["footprint"].to_numpy()))
    counts = manifest["summary"].get("counts", {})
    features = json.loads((directory / "features.json").read_text(encoding="utf-8"))
    stations = tuple(BaseStation(**bs) for bs in
                     json.loads((directory / "base_stations.json").read_text(encoding="utf-8")))
    return SceneArtifact(directory, manifest, Footprints(pd.DataFrame(table), counts),
                         {"region_half_size_m": features["region_half_size_m"],
                          **features["features"]}, stations)


OSM_STAGE = "osm"


def write_raw_buildings(raw: RawBuildings, directory: str | Path,
                        query: dict[str, Any]) -> dict[str, Any]:
    """Cache fetched OSM buildings as GeoParquet (WGS84) with their provenance."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    frame = raw.to_frame()
    table = pa.Table.from_pandas(frame, preserve_index=False)
    extent = raw.extent
    geo = {"version": "1.1.0", "primary_column": "geometry",
           "columns": {"geometry": {"encoding": "WKB",
                                    "geometry_types": ["Polygon", "MultiPolygon"],
                                    **({"bbox": list(extent)} if extent else {})}}}
    table = table.replace_schema_metadata({"geo": json.dumps(geo, sort_keys=True)})
    with atomic_directory(directory) as tmp:
        pq.write_table(table, tmp / "buildings_raw.parquet", compression="zstd")
        manifest = write_manifest(tmp, stage=OSM_STAGE, inputs={"source": raw.source},
                                  params={"query": query},
                                  summary={"elements": len(raw), "counts": raw.counts})
    return manifest


def read_raw_buildings(directory: str | Path) -> RawBuildings:
    """Read and verify a cached OSM fetch."""
    import pyarrow.parquet as pq

    directory = Path(directory)
    manifest = verify_artifact(directory)
    if manifest.get("stage") != OSM_STAGE:
        raise ArtifactError(f"{str(directory)!r} holds a {manifest.get('stage')!r} artifact, "
                            f"not an OSM fetch.")
    frame = pq.read_table(directory / "buildings_raw.parquet").to_pandas()
    return RawBuildings.from_frame(frame, manifest["inputs"]["source"],
                                   manifest["summary"]["counts"])
