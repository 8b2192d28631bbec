"""Import Mitsuba/Sionna RT scenes (XML + PLY, e.g. Blender/Blosm exports) as footprints.

The importer reads a scene's meshes, classifies each by its material and name, and
derives building parts from the roofs: each connected set of roof triangles, projected
to the ground, is one part whose height is the roof's top. The scene is then rebuilt by
the same extrusion as an OSM city, so the mesh is watertight and the invalid-placement
checks and scene features treat imported and OSM cities alike.

Choices (documented in the README):

- vegetation and forest meshes are dropped (the radio twin models no foliage), as are
  water surfaces; ground meshes are replaced by our ground plane over the region;
- every other mesh is a building; its material is recorded and unknown kinds counted.
  The rebuilt scene keeps each surface's ITU material: a part's roof (and floor) that of
  the mesh its roof comes from, its walls that of most of the wall area along its
  outline (within 1 m: Blosm exports a building's walls and roof as separate meshes,
  which may be of different materials), the roof's where no wall is found; a material
  that is no ITU material gets ``scene.building_material``;
- parts that coincide with an earlier part (footprint IoU above 0.9: an export that
  holds a building twice, under two mesh names) are dropped, the first kept;
- geometry above ``scene.max_building_height_m`` (an export artefact) keeps its
  footprint (the hull of its faces) at the city's default height; parts lower than
  ``scene.min_building_height_m`` (e.g. a flat patch lying on the ground) are dropped;
  both are counted;
- one roof component is one building (Blosm draws each OSM building or part as its own
  roof; row houses that merely touch are separate buildings);
- heights are measured from the local ground: the lowest building vertex within 25 m,
  so that scenes whose buildings sit at terrain elevation stand on our flat ground at
  z = 0 with their own heights, and a tower on a podium reaches down to the podium's
  ground;
- everything is re-centred on the centre of the scene's extent (its ground mesh, if any).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
import shapely
from shapely.strtree import STRtree

from ..artifacts import sha256_file
from ..config import SceneParams
from ..errors import SceneImportError
from ..itu import ITU_PARAMETERS, itu_name
from .footprints import Footprints, clean_parts
from .mesh import GROUND, OTHER, ROOF, WALL, SceneMesh, read_ply

__all__ = [
    "ITU_MATERIALS",
    "SIONNA_DEFAULT_THICKNESS_M",
    "ImportedScene",
    "OriginalSurfaces",
    "footprints_from_scene_xml",
    "material_kind",
    "surfaces_from_scene_xml",
]

#: ITU-R P.2040 material names as Sionna RT spells them (without the ``itu_`` prefix).
ITU_MATERIALS = tuple(name for name in ITU_PARAMETERS if name != "vacuum")
# Whole words only: Raleigh's "Moore_Square_Parking_Deck" and "227_Fayetteville_Street" are
# buildings, not a park and a tree.
_VEGETATION = re.compile(
    r"(^|[^a-z])(forest|vegetation|trees?|grass|parks?|foliage)([^a-z]|$)", re.IGNORECASE
)
_WATER = re.compile(r"water", re.IGNORECASE)
_GROUND_NAME = re.compile(r"(^|[^a-z])(plane|ground|terrain)([^a-z]|$)", re.IGNORECASE)
_DUPLICATE_IOU = 0.9
_ROOF_NORMAL_Z = 0.5
_GROUND_RADIUS_M = 25.0
_WALL_DISTANCE_M = 1.0


def _normalise_material(material_id: str) -> str:
    """``mat-itu_concrete`` / ``itu_concrete`` / ``concrete`` -> ``concrete``."""
    name = material_id.lower()
    for prefix in ("mat-", "mat_", "itu_", "itu-"):
        if name.startswith(prefix):
            name = name[len(prefix) :]
    return name


def material_kind(material_id: str, shape_name: str) -> tuple[str, str]:
    """Classify a shape: ``(kind, material)``, kind in building/ground/vegetation/water.

    The name decides vegetation and water (Blosm gives forests a ground material); a
    ground material or a ground-like name makes ground; everything else is a building.
    Unknown building materials are reported as ``"unknown"``.
    """
    material = _normalise_material(material_id)
    if _VEGETATION.search(shape_name):
        return "vegetation", material
    if _WATER.search(shape_name) or _WATER.search(material):
        return "water", material
    if material.endswith("ground") or _GROUND_NAME.search(Path(shape_name).stem):
        return "ground", material
    return "building", material if material in ITU_MATERIALS else "unknown"


@dataclass(frozen=True)
class ImportedScene:
    """What the importer found, besides the footprints.

    Attributes
    ----------
    footprints
        The cleaned building parts, local ENU [m].
    shift_m
        ``(dx, dy)`` [m] added to the scene's coordinates to re-centre it.
    has_ground
        Whether the scene had a ground mesh of its own.
    counts
        Meshes per kind and material, triangles, repairs and drops.
    inputs
        SHA-256 of the scene XML and of every mesh it references, by path relative to the
        XML's folder.
    ground_p90_m
        [m] the 90th percentile over the parts of the local ground they stand on in the
        XML (the lowest building vertex within 25 m): about 0 for a scene on flat ground
        at z = 0, metres to tens of metres for one whose buildings stand on terrain.
    """

    footprints: Footprints
    shift_m: tuple[float, float]
    has_ground: bool
    counts: dict[str, int] = field(default_factory=dict)
    inputs: dict[str, str] = field(default_factory=dict)
    ground_p90_m: float = 0.0


_EXPORT_AGAIN = "export the scene again, or pass another --scene-xml"
_DROP_OR_EXPORT = (
    "remove that <shape> from the XML, export the scene again, or pass another --scene-xml"
)


def _shapes(xml_path: Path) -> list[tuple[str, Path, str]]:
    """``(shape name, mesh path, material id)`` for every mesh the XML references."""
    try:
        root = ET.parse(xml_path).getroot()
    except ET.ParseError as exc:
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} is not well-formed XML ({exc}); "
            f"it is truncated or not a scene file: {_EXPORT_AGAIN}."
        ) from exc
    except (LookupError, ValueError) as exc:  # an unknown or unsupported declared encoding
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} cannot be decoded ({exc}); save "
            f"it as UTF-8 or {_EXPORT_AGAIN}."
        ) from exc
    except OSError as exc:
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} cannot be read ({exc}); check "
            f"its permissions, or {_EXPORT_AGAIN}."
        ) from exc
    if root.tag != "scene":
        raise SceneImportError(
            f"{str(xml_path)!r} is not a Mitsuba scene (root element "
            f"<{root.tag}>, expected <scene>); pass the scene's XML file "
            f"with --scene-xml."
        )
    shapes = []
    for shape in root.iter("shape"):
        kind = shape.get("type")
        filename = shape.find("string[@name='filename']")
        if kind not in ("ply", "obj"):
            raise SceneImportError(
                f"scene XML {str(xml_path)!r}: shape {shape.get('id')!r} of "
                f"type {kind!r} is not supported; only ply and obj meshes "
                f"are: {_DROP_OR_EXPORT}."
            )
        value = filename.get("value") if filename is not None else None
        if not value:
            raise SceneImportError(
                f"scene XML {str(xml_path)!r}: shape {shape.get('id')!r} "
                f'names no mesh file (no <string name="filename" '
                f"value=...>); {_DROP_OR_EXPORT}."
            )
        ref = shape.find("ref")
        nested = shape.find("bsdf")
        material = (
            ref.get("id")
            if ref is not None
            else (nested.get("id") or nested.get("type") if nested is not None else None)
        )
        try:
            path = (xml_path.parent / value).resolve()
            exists = path.is_file()
        except OSError as exc:  # e.g. a file name too long for the file system
            raise SceneImportError(
                f"scene XML {str(xml_path)!r} references the mesh "
                f"{value!r}, which cannot be looked up ({exc}); "
                f"{_EXPORT_AGAIN}."
            ) from exc
        if not exists:
            raise SceneImportError(
                f"scene XML {str(xml_path)!r} references the mesh "
                f"{value!r}, which is not a file at {str(path)!r}; copy "
                f"the scene's meshes next to the XML as it expects, or "
                f"{_EXPORT_AGAIN}."
            )
        shapes.append((shape.get("id") or path.stem, path, material or "unknown"))
    if not shapes:
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} references no mesh (no <shape> "
            f"of type ply or obj); {_EXPORT_AGAIN}."
        )
    return shapes


#: What reading a broken mesh raises: trimesh's parsers fail with these (fuzzed:
#: truncated and bit-flipped PLY files); UnboundLocalError is a trimesh bug on some
#: corrupt headers.
_MESH_READ_ERRORS = (
    ValueError,
    OSError,
    EOFError,
    KeyError,
    IndexError,
    TypeError,
    UnboundLocalError,
)


def _read_mesh(path: Path) -> SceneMesh:
    """A scene's mesh file, checked: triangles indexing existing, finite vertices."""
    try:
        mesh = read_ply(path) if path.suffix.lower() == ".ply" else _read_other(path)
    except NotImplementedError as exc:  # trimesh knows no such format
        raise SceneImportError(
            f"mesh {str(path)!r} is in a format that cannot be read ({exc}); "
            f"give it as .ply or .obj: {_DROP_OR_EXPORT}."
        ) from exc
    except _MESH_READ_ERRORS as exc:
        raise SceneImportError(
            f"mesh {str(path)!r} cannot be read ({type(exc).__name__}: "
            f"{exc}); it is truncated or corrupt: {_DROP_OR_EXPORT}."
        ) from exc
    vertices, faces = mesh.vertices, mesh.faces
    problem = None
    if (
        vertices.ndim != 2
        or vertices.shape[1] != 3
        or faces.ndim != 2
        or faces.shape[1] != 3
        or len(mesh.material) != len(faces)
    ):
        problem = (
            f"its arrays have unexpected shapes (vertices {vertices.shape}, faces "
            f"{faces.shape}, materials {mesh.material.shape})"
        )
    elif len(faces) == 0:
        problem = "it holds no triangle"
    elif faces.min() < 0 or faces.max() >= len(vertices):
        problem = (
            f"a triangle uses vertex {int(faces.min() if faces.min() < 0 else faces.max())}"
            f" of {len(vertices)}"
        )
    elif not np.isfinite(vertices).all():
        problem = f"{int((~np.isfinite(vertices)).any(axis=1).sum())} vertices are not finite"
    if problem is not None:
        raise SceneImportError(
            f"mesh {str(path)!r} is not a usable triangle mesh ({problem}); {_DROP_OR_EXPORT}."
        )
    return mesh


