"""Importing Mitsuba/Sionna scenes: classification, twins, terrain, absurd geometry; and
the surface materials of imported and OSM scenes, as both engines see them."""

from __future__ import annotations

from collections.abc import Callable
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
    walls = SceneMesh(
        mesh.vertices, mesh.faces[mesh.material == WALL], mesh.material[mesh.material == WALL]
    )
    roof = SceneMesh(mesh.vertices, mesh.faces[top], mesh.material[top])
    return walls, roof


def write_scene(
    directory: Path,
    buildings,
    *,
    ground: float | None = None,
    extra: list[tuple[str, str, SceneMesh]] = (),
    materials: dict[str, tuple[str, str]] | None = None,
) -> Path:
    """Write a Blender-export style scene; ``buildings`` = [(name, polygon, z0, z1)];
    ``materials``: a building's (wall, roof) material ids, default concrete walls and
    metal roofs."""
    (directory / "meshes").mkdir(parents=True)
    shapes = []
    for name, polygon, z0, z1 in buildings:
        walls, roof = _blosm_meshes(polygon, z0, z1)
        wall_id, roof_id = (materials or {}).get(name, ("mat-itu_concrete", "mat-itu_metal"))
        for part, mesh in (("wall", walls), ("roof", roof)):
            (directory / "meshes" / f"{name}-{part}.ply").write_bytes(ply_bytes(mesh, False))
            shapes.append((f"{name}-{part}", wall_id if part == "wall" else roof_id))
    if ground is not None:
        plane = SceneMesh(
            np.array(
                [
                    [-ground, -ground, 0],
                    [ground, -ground, 0],
                    [ground, ground, 0],
                    [-ground, ground, 0],
                ],
                float,
            ),
            np.array([[0, 1, 2], [0, 2, 3]]),
            np.zeros(2, np.uint8),
        )
        (directory / "meshes" / "Plane.ply").write_bytes(ply_bytes(plane, False))
        shapes.append(("Plane", "mat-itu_medium_dry_ground"))
    for name, material, mesh in extra:
        (directory / "meshes" / f"{name}.ply").write_bytes(ply_bytes(mesh, False))
        shapes.append((name, material))
    materials = sorted({m for _, m in shapes})
    xml = ['<scene version="2.1.0">']
    xml += [f'<bsdf type="diffuse" id="{m}" name="{m}"/>' for m in materials]
    xml += [
        f'<shape type="ply" id="mesh-{n}"><string name="filename" '
        f'value="meshes/{n}.ply"/><ref id="{m}" name="bsdf"/></shape>'
        for n, m in shapes
    ]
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
    assert material_kind("mat-itu_wet_ground", "None_trees_001")[0] == "vegetation"
    assert material_kind("mat-itu_wet_ground", "city_park")[0] == "vegetation"


@pytest.mark.parametrize(
    "shape",
    [
        "mesh-Moore_Square_Parking_Deck-wall meshes/Moore_Square_Parking_Deck-wall.ply",
        "mesh-227_Fayetteville_Street-roof meshes/227_Fayetteville_Street-roof.ply",
        "mesh-Red_Hat_Tower_Public_Parking-roof",
        "Treehouse_Apartments",
    ],
)
def test_words_that_contain_a_vegetation_word_are_buildings(shape):
    # "Parking" holds "park" and "Street" holds "tree": Raleigh's shared scene names ten
    # buildings so, and a substring match dropped all of them as vegetation.
    assert material_kind("mat-itu_brick", shape)[0] == "building"


