"""The scene as the engine sees it: triangles in an Embree BVH, with radio materials.

Queries go straight to embreex (``EmbreeScene.run``), batched, float32; occlusion tests
of finite segments use ``query="OCCLUDED"`` with per-ray distances (trimesh's
``intersects_any`` would ignore the segment's length). Embree releases the GIL while it
traces, so a large batch is cut into contiguous slices traced by a few threads at once
(``SPARSEPILOT_RAY_THREADS``, default: the CPUs this process may use, at most 8) and
put back together in order: the answer is the same as one thread's.
"""

from __future__ import annotations

import os
import threading
from collections import deque
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from ..errors import ArtifactError
from ..scene.mesh import GROUND, ROOF, WALL, SceneMesh
from .materials import RadioMaterial

__all__ = ["SceneGeometry", "SURFACE_OFFSET_M", "geometry_from_scene"]

#: Rays leaving a surface start this far off it [m], against self-intersection.
SURFACE_OFFSET_M = 2e-3
# Batches smaller than this many rays per thread are traced in the caller's thread.
_RAYS_PER_THREAD = 8_192
# cast_slices: slices of at least this many rays, at most this many slices per thread.
_SLICE_RAYS, _SLICES_PER_THREAD = 8_192, 4
# Queries of the indoor mask with at least this many points are remembered (a grid's
# cells: every map of a scene asks for the same mask); the last few are kept.
_MEMO_MIN_POINTS, _MEMO_SIZE = 1_024, 2


def ray_threads() -> int:
    """Threads that share a batch of rays: ``SPARSEPILOT_RAY_THREADS`` or the CPUs this
    process may run on (at most 8)."""
    value = os.environ.get("SPARSEPILOT_RAY_THREADS", "")
    if value.strip():
        return max(1, int(value))
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cpus, 8))


class _TracingPool(NamedTuple):
    """The tracing threads of the process ``pid``: ``threads`` of them in ``pool``."""

    pid: int
    threads: int
    pool: ThreadPoolExecutor


_POOL: _TracingPool | None = None
_POOL_LOCK, _MEMO_LOCK = threading.Lock(), threading.Lock()


