"""Radio-map engine performance and the UAV lattice's error.

Per 400 x 400 map, depth 2, on the shared Raleigh and Boston scenes, UAVs at 60-200 m:

- paper fidelity at 100k samples (target: no slower than Sionna RT here, 0.02-0.03 s on
  Raleigh and 0.11-0.16 s on Boston), with Sionna timed in the same run when installed;
- converged fidelity (target: under 1.5 s per map);
- the raw Embree throughput on the same scene, and the share of it the engine reaches;
- time against cells, samples and depth;
- the environment's query: 150 users, 5 UAVs at new positions, the BSs (target: under
  10 ms median), served by the quantised lattice, warm;
- the lattice's error against maps at the exact (held-out) positions.

    python benchmarks/bench_radiomap.py [--shared ../shared] [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.cities import load_registry
from sparsepilot.config import load_params
from sparsepilot.propagation.cache import RadioMapCache
from sparsepilot.propagation.embree_engine import EmbreeSolver
from sparsepilot.propagation.factory import (
    bs_transmitters,
    grid_for,
    uav_provider,
    uav_transmitter,
)
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.lattice import lattice_points
from sparsepilot.propagation.paper import paper_path_gain
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.stage import import_scene

POSITIONS = [
    (37.0, -52.0, 60.0),
    (-210.0, 140.0, 100.0),
    (160.0, 220.0, 140.0),
    (-90.0, -260.0, 180.0),
    (250.0, -120.0, 200.0),
]


def _median_time(fn, repeat: int) -> float:
    fn()  # warm-up (BVH build, caches, JIT for Sionna)
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _sionna_solver(xml: Path, radio):
    try:
        import sionna.rt as rt
    except ImportError:
        return None
    scene = rt.load_scene(str(xml))
    scene.frequency = radio.carrier_frequency_hz
    scene.tx_array = rt.PlanarArray(
        num_rows=1, num_cols=1, pattern=radio.antenna_pattern, polarization=radio.polarization
    )
    scene.rx_array = scene.tx_array
    solver = rt.RadioMapSolver()

    def run(position, samples, seed=0):
        for name in list(scene.transmitters):
            scene.remove(name)
        scene.add(
            rt.Transmitter(
                "tx",
                position=list(position),
                orientation=[0, np.pi / 2, 0],
                power_dbm=radio.tx_power_dbm,
            )
        )
        rm = solver(
            scene,
            center=[0, 0, radio.rx_height_m],
            orientation=[0, 0, 0],
            size=[2000, 2000],
            cell_size=[radio.cell_size_m] * 2,
            samples_per_tx=samples,
            max_depth=radio.max_depth,
            los=radio.los,
            specular_reflection=radio.specular_reflection,
            refraction=radio.refraction,
            seed=seed,
        )
        return np.array(rm.path_gain)[0]

    return run


def _bench_city(city, place, args, params, layout, repeat):
    radio = params.radio
    xml = args.shared / "scenes" / place.scene.folder / place.scene.xml
    import_scene(place, params.scene, layout, xml)
    scene = read_scene(layout.scene(city))
    geometry = geometry_from_scene(scene)
    grid = grid_for(scene.half_size_m, radio)
    paper, converged = EmbreeSolver(radio, "paper"), EmbreeSolver(radio, "converged")
    txs = [uav_transmitter(p, radio) for p in POSITIONS]
    t_paper = statistics.median(
        _median_time(partial(paper, geometry, tx, grid), repeat) for tx in txs
    )
    t_conv = statistics.median(
        _median_time(partial(converged, geometry, tx, grid), 1) for tx in txs
    )
    sionna = _sionna_solver(layout.scene(city) / "scene.xml", radio)
    t_s100k = t_s10m = float("nan")
    if sionna is not None:
        t_s100k = statistics.median(
            _median_time(partial(sionna, p, 100_000), repeat) for p in POSITIONS
        )
        if not args.quick:
            t_s10m = statistics.median(
                _median_time(partial(sionna, p, 10_000_000), 1) for p in POSITIONS[:3]
            )
    # Raw Embree throughput on this scene: the engine's ceiling.
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(np.array(POSITIONS[2]), d.shape)
    throughput = len(d) / _median_time(partial(geometry.intersect, o, d), 3)
    _, stats = paper_path_gain(geometry, txs[2], grid, radio, seed=0)
    share = stats["segments"] / throughput / t_paper
    print(
        f"{city:8} {t_paper:10.3f}s {t_s100k:11.3f}s {t_paper / t_s100k:6.2f} "
        f"{t_conv:9.2f}s {t_s10m:10.2f}s {throughput / 1e6:14.1f} {share:6.0%}"
    )
    return scene, geometry, grid


def _scaling_table(scene, geometry, args, radio):
    tx = uav_transmitter(POSITIONS[1], radio)
    print("\n== paper fidelity, Raleigh: time per map against cells, samples, depth ==")
    print(f"{'cell [m]':>9} {'cells':>8} {'samples':>9} {'depth':>6} {'time [s]':>9}")
    for cell in (10.0, 5.0, 2.5):
        for samples in (100_000, 1_000_000):
            for depth in (0, 1, 2):
                if args.quick and (samples > 100_000 or cell != 5.0):
                    continue
                r = dataclasses.replace(
                    radio, cell_size_m=cell, samples_per_tx=samples, max_depth=depth
                )
                g = grid_for(scene.half_size_m, r)
                t = _median_time(partial(paper_path_gain, geometry, tx, g, r, 0), 1)
                print(f"{cell:9.1f} {g.n * g.n:8d} {samples:9d} {depth:6d} {t:9.3f}")


def _env_query(scene, geometry, grid, params, cache_dir):
    """5 UAVs at new positions each query, inside a small lattice block built first."""
    radio = params.radio
    rng = np.random.default_rng(1)
    users = rng.uniform(-900, 900, size=(150, 2))
    cells = grid.flat_index(users)
    print("\n== the environment's query: 150 users, 5 UAVs at new positions, the BSs ==")
    for fidelity in ("paper", "converged"):
        cache = RadioMapCache(cache_dir / fidelity)
        provider = uav_provider(geometry, grid, radio, fidelity, cache)
        solver = provider.solver
        bs_rss = np.stack(
            [
                solver(geometry, b, grid).rss_dbm.reshape(-1)[cells]
                for b in bs_transmitters(scene, radio)
            ]
        )
        low, high = [-100.0, -100.0, 80.0], [100.0, 100.0, 120.0]
        block = [
            p
            for p in lattice_points(provider, (80.0, 120.0))
            if all(lo - 25 <= v <= hi + 25 for v, lo, hi in zip(p, low, high))
        ]
        start = time.perf_counter()
        for point in block:
            cache.get(solver, geometry, uav_transmitter(point, radio), grid, 0)
        build_s = time.perf_counter() - start
        steps = [rng.uniform(low, high, size=(5, 3)) for _ in range(200)]
        for label, memory in (("from disk", 0), ("from memory", 4096)):
            provider = uav_provider(geometry, grid, radio, fidelity, cache)
            provider.memory_maps = memory
            times = []
            for positions in steps:
                t0 = time.perf_counter()
                np.max(np.vstack([provider.rss(positions, cells), bs_rss]), axis=0)
                times.append(time.perf_counter() - t0)
            print(
                f"{fidelity:9} {label:11}: median {np.median(times) * 1e3:6.2f} ms, p90 "
                f"{np.percentile(times, 90) * 1e3:6.2f} ms over 200 queries (maps read "
                f"{provider.misses}, memory hits {provider.hits}; the {len(block)} lattice "
                f"maps of the block built in {build_s:.1f} s)"
            )


def _lattice_error(geometry, grid, params, quick):
    radio = params.radio
    rng = np.random.default_rng(2)
    cells = grid.flat_index(rng.uniform(-900, 900, size=(150, 2)))
    held_out = rng.uniform([-400, -400, 60], [400, 400, 200], size=(6 if quick else 12, 3))
    threshold = params.coverage.threshold_dbm
    print("\n== lattice error against maps at the exact, held-out positions ==")
    # The estimator's own sensitivity: exact maps 3 m apart, no lattice involved.
    for fidelity in ("paper", "converged"):
        solver = EmbreeSolver(radio, fidelity)
        flips = []
        for position in held_out:
            a = solver(geometry, uav_transmitter(position, radio), grid).rss_dbm.reshape(-1)
            b = solver(
                geometry, uav_transmitter(position + [3.0, 3.0, 0.0], radio), grid
            ).rss_dbm.reshape(-1)
            flips.append(np.mean((a[cells] >= threshold) != (b[cells] >= threshold)))
        print(
            f"baseline, exact maps 3 m apart {fidelity:9}: coverage decision flips "
            f"{np.mean(flips) * 100:.1f} % of users"
        )
    for quantum in ((50.0, 20.0), (10.0, 10.0)):
        r = dataclasses.replace(radio, uav_lattice_xy_m=quantum[0], uav_lattice_z_m=quantum[1])
        for fidelity in ("paper", "converged"):
            provider = uav_provider(geometry, grid, r, fidelity, None)
            d_cov, d_rss, flips = [], [], []
            for position in held_out:
                exact = provider.solver(geometry, uav_transmitter(position, r), grid)
                snapped = provider.map_at(position)
                d_cov.append(snapped.coverage_share(threshold) - exact.coverage_share(threshold))
                a, b = exact.rss_dbm.reshape(-1)[cells], snapped.rss_dbm.reshape(-1)[cells]
                d_rss.append(np.abs(a - b))
                flips.append(np.mean((a >= threshold) != (b >= threshold)))
            d_rss = np.concatenate(d_rss)
            print(
                f"{quantum[0]:g} m x {quantum[1]:g} m {fidelity:9}: coverage share |diff| "
                f"mean {np.mean(np.abs(d_cov)) * 100:.2f} pp (max "
                f"{np.max(np.abs(d_cov)) * 100:.2f}); per-user |dRSS| median "
                f"{np.median(d_rss):.2f} dB, p90 {np.percentile(d_rss, 90):.2f} dB; coverage "
                f"decision flips {np.mean(flips) * 100:.1f} % of users"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--shared", type=Path, default=Path(__file__).resolve().parents[2] / "shared"
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no 10M Sionna")
    args = parser.parse_args()
    params = load_params()
    repeat = 2 if args.quick else 5
    registry = load_registry()
    tmp = Path(tempfile.mkdtemp())
    layout = ArtifactLayout(tmp)
    print("== time per map (median over 5 UAV positions x repeats; warm) ==")
    print(
        f"{'city':8} {'paper 100k':>11} {'Sionna 100k':>12} {'ratio':>6} "
        f"{'converged':>10} {'Sionna 10M':>11} {'Embree Mray/s':>14} {'share':>6}"
    )
    scenes = {
        city: _bench_city(city, registry[city], args, params, layout, repeat)
        for city in ("raleigh", "boston")
    }
    scene, geometry, grid = scenes["raleigh"]
    _scaling_table(scene, geometry, args, params.radio)
    _env_query(scene, geometry, grid, params, layout.uav_maps(scene.name))
    _lattice_error(geometry, grid, params, args.quick)


if __name__ == "__main__":
    main()
