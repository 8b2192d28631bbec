"""The radio-map stage: the BS maps of a scene, computed into the cache, and the stage's
manifest.

The artifact is ``artifacts/radiomaps/<city>/``: one cache entry per BS and fidelity
(:mod:`.cache`; path gain ``[n_y, n_x]`` over the scene's grid) and ``manifest.json``,
which lists them with their coverage shares at ``coverage.threshold_dbm`` [dBm].
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..artifacts import MANIFEST, atomic_write_bytes, json_bytes
from ..config import CoverageParams, RadioParams
from ..errors import RadioMapError
from ..scene.export import read_scene
from .cache import RadioMapCache
from .factory import bs_transmitters, scene_grid, solver_for
from .geometry import geometry_from_scene
from .radiomap import RadioMap

__all__ = ["build_bs_maps"]


def build_bs_maps(
    scene_dir: Path,
    cache_dir: Path,
    radio: RadioParams,
    coverage: CoverageParams,
    fidelities: list[str],
    seed: int = 0,
    report: Callable[[str], None] = lambda _: None,
    engine: str = "embree",
) -> dict[str, Any]:
    """Compute (or find in the cache) every BS map of the scene, per fidelity.

    Returns a summary: per fidelity and BS, the coverage share at ``coverage.threshold_dbm``
    over outdoor cells, the share of cells reached, and the time; and the union over BSs.
    """
    scene = read_scene(scene_dir)
    if not scene.base_stations:
        raise RadioMapError(
            f"scene {scene.name!r} has no base station; its registry entry "
            f"or the scene stage's site rule gives them."
        )
    grid = scene_grid(scene, radio)  # before the geometry: a misfit fails at once
    geometry = geometry_from_scene(scene)
    cache = RadioMapCache(cache_dir)
    summary: dict[str, Any] = {
        "scene": scene.name,
        "scene_hash": geometry.content_hash,
        "grid": {"n": grid.n, "cell_size_m": grid.cell_size_m},
    }
    summary["engine"] = engine
    for fidelity in fidelities:
        solver = solver_for(engine, radio, fidelity)
        maps: list[RadioMap] = []
        rows = {}
        for tx in bs_transmitters(scene, radio):
            report(f"{fidelity} map of {tx.name} at {tuple(round(v, 1) for v in tx.position)}")
            radio_map = cache.get(solver, geometry, tx, grid, seed)
            maps.append(radio_map)
            rows[tx.name] = {
                "coverage_share": round(radio_map.coverage_share(coverage.threshold_dbm), 4),
                "reached_share": round(float(radio_map.reached.mean()), 4),
                "seconds": radio_map.metadata.get("seconds"),
                "cached": bool(radio_map.metadata.get("cached", False)),
            }
        best = np.max([m.rss_dbm for m in maps], axis=0)
        outdoor = ~maps[0].indoor
        rows["all_bs"] = {
            "coverage_share": round(float((best[outdoor] >= coverage.threshold_dbm).mean()), 4)
        }
        summary[fidelity] = rows
    summary["recomputed_corrupt_entries"] = cache.recomputed_corrupt
    _write_stage_manifest(cache_dir, scene, radio, coverage, summary)
    return summary


def _write_stage_manifest(
    cache_dir: Path, scene, radio: RadioParams, coverage: CoverageParams, summary: dict[str, Any]
) -> None:
    """``manifest.json`` of the radio-map stage: the BS maps it made, for the stages after
    it (and DVC) to depend on. The cache folder also memoises UAV maps that later stages
    add, so the manifest lists only this stage's entries, not the folder."""
    import copy
    import dataclasses

    from .. import __version__

    rows: dict[str, Any] = copy.deepcopy(
        {k: v for k, v in summary.items() if k != "recomputed_corrupt_entries"}
    )
    manifest: dict[str, Any] = {
        "stage": "radiomap",
        "package_version": __version__,
        "inputs": {"scene": scene.content_hash},
        "params": {"radio": dataclasses.asdict(radio), "coverage": dataclasses.asdict(coverage)},
        "summary": rows,
    }
    for row in (
        r
        for f in rows
        if isinstance(rows[f], dict)
        for r in rows[f].values()
        if isinstance(r, dict)
    ):
        row.pop("seconds", None)  # timings vary between runs; the manifest should not
    atomic_write_bytes(Path(cache_dir) / MANIFEST, json_bytes(manifest))