def _components(
    mesh: SceneMesh, owner: np.ndarray, faces: np.ndarray, *, across_shapes: bool = False
) -> list[tuple[np.ndarray, int]]:
    """Connected components of some faces: ``(face indices, owning shape index)`` each.

    Vertices are welded at 1 cm so that the triangles of one roof connect; unless
    ``across_shapes``, faces of different shapes never do, so that a roof and its
    coincident twin stay apart.
    """
    import trimesh

    if len(faces) == 0:
        return []
    group = np.zeros_like(owner) if across_shapes else owner
    key = np.column_stack(
        [
            np.round(mesh.vertices * 100).astype(np.int64)[mesh.faces[faces]].reshape(-1, 3),
            np.repeat(group[faces], 3),
        ]
    )
    _, welded = np.unique(key, axis=0, return_inverse=True)
    welded = welded.reshape(-1, 3)
    edges = np.concatenate([welded[:, [0, 1]], welded[:, [1, 2]], welded[:, [2, 0]]])
    labels = trimesh.graph.connected_component_labels(edges, node_count=int(welded.max()) + 1)
    face_label = labels[welded[:, 0]]
    order = np.argsort(face_label, kind="stable")
    splits = np.flatnonzero(np.diff(face_label[order])) + 1
    return [(faces[idx], int(owner[faces[idx[0]]])) for idx in np.split(order, splits)]


