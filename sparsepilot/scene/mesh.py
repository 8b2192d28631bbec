"""Watertight prisms from footprints, a ground plane, and PLY input/output.

Faces carry a material id: :data:`GROUND`, :data:`WALL` or :data:`ROOF` (horizontal
building faces: tops and, so that every prism is closed, bottoms), or :data:`OTHER`
(a surface of an imported scene that is neither building nor ground: vegetation, water,
traced by the radio engines but no building); and, in a scene's
mesh, a radio material: an index into the scene's table of ITU materials (ground first,
:attr:`SceneMesh.radio`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import cast

import mapbox_earcut
import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = [
    "GROUND",
    "WALL",
    "ROOF",
    "OTHER",
    "MATERIAL_NAMES",
    "SceneMesh",
    "extrude_parts",
    "ground_plane",
    "mesh_from_parts",
    "ply_bytes",
    "read_ply",
]

GROUND, WALL, ROOF, OTHER = 0, 1, 2, 3
MATERIAL_NAMES = {GROUND: "ground", WALL: "wall", ROOF: "roof", OTHER: "other"}


@dataclass(frozen=True)
class SceneMesh:
    """A triangle mesh with one material id per face.

    Attributes
    ----------
    vertices
        ``[n_v, 3]`` float64, local ENU [m].
    faces
        ``[n_f, 3]`` int64, counter-clockwise seen from outside.
    material
        ``[n_f]`` uint8, :data:`GROUND`, :data:`WALL`, :data:`ROOF` or :data:`OTHER`.
    radio
        ``[n_f]`` uint8 index into the scene's radio materials (0: the ground's), or
        None where none is given (a mesh read from elsewhere, a scene written before
        surfaces had materials of their own).
    """

    vertices: np.ndarray
    faces: np.ndarray
    material: np.ndarray
    radio: np.ndarray | None = None

    @property
    def n_triangles(self) -> int:
        return int(len(self.faces))

    def select(self, material: int, radio: int | None = None) -> SceneMesh:
        """The faces of one material (and, given, of one radio material), with only the
        vertices they use."""
        keep = self.material == material
        if radio is not None:
            keep &= self.radio == radio
        faces = self.faces[keep]
        used, inverse = np.unique(faces, return_inverse=True)
        return SceneMesh(
            self.vertices[used],
            inverse.reshape(-1, 3).astype(np.int64),
            np.full(len(faces), material, dtype=np.uint8),
            None if self.radio is None else self.radio[keep],
        )

    @staticmethod
    def concatenate(meshes: list[SceneMesh]) -> SceneMesh:
        """One mesh of several; radio materials kept if every mesh has them."""
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        radio = (
            np.concatenate([m.radio for m in meshes]).astype(np.uint8)
            if all(m.radio is not None for m in meshes)
            else None
        )
        return SceneMesh(
            np.concatenate([m.vertices for m in meshes]),
            np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]),
            np.concatenate([m.material for m in meshes]),
            radio,
        )


def _rings(polygon: Polygon) -> list[np.ndarray]:
    """Exterior (counter-clockwise) then holes (clockwise), without the closing point.

    Collinear points are removed first: earcut would fill them with zero-area triangles,
    whose winding is arbitrary and would break the pairing of edges.
    """
    polygon = shapely.orient_polygons(shapely.simplify(polygon, 0.0))
    return [np.asarray(r.coords)[:-1, :2] for r in (polygon.exterior, *polygon.interiors)]


def _prism(polygon: Polygon, base: float, top: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rings = _rings(polygon)
    xy = np.concatenate(rings)  # [n, 2]
    n = len(xy)
    ends = np.cumsum([len(r) for r in rings]).astype(np.uint32)
    caps = mapbox_earcut.triangulate_float64(xy, ends).reshape(-1, 3).astype(np.int64)
    a, b, c = xy[caps[:, 0]], xy[caps[:, 1]], xy[caps[:, 2]]
    clockwise = ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]) < 0
    caps[clockwise] = caps[clockwise][:, ::-1]
    starts = np.concatenate([[0], ends[:-1]]).astype(np.int64)
    i = np.arange(n)
    ring_of = np.searchsorted(ends, i, side="right")
    j = np.where(i + 1 == ends[ring_of], starts[ring_of], i + 1)  # next vertex on the ring
    # Vertices 0..n-1 are at the base, n..2n-1 at the top.
    walls = np.concatenate([np.column_stack([i, j, j + n]), np.column_stack([i, j + n, i + n])])
    # A valid polygon may have a hole touching its shell at a vertex: both rings then hold
    # that point, and the copies must be one vertex for the edges to pair up.
    unique_xy, first, canon = np.unique(xy, axis=0, return_index=True, return_inverse=True)
    if len(unique_xy) < n:
        order = np.argsort(first)  # keep ring order so that the bytes stay deterministic
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        canon = rank[canon.reshape(-1)]
        xy, n = unique_xy[order], len(unique_xy)
        caps, walls = canon[caps], canon[walls % len(canon)] + n * (walls >= len(canon))
    faces = np.concatenate([caps[:, ::-1], caps + n, walls])
    vertices = np.concatenate(
        [np.column_stack([xy, np.full(n, base)]), np.column_stack([xy, np.full(n, top)])]
    )
    material = np.concatenate([np.full(2 * len(caps), ROOF), np.full(len(walls), WALL)])
    return vertices, faces, material.astype(np.uint8)


def extrude_parts(
    footprints: np.ndarray,
    base_m: np.ndarray,
    height_m: np.ndarray,
    wall_radio: np.ndarray | None = None,
    roof_radio: np.ndarray | None = None,
) -> SceneMesh:
    """One closed prism per footprint, from ``base_m`` to ``height_m`` [m] above ground.

    Parameters
    ----------
    footprints
        ``[n]`` shapely Polygons (holes allowed), local ENU [m].
    base_m, height_m
        ``[n]`` bottom and top [m].
    wall_radio, roof_radio
        ``[n]`` radio material of each prism's walls and of its top and bottom
        (:attr:`SceneMesh.radio`); None: the mesh has no radio materials.
    """
    pieces = [_prism(p, float(b), float(h)) for p, b, h in zip(footprints, base_m, height_m)]
    with_radio = wall_radio is not None and roof_radio is not None
    if not pieces:
        return SceneMesh(
            np.zeros((0, 3)),
            np.zeros((0, 3), np.int64),
            np.zeros(0, np.uint8),
            np.zeros(0, np.uint8) if with_radio else None,
        )
    offsets = np.cumsum([0] + [len(v) for v, _, _ in pieces[:-1]])
    material = np.concatenate([m for _, _, m in pieces])
    radio = None
    if with_radio:
        part = np.repeat(np.arange(len(pieces)), [len(m) for _, _, m in pieces])
        radio = np.where(
            material == WALL, np.asarray(wall_radio)[part], np.asarray(roof_radio)[part]
        ).astype(np.uint8)
    return SceneMesh(
        np.concatenate([v for v, _, _ in pieces]),
        np.concatenate([f + o for (_, f, _), o in zip(pieces, offsets)]),
        material,
        radio,
    )


def ground_plane(bounds: tuple[float, float, float, float], z: float = 0.0) -> SceneMesh:
    """Two upward-facing triangles covering ``(xmin, ymin, xmax, ymax)`` [m] at height z
    (radio material 0, the ground's)."""
    xmin, ymin, xmax, ymax = bounds
    vertices = np.array([[xmin, ymin, z], [xmax, ymin, z], [xmax, ymax, z], [xmin, ymax, z]])
    return SceneMesh(
        vertices,
        np.array([[0, 1, 2], [0, 2, 3]]),
        np.full(2, GROUND, dtype=np.uint8),
        np.zeros(2, np.uint8),
    )


def mesh_from_parts(
    footprints: np.ndarray,
    base_m: np.ndarray,
    height_m: np.ndarray,
    bounds: tuple[float, float, float, float],
    wall_radio: np.ndarray | None = None,
    roof_radio: np.ndarray | None = None,
) -> SceneMesh:
    """The scene mesh: the ground plane over the region, then every building prism (with
    their radio materials, where given)."""
    return SceneMesh.concatenate(
        [ground_plane(bounds), extrude_parts(footprints, base_m, height_m, wall_radio, roof_radio)]
    )


def ply_bytes(mesh: SceneMesh, with_material: bool) -> bytes:
    """A binary little-endian PLY (float32 vertices), optionally with a face ``material``
    (and ``radio_material``, where the mesh has radio materials)."""
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by sparsepilot",
        f"element vertex {len(mesh.vertices)}",
        "property float x",
        "property float y",
        "property float z",
        f"element face {len(mesh.faces)}",
        "property list uchar int vertex_indices",
    ]
    face_fields = [("n", "u1"), ("idx", "<i4", (3,))]
    radio = with_material and mesh.radio is not None
    if with_material:
        header.append("property uchar material")
        face_fields.append(("material", "u1"))
    if radio:
        header.append("property uchar radio_material")
        face_fields.append(("radio_material", "u1"))
    header.append("end_header")
    faces = np.zeros(len(mesh.faces), dtype=face_fields)
    faces["n"] = 3
    faces["idx"] = mesh.faces
    if with_material:
        faces["material"] = mesh.material
    if radio:
        faces["radio_material"] = mesh.radio
    return (
        ("\n".join(header) + "\n").encode("ascii")
        + mesh.vertices.astype("<f4").tobytes()
        + faces.tobytes()
    )


def read_ply(path: str | Path) -> SceneMesh:
    """Read a triangle PLY written by :func:`ply_bytes` or by Blender (any extra properties).

    Faces without a ``material`` property get :data:`WALL`; the caller reclassifies.
    A ``radio_material`` property becomes :attr:`SceneMesh.radio`.
    """
    import trimesh

    # force="mesh" always returns a Trimesh; trimesh.load is annotated as any Geometry.
    mesh = cast(trimesh.Trimesh, trimesh.load(str(path), process=False, force="mesh"))
    raw = mesh.metadata.get("_ply_raw", {})
    face_data = raw.get("face", {}).get("data")
    names = getattr(getattr(face_data, "dtype", None), "names", None) or ()
    if "material" in names:
        material = face_data["material"]
    else:
        material = np.full(len(mesh.faces), WALL, dtype=np.uint8)
    radio = (
        np.asarray(face_data["radio_material"], dtype=np.uint8).reshape(-1)
        if "radio_material" in names
        else None
    )
    return SceneMesh(
        np.asarray(mesh.vertices, dtype=np.float64),
        np.asarray(mesh.faces, dtype=np.int64),
        np.asarray(material, dtype=np.uint8).reshape(-1),
        radio,
    )