def test_boxes_on_terrain_get_heights_above_their_base(tmp_path, params):
    # Buildings at terrain elevation 5 m and 12 m, no ground mesh: heights are their own.
    path = write_scene(
        tmp_path,
        [
            ("a", shapely.box(-100, -50, -60, -10), 5.0, 15.0),
            ("b", shapely.box(60, 20, 90, 60), 12.0, 42.0),
        ],
    )
    imported = _import(path, params)
    parts = imported.footprints.parts.sort_values("height_m")
    assert list(parts["height_m"]) == pytest.approx([10.0, 30.0])
    assert list(parts["area_m2"]) == pytest.approx([1600.0, 1200.0])
    assert set(parts["height_source"]) == {"mesh"} and not imported.has_ground
    # Re-centred on the middle of the buildings' extent: x in [-100, 90], y in [-50, 60].
    assert imported.shift_m == pytest.approx((5.0, -5.0))
    assert parts["footprint"].iloc[0].bounds == pytest.approx((-95, -55, -55, -15))
    assert imported.counts["material_metal"] == 2 and imported.counts["material_concrete"] == 2
    assert imported.ground_p90_m == pytest.approx(12.0 - 0.1 * (12.0 - 5.0))


def test_a_scene_on_terrain_is_traced_extruded(tmp_path, params):
    """``scene.surfaces: original`` traces the XML's surfaces only where its buildings stand
    on flat ground at z = 0 (``scene.original_max_ground_m``): on terrain the users' plane
    would pass beneath them. Elsewhere the extrusion, and the scene says why."""
    from sparsepilot.cities import Place
    from sparsepilot.scene.build import scene_from_scene_xml

    place = Place("hill", "hill", "test", (35.0, -80.0), DEFAULT_H, ())
    terrain = write_scene(
        tmp_path / "terrain",
        [
            ("a", shapely.box(-100, -50, -60, -10), 5.0, 15.0),
            ("b", shapely.box(60, 20, 90, 60), 12.0, 42.0),
        ],
    )
    scene = scene_from_scene_xml(terrain, place, params.scene)
    assert scene.surfaces is None and scene.summary["surfaces"] == "extruded"
    assert scene.source["surfaces"] == "extruded" and scene.source["ground_p90_m"] > 1.0
    raised = scene_from_scene_xml(
        terrain, place, params.replace("scene", original_max_ground_m=20.0).scene
    )
    assert raised.summary["surfaces"] == "original"


def test_twins_vegetation_absurd_and_flat_patches(tmp_path, params):
    tree_walls, _ = _blosm_meshes(shapely.box(0, 0, 5, 5), 0.0, 8.0)
    patch_walls, patch_roof = _blosm_meshes(shapely.box(-300, -300, -200, -200), 0.0, 0.3)
    path = write_scene(
        tmp_path,
        [
            ("keep", shapely.box(-50, -50, 50, 50), 0.0, 20.0),
            ("twin", shapely.box(-50, -50, 50.2, 50), 0.0, 21.0),  # Boston-style duplicate
            ("absurd", shapely.box(200, 200, 240, 240), 0.0, 2320.0),  # Atlanta-style artefact
            ("patch", shapely.box(-300, -300, -200, -200), 0.0, 0.3),
        ],  # Raleigh-style patch
        ground=500.0,
        extra=[("None_forest", "mat-itu_wet_ground", tree_walls)],
    )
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
    podium = shapely.Polygon(
        [(-40, -40), (40, -40), (40, 40), (-40, 40)], [[(-10, -10), (-10, 10), (10, 10), (10, -10)]]
    )
    path = write_scene(
        tmp_path,
        [("podium", podium, 3.0, 23.0), ("tower", shapely.box(-10, -10, 10, 10), 23.0, 83.0)],
    )
    parts = _import(path, params).footprints.parts.sort_values("height_m")
    assert list(parts["height_m"]) == pytest.approx([20.0, 80.0])
    assert parts["footprint"].iloc[0].interiors and parts["area_m2"].sum() == pytest.approx(6400.0)


def test_parts_outside_the_region_are_dropped_or_clipped(tmp_path, params):
    path = write_scene(
        tmp_path,
        [
            ("inside", shapely.box(-10, -10, 10, 10), 0.0, 10.0),
            ("edge", shapely.box(990, -10, 1030, 10), 0.0, 10.0),
            ("far", shapely.box(1500, -10, 1520, 10), 0.0, 10.0),
        ],
        ground=1600.0,
    )
    imported = _import(path, params)
    assert imported.counts["dropped_outside_region"] == 1
    assert imported.counts["clipped_at_region_edge"] == 1
    assert sorted(imported.footprints.parts["area_m2"]) == pytest.approx([200.0, 400.0])