def _roof_parts(
    mesh: SceneMesh, owner: np.ndarray, candidates: np.ndarray
) -> list[tuple[np.ndarray, int]]:
    """Connected components of the roof faces (normal within 60 degrees of vertical)."""
    v = mesh.vertices[mesh.faces]  # [n_f, 3, 3]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    roof = candidates & (norm > 1e-9) & (np.abs(normal[:, 2]) > _ROOF_NORMAL_Z * norm)
    return _components(mesh, owner, np.flatnonzero(roof))


def footprints_from_scene_xml(
    xml_path: str | Path, params: SceneParams, default_height_m: float
) -> ImportedScene:
    """Derive building parts from a Mitsuba/Sionna scene.

    Parameters
    ----------
    xml_path
        The scene XML; meshes are resolved relative to it.
    params
        The scene section (region, height limits, sliver thresholds).
    default_height_m
        The city's default height [m], used to repair absurd roofs.

    Raises
    ------
    SceneImportError
        On a malformed XML, a missing or unreadable mesh, or a scene without buildings.
    """
    xml_path = Path(xml_path)
    if xml_path.is_dir():
        raise SceneImportError(
            f"scene XML {str(xml_path)!r} is a directory; pass the scene's XML file itself."
        )
    if not xml_path.is_file():
        raise SceneImportError(f"scene XML {str(xml_path)!r} does not exist; check the path.")
    counts: Counter[str] = Counter()
    shapes = _shapes(xml_path)
    inputs = {xml_path.name: _sha256(xml_path)}
    inputs.update(
        {
            Path(os.path.relpath(p, xml_path.parent.resolve())).as_posix(): _sha256(p)
            for p in sorted({p for _, p, _ in shapes})
        }
    )
    building_meshes: list[SceneMesh] = []
    names: list[str] = []
    materials: list[str] = []
    ground_vertices: list[np.ndarray] = []
    for name, path, material_id in shapes:
        kind, material = material_kind(material_id, f"{name} {path.name}")
        counts[f"meshes_{kind}"] += 1
        if kind in ("vegetation", "water"):
            continue
        mesh = _read_mesh(path)
        if kind == "ground":
            ground_vertices.append(mesh.vertices)
            continue
        counts[f"material_{material}"] += 1
        counts["triangles_buildings"] += mesh.n_triangles
        building_meshes.append(mesh)
        names.append(path.stem)
        materials.append(material)
    if not building_meshes:
        raise SceneImportError(
            f"scene {str(xml_path)!r} has no building mesh (only "
            f"ground, vegetation or water); import a scene with buildings, "
            f"or build the place from OSM with 'sparsepilot scenes build'."
        )

    owner = np.concatenate([np.full(m.n_triangles, i) for i, m in enumerate(building_meshes)])
    mesh = SceneMesh.concatenate(building_meshes)
    has_ground = bool(ground_vertices)
    extent_vertices = np.concatenate(ground_vertices) if has_ground else mesh.vertices
    lo, hi = extent_vertices[:, :2].min(0), extent_vertices[:, :2].max(0)
    shift = (-float(lo[0] + hi[0]) / 2, -float(lo[1] + hi[1]) / 2)
    mesh = SceneMesh(mesh.vertices + np.array([*shift, 0.0]), mesh.faces, mesh.material)

    face_z = mesh.vertices[mesh.faces][:, :, 2]  # [n_f, 3]
    absurd = face_z.max(axis=1) - float(mesh.vertices[:, 2].min()) > params.max_building_height_m
    roofs = [
        _record(mesh, faces, f"{names[shape]}#{k}", materials[shape])
        for k, (faces, shape) in enumerate(_roof_parts(mesh, owner, ~absurd))
    ]
    records = [r for r in roofs if r is not None]
    counts["roof_components"] = len(records)
    # Absurd geometry (a roof kilometres high) keeps its footprint, at the default height.
    # Walls and roof of one absurd building are separate shapes: weld across them.
    for k, (faces, shape) in enumerate(
        _components(mesh, owner, np.flatnonzero(absurd), across_shapes=True)
    ):
        hull = shapely.convex_hull(
            shapely.multipoints(mesh.vertices[mesh.faces[faces]].reshape(-1, 3)[:, :2])
        )
        records.append(
            {
                "ref": f"{names[shape]}#absurd{k}",
                "geometry": hull,
                "top_z": None,
                "height_source": "default",
                "source_material": materials[shape],
            }
        )
        counts["repaired_absurd_geometry"] += 1

    _set_materials(records, mesh, owner, materials, ~absurd)
    records = _drop_duplicates(records, counts)
    for k, rec in enumerate(records):
        # One roof component is one building: Blosm draws each OSM building (or part) as
        # its own roof, and row houses that merely touch are separate buildings.
        rec["building_key"] = f"{k:08d}"
        rec["is_part"] = False
    _set_heights(records, mesh, ~absurd, default_height_m)
    # Where the scene's buildings stand: above z = 0 where it lies on terrain.
    ground_p90 = float(np.percentile([r["ground_z"] for r in records], 90)) if records else 0.0
    low = [r for r in records if r["height_m"] < params.min_building_height_m]
    counts["dropped_too_low"] += len(low)
    records = [r for r in records if r["height_m"] >= params.min_building_height_m]
    cleaned = clean_parts(records, params)
    counts.update(cleaned.counts)
    return ImportedScene(
        Footprints(cleaned.parts, dict(sorted(counts.items()))),
        shift,
        has_ground,
        dict(sorted(counts.items())),
        inputs,
        ground_p90,
    )


