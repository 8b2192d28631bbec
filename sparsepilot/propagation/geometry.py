"""The scene as the engine sees it: triangles in an Embree BVH, with radio materials.

Queries go straight to embreex (``EmbreeScene.run``), batched, float32; occlusion tests
of finite segments use ``query="OCCLUDED"`` with per-ray distances (trimesh's
``intersects_any`` would ignore the segment's length).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ArtifactError
from ..scene.mesh import GROUND, SceneMesh
from .materials import RadioMaterial

__all__ = ["SceneGeometry", "SURFACE_OFFSET_M", "geometry_from_scene"]

#: Rays leaving a surface start this far off it [m], against self-intersection.
SURFACE_OFFSET_M = 2e-3


@dataclass(frozen=True, eq=False)
class SceneGeometry:
    """Triangles, unit normals and a material per triangle, with the Embree BVH.

    Attributes
    ----------
    vertices, faces
        The mesh, local ENU [m].
    material_index
        ``[n_f]`` index into ``materials`` per triangle.
    materials
        The radio materials (ground first).
    """

    vertices: np.ndarray
    faces: np.ndarray
    material_index: np.ndarray
    materials: tuple[RadioMaterial, ...]
    content_hash: str = ""
    scene_xml: str = ""  # the Sionna/Mitsuba XML of the same scene, for the Sionna engine

    @classmethod
    def from_mesh(cls, mesh: SceneMesh, ground: RadioMaterial, building: RadioMaterial,
                  content_hash: str = "", scene_xml: str = "") -> SceneGeometry:
        index = np.where(mesh.material == GROUND, 0, 1).astype(np.int8)
        return cls(mesh.vertices, mesh.faces, index, (ground, building), content_hash,
                   scene_xml)

    @cached_property
    def top_z(self) -> float:
        """Highest point of the scene [m]."""
        return float(self.vertices[:, 2].max())

    @cached_property
    def normals(self) -> np.ndarray:  # [n_f, 3] unit geometric normals
        tri = self.vertices[self.faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)

    @cached_property
    def scene(self):
        """The Embree scene, built on first use."""
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh

        bvh = rtcore_scene.EmbreeScene()
        TriangleMesh(bvh, self.vertices[self.faces].astype(np.float32))
        return bvh

    def intersect(self, origins: np.ndarray, directions: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """First hit along rays: ``(t [m], triangle)``, ``(inf, -1)`` on a miss."""
        if len(origins) == 0:
            return np.zeros(0), np.zeros(0, np.int64)
        out = self.scene.run(np.ascontiguousarray(origins, np.float32),
                             np.ascontiguousarray(directions, np.float32), output=1)
        prim = out["primID"].astype(np.int64)
        t = np.where(prim >= 0, out["tfar"].astype(np.float64), np.inf)
        return t, prim

    def occluded(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:  # [n] bool
        """Whether anything lies on the segments from ``origins`` to ``targets``."""
        if len(origins) == 0:
            return np.zeros(0, bool)
        delta = targets - origins
        dist = np.linalg.norm(delta, axis=1)
        d = delta / np.maximum(dist, 1e-12)[:, None]
        hit = self.scene.run(np.ascontiguousarray(origins, np.float32),
                             np.ascontiguousarray(d, np.float32), query="OCCLUDED",
                             dists=np.ascontiguousarray(dist, np.float32))
        return np.asarray(hit) >= 0

    def indoor_mask(self, points: np.ndarray) -> np.ndarray:  # [n] bool
        """Whether each point lies under (or on) a building surface, inside a footprint."""
        top = np.column_stack([points[:, :2], np.full(len(points), 5000.0)])
        down = np.tile([0.0, 0.0, -1.0], (len(points), 1))
        t, prim = self.intersect(top, down)
        hit_z = 5000.0 - t
        return (prim >= 0) & (self.material_index[np.maximum(prim, 0)] != 0) & \
            (hit_z >= points[:, 2])


def geometry_from_scene(scene) -> SceneGeometry:
    """The engine's view of a scene artifact (:class:`sparsepilot.scene.export.SceneArtifact`):
    its mesh, with the materials and slab thicknesses its manifest records."""
    p = scene.manifest["params"]["scene"]
    try:
        ground = RadioMaterial(p["ground_material"], p["ground_thickness_m"])
        building = RadioMaterial(p["building_material"], p["building_thickness_m"])
    except KeyError as exc:
        raise ArtifactError(f"the scene in {str(scene.directory)!r} was written by an older "
                            f"version (no {exc.args[0]!r}); rebuild it with 'sparsepilot "
                            f"scenes build' or 'scenes import'.") from None
    return SceneGeometry.from_mesh(scene.mesh(), ground, building,
                                   content_hash=scene.content_hash,
                                   scene_xml=str(scene.directory.resolve() / "scene.xml"))