AGAIN = "export the scene again, or pass another --scene-xml"
DROP_OR_AGAIN = "remove that <shape> from the XML, " + AGAIN


def _good_scene(directory: Path) -> Path:
    return write_scene(
        directory,
        [
            ("a", shapely.box(0, 0, 40, 40), 0.0, 10.0),
            ("b", shapely.box(60, 0, 100, 30), 0.0, 30.0),
        ],
        ground=200.0,
    )


def _mesh_file(xml: Path, name: str = "a-roof") -> Path:
    return xml.parent / "meshes" / f"{name}.ply"


def _ply(vertices, faces) -> bytes:
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    return ply_bytes(
        SceneMesh(
            np.asarray(vertices, float).reshape(-1, 3), faces, np.full(len(faces), ROOF, np.uint8)
        ),
        False,
    )


_ASCII_HEADER = (
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    "end_header\n"
)


def _add_shape(xml: Path, filename: str) -> None:
    xml.write_text(
        xml.read_text().replace(
            "</scene>",
            f'<shape type="obj" id="mesh-x"><string name="filename" value="{filename}"/>'
            f'<ref id="mat-itu_concrete"/></shape></scene>',
        )
    )


# Breakers: each breaks a good scene and returns the file the message must name.
Breaker = Callable[[Path], Path]


def xml_text(text: str | bytes) -> Breaker:
    def breaker(xml: Path) -> Path:
        xml.write_bytes(text.encode() if isinstance(text, str) else text)
        return xml

    return breaker


def mesh_bytes(data: str | bytes, name: str = "a-roof") -> Breaker:
    def breaker(xml: Path) -> Path:
        path = _mesh_file(xml, name)
        path.write_bytes(data.encode() if isinstance(data, str) else data)
        return path

    return breaker


def truncated(fraction: float, name: str | None = None) -> Breaker:
    """The first ``fraction`` of the XML (``name`` None) or of the mesh ``name``."""

    def breaker(xml: Path) -> Path:
        path = xml if name is None else _mesh_file(xml, name)
        data = path.read_bytes()
        path.write_bytes(data[: int(len(data) * fraction)])
        return path

    return breaker


def missing_xml(xml: Path) -> Path:
    xml.unlink()
    return xml


def xml_is_a_directory(xml: Path) -> Path:
    xml.unlink()
    xml.mkdir()
    return xml


def only_ground(xml: Path) -> Path:
    lines = xml.read_text().splitlines()
    xml.write_text("\n".join(x for x in lines if "mesh-a" not in x and "mesh-b" not in x))
    return xml


def missing_ply(xml: Path) -> Path:
    _mesh_file(xml, "a-wall").unlink()
    return xml


def ply_is_a_directory(xml: Path) -> Path:
    _mesh_file(xml).unlink()
    _mesh_file(xml).mkdir()
    return xml


def garbage_obj(xml: Path) -> Path:
    path = xml.parent / "meshes" / "x.obj"
    path.write_bytes(GARBAGE)
    _add_shape(xml, "meshes/x.obj")
    return path


def mesh_of_unknown_format(xml: Path) -> Path:
    _add_shape(xml, "scene.xml")  # the XML itself as a mesh: trimesh knows no such format
    return xml


GARBAGE = bytes(range(256)) * 4
TRIANGLE = [[0, 0, 10], [40, 0, 10], [40, 40, 10]]