def _pool(threads: int) -> ThreadPoolExecutor:
    """The process's tracing threads, at least ``threads`` of them (a forked child makes
    its own; a pool outgrown is left to idle, as another thread may still use it)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None or _POOL.pid != os.getpid() or _POOL.threads < threads:
            _POOL = _TracingPool(
                os.getpid(), threads, ThreadPoolExecutor(threads, thread_name_prefix="embree")
            )
        return _POOL.pool


def split_run(scene, origins: np.ndarray, directions: np.ndarray, **kwargs):
    """``scene.run`` on contiguous float32 rays, split over :func:`ray_threads`."""
    n = len(origins)
    threads = min(ray_threads(), n // _RAYS_PER_THREAD)
    if threads <= 1:
        return scene.run(origins, directions, **kwargs)
    bounds = np.linspace(0, n, threads + 1).astype(np.int64)
    dists = kwargs.pop("dists", None)

    def part(a: int, b: int):
        extra = {} if dists is None else {"dists": dists[a:b]}
        return scene.run(origins[a:b], directions[a:b], **kwargs, **extra)

    pool = _pool(threads - 1)
    futures = [pool.submit(part, a, b) for a, b in zip(bounds[:-2], bounds[1:-1])]
    last = part(bounds[-2], bounds[-1])  # the caller's share
    parts = [f.result() for f in futures] + [last]
    if isinstance(parts[0], dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate([np.asarray(p) for p in parts])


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
    building
        ``[n_f]`` bool, the triangles of buildings (walls and roofs): what
        :meth:`indoor_mask` looks for. Neither the ground nor an imported scene's
        vegetation and water are.
    """

    vertices: np.ndarray
    faces: np.ndarray
    material_index: np.ndarray
    materials: tuple[RadioMaterial, ...]
    building: np.ndarray
    content_hash: str = ""
    scene_xml: str = ""  # the Sionna/Mitsuba XML of the same scene, for the Sionna engine
    _indoor_memo: list = field(default_factory=list, init=False, repr=False, compare=False)

    @classmethod
    def from_mesh(
        cls,
        mesh: SceneMesh,
        ground: RadioMaterial,
        building: RadioMaterial,
        content_hash: str = "",
        scene_xml: str = "",
    ) -> SceneGeometry:
        index = np.where(mesh.material == GROUND, 0, 1).astype(np.int8)
        return cls(
            mesh.vertices,
            mesh.faces,
            index,
            (ground, building),
            _buildings(mesh),
            content_hash,
            scene_xml,
        )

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

    @cached_property
    def _by_top(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Triangles' tops, descending, with their xy bounding boxes in that order."""
        tri = self.vertices[self.faces]
        top = tri[:, :, 2].max(axis=1)
        order = np.argsort(-top, kind="stable")
        return (
            np.ascontiguousarray(top[order]),
            np.ascontiguousarray(tri[order, :, :2].min(axis=1)),
            np.ascontiguousarray(tri[order, :, :2].max(axis=1)),
        )

    def tall_triangles(self, z: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(top, xy_min, xy_max)`` of the triangles that reach above height ``z``."""
        top, lo, hi = self._by_top
        k = int(np.searchsorted(-top, -z, side="left"))
        return top[:k], lo[:k], hi[:k]

    @cached_property
    def triangle_material(self) -> np.ndarray:  # [n_f] int32, contiguous, read-only
        """``material_index`` as the compiled kernels read it."""
        index = np.ascontiguousarray(self.material_index, np.int32)
        index.setflags(write=False)
        return index

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Embree's first hit along rays given as contiguous float32 ``[n, 3]`` arrays:
        ``(tfar, triangle)``, float32 and int32 as Embree returns them, triangle -1 on
        a miss (where ``tfar`` is meaningless)."""
        if len(origins) == 0:
            return np.zeros(0, np.float32), np.zeros(0, np.int32)
        out = split_run(self.scene, origins, directions, output=1)
        return out["tfar"], out["primID"]

    def cast_slices(
        self, origins: np.ndarray, directions: np.ndarray
    ) -> Iterator[tuple[int, int, np.ndarray, np.ndarray]]:
        """:meth:`cast` in consecutive slices ``(start, stop, tfar, triangle)``, yielded
        in order as they are ready.

        The tracing threads (all but one of :func:`ray_threads`) take slices off a
        queue; so does the caller's thread whenever the next slice in order is not
        ready, so that it traces instead of waiting and works on each slice (between
        the ``yield``s) while the others trace. One slice, traced here, with one thread.
        """
        n = len(origins)
        threads = ray_threads()
        slices = min(n // _SLICE_RAYS, _SLICES_PER_THREAD * threads)
        if threads <= 1 or slices <= 1:
            yield (0, n, *self.cast(origins, directions))
            return
        bounds = np.linspace(0, n, slices + 1).astype(np.int64).tolist()
        todo = deque(range(slices))
        done: list = [None] * slices
        ready = [threading.Event() for _ in range(slices)]

        def trace_one() -> bool:
            try:
                i = todo.popleft()
            except IndexError:
                return False
            a, b = bounds[i], bounds[i + 1]
            try:
                done[i] = self.scene.run(origins[a:b], directions[a:b], output=1)
            except BaseException as exc:  # handed to the caller's thread
                done[i] = exc
            ready[i].set()
            return True

        def work() -> None:
            while trace_one():
                pass

        helpers = [_pool(threads - 1).submit(work) for _ in range(threads - 1)]
        try:
            for i in range(slices):
                while not ready[i].is_set():
                    if not trace_one():
                        ready[i].wait()
                if isinstance(done[i], BaseException):
                    raise done[i]
                yield bounds[i], bounds[i + 1], done[i]["tfar"], done[i]["primID"]
        finally:
            todo.clear()
            for helper in helpers:  # none still reads the caller's arrays
                helper.result()

    def intersect(
        self, origins: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """First hit along rays: ``(t [m], triangle)``, ``(inf, -1)`` on a miss."""
        if len(origins) == 0:
            return np.zeros(0), np.zeros(0, np.int64)
        out = split_run(
            self.scene,
            np.ascontiguousarray(origins, np.float32),
            np.ascontiguousarray(directions, np.float32),
            output=1,
        )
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
        hit = split_run(
            self.scene,
            np.ascontiguousarray(origins, np.float32),
            np.ascontiguousarray(d, np.float32),
            query="OCCLUDED",
            dists=np.ascontiguousarray(dist, np.float32),
        )
        return np.asarray(hit) >= 0

    def indoor_mask(self, points: np.ndarray) -> np.ndarray:  # [n] bool
        """Whether each point lies under (or on) a building surface, inside a footprint.

        Large queries are remembered (each map of a scene asks for its grid's cells):
        the last few point sets and their answers; the answer is a fresh array either
        way.
        """
        points = np.asarray(points)
        if len(points) < _MEMO_MIN_POINTS:
            return self._indoor(points)
        memo = self._indoor_memo
        with _MEMO_LOCK:
            known = next(
                (
                    mask
                    for seen, mask in memo
                    if seen.shape == points.shape and np.array_equal(seen, points)
                ),
                None,
            )
        if known is None:
            known = self._indoor(points)
            with _MEMO_LOCK:
                memo.insert(0, (np.array(points), known))
                del memo[_MEMO_SIZE:]
        return known.copy()

    def _indoor(self, points: np.ndarray) -> np.ndarray:
        top = np.column_stack([points[:, :2], np.full(len(points), 5000.0)])
        down = np.tile([0.0, 0.0, -1.0], (len(points), 1))
        t, prim = self.intersect(top, down)
        hit_z = 5000.0 - t
        return (prim >= 0) & self.building[np.maximum(prim, 0)] & (hit_z >= points[:, 2])


def _buildings(mesh: SceneMesh) -> np.ndarray:  # [n_f] bool
    return np.isin(mesh.material, (WALL, ROOF))


def geometry_from_scene(scene) -> SceneGeometry:
    """The engine's view of a scene artifact (:class:`sparsepilot.scene.export.SceneArtifact`):
    its mesh, each surface with the radio material and slab thickness the scene records
    (a scene written before surfaces had materials of their own: its ground and
    building materials)."""
    materials = tuple(RadioMaterial(name, thickness) for name, thickness in scene.radio_materials())
    mesh = scene.mesh()
    if mesh.radio is None:
        index = np.where(mesh.material == GROUND, 0, 1)
    elif len(mesh.radio) and int(mesh.radio.max()) >= len(materials):
        raise ArtifactError(
            f"the scene in {str(scene.directory)!r} gives a surface radio "
            f"material {int(mesh.radio.max())} of {len(materials)}; rebuild it "
            f"with 'sparsepilot scenes build' or 'scenes import'."
        )
    else:
        index = mesh.radio
    return SceneGeometry(
        mesh.vertices,
        mesh.faces,
        np.asarray(index, np.int8),
        materials,
        _buildings(mesh),
        content_hash=scene.content_hash,
        scene_xml=str(scene.directory.resolve() / "scene.xml"),
    )
