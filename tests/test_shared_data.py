"""Integration: every shared scene imports and every shared OSM extract builds.

Skipped where ``../shared/`` (or $SPARSEPILOT_SHARED) lacks the data.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely
import trimesh
from mesh_checks import is_closed
from required import require_module, skip_or_fail

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cities import custom_place, load_registry
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.importer import footprints_from_scene_xml
from sparsepilot.scene.mesh import GROUND, SceneMesh
from sparsepilot.scene.osm import raw_buildings_from_file
from sparsepilot.scene.sites import auto_bs_sites
from sparsepilot.scene.stage import build_scene, import_scene

SHARED = Path(os.environ.get("SPARSEPILOT_SHARED", Path(__file__).resolve().parents[2] / "shared"))


def shared_path(*parts: str) -> Path:
    """A path under ../shared/, or skip the test when it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        skip_or_fail(f"shared data not present: {path}")
    return path


REGISTRY = load_registry()


def _roof_area_of_source(xml: Path, shift_m, half_size_m: float) -> float:
    """The area [m^2] the source scene's building meshes cover seen from above: the union
    of their horizontal triangles, shifted as the import shifts them, inside the region.
    Read with trimesh from the XML, independently of the importer."""
    root = ET.parse(xml).getroot()
    triangles = []
    for shape in root.iter("shape"):
        filename = shape.find("string[@name='filename']")
        ref = shape.find("ref")
        # Every mesh of a material that is no ground is a building here: the shared
        # scenes give ground and vegetation (alone) ground materials. Not the importer's
        # material_kind, whose mistakes this check is to catch.
        if ref is None or "ground" in ref.get("id", ""):
            continue
        mesh = trimesh.load(xml.parent / filename.get("value"), process=False)
        v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
        normal = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        flat = np.abs(normal[:, 2]) > 0.7 * np.maximum(np.linalg.norm(normal, axis=1), 1e-12)
        triangles.append(v[f[flat]][:, :, :2] + np.asarray(shift_m))
    polygons = shapely.polygons(np.concatenate(triangles))
    polygons = shapely.make_valid(polygons[shapely.area(polygons) > 1e-6])
    h = half_size_m
    return shapely.intersection(shapely.union_all(polygons), shapely.box(-h, -h, h, h)).area


def _check_scene_artifact(directory, params) -> None:
    scene = read_scene(directory)  # verifies every file's hash
    parts = scene.footprints.parts
    h = params.scene.region_half_size_m
    assert shapely.within(scene.footprints.polygons(), shapely.box(-h, -h, h, h).buffer(1e-6)).all()
    assert all(
        p.is_valid and p.area >= params.scene.min_footprint_area_m2 for p in parts["footprint"]
    )
    assert (parts["height_m"] > parts["base_m"]).all()
    assert parts["height_m"].max() <= params.scene.max_building_height_m
    mesh = scene.mesh()
    if scene.manifest["summary"]["surfaces"] == "extruded":
        solid = mesh.faces[mesh.material != GROUND]
        solids = trimesh.Trimesh(mesh.vertices, solid, process=False)
        assert is_closed(SceneMesh(mesh.vertices, solid, mesh.material[mesh.material != GROUND]))
        assert solids.volume == pytest.approx(
            float(np.sum(parts["area_m2"] * (parts["height_m"] - parts["base_m"]))), rel=2e-3
        )
        ground = mesh.select(GROUND)
        assert np.ptp(ground.vertices[:, 0]) == pytest.approx(2 * h)
    else:  # the source's triangles, every one (read independently of the importer)
        source = Path(scene.manifest["inputs"]["source"]["xml"])
        assert mesh.n_triangles == sum(
            len(trimesh.load(source.parent / f.get("value"), process=False).faces)
            for f in ET.parse(source).getroot().iter("string")
            if f.get("name") == "filename"
        )
    # The scene XML: well-formed, ITU radio materials, every mesh present and readable.
    root = ET.parse(directory / "scene.xml").getroot()
    materials = {
        b.get("id"): b.find("string[@name='type']").get("value") for b in root.iter("bsdf")
    }
    # Extruded: the ground's and every material of a wall or roof (Raleigh: brick and
    # metal). Original: the radio materials the faces use.
    table = scene.radio_materials()
    used = {table[k][0].removeprefix("itu_") for k in np.unique(mesh.radio)}
    assert set(materials.values()) == used
    total = 0
    for shape in root.iter("shape"):
        assert shape.find("ref").get("id") in materials
        ply = directory / shape.find("string[@name='filename']").get("value")
        total += len(trimesh.load(ply, process=False).faces)
    assert total == mesh.n_triangles
    for bs in scene.base_stations:
        assert abs(bs.x_m) < h and abs(bs.y_m) < h and bs.z_m > 0


@pytest.mark.parametrize("city", ["raleigh", "boston"])
def test_import_shared_scene_extruded(city, tmp_path, params):
    """``scene.surfaces: extruded``: the mesh is the footprints' watertight extrusion."""
    params = params.replace("scene", surfaces="extruded")
    place = REGISTRY[city]
    xml = shared_path("scenes", place.scene.folder, place.scene.xml)
    import_scene(place, params.scene, ArtifactLayout(tmp_path), xml)
    _check_scene_artifact(tmp_path / "scenes" / city, params)