#: case -> (breaker, what is wrong, the fix).
BAD_SCENES: dict[str, tuple[Breaker, str, str]] = {
    "missing-xml": (missing_xml, "does not exist", "check the path"),
    "xml-is-a-directory": (
        xml_is_a_directory,
        "is a directory",
        "pass the scene's XML file itself",
    ),
    "empty-xml": (xml_text(b""), "not well-formed XML (no element found", AGAIN),
    "not-xml": (xml_text("just some notes"), "not well-formed XML", AGAIN),
    "binary-xml": (xml_text(GARBAGE), "not well-formed XML", AGAIN),
    "truncated-xml": (truncated(0.5), "it is truncated or not a scene file", AGAIN),
    "unknown-encoding": (
        xml_text('<?xml version="1.0" encoding="klingon"?><scene/>'),
        "cannot be decoded (unknown encoding: klingon)",
        "save it as UTF-8",
    ),
    "html-root": (xml_text("<html/>"), "is not a Mitsuba scene", "pass the scene's XML file"),
    "no-shapes": (
        xml_text('<scene version="2.1.0"><bsdf type="diffuse" id="m"/></scene>'),
        "references no mesh",
        AGAIN,
    ),
    "only-ground": (only_ground, "has no building mesh", "sparsepilot scenes build"),
    "sphere-shape": (
        xml_text('<scene><shape type="sphere" id="s"/></scene>'),
        "type 'sphere' is not supported",
        DROP_OR_AGAIN,
    ),
    "filename-without-value": (
        xml_text('<scene><shape type="ply" id="s"><string name="filename"/></shape></scene>'),
        "shape 's' names no mesh file",
        DROP_OR_AGAIN,
    ),
    "shape-without-filename": (
        xml_text('<scene><shape type="ply" id="s"><ref id="m"/></shape></scene>'),
        "shape 's' names no mesh file",
        DROP_OR_AGAIN,
    ),
    "missing-ply": (
        missing_ply,
        "references the mesh 'meshes/a-wall.ply', which is not a file",
        "copy the scene's meshes next to the XML",
    ),
    "ply-is-a-directory": (ply_is_a_directory, "which is not a file", AGAIN),
    "empty-ply": (mesh_bytes(b""), "cannot be read (ValueError: Not a ply file!)", DROP_OR_AGAIN),
    "garbage-ply": (mesh_bytes(GARBAGE), "it is truncated or corrupt", DROP_OR_AGAIN),
    "ply-cut-in-header": (truncated(0.1, "a-roof"), "it is truncated or corrupt", DROP_OR_AGAIN),
    "ply-cut-in-data": (truncated(0.8, "a-wall"), "PLY is unexpected length", DROP_OR_AGAIN),
    "ground-ply-cut": (truncated(0.9, "Plane"), "it is truncated or corrupt", DROP_OR_AGAIN),
    "ply-bad-property-type": (
        mesh_bytes(_ASCII_HEADER.replace("float x", "quux x") + "0 0 1\n1 0 1\n1 1 1\n3 0 1 2\n"),
        "cannot be read (KeyError: 'quux')",
        DROP_OR_AGAIN,
    ),
    "ply-missing-rows": (
        mesh_bytes(_ASCII_HEADER + "0 0 1\n1 0 1\n"),
        "unexpected shapes",
        DROP_OR_AGAIN,
    ),
    "ply-index-out-of-range": (
        mesh_bytes(_ply(TRIANGLE, [0, 1, 99])),
        "a triangle uses vertex 99 of 3",
        DROP_OR_AGAIN,
    ),
    "ply-negative-index": (
        mesh_bytes(_ASCII_HEADER + "0 0 10\n40 0 10\n40 40 10\n3 0 1 -7\n"),
        "a triangle uses vertex -7 of 3",
        DROP_OR_AGAIN,
    ),
    "ply-nan-vertex": (
        mesh_bytes(_ply([[0, 0, np.nan], *TRIANGLE[1:]], [0, 1, 2])),
        "1 vertices are not finite",
        DROP_OR_AGAIN,
    ),
    "ply-without-triangles": (mesh_bytes(_ply([], [])), "it holds no triangle", DROP_OR_AGAIN),
    "garbage-obj": (garbage_obj, "it holds no triangle", DROP_OR_AGAIN),
    "unknown-mesh-format": (
        mesh_of_unknown_format,
        "is in a format that cannot be read",
        "give it as .ply or .obj",
    ),
}


