"""Scene artifacts: write a Scene to ``artifacts/scenes/<name>/`` and read it back.

Layout::

    scene.ply          every triangle the radio engines trace, with face properties
                       ``material`` (0 ground, 1 wall, 2 roof, 3 other: an imported
                       scene's vegetation or water) and ``radio_material`` (index into
                       the manifest's ``summary.radio_materials``)
    scene.xml          Mitsuba/Sionna RT scene over meshes/, one ITU material per surface
    meshes/ground.ply  meshes/wall.ply  meshes/roof.ply: the surfaces of the default
                       building material; meshes/wall-<kind>.ply, roof-<kind>.ply: those of
                       another (e.g. wall-brick.ply); meshes/other-<kind>.ply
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

__all__ = [
    "SCENE_STAGE",
    "OSM_STAGE",
    "scene_xml",
    "write_scene",
    "SceneArtifact",
    "read_scene",
    "write_raw_buildings",
    "read_raw_buildings",
]

SCENE_STAGE = "scene"


def _mesh_name(role: int, material: str, default: str) -> str:
    """``wall``, ``roof``, ``ground`` for the default materials; ``wall-brick`` else."""
    name = MATERIAL_NAMES[role]
    return (
        name if material == default or role == GROUND else f"{name}-{material.removeprefix('itu_')}"
    )


def _surfaces(
    mesh: SceneMesh, radio_materials: tuple[tuple[str, float], ...], params: SceneParams
) -> list[tuple[str, int, int]]:
    """``(mesh name, role, radio material index)`` of every non-empty surface group, in
    role then table order; a mesh without radio materials has two: 0 the ground's, 1
    every building surface's."""
    if mesh.radio is None:
        return [(MATERIAL_NAMES[role], role, int(role != GROUND)) for role in (GROUND, WALL, ROOF)]
    present = set(zip(mesh.material.tolist(), mesh.radio.tolist()))
    return [
        (_mesh_name(role, radio_materials[k][0], params.building_material), role, k)
        for role in MATERIAL_NAMES
        for k in range(len(radio_materials))
        if (role, k) in present
    ]


def scene_xml(
    params: SceneParams,
    radio_materials: tuple[tuple[str, float], ...] | None = None,
    surfaces: list[tuple[str, int, int]] | None = None,
) -> str:
    """The Mitsuba 3 scene of Sionna RT (>= 1.0): ITU radio materials over the PLY meshes.

    ``radio_materials``: ``(itu name, thickness [m])``, the ground's first; ``surfaces``:
    ``(mesh name, role, material index)`` (:func:`_surfaces`). Without them: ground,
    walls and roofs of the scene's two default materials.
    """
    if radio_materials is None:
        radio_materials = (
            (params.ground_material, params.ground_thickness_m),
            (params.building_material, params.building_thickness_m),
        )
    if surfaces is None:
        surfaces = [
            (MATERIAL_NAMES[role], role, int(role != GROUND)) for role in (GROUND, WALL, ROOF)
        ]

    def material(mat: str, thickness: float) -> str:
        kind = mat.removeprefix("itu_")
        return (
            f'  <bsdf type="itu-radio-material" id={quoteattr("mat-" + mat)}>\n'
            f'    <string name="type" value={quoteattr(kind)}/>\n'
            f'    <float name="thickness" value="{thickness}"/>\n'
            f"  </bsdf>\n"
        )

    def shape(name: str, mat: str) -> str:
        return (
            f'  <shape type="ply" id={quoteattr(name)}>\n'
            f'    <string name="filename" value={quoteattr(f"meshes/{name}.ply")}/>\n'
            f'    <boolean name="face_normals" value="true"/>\n'
            f'    <ref id={quoteattr("mat-" + mat)} name="bsdf"/>\n'
            f"  </shape>\n"
        )

    used = sorted({k for _, _, k in surfaces})
    # Building materials first, then the ground's: a fixed order that keeps the XML (and
    # so the hash) of a scene of the two default materials stable.
    order = [k for k in used if k != 0] + [k for k in used if k == 0]
    return (
        '<?xml version="1.0" encoding="utf-8"?>\n<scene version="2.1.0">\n'
        + "".join(material(*radio_materials[k]) for k in order)
        + "".join(shape(name, radio_materials[k][0]) for name, _, k in surfaces)
        + "</scene>\n"
    )