def _record(mesh: SceneMesh, faces: np.ndarray, ref: str, material: str) -> dict[str, Any] | None:
    """A part from roof faces: the union of their ground projections, and the roof's top."""
    tri = mesh.vertices[mesh.faces[faces]]  # [n, 3, 3]
    polygons = shapely.polygons(np.concatenate([tri, tri[:, :1]], axis=1)[:, :, :2])
    polygons = polygons[shapely.area(polygons) > 1e-6]
    if len(polygons) == 0:
        return None
    # A roof's triangles tile it, so the (much faster) coverage union is exact; where a
    # mesh has overlapping triangles GEOS refuses or returns an invalid result, and the
    # full union is taken.
    try:
        outline = shapely.coverage_union_all(polygons)
    except shapely.errors.GEOSException:
        outline = None
    if outline is None or not outline.is_valid:
        outline = shapely.union_all(polygons)
    return {
        "ref": ref,
        "geometry": outline,
        "top_z": float(tri[:, :, 2].max()),
        "height_source": "mesh",
        "source_material": material,
    }


def _set_materials(
    records: list[dict[str, Any]],
    mesh: SceneMesh,
    owner: np.ndarray,
    materials: list[str],
    sane: np.ndarray,
) -> None:
    """Each part's ``roof_material`` (its roof mesh's) and ``wall_material``: the material
    with the most wall area (faces steeper than a roof's) whose centres lie within
    ``_WALL_DISTANCE_M`` of the part's outline, the roof's where there is none; None
    (the scene's default) for a material that is no ITU material."""
    v = mesh.vertices[mesh.faces]  # [n_f, 3, 3]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    wall = np.flatnonzero(sane & (norm > 1e-9) & (np.abs(normal[:, 2]) <= _ROOF_NORMAL_Z * norm))
    kinds = np.array(materials, dtype=object)[owner[wall]]
    # buffer(0): a polygon or multipolygon, whose boundary is its rings.
    outlines = shapely.boundary(
        shapely.buffer(np.array([r["geometry"] for r in records], dtype=object), 0)
    )
    if len(wall):
        centres = shapely.points(v[wall].mean(axis=1)[:, :2])
        near_part, near_face = STRtree(centres).query(
            outlines, predicate="dwithin", distance=_WALL_DISTANCE_M
        )
    else:
        near_part = near_face = np.zeros(0, np.int64)
    area: dict[int, dict[str, float]] = {}  # part -> source material -> wall area
    for i, j in zip(near_part.tolist(), near_face.tolist()):
        by_material = area.setdefault(i, {})
        by_material[kinds[j]] = by_material.get(kinds[j], 0.0) + float(norm[wall[j]])
    for i, rec in enumerate(records):
        own = rec["source_material"]
        by_material = area.get(i, {})
        walls = max(sorted(by_material), key=by_material.__getitem__) if by_material else own
        rec["wall_material"], rec["roof_material"] = itu_name(walls), itu_name(own)