@pytest.mark.parametrize("case", list(BAD_SCENES))
def test_malformed_scenes_raise_one_clear_scene_import_error(tmp_path, params, case):
    """Every broken scene XML or mesh is one SceneImportError naming the broken file,
    what is wrong and the fix; never trimesh's or ElementTree's own exception."""
    xml = _good_scene(tmp_path / "scene")
    _import(xml, params)  # the good scene imports
    breaks, what, fix = BAD_SCENES[case]
    named = breaks(xml)
    with pytest.raises(SceneImportError) as info:
        _import(xml, params)
    message = str(info.value)
    assert repr(str(named)) in message
    assert what in message
    assert fix in message
    assert "\n" not in message


def test_cli_reports_a_broken_mesh_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from sparsepilot.cli import app

    xml = _good_scene(tmp_path / "scene")
    mesh_bytes(_ply(TRIANGLE, [0, 1, 99]))(xml)  # was an IndexError deep in the importer
    artifacts = tmp_path / "artifacts"
    result = CliRunner().invoke(
        app,
        [
            "scenes",
            "import",
            "--city",
            "raleigh",
            "--scene-xml",
            str(xml),
            "--artifacts",
            str(artifacts),
        ],
    )
    assert result.exit_code == 1, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and str(_mesh_file(xml)) in errors[0], result.output
    assert "Traceback" not in result.output
    assert not artifacts.exists() or not any(artifacts.rglob("*.parquet"))


def test_shape_whose_material_has_no_id_is_an_unknown_material(tmp_path, params):
    """A <ref> or nested <bsdf> without an id (hand-edited XML) no longer crashes on None."""
    xml = _good_scene(tmp_path / "scene")
    text = xml.read_text()
    text = text.replace('<ref id="mat-itu_concrete" name="bsdf"/>', '<ref name="bsdf"/>', 1)
    text = text.replace('<ref id="mat-itu_metal" name="bsdf"/>', "<bsdf/>", 1)
    xml.write_text(text)
    imported = _import(xml, params)
    assert imported.counts["material_unknown"] == 2
    assert len(imported.footprints.parts) == 2


# --- surface materials ------------------------------------------------------------------


def _material_scene(directory: Path) -> Path:
    """Brick walls under a metal roof, glass under glass, and walls of no ITU material
    (the default's) under a wood roof; the middle one touches the first."""
    return write_scene(
        directory,
        [
            ("a", shapely.box(-60, -20, -20, 20), 0.0, 20.0),
            ("b", shapely.box(-20, -20, 10, 20), 0.0, 35.0),
            ("c", shapely.box(40, 0, 80, 40), 0.0, 10.0),
        ],
        ground=300.0,
        materials={
            "a": ("mat-itu_brick", "mat-itu_metal"),
            "b": ("mat-itu_glass", "mat-itu_glass"),
            "c": ("mat-unobtainium", "itu_wood"),
        },
    )


def _by_ref(parts) -> dict[str, tuple[str, str]]:
    return {
        r.split("-")[0]: (w, f)
        for r, w, f in zip(parts["ref"], parts["wall_material"], parts["roof_material"])
    }


def test_imported_surfaces_keep_their_material(tmp_path, params):
    imported = _import(_material_scene(tmp_path), params)
    assert _by_ref(imported.footprints.parts) == {
        "a": ("itu_brick", "itu_metal"),
        "b": ("itu_glass", "itu_glass"),
        # Walls of no ITU material get the scene's default (concrete), counted.
        "c": (params.scene.building_material, "itu_wood"),
    }
    assert imported.counts["material_unknown"] == 1


