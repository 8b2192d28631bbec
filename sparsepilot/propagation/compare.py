"""Both engines side by side, in both fidelities, against a many-seed Sionna reference."""

from __future__ import annotations

import csv
import dataclasses
import io
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..artifacts import atomic_write_bytes
from ..config import CoverageParams, RadioParams
from ..scene.export import read_scene
from .embree_engine import EmbreeSolver
from .factory import grid_for, uav_transmitter
from .geometry import geometry_from_scene
from .radiomap import RadioMap
from .sionna_engine import SionnaSolver, check_sionna
from .solver import RadioSolver

__all__ = ["EngineComparison", "compare_engines", "map_errors", "write_comparison"]


def map_errors(radio_map: RadioMap, reference: RadioMap, threshold_dbm: float) -> dict:
    """Errors of a map against a reference over the cells both reach, and reach/coverage."""
    both = radio_map.reached & reference.reached
    d = np.abs(radio_map.path_gain_db[both] - reference.path_gain_db[both])
    outdoor = ~reference.indoor
    agree = (radio_map.rss_dbm >= threshold_dbm) == (reference.rss_dbm >= threshold_dbm)
    return {
        "median_abs_drss_db": float(np.median(d)) if d.size else float("nan"),
        "p90_abs_drss_db": float(np.percentile(d, 90)) if d.size else float("nan"),
        "reached_by_one_only": float((radio_map.reached ^ reference.reached).mean()),
        "coverage_decision_agreement": float(agree[outdoor].mean()),
        "reached_share": float(radio_map.reached.mean()),
        "coverage_share": radio_map.coverage_share(threshold_dbm),
    }


@dataclass(frozen=True)
class EngineComparison:
    """Maps and figures of the comparison (rows: engine and fidelity)."""

    maps: dict[str, RadioMap]
    rows: list[dict] = field(default_factory=list)


def compare_engines(
    scene_dir: Path,
    radio: RadioParams,
    coverage: CoverageParams,
    position: tuple[float, float, float],
    reference_samples: int = 10_000_000,
    reference_seeds: int = 10,
    seed: int = 0,
) -> EngineComparison:
    """Ours and Sionna's maps of one UAV, paper and converged, and their errors.

    The reference is Sionna at ``reference_seeds`` x ``reference_samples``; the rows
    hold each map's time and errors against it (the reference's own row compares one of
    its seeds with the mean of the others, its noise floor).
    """
    check_sionna()
    scene = read_scene(scene_dir)
    geometry = geometry_from_scene(scene)
    grid = grid_for(scene.half_size_m, radio)
    tx = uav_transmitter(position, radio)
    sionna = SionnaSolver(radio, "paper")
    embree = EmbreeSolver(radio, "paper")
    # Warm-ups: Embree's BVH and the wall probe's lattice, Dr.Jit's kernels at these
    # settings; what is timed below is the steady state, as in a pipeline.
    embree(geometry, tx, grid, seed)
    embree.with_fidelity("converged")(geometry, tx, grid, seed)
    sionna(geometry, tx, grid, seed)
    # The same loaded scenes (sionna.scenes) at the reference's sample count.
    sionna_10m = dataclasses.replace(
        sionna, radio=dataclasses.replace(radio, samples_per_tx=reference_samples)
    )
    runs: dict[str, tuple[RadioSolver, int]] = {
        "embree / paper": (embree, seed),
        "sionna / paper": (sionna, seed),
        "embree / converged": (embree.with_fidelity("converged"), seed),
        f"sionna / paper at {reference_samples:,}": (sionna_10m, seed),
    }
    maps: dict[str, RadioMap] = {}
    seconds: dict[str, float] = {}
    for name, (solver, s) in runs.items():
        start = time.perf_counter()
        maps[name] = solver(geometry, tx, grid, s)
        seconds[name] = time.perf_counter() - start
    reference_maps = [maps[f"sionna / paper at {reference_samples:,}"]] + [
        sionna_10m(geometry, tx, grid, seed + k + 1) for k in range(reference_seeds - 1)
    ]
    mean = np.mean([m.path_gain for m in reference_maps], axis=0)
    reference = RadioMap(
        grid,
        tx,
        mean,
        reference_maps[0].indoor,
        radio.rss_clip_dbm,
        {
            "engine": "sionna",
            "fidelity": "reference",
            "samples_per_tx": reference_samples,
            "seeds": reference_seeds,
        },
    )
    rest = np.mean([m.path_gain for m in reference_maps[1:]], axis=0)
    floor = RadioMap(grid, tx, rest, reference_maps[0].indoor, radio.rss_clip_dbm, {})
    maps["reference"] = reference
    rows = []
    for name, radio_map in maps.items():
        if name == "reference":
            continue
        against = floor if name.startswith("sionna / paper at") else reference
        rows.append(
            {
                "run": name,
                "seconds_per_map": round(seconds[name], 3),
                **{
                    k: round(v, 4)
                    for k, v in map_errors(radio_map, against, coverage.threshold_dbm).items()
                },
            }
        )
    return EngineComparison(maps, rows)


def write_comparison(
    result: EngineComparison, scene_dir: Path, directory: Path, stem: str, threshold_dbm: float
) -> tuple[Path, Path]:
    """Write the comparison's figure ``<stem>.png`` and its rows ``<stem>.csv`` (one per
    engine and fidelity) into ``directory``; return their paths."""
    from .plot import write_comparison_png

    png, table = directory / f"{stem}.png", directory / f"{stem}.csv"
    write_comparison_png(result.maps, read_scene(scene_dir), png, threshold_dbm)
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=list(result.rows[0]))
    writer.writeheader()
    writer.writerows(result.rows)
    atomic_write_bytes(table, text.getvalue().encode("utf-8"))
    return png, table
