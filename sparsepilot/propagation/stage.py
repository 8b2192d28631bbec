"""The radio-map stage: the BS maps of a scene, computed into the cache."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..artifacts import MANIFEST, ArtifactLayout, atomic_write_bytes, json_bytes
from ..config import CoverageParams, RadioParams
from ..errors import RadioMapError
from ..executor import Executor, SerialExecutor
from ..scene.export import SceneArtifact, read_scene
from .cache import EncodedMap, RadioMapCache, map_key
from .geometry import SceneGeometry, geometry_from_scene
from .grid import RadioGrid
from .radiomap import RadioMap
from .solver import EmbreeSolver
from .transmitter import Transmitter
from .uav import UAVMapProvider

__all__ = ["ENGINES", "solver_for", "grid_for", "bs_transmitters", "uav_transmitter",
           "build_bs_maps", "radio_map_for", "uav_provider", "lattice_points",
           "build_uav_lattice", "bs_maps_for"]


ENGINES = ("embree", "sionna")


def solver_for(engine: str, radio: RadioParams, fidelity: str):
    """The solver of an engine ("embree" or "sionna") at a fidelity."""
    if engine == "embree":
        return EmbreeSolver(radio, fidelity)
    if engine == "sionna":
        from .sionna_engine import SionnaSolver, check_sionna

        check_sionna()
        return SionnaSolver(radio, fidelity)
    raise RadioMapError(f"--engine {engine!r} is not one of {', '.join(ENGINES)}.")


def grid_for(half_size_m: float, radio: RadioParams) -> RadioGrid:
    return RadioGrid(half_size_m, radio.cell_size_m, radio.rx_height_m)


def _scene_grid(scene, radio: RadioParams) -> RadioGrid:
    """The radio grid over a scene's region; an error names the scene. A ``--bbox`` scene
    built with this ``radio.cell_size_m`` always has one
    (:func:`sparsepilot.cities.snap_region`)."""
    try:
        return grid_for(scene.half_size_m, radio)
    except RadioMapError as exc:
        raise RadioMapError(f"scene {scene.name!r}: {exc}") from None


def bs_transmitters(scene, radio: RadioParams) -> list[Transmitter]:
    return [Transmitter(bs.name, bs.position, "bs", radio.tx_power_dbm, radio.antenna_pattern,
                        radio.polarization) for bs in scene.base_stations]


def uav_transmitter(position: tuple[float, float, float], radio: RadioParams,
                    name: str = "uav") -> Transmitter:
    return Transmitter(name, tuple(float(v) for v in position), "uav", radio.tx_power_dbm,
                       radio.antenna_pattern, radio.polarization)


def build_bs_maps(scene_dir: Path, cache_dir: Path, radio: RadioParams,
                  coverage: CoverageParams, fidelities: list[str], seed: int = 0,
                  report: Callable[[str], None] = lambda _: None,
                  engine: str = "embree") -> dict[str, Any]:
    """Compute (or find in the cache) every BS map of the scene, per fidelity.

    Returns a summary: per fidelity and BS, the coverage share at ``coverage.threshold_dbm``
    over outdoor cells, the share of cells reached, and the time; and the union over BSs.
    """
    scene = read_scene(scene_dir)
    if not scene.base_stations:
        raise RadioMapError(f"scene {scene.name!r} has no base station; its registry entry "
                            f"or the scene stage's site rule gives them.")
    grid = _scene_grid(scene, radio)  # before the geometry: a misfit fails at once
    geometry = geometry_from_scene(scene)
    cache = RadioMapCache(cache_dir)
    summary: dict[str, Any] = {"scene": scene.name, "scene_hash": geometry.content_hash,
                               "grid": {"n": grid.n, "cell_size_m": grid.cell_size_m}}
    summary["engine"] = engine
    for fidelity in fidelities:
        solver = solver_for(engine, radio, fidelity)
        maps: list[RadioMap] = []
        rows = {}
        for tx in bs_transmitters(scene, radio):
            report(f"{fidelity} map of {tx.name} at {tuple(round(v, 1) for v in tx.position)}")
            radio_map = cache.get(solver, geometry, tx, grid, seed)
            maps.append(radio_map)
            rows[tx.name] = {"coverage_share": round(radio_map.coverage_share(
                coverage.threshold_dbm), 4), "reached_share": round(float(
                    radio_map.reached.mean()), 4), "seconds": radio_map.metadata.get("seconds"),
                "cached": bool(radio_map.metadata.get("cached", False))}
        best = np.max([m.rss_dbm for m in maps], axis=0)
        outdoor = ~maps[0].indoor
        rows["all_bs"] = {"coverage_share": round(float(
            (best[outdoor] >= coverage.threshold_dbm).mean()), 4)}
        summary[fidelity] = rows
    summary["recomputed_corrupt_entries"] = cache.recomputed_corrupt
    _write_stage_manifest(cache_dir, scene, radio, coverage, summary)
    return summary


def _write_stage_manifest(cache_dir: Path, scene, radio: RadioParams, coverage: CoverageParams,
                          summary: dict[str, Any]) -> None:
    """``manifest.json`` of the radio-map stage: the BS maps it made, for the stages after
    it (and DVC) to depend on. The cache folder also memoises UAV maps that later stages
    add, so the manifest lists only this stage's entries, not the folder."""
    import copy
    import dataclasses

    from .. import __version__

    manifest = {"stage": "radiomap", "package_version": __version__,
                "inputs": {"scene": scene.content_hash},
                "params": {"radio": dataclasses.asdict(radio),
                           "coverage": dataclasses.asdict(coverage)},
                "summary": copy.deepcopy({k: v for k, v in summary.items()
                                          if k != "recomputed_corrupt_entries"})}
    rows = manifest["summary"]
    for row in (r for f in rows if isinstance(rows[f], dict) for r in rows[f].values()
                if isinstance(r, dict)):
        row.pop("seconds", None)  # timings vary between runs; the manifest should not
    atomic_write_bytes(Path(cache_dir) / MANIFEST, json_bytes(manifest))