def test_a_roof_without_walls_of_its_own_gives_its_material_to_them(tmp_path, params):
    _, roof = _blosm_meshes(shapely.box(0, 0, 30, 30), 0.0, 15.0)
    path = write_scene(
        tmp_path,
        [("a", shapely.box(-60, -20, -20, 20), 0.0, 20.0)],
        extra=[("lid", "mat-itu_marble", roof)],
    )
    parts = _import(path, params).footprints.parts
    assert _by_ref(parts)["lid#1"] == ("itu_marble", "itu_marble")


def test_surface_materials_reach_the_scene_artifact_and_both_engines(tmp_path, params):
    """Each surface's material is in the mesh (scene.ply's ``radio_material``), the
    manifest's table, the Sionna XML (one mesh per surface kind and material) and the
    Embree engine's geometry."""
    from sparsepilot.cities import Place
    from sparsepilot.propagation.geometry import geometry_from_scene
    from sparsepilot.scene.build import scene_from_scene_xml
    from sparsepilot.scene.export import read_scene
    from sparsepilot.scene.export import write_scene as write_artifact
    from sparsepilot.scene.mesh import GROUND, read_ply

    params = params.replace("scene", surfaces="extruded")
    place = Place("mixed", "mixed", "test", (35.0, -80.0), DEFAULT_H, ())
    scene = scene_from_scene_xml(_material_scene(tmp_path / "in"), place, params.scene)
    write_artifact(scene, tmp_path / "out", {})
    artifact = read_scene(tmp_path / "out")
    default = params.scene.building_material
    table = artifact.radio_materials()
    assert [name for name, _ in table] == [
        params.scene.ground_material,
        default,
        "itu_brick",
        "itu_glass",
        "itu_metal",
        "itu_wood",
    ]
    assert {t for _, t in table[1:]} == {params.scene.building_thickness_m}
    summary = artifact.manifest["summary"]
    assert summary["materials"]["wall"] == {default: 1, "itu_brick": 1, "itu_glass": 1}
    meshes = sorted(p.name for p in (tmp_path / "out" / "meshes").iterdir())
    assert meshes == [
        "ground.ply",
        "roof-glass.ply",
        "roof-metal.ply",
        "roof-wood.ply",
        "wall-brick.ply",
        "wall-glass.ply",
        "wall.ply",
    ]
    xml = (tmp_path / "out" / "scene.xml").read_text()
    for name, _ in table[1:]:
        assert f'id="mat-{name}"' in xml
    assert (
        'value="meshes/wall-brick.ply"/>\n    <boolean name="face_normals" value="true"/>'
        '\n    <ref id="mat-itu_brick"' in xml
    )
    # Each file holds the faces of its kind and material; the Embree view agrees.
    mesh = read_ply(tmp_path / "out" / "scene.ply")
    geometry = geometry_from_scene(artifact)
    assert [m.name for m in geometry.materials] == [name for name, _ in table]
    np.testing.assert_array_equal(geometry.material_index, mesh.radio)
    assert set(mesh.radio[mesh.material == GROUND]) == {0}
    brick = table.index(("itu_brick", params.scene.building_thickness_m))
    walls = read_ply(tmp_path / "out" / "meshes" / "wall-brick.ply")
    assert walls.n_triangles == int(np.sum((mesh.material == WALL) & (mesh.radio == brick)))
    parts = artifact.footprints.parts
    a = parts[parts["ref"].str.startswith("a-")]["footprint"].iloc[0]
    np.testing.assert_allclose(
        [*walls.vertices[:, :2].min(0), *walls.vertices[:, :2].max(0)], a.bounds, atol=1e-3
    )  # building a's walls