def _set_heights(
    records: list[dict[str, Any]], mesh: SceneMesh, sane: np.ndarray, default_height_m: float
) -> None:
    """Heights above the local ground: the lowest wall vertex near each part.

    Blosm scenes without terrain leave buildings at their terrain elevation. On our flat
    ground each building stands on z = 0 with its height above the lowest building vertex
    within ``_GROUND_RADIUS_M`` of it: that radius reaches from a tower on a podium to the
    podium's walls, which go down to the ground, while the terrain changes little over it.
    """
    points = mesh.vertices[mesh.faces[sane]].reshape(-1, 3)
    points = points[np.unique(np.round(points * 100), axis=0, return_index=True)[1]]
    geoms = np.array([r["geometry"] for r in records], dtype=object)
    near_point, near_part = STRtree(geoms).query(
        shapely.points(points[:, :2]), predicate="dwithin", distance=_GROUND_RADIUS_M
    )
    ground = np.full(len(records), float(mesh.vertices[:, 2].min()))
    found = np.full(len(records), np.inf)
    np.minimum.at(found, near_part, points[near_point, 2])
    ground = np.where(np.isfinite(found), found, ground)
    for rec, z in zip(records, ground):
        rec["base_m"] = 0.0
        rec["ground_z"] = float(z)
        rec["height_m"] = default_height_m if rec["top_z"] is None else rec["top_z"] - z


