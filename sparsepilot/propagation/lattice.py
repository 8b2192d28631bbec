"""The UAV lattice: every lattice point's map precomputed into the UAV-map cache.

A UAV's map is served from the nearest point of the lattice of ``radio.uav_lattice_*``
(:class:`~.uav.UAVMapProvider`); this module lists the points a UAV in the region and
altitude range can be served from, and computes the maps not yet cached on an executor:
the tasks compute and encode, the driver alone writes. Points are in the local frame [m].
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..artifacts import atomic_write_bytes, json_bytes
from ..config import RadioParams
from ..executor import Executor, SerialExecutor
from ..scene.export import SceneArtifact, read_scene
from .cache import EncodedMap, RadioMapCache, map_key
from .factory import scene_grid, uav_provider
from .geometry import SceneGeometry, geometry_from_scene
from .uav import UAVMapProvider

__all__ = ["build_uav_lattice", "lattice_points", "lattice_record"]


def lattice_record(cache_dir: Path, fidelity: str) -> Path:
    """``<cache_dir>/lattice-<fidelity>.json``: written once every map of the lattice is
    cached, with what it holds (no time of day, so that a full cache rewrites it byte for
    byte); the DVC stage ``uav-lattice`` has it as its output."""
    return Path(cache_dir) / f"lattice-{fidelity}.json"


def lattice_points(provider: UAVMapProvider, z_range_m: tuple[float, float]) -> list[tuple]:
    """Every lattice point a UAV in the region and altitude range can be served from."""
    h, q, qz = provider.grid.half_size_m, provider.quantum_xy_m, provider.quantum_z_m
    xs = np.arange(-np.floor(h / q), np.floor(h / q) + 1) * q
    zs = np.arange(np.floor(z_range_m[0] / qz + 0.5), np.floor(z_range_m[1] / qz + 0.5) + 1) * qz
    points = {provider.snap(np.array([x, y, z])) for x in xs for y in xs for z in zs}
    return sorted(points)


# A worker's Embree scene of the lattice it is computing, by scene hash: built once per
# worker, not once per task (the newest only, so that memory stays bounded).
_GEOMETRY: dict[str, SceneGeometry] = {}


def _worker_geometry(scene: SceneArtifact) -> SceneGeometry:
    if scene.content_hash not in _GEOMETRY:
        _GEOMETRY.clear()
        _GEOMETRY[scene.content_hash] = geometry_from_scene(scene)
    return _GEOMETRY[scene.content_hash]


@dataclass(frozen=True)
class _LatticeInputs:
    scene: SceneArtifact
    radio: RadioParams
    fidelity: str
    seed: int
    engine: str


def _lattice_maps(
    points: tuple[tuple[float, float, float], ...], inputs: _LatticeInputs
) -> list[EncodedMap]:
    """The cache entries of some lattice points (a task of :func:`build_uav_lattice`),
    encoded here: the driver only writes them."""
    geometry = _worker_geometry(inputs.scene)
    provider = uav_provider(
        geometry,
        scene_grid(inputs.scene, inputs.radio),
        inputs.radio,
        inputs.fidelity,
        None,
        inputs.seed,
        inputs.engine,
    )
    entries = []
    for point in points:
        tx = provider.transmitter_at(point)
        key = map_key(
            geometry.content_hash,
            provider.solver,
            tx,
            provider.grid,
            inputs.seed,
            geometry.materials,
        )
        entries.append(
            EncodedMap.of(key, provider.solver(geometry, tx, provider.grid, inputs.seed))
        )
    return entries


def build_uav_lattice(
    scene_dir: Path,
    cache_dir: Path,
    radio: RadioParams,
    z_range_m: tuple[float, float],
    fidelity: str,
    seed: int = 0,
    progress: Callable[[int, int], None] = lambda done, total: None,
    engine: str = "embree",
    executor: Executor | None = None,
    points_per_task: int = 32,
    only: Sequence[tuple[float, float, float]] | None = None,
) -> dict[str, Any]:
    """Precompute every UAV lattice map into the cache; report counts and time.

    The maps not yet cached are computed ``points_per_task`` to a task on ``executor``
    (default: serial); each comes back to the driver, which stores it as it arrives.
    ``only``: these lattice points instead of every one; without it, the whole lattice
    cached is recorded in :func:`lattice_record`.
    """
    executor = executor or SerialExecutor()
    scene = read_scene(scene_dir)
    geometry = geometry_from_scene(scene)
    cache = RadioMapCache(cache_dir)
    provider = uav_provider(
        geometry, scene_grid(scene, radio), radio, fidelity, cache, seed, engine
    )
    points = list(only) if only is not None else lattice_points(provider, z_range_m)
    start = time.perf_counter()

    todo = [
        p
        for p in points
        if cache.find(provider.solver, geometry, provider.transmitter_at(p), provider.grid, seed)
        is None
    ]
    chunks = [tuple(todo[i : i + points_per_task]) for i in range(0, len(todo), points_per_task)]
    done = len(points) - len(todo)
    progress(done, len(points))

    def store(index: int, entries: list[EncodedMap]) -> None:
        nonlocal done
        for entry in entries:
            cache.store(entry)
        done += len(entries)
        progress(done, len(points))

    executor.map(
        _lattice_maps,
        chunks,
        names=[f"lattice {scene.name} {fidelity} {i}" for i in range(len(chunks))],
        shared=_LatticeInputs(scene, radio, fidelity, seed, engine),
        on_result=store,
    )
    if only is None:
        record = {
            "fidelity": fidelity,
            "engine": engine,
            "estimator_seed": seed,
            "points": len(points),
            "quantum_m": [provider.quantum_xy_m, provider.quantum_z_m],
            "z_range_m": list(z_range_m),
        }
        atomic_write_bytes(lattice_record(cache_dir, fidelity), json_bytes(record))
    return {
        "fidelity": fidelity,
        "points": len(points),
        "computed": len(todo),
        "quantum_m": [provider.quantum_xy_m, provider.quantum_z_m],
        "seconds": round(time.perf_counter() - start, 1),
        "executor": executor.describe(),
        "recomputed_corrupt_entries": cache.recomputed_corrupt,
    }