def _original_scene(directory: Path) -> Path:
    """Two buildings, the second twice (a coincident copy under another name), a hedge of
    vegetation over the street between them, no ground mesh."""
    hedge = extrude_parts(
        np.array([shapely.box(45, 0, 55, 30)], dtype=object), np.array([0.0]), np.array([6.0])
    )
    walls, roof = _blosm_meshes(shapely.box(60, 0, 100, 30), 0.0, 30.0)
    return write_scene(
        directory,
        [
            ("a", shapely.box(0, 0, 40, 40), 0.0, 10.0),
            ("b", shapely.box(60, 0, 100, 30), 0.0, 30.0),
        ],
        extra=[
            ("b_001-wall", "mat-itu_concrete", walls),
            ("b_001-roof", "mat-itu_metal", roof),
            ("None_vegetation", "mat-itu_wet_ground", hedge),
        ],
    )


def test_original_surfaces_are_the_xmls_triangles_shifted(tmp_path, params):
    """``scene.surfaces: original``: the mesh is every triangle of the XML, vegetation and
    the duplicate included, moved by the import's shift alone, each with its material at
    Sionna's default thickness; no ground where the XML has none; the footprints are
    still the deduplicated extrusion's."""
    from sparsepilot.cities import Place
    from sparsepilot.scene.build import scene_from_scene_xml
    from sparsepilot.scene.importer import SIONNA_DEFAULT_THICKNESS_M, _shapes
    from sparsepilot.scene.mesh import GROUND, OTHER, read_ply

    xml = _original_scene(tmp_path)
    place = Place("orig", "orig", "test", (35.0, -80.0), DEFAULT_H, ())
    scene = scene_from_scene_xml(xml, place, params.scene)
    assert params.scene.surfaces == "original"
    assert len(scene.footprints.parts) == 2  # the copy of b is no second building
    shift = np.array([*footprints_from_scene_xml(xml, params.scene, DEFAULT_H).shift_m, 0.0])
    sources = [read_ply(path) for _, path, _ in _shapes(xml)]
    expected = np.concatenate([m.vertices[m.faces] for m in sources]) + shift  # [n_f, 3, 3]
    mesh = scene.mesh
    np.testing.assert_allclose(mesh.vertices[mesh.faces], expected)
    assert not (mesh.material == GROUND).any()
    hedge = sources[-1].n_triangles
    assert (mesh.material[-hedge:] == OTHER).all() and (mesh.material[:-hedge] != OTHER).all()
    table = scene.radio_materials
    assert table[0][0] == params.scene.ground_material  # index 0 stays the ground's
    assert {t for _, t in table[1:]} == {SIONNA_DEFAULT_THICKNESS_M}
    assert [table[k][0] for k in mesh.radio[-hedge:]] == ["itu_wet_ground"] * hedge
    assert scene.summary["surfaces"] == "original"


def test_vegetation_is_no_building_for_the_indoor_mask(tmp_path, params):
    """A cell under the hedge is outdoors, one under a roof indoors: the radio engines'
    indoor mask looks for building faces, not for any face above the ground."""
    from sparsepilot.cities import Place
    from sparsepilot.propagation.geometry import geometry_from_scene
    from sparsepilot.scene.build import scene_from_scene_xml
    from sparsepilot.scene.export import read_scene
    from sparsepilot.scene.export import write_scene as write_artifact

    xml = _original_scene(tmp_path / "in")
    place = Place("orig", "orig", "test", (35.0, -80.0), DEFAULT_H, ())
    write_artifact(scene_from_scene_xml(xml, place, params.scene), tmp_path / "out", {})
    geometry = geometry_from_scene(read_scene(tmp_path / "out"))
    dx, dy = footprints_from_scene_xml(xml, params.scene, DEFAULT_H).shift_m
    points = np.array(
        [[50.0 + dx, 15.0 + dy, 1.5], [20.0 + dx, 20.0 + dy, 1.5], [50 + dx, 60 + dy, 1.5]]
    )
    assert geometry.indoor_mask(points).tolist() == [False, True, False]