def _sha256(path: Path) -> str:
    try:
        return sha256_file(path)
    except OSError as exc:
        raise SceneImportError(
            f"scene file {str(path)!r} cannot be read ({exc}); check its "
            f"permissions, or {_EXPORT_AGAIN}."
        ) from exc


def _read_other(path: Path) -> SceneMesh:
    import trimesh

    # force="mesh" always returns a Trimesh; trimesh.load is annotated as any Geometry.
    loaded = cast(trimesh.Trimesh, trimesh.load(str(path), process=False, force="mesh"))
    return SceneMesh(
        np.asarray(loaded.vertices, float),
        np.asarray(loaded.faces, np.int64),
        np.ones(len(loaded.faces), np.uint8),
    )


def _drop_duplicates(records: list[dict[str, Any]], counts: Counter[str]) -> list[dict[str, Any]]:
    """Drop parts whose footprint coincides (IoU > 0.9) with an earlier part's."""
    geoms = np.array([shapely.make_valid(r["geometry"]) for r in records], dtype=object)
    tree = STRtree(geoms)
    left, right = tree.query(geoms, predicate="intersects")
    later = right > left
    left, right = left[later], right[later]
    inter = shapely.area(shapely.intersection(geoms[left], geoms[right]))
    union = shapely.area(geoms[left]) + shapely.area(geoms[right]) - inter
    duplicate = set(right[inter > _DUPLICATE_IOU * union].tolist())
    counts["dropped_duplicate_parts"] += len(duplicate)
    return [r for i, r in enumerate(records) if i not in duplicate]


#: [m] the slab thickness Sionna RT gives a radio material the scene XML names no
#: thickness for (``RadioMaterial``'s default).
SIONNA_DEFAULT_THICKNESS_M = 0.1


