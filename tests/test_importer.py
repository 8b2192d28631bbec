"""Importing Mitsuba/Sionna scenes: classification, twins, terrain, absurd geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

from sparsepilot.errors import SceneImportError
from sparsepilot.scene.importer import footprints_from_scene_xml, material_kind
from sparsepilot.scene.mesh import ROOF, WALL, SceneMesh, extrude_parts, ply_bytes

DEFAULT_H = 12.0


def _blosm_meshes(polygon, z0: float, z1: float) -> tuple[SceneMesh, SceneMesh]:
    """Wall and roof meshes as Blosm exports them: no floor, separate files."""
    mesh = extrude_parts(np.array([polygon], dtype=object), np.array([z0]), np.array([z1]))
    top = (mesh.material == ROOF) & (mesh.vertices[mesh.faces][:, :, 2].min(axis=1) == z1)
    walls = SceneMesh(mesh.vertices, mesh.faces[mesh.material == WALL],
                      mesh.material[mesh.material == WALL])
    roof = SceneMesh(mesh.vertices, mesh.faces[top], mesh.material[top])
    return walls, roof


def write_scene(directory: Path, buildings, *, ground: float | None = None,
                extra: list[tuple[str, str, SceneMesh]] = ()) -> Path:
    """Write a Blender-export style scene; ``buildings`` = [(name, polygon, z0, z1)]."""
    (directory / "meshes").mkdir(parents=True)
    shapes = []
    for name, polygon, z0, z1 in buildings:
        walls, roof = _blosm_meshes(polygon, z0, z1)
        for part, mesh in (("wall", walls), ("roof", roof)):
            (directory / "meshes" / f"{name}-{part}.ply").write_bytes(ply_bytes(mesh, False))
            shapes.append((f"{name}-{part}", "mat-itu_concrete" if part == "wall"
                           else "mat-itu_metal"))
    if ground is not None:
        plane = SceneMesh(np.array([[-ground, -ground, 0], [ground, -ground, 0],
                                    [ground, ground, 0], [-ground, ground, 0]], float),
                          np.array([[0, 1, 2], [0, 2, 3]]), np.zeros(2, np.uint8))
        (directory / "meshes" / "Plane.ply").write_bytes(ply_bytes(plane, False))
        shapes.append(("Plane", "mat-itu_medium_dry_ground"))
    for name, material, mesh in extra:
        (directory / "meshes" / f"{name}.ply").write_bytes(ply_bytes(mesh, False))
        shapes.append((name, material))
    materials = sorted({m for _, m in shapes})
    xml = ['<scene version="2.1.0">']
    xml += [f'<bsdf type="diffuse" id="{m}" name="{m}"/>' for m in materials]
    xml += [f'<shape type="ply" id="mesh-{n}"><string name="filename" '
            f'value="meshes/{n}.ply"/><ref id="{m}" name="bsdf"/></shape>' for n, m in shapes]
    xml.append("</scene>")
    path = directory / "scene.xml"
    path.write_text("\n".join(xml))
    return path


def _import(path, params):
    return footprints_from_scene_xml(path, params.scene, DEFAULT_H)


def test_material_kinds():
    assert material_kind("mat-itu_concrete", "None_buildings-wall") == ("building", "concrete")
    assert material_kind("itu_brick", "x") == ("building", "brick")
    assert material_kind("mat-itu_wet_ground", "None_forest") == ("vegetation", "wet_ground")
    assert material_kind("mat-itu_wet_ground", "None_vegetation.ply")[0] == "vegetation"
    assert material_kind("mat-itu_medium_dry_ground", "Plane")[0] == "ground"
    assert material_kind("mat-Material.001", "terrain")[0] == "ground"
    assert material_kind("mat-water", "river")[0] == "water"
    assert material_kind("mat-unobtainium", "tower") == ("building", "unknown")


def test_boxes_on_terrain_get_heights_above_their_base(tmp_path, params):
    # Buildings at terrain elevation 5 m and 12 m, no ground mesh: heights are their own.
    path = write_scene(tmp_path, [("a", shapely.box(-100, -50, -60, -10), 5.0, 15.0),
                                  ("b", shapely.box(60, 20, 90, 60), 12.0, 42.0)])
    imported = _import(path, params)
    parts = imported.footprints.parts.sort_values("height_m")
    assert list(parts["height_m"]) == pytest.approx([10.0, 30.0])
    assert list(parts["area_m2"]) == pytest.approx([1600.0, 1200.0])
    assert set(parts["height_source"]) == {"mesh"} and not imported.has_ground
    # Re-centred on the middle of the buildings' extent: x in [-100, 90], y in [-50, 60].
    assert imported.shift_m == pytest.approx((5.0, -5.0))
    assert parts["footprint"].iloc[0].bounds == pytest.approx((-95, -55, -55, -15))
    assert imported.counts["material_metal"] == 2 and imported.counts["material_concrete"] == 2


def test_twins_vegetation_absurd_and_flat_patches(tmp_path, params):
    tree_walls, _ = _blosm_meshes(shapely.box(0, 0, 5, 5), 0.0, 8.0)
    patch_walls, patch_roof = _blosm_meshes(shapely.box(-300, -300, -200, -200), 0.0, 0.3)
    path = write_scene(
        tmp_path,
        [("keep", shapely.box(-50, -50, 50, 50), 0.0, 20.0),
         ("twin", shapely.box(-50, -50, 50.2, 50), 0.0, 21.0),   # Boston-style duplicate
         ("absurd", shapely.box(200, 200, 240, 240), 0.0, 2320.0),  # Atlanta-style artefact
         ("patch", shapely.box(-300, -300, -200, -200), 0.0, 0.3)],  # Raleigh-style patch
        ground=500.0, extra=[("None_forest", "mat-itu_wet_ground", tree_walls)])
    imported = _import(path, params)
    parts = imported.footprints.parts
    counts = imported.counts
    assert counts["dropped_duplicate_parts"] == 1
    assert counts["meshes_vegetation"] == 1 and counts["meshes_ground"] == 1
    assert counts["repaired_absurd_geometry"] >= 1 and counts["dropped_too_low"] == 1
    assert imported.has_ground and imported.shift_m == pytest.approx((0.0, 0.0))
    assert len(parts) == 2
    kept = parts[parts["height_source"] == "mesh"].iloc[0]
    assert kept["height_m"] == pytest.approx(20.0) and kept["ref"].startswith("keep")
    absurd = parts[parts["height_source"] == "default"].iloc[0]
    assert absurd["height_m"] == DEFAULT_H
    assert absurd["footprint"].area == pytest.approx(1600.0)
    assert parts["height_m"].max() <= params.scene.max_building_height_m


def test_tower_on_a_podium_stands_on_the_ground(tmp_path, params):
    podium = shapely.Polygon([(-40, -40), (40, -40), (40, 40), (-40, 40)],
                             [[(-10, -10), (-10, 10), (10, 10), (10, -10)]])
    path = write_scene(tmp_path, [("podium", podium, 3.0, 23.0),
                                  ("tower", shapely.box(-10, -10, 10, 10), 23.0, 83.0)])
    parts = _import(path, params).footprints.parts.sort_values("height_m")
    assert list(parts["height_m"]) == pytest.approx([20.0, 80.0])
    assert parts["footprint"].iloc[0].interiors and parts["area_m2"].sum() == \
        pytest.approx(6400.0)


def test_parts_outside_the_region_are_dropped_or_clipped(tmp_path, params):
    path = write_scene(tmp_path, [("inside", shapely.box(-10, -10, 10, 10), 0.0, 10.0),
                                  ("edge", shapely.box(990, -10, 1030, 10), 0.0, 10.0),
                                  ("far", shapely.box(1500, -10, 1520, 10), 0.0, 10.0)],
                       ground=1600.0)
    imported = _import(path, params)
    assert imported.counts["dropped_outside_region"] == 1
    assert imported.counts["clipped_at_region_edge"] == 1
    assert sorted(imported.footprints.parts["area_m2"]) == pytest.approx([200.0, 400.0])


def test_bad_scenes(tmp_path, params):
    with pytest.raises(SceneImportError, match="does not exist"):
        _import(tmp_path / "none.xml", params)
    bad = tmp_path / "bad.xml"
    bad.write_text("<scene><shape type='ply'>")
    with pytest.raises(SceneImportError, match="not well-formed"):
        _import(bad, params)
    other = tmp_path / "other.xml"
    other.write_text("<html/>")
    with pytest.raises(SceneImportError, match="not a Mitsuba scene"):
        _import(other, params)
    missing = tmp_path / "missing.xml"
    missing.write_text('<scene><shape type="ply"><string name="filename" value="m/x.ply"/>'
                       '<ref id="mat-itu_concrete"/></shape></scene>')
    with pytest.raises(SceneImportError, match="m/x.ply"):
        _import(missing, params)
    empty = tmp_path / "empty.xml"
    empty.write_text("<scene/>")
    with pytest.raises(SceneImportError, match="references no mesh"):
        _import(empty, params)
    garbage_dir = tmp_path / "g"
    (garbage_dir / "meshes").mkdir(parents=True)
    (garbage_dir / "meshes" / "x.ply").write_bytes(b"ply\nformat nonsense\n")
    (garbage_dir / "s.xml").write_text('<scene><shape type="ply"><string name="filename" '
                                       'value="meshes/x.ply"/><ref id="c"/></shape></scene>')
    with pytest.raises(SceneImportError, match="cannot be read"):
        _import(garbage_dir / "s.xml", params)