def _parts_table(footprints: Footprints) -> Any:
    import pyarrow as pa

    parts = footprints.parts
    columns = {c: parts[c].to_numpy() for c in PART_COLUMNS if c != "footprint"}
    columns["footprint"] = shapely.to_wkb(footprints.polygons(), output_dimension=2)
    table = pa.table({c: columns[c] for c in PART_COLUMNS})
    # GeoParquet 1.1 metadata; crs null = an engineering frame (local ENU), not WGS84.
    geo = {
        "version": "1.1.0",
        "primary_column": "footprint",
        "columns": {
            "footprint": {
                "encoding": "WKB",
                "geometry_types": ["Polygon"],
                "crs": None,
                "bbox": [float(v) for v in shapely.total_bounds(footprints.polygons())],
            }
        },
    }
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
        surfaces = _surfaces(mesh, scene.radio_materials, params)
        for name, role, k in surfaces:
            (tmp / "meshes" / f"{name}.ply").write_bytes(
                ply_bytes(
                    mesh.select(role, k if mesh.radio is not None else None), with_material=False
                )
            )
        (tmp / "scene.xml").write_text(
            scene_xml(params, scene.radio_materials, surfaces), encoding="utf-8"
        )
        pq.write_table(
            _parts_table(scene.footprints), tmp / "buildings.parquet", compression="zstd"
        )
        (tmp / "features.json").write_bytes(
            json_bytes(
                {
                    "region_half_size_m": scene.half_size_m,
                    "features": scene.features,
                    "vector_names": list(FEATURE_NAMES),
                }
            )
        )
        (tmp / "base_stations.json").write_bytes(
            json_bytes([dataclasses.asdict(bs) for bs in scene.base_stations])
        )
        write_preview(scene, tmp / "preview.png")
        manifest = write_manifest(
            tmp,
            stage=SCENE_STAGE,
            inputs={"source": scene.source, **inputs},
            params={"scene": dataclasses.asdict(params), "place": dataclasses.asdict(scene.place)},
            summary=scene.summary,
        )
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
        return sha256_bytes(
            json_bytes(
                {k: files[k] for k in ("scene.ply", "buildings.parquet", "base_stations.json")}
            )
        )

    def mesh(self) -> SceneMesh:
        """The scene's mesh; its ``radio`` indexes :meth:`radio_materials` (None in a
        scene written before surfaces had materials of their own)."""
        return read_ply(self.directory / "scene.ply")

    def radio_materials(self) -> tuple[tuple[str, float], ...]:
        """``(itu name, slab thickness [m])`` per radio material, the ground's first: the
        manifest's table, or for a scene written before it, the ground and building
        materials of its parameters (index 0 ground, 1 every building surface).

        Raises
        ------
        ArtifactError
            For a scene older still, whose parameters name no materials.
        """
        table = self.manifest["summary"].get("radio_materials")
        if table is not None:
            return tuple((m["name"], float(m["thickness_m"])) for m in table)
        p = self.manifest["params"]["scene"]
        try:
            return (
                (p["ground_material"], float(p["ground_thickness_m"])),
                (p["building_material"], float(p["building_thickness_m"])),
            )
        except KeyError as exc:
            raise ArtifactError(
                f"the scene in {str(self.directory)!r} was written by an "
                f"older version (no {exc.args[0]!r}); rebuild it with "
                f"'sparsepilot scenes build' or 'scenes import'."
            ) from None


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
        raise ArtifactError(
            f"no scene at {str(directory)!r}; build it first with "
            f"'sparsepilot scenes build' or 'sparsepilot scenes import'."
        )
    manifest = verify_artifact(directory)
    if manifest.get("stage") != SCENE_STAGE:
        raise ArtifactError(
            f"{str(directory)!r} holds a {manifest.get('stage')!r} artifact, not a scene."
        )
    table = pq.read_table(directory / "buildings.parquet").to_pandas()
    table["footprint"] = list(shapely.from_wkb(table["footprint"].to_numpy()))
    counts = manifest["summary"].get("counts", {})
    features = json.loads((directory / "features.json").read_text(encoding="utf-8"))
    stations = tuple(
        BaseStation(**bs)
        for bs in json.loads((directory / "base_stations.json").read_text(encoding="utf-8"))
    )
    return SceneArtifact(
        directory,
        manifest,
        Footprints(pd.DataFrame(table), counts),
        {"region_half_size_m": features["region_half_size_m"], **features["features"]},
        stations,
    )


OSM_STAGE = "osm"


def write_raw_buildings(
    raw: RawBuildings, directory: str | Path, query: dict[str, Any]
) -> dict[str, Any]:
    """Cache fetched OSM buildings as GeoParquet (WGS84) with their provenance."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    frame = raw.to_frame()
    table = pa.Table.from_pandas(frame, preserve_index=False)
    extent = raw.extent
    geo = {
        "version": "1.1.0",
        "primary_column": "geometry",
        "columns": {
            "geometry": {
                "encoding": "WKB",
                "geometry_types": ["Polygon", "MultiPolygon"],
                **({"bbox": list(extent)} if extent else {}),
            }
        },
    }
    table = table.replace_schema_metadata({"geo": json.dumps(geo, sort_keys=True)})
    with atomic_directory(directory) as tmp:
        pq.write_table(table, tmp / "buildings_raw.parquet", compression="zstd")
        manifest = write_manifest(
            tmp,
            stage=OSM_STAGE,
            inputs={"source": raw.source},
            params={"query": query},
            summary={"elements": len(raw), "counts": raw.counts},
        )
    return manifest


def read_raw_buildings(directory: str | Path) -> RawBuildings:
    """Read and verify a cached OSM fetch."""
    import pyarrow.parquet as pq

    directory = Path(directory)
    manifest = verify_artifact(directory)
    if manifest.get("stage") != OSM_STAGE:
        raise ArtifactError(
            f"{str(directory)!r} holds a {manifest.get('stage')!r} artifact, not an OSM fetch."
        )
    frame = pq.read_table(directory / "buildings_raw.parquet").to_pandas()
    return RawBuildings.from_frame(
        frame, manifest["inputs"]["source"], manifest["summary"]["counts"]
    )