@dataclass(frozen=True)
class OriginalSurfaces:
    """Every surface of an imported scene as the XML gives it, in our frame.

    Attributes
    ----------
    mesh
        The XML's triangles, shifted by the import's ``shift_m`` (z unchanged): faces of
        ground meshes :data:`~.mesh.GROUND`, of vegetation and water meshes
        :data:`~.mesh.OTHER`, of every other mesh :data:`~.mesh.ROOF` where they face up
        or down and :data:`~.mesh.WALL` else; ``radio`` indexes ``materials``.
    materials
        ``(itu name, slab thickness [m])`` per radio material; index 0 is the ground's
        (the XML's ground material, or ``scene.ground_material`` where it has no ground),
        used by ground faces alone. A thickness is the XML's where its material names one,
        else Sionna RT's default :data:`SIONNA_DEFAULT_THICKNESS_M`.
    """

    mesh: SceneMesh
    materials: tuple[tuple[str, float], ...]


def _xml_thicknesses(xml_path: Path) -> dict[str, float]:
    """``{material id: thickness [m]}`` for the XML's ``itu-radio-material`` bsdfs that
    name a thickness."""
    thickness = {}
    for bsdf in ET.parse(xml_path).getroot().iter("bsdf"):
        value = bsdf.find("float[@name='thickness']")
        if bsdf.get("type") == "itu-radio-material" and value is not None and bsdf.get("id"):
            thickness[str(bsdf.get("id"))] = float(value.get("value", SIONNA_DEFAULT_THICKNESS_M))
    return thickness


def surfaces_from_scene_xml(
    xml_path: str | Path, shift_m: tuple[float, float], params: SceneParams
) -> OriginalSurfaces:
    """The surfaces Sionna RT traces in a Mitsuba/Sionna scene, in our frame.

    Nothing is dropped, merged or repaired: vegetation, water, duplicate meshes and
    geometry above ``scene.max_building_height_m`` are traced as the XML gives them, and a
    scene without a ground mesh has no ground. A material that is no ITU material gets
    ``scene.building_material``.

    Parameters
    ----------
    xml_path
        The scene XML; meshes are resolved relative to it.
    shift_m
        ``(dx, dy)`` [m] added to the XML's coordinates (:attr:`ImportedScene.shift_m`).
    params
        The scene section (the default materials).

    Raises
    ------
    SceneImportError
        On a malformed XML or a missing or unreadable mesh.
    """
    xml_path = Path(xml_path)
    thickness = _xml_thicknesses(xml_path)
    meshes: list[SceneMesh] = []
    keys: list[tuple[str, float]] = []
    ground_key: tuple[str, float] | None = None
    for name, path, material_id in _shapes(xml_path):
        kind, material = material_kind(material_id, f"{name} {path.name}")
        itu = itu_name(material) or params.building_material
        key = (itu, thickness.get(material_id, SIONNA_DEFAULT_THICKNESS_M))
        mesh = _read_mesh(path)
        v = mesh.vertices[mesh.faces]  # [n_f, 3, 3]
        normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        up = np.abs(normal[:, 2]) > _ROOF_NORMAL_Z * np.linalg.norm(normal, axis=1)
        if kind == "ground":
            role = np.full(mesh.n_triangles, GROUND, np.uint8)
            ground_key = ground_key or key
        elif kind in ("vegetation", "water"):
            role = np.full(mesh.n_triangles, OTHER, np.uint8)
        else:
            role = np.where(up, ROOF, WALL).astype(np.uint8)
        meshes.append(SceneMesh(mesh.vertices + np.array([*shift_m, 0.0]), mesh.faces, role))
        keys.append(key)
    ground = ground_key or (params.ground_material, params.ground_thickness_m)
    others = sorted({k for k, m in zip(keys, meshes) if not (m.material == GROUND).all()})
    table = (ground, *others)
    index = {k: i for i, k in enumerate(others, start=1)}
    radio = [
        np.where(m.material == GROUND, 0, index.get(k, 0)).astype(np.uint8)
        for k, m in zip(keys, meshes)
    ]
    mesh = SceneMesh.concatenate(
        [SceneMesh(m.vertices, m.faces, m.material, r) for m, r in zip(meshes, radio)]
    )
    return OriginalSurfaces(mesh, table)