@pytest.mark.parametrize("city", list(REGISTRY))
def test_import_shared_scene(city, tmp_path, params):
    place = REGISTRY[city]
    xml = shared_path("scenes", place.scene.folder, place.scene.xml)
    scene, manifest = import_scene(place, params.scene, ArtifactLayout(tmp_path), xml)
    # The footprints cover what the source's roofs cover (within 5 %: slivers, parts
    # lower than a building and clipping at the region's edge): a lost, duplicated or
    # misplaced building would show.
    shift = footprints_from_scene_xml(xml, params.scene, place.default_building_height_m).shift_m
    roofs = _roof_area_of_source(xml, shift, params.scene.region_half_size_m)
    covered = shapely.union_all(scene.footprints.polygons()).area
    assert covered == pytest.approx(roofs, rel=0.05), (covered, roofs)
    assert set(scene.footprints.height_sources) <= {"mesh", "default"}
    assert manifest["inputs"]["source"]["inputs_sha256"]
    _check_scene_artifact(tmp_path / "scenes" / city, params)
    # The registry's sites are what the documented rule picks on this scene ...
    sites = auto_bs_sites(
        scene.footprints, params.scene.region_half_size_m, n=len(place.base_stations)
    )
    assert [(s.x_m, s.y_m) for s in sites] == [(s.x_m, s.y_m) for s in place.base_stations]
    # ... and every site stands on a roof of that rule (15-60 m, at least 300 m^2), inside
    # that roof's footprint, its antenna a mast above the roof.
    parts = scene.footprints.parts
    for bs in scene.base_stations:
        assert bs.roof_part >= 0, bs
        (roof,) = [r for _, r in parts[parts["part_id"] == bs.roof_part].iterrows()]
        assert 15.0 <= roof["height_m"] <= 60.0 and roof["area_m2"] >= 300.0, (bs, roof)
        assert shapely.contains_xy(roof["footprint"], bs.x_m, bs.y_m), bs
        assert bs.z_m == pytest.approx(roof["height_m"] + params.scene.bs_mast_height_m)
    counts = scene.counts
    if city == "boston":  # every building is listed twice in the shared scene
        assert counts["dropped_duplicate_parts"] > 0.9 * scene.footprints.n_buildings
    if city == "atlanta":  # one building about 2,320 m tall
        assert counts["repaired_absurd_geometry"] >= 1
    # Only Raleigh's buildings stand on flat ground at z = 0, so only Raleigh is traced on
    # its own surfaces; the other six stand on terrain (Boston's 90 % within 5 m of z = 0).
    assert manifest["summary"]["surfaces"] == ("original" if city == "raleigh" else "extruded")
    if city == "raleigh":  # a ground plane of its own, and a concrete patch on it
        assert manifest["inputs"]["source"]["had_ground_plane"]
        assert counts["dropped_too_low"] >= 1
        assert counts.get("meshes_vegetation", 0) == 0  # its parking decks are buildings
    if city in ("atlanta", "chicago", "seattle", "san_francisco", "los_angeles"):
        assert counts["meshes_vegetation"] >= 1


SHARED_OSM = ["boston.osm", "chicago.osm.pbf", "san_francisco.osm.pbf", "los_angeles.osm"]


@pytest.mark.parametrize("filename", SHARED_OSM)
def test_build_shared_osm_extract(filename, tmp_path, params):
    path = shared_path("osm", filename)
    raw = raw_buildings_from_file(path)
    # Centre on the core of the extract (the median building), which the registry
    # centres are not: the extracts show other parts of these cities.
    centroids = shapely.get_coordinates(
        shapely.centroid(np.array([g for g in raw.geometry if g is not None], dtype=object))
    )
    lon, lat = np.median(centroids, axis=0)
    name = filename.split(".")[0].replace("_", "-") + "-extract"
    place = custom_place(name, center=(float(lat), float(lon)), default_building_height_m=12.0)
    scene, manifest = build_scene(place, params.scene, ArtifactLayout(tmp_path), osm_file=path)
    sources = scene.footprints.height_sources
    assert sources.get("height", 0) + sources.get("levels", 0) > sources.get("default", 0)
    assert scene.footprints.n_buildings > 100
    assert manifest["inputs"]["source"]["fetch"]["sha256"]
    _check_scene_artifact(tmp_path / "scenes" / name, params)


def test_registry_city_outside_an_extract_is_refused(tmp_path, params):
    from sparsepilot.errors import OSMFileError

    path = shared_path("osm", "boston.osm")  # Downtown; the registry's Boston is Back Bay
    with pytest.raises(OSMFileError, match="lat 42.34"):
        build_scene(REGISTRY["boston"], params.scene, ArtifactLayout(tmp_path), osm_file=path)
    assert not (tmp_path / "scenes").exists() and not (tmp_path / "osm").exists()


def test_scene_xml_loads_in_sionna(tmp_path, params):
    rt = require_module("sionna.rt")
    place = REGISTRY["raleigh"]
    xml = shared_path("scenes", place.scene.folder, place.scene.xml)
    import_scene(place, params.scene, ArtifactLayout(tmp_path), xml)
    try:
        scene = rt.load_scene(str(tmp_path / "scenes" / "raleigh" / "scene.xml"))
    except Exception as exc:  # Dr.Jit without a usable LLVM: not this test's subject
        if "LLVM" in str(exc):
            skip_or_fail(f"Dr.Jit LLVM backend unavailable: {exc}")
        raise
    names = {o.radio_material.name for o in scene.objects.values()}
    # Raleigh's own materials: brick walls, metal roofs, two concrete plazas and its
    # ground, each at Sionna's default thickness, as the original XML gives them.
    assert names == {"itu_brick", "itu_metal", "itu_concrete", "itu_medium_dry_ground"}
    thickness = [float(o.radio_material.thickness[0]) for o in scene.objects.values()]
    assert thickness == pytest.approx([0.1] * len(thickness))