def test_a_scene_of_the_default_material_is_written_as_before(town, params):
    """An OSM or synthetic scene without other materials: ground, wall and roof meshes of
    the two default materials, as scenes were written before materials per surface."""
    from sparsepilot.scene.export import scene_xml

    xml = (town.directory / "scene.xml").read_text()
    assert xml == scene_xml(params.scene)  # materials only: the region does not matter
    assert sorted(p.name for p in (town.directory / "meshes").iterdir()) == [
        "ground.ply",
        "roof.ply",
        "wall.ply",
    ]
    assert town.radio_materials() == (
        (params.scene.ground_material, params.scene.ground_thickness_m),
        (params.scene.building_material, params.scene.building_thickness_m),
    )


def test_a_scene_written_before_materials_per_surface_still_reads(tmp_path, town, params):
    """No table in the manifest, no ``radio_material`` in scene.ply: ground and building
    materials from its parameters, as before."""
    import json
    import shutil

    from sparsepilot.artifacts import sha256_file
    from sparsepilot.propagation.geometry import geometry_from_scene
    from sparsepilot.scene.export import read_scene
    from sparsepilot.scene.mesh import GROUND

    old = tmp_path / "old"
    shutil.copytree(town.directory, old)
    mesh = town.mesh()
    (old / "scene.ply").write_bytes(
        ply_bytes(SceneMesh(mesh.vertices, mesh.faces, mesh.material), True)
    )
    manifest = json.loads((old / "manifest.json").read_text())
    del manifest["summary"]["radio_materials"]
    manifest["files"]["scene.ply"] = sha256_file(old / "scene.ply")
    (old / "manifest.json").write_text(json.dumps(manifest))
    artifact = read_scene(old)
    assert artifact.mesh().radio is None
    geometry = geometry_from_scene(artifact)
    assert [m.name for m in geometry.materials] == [
        params.scene.ground_material,
        params.scene.building_material,
    ]
    np.testing.assert_array_equal(geometry.material_index, (mesh.material != GROUND))
    np.testing.assert_array_equal(geometry_from_scene(town).material_index, geometry.material_index)


def test_osm_material_tags_map_onto_itu_materials(tmp_path, params):
    from osm_fixtures import OSMBuilder

    from sparsepilot.frame import LocalFrame
    from sparsepilot.scene.footprints import footprints_from_raw
    from sparsepilot.scene.osm import raw_buildings_from_file

    osm = OSMBuilder()
    brick = osm.rect(-100, -100, -60, -60, {"building": "yes", "building:material": "brick"})
    stone = osm.rect(-40, -100, 0, -60, {"building": "yes", "building:material": "stone"})
    plain = osm.rect(20, -100, 60, -60, {"building": "yes"})
    glass = osm.rect(
        -100,
        0,
        -60,
        40,
        {"building": "yes", "building:material": "Glass;steel", "roof:material": "metal"},
    )
    outline = osm.rect(
        0, 0, 60, 60, {"building": "yes", "building:material": "wood", "roof:material": "tiles"}
    )
    part = osm.rect(10, 10, 30, 30, {"building:part": "yes", "height": "20"})
    raw = raw_buildings_from_file(osm.write(tmp_path / "data.osm"))
    fp = footprints_from_raw(raw, LocalFrame(osm.lat0, osm.lon0), params.scene, 7.5)
    default = params.scene.building_material
    got = {
        r: (w, f)
        for r, w, f in zip(fp.parts["ref"], fp.parts["wall_material"], fp.parts["roof_material"])
    }
    assert got[f"way/{brick}"] == ("itu_brick", "itu_brick")
    assert got[f"way/{stone}"] == (default, default)  # stone: no ITU material
    assert got[f"way/{plain}"] == (default, default)
    assert got[f"way/{glass}"] == ("itu_glass", "itu_metal")
    # roof:material=tiles has no ITU counterpart: the roof takes the walls' material; the
    # part, untagged, takes its outline's.
    assert got[f"way/{outline}"] == ("itu_wood", "itu_wood")
    assert got[f"way/{part}"] == ("itu_wood", "itu_wood")
    assert fp.counts["material_tag_itu"] == 4 and fp.counts["material_tag_not_itu"] == 1
    assert fp.counts["material_untagged"] == 1
