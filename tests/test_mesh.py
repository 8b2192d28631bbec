"""Extrusion: closed, outward-facing prisms with exact volumes; PLY round trip."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import trimesh
from mesh_checks import is_closed

from sparsepilot.scene.mesh import (
    GROUND,
    ROOF,
    WALL,
    SceneMesh,
    extrude_parts,
    mesh_from_parts,
    ply_bytes,
    read_ply,
)


def _trimesh(mesh: SceneMesh) -> trimesh.Trimesh:
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


COURTYARD = shapely.Polygon(
    [(0, 0), (40, 0), (40, 30), (0, 30)], [[(10, 10), (10, 20), (30, 20), (30, 10)]]
)
L_SHAPE = shapely.Polygon([(0, 0), (20, 0), (20, 5), (5, 5), (5, 20), (0, 20)])
# Collinear points give earcut zero-area triangles, which must be wound like the rest.
COLLINEAR = shapely.Polygon(
    [(0, 0), (5, 0), (10, 0), (20, 0), (20, 20), (0, 20)],
    [[(5, 5), (5, 15), (15, 15), (15, 10), (15, 7), (15, 5), (8, 5)]],
)
# Valid, with a hole that touches the shell at (0, 10): the point is in both rings.
TOUCHING_HOLE = shapely.Polygon(
    [(0, 0), (20, 0), (20, 20), (0, 20), (0, 10)], [[(0, 10), (10, 5), (10, 15)]]
)


@pytest.mark.parametrize(
    "polygon",
    [
        shapely.box(0, 0, 10, 20),
        COURTYARD,
        L_SHAPE,
        TOUCHING_HOLE,
        COLLINEAR,
        shapely.Polygon([(0, 0), (0, 10), (10, 10), (10, 0)]),
    ],
)
def test_prism_is_closed_with_exact_volume(polygon):
    mesh = extrude_parts(np.array([polygon], dtype=object), np.array([2.0]), np.array([17.0]))
    tm = _trimesh(mesh)
    assert is_closed(mesh)
    assert tm.is_watertight == (polygon is not TOUCHING_HOLE)
    # A positive volume means every normal points outwards.
    assert tm.volume == pytest.approx(polygon.area * 15.0, rel=1e-9)
    assert mesh.vertices[:, 2].min() == 2.0 and mesh.vertices[:, 2].max() == 17.0
    normals = tm.face_normals
    roof = mesh.material == ROOF
    assert np.allclose(np.abs(normals[roof][:, 2]), 1.0)
    assert np.allclose(normals[mesh.material == WALL][:, 2], 0.0, atol=1e-12)
    top = roof & (mesh.vertices[mesh.faces][:, :, 2].min(axis=1) == 17.0)
    assert np.all(normals[top][:, 2] > 0)
    assert tm.area_faces[top].sum() == pytest.approx(polygon.area)


def test_scene_mesh_has_ground_then_buildings():
    mesh = mesh_from_parts(
        np.array([COURTYARD], dtype=object),
        np.zeros(1),
        np.full(1, 10.0),
        (-100.0, -100.0, 100.0, 100.0),
    )
    ground = mesh.select(GROUND)
    assert ground.n_triangles == 2
    assert _trimesh(ground).area == pytest.approx(200.0 * 200.0)
    assert np.all(_trimesh(ground).face_normals[:, 2] > 0.99)
    assert _trimesh(mesh.select(ROOF)).area == pytest.approx(2 * COURTYARD.area)
    assert _trimesh(mesh.select(WALL)).area == pytest.approx(COURTYARD.length * 10.0)


def test_ply_round_trip_keeps_materials(tmp_path):
    mesh = mesh_from_parts(
        np.array([L_SHAPE], dtype=object), np.zeros(1), np.full(1, 6.0), (-50.0, -50.0, 50.0, 50.0)
    )
    path = tmp_path / "scene.ply"
    path.write_bytes(ply_bytes(mesh, with_material=True))
    back = read_ply(path)
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.material, mesh.material)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-4)  # float32 on disk
    plain = tmp_path / "plain.ply"
    plain.write_bytes(ply_bytes(mesh, with_material=False))
    assert trimesh.load(plain, process=False).faces.shape == mesh.faces.shape
    # The bytes are the binary PLY format itself, decoded here independently of read_ply.
    data = ply_bytes(mesh, True)
    header = (
        b"ply\nformat binary_little_endian 1.0\ncomment written by sparsepilot\n"
        b"element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
        b"element face %d\nproperty list uchar int vertex_indices\n"
        b"property uchar material\nend_header\n"
    ) % (len(mesh.vertices), len(mesh.faces))
    assert data.startswith(header)
    body = data[len(header) :]
    vertices = np.frombuffer(body, "<f4", 3 * len(mesh.vertices)).reshape(-1, 3)
    faces = np.frombuffer(
        body, np.dtype([("n", "u1"), ("v", "<i4", 3), ("m", "u1")]), offset=vertices.nbytes
    )
    assert len(body) == vertices.nbytes + faces.nbytes
    np.testing.assert_array_equal(vertices, mesh.vertices.astype(np.float32))
    assert (faces["n"] == 3).all()
    np.testing.assert_array_equal(faces["v"], mesh.faces)
    np.testing.assert_array_equal(faces["m"], mesh.material)