def radio_map_for(artifacts: Path, city: str, position: tuple[float, float, float],
                  kind: str, radio: RadioParams, fidelity: str, seed: int = 0,
                  engine: str = "embree"):
    """One transmitter's map over a built scene, through the city's cache (BS maps with
    the BS maps, any other kind with the UAV maps); and the scene."""
    layout = ArtifactLayout(artifacts)
    scene = read_scene(layout.require_scene(city))
    geometry = geometry_from_scene(scene)
    tx = Transmitter(f"{kind}-show", tuple(float(v) for v in position), kind,
                     radio.tx_power_dbm, radio.antenna_pattern, radio.polarization)
    cache_dir = layout.radiomaps(city) if kind == "bs" else layout.uav_maps(city)
    radio_map = RadioMapCache(cache_dir).get(
        solver_for(engine, radio, fidelity), geometry, tx, _scene_grid(scene, radio),
        seed)
    return radio_map, scene


def uav_provider(geometry, grid: RadioGrid, radio: RadioParams, fidelity: str,
                 cache: RadioMapCache | None, seed: int = 0,
                 engine: str = "embree") -> UAVMapProvider:
    """The UAV maps of a scene on the lattice of ``radio.uav_lattice_*``."""
    return UAVMapProvider(solver_for(engine, radio, fidelity), geometry, grid,
                          uav_transmitter((0.0, 0.0, 100.0), radio), cache,
                          radio.uav_lattice_xy_m, radio.uav_lattice_z_m, seed=seed)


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


def _lattice_maps(points: tuple[tuple[float, float, float], ...], inputs: _LatticeInputs
                  ) -> list[EncodedMap]:
    """The cache entries of some lattice points (a task of :func:`build_uav_lattice`),
    encoded here: the driver only writes them."""
    geometry = _worker_geometry(inputs.scene)
    provider = uav_provider(geometry, _scene_grid(inputs.scene, inputs.radio), inputs.radio,
                            inputs.fidelity, None, inputs.seed, inputs.engine)
    entries = []
    for point in points:
        tx = provider.transmitter_at(point)
        key = map_key(geometry.content_hash, provider.solver, tx, provider.grid, inputs.seed,
                      geometry.materials)
        entries.append(EncodedMap.of(key, provider.solver(geometry, tx, provider.grid,
                                                         inputs.seed)))
    return entries


def build_uav_lattice(scene_dir: Path, cache_dir: Path, radio: RadioParams,
                      z_range_m: tuple[float, float], fidelity: str, seed: int = 0,
                      progress: Callable[[int, int], None] = lambda done, total: None,
                      engine: str = "embree", executor: Executor | None = None,
                      points_per_task: int = 32,
                      only: Sequence[tuple[float, float, float]] | None = None
                      ) -> dict[str, Any]:
    """Precompute every UAV lattice map into the cache; report counts and time.

    The maps not yet cached are computed ``points_per_task`` to a task on ``executor``
    (default: serial); each comes back to the driver, which stores it as it arrives.
    ``only``: these lattice points instead of every one (a measured subset).
    """
    import time

    executor = executor or SerialExecutor()
    scene = read_scene(scene_dir)
    geometry = geometry_from_scene(scene)
    cache = RadioMapCache(cache_dir)
    provider = uav_provider(geometry, _scene_grid(scene, radio), radio, fidelity, cache, seed,
                            engine)
    points = list(only) if only is not None else lattice_points(provider, z_range_m)
    start = time.perf_counter()

    todo = [p for p in points if cache.find(provider.solver, geometry,
                                            provider.transmitter_at(p), provider.grid,
                                            seed) is None]
    chunks = [tuple(todo[i:i + points_per_task]) for i in range(0, len(todo), points_per_task)]
    done = len(points) - len(todo)
    progress(done, len(points))

    def store(index: int, entries: list[EncodedMap]) -> None:
        nonlocal done
        for entry in entries:
            cache.store(entry)
        done += len(entries)
        progress(done, len(points))

    executor.map(_lattice_maps, chunks, names=[f"lattice {scene.name} {fidelity} {i}"
                                               for i in range(len(chunks))],
                 shared=_LatticeInputs(scene, radio, fidelity, seed, engine), on_result=store)
    return {"fidelity": fidelity, "points": len(points), "computed": len(todo),
            "quantum_m": [provider.quantum_xy_m, provider.quantum_z_m],
            "seconds": round(time.perf_counter() - start, 1), "executor": executor.describe(),
            "recomputed_corrupt_entries": cache.recomputed_corrupt}


def bs_maps_for(layout: ArtifactLayout, city: str, scene, radio: RadioParams
                ) -> tuple[RadioMap, ...] | None:
    """The BS maps of ``city``'s scene under ``radio`` from the radio-map stage's cache or the memo,
    to send to a stage's tasks by value; None if some are in neither (a task computes
    those into its memo)."""
    geometry = geometry_from_scene(scene)
    grid = grid_for(scene.half_size_m, radio)
    solver = solver_for("embree", radio, radio.fidelity)
    caches = [RadioMapCache(layout.radiomaps(city)), RadioMapCache(layout.uav_maps(city))]
    maps = []
    for tx in bs_transmitters(scene, radio):
        found = next((m for c in caches if (m := c.find(solver, geometry, tx, grid))
                      is not None), None)
        if found is None:
            return None
        maps.append(found)
    return tuple(maps)
