"""Radio-map engine performance and the UAV lattice's error (issue 3 targets).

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
from pathlib import Path

import numpy as np

from sparsepilot.cities import load_registry
from sparsepilot.config import load_params
from sparsepilot.propagation.geometry import geometry_from_scene
from sparsepilot.propagation.paper import paper_path_gain
from sparsepilot.propagation.solver import EmbreeSolver
from sparsepilot.propagation.stage import bs_transmitters, grid_for, uav_transmitter
from sparsepilot.propagation.uav import UAVMapProvider
from sparsepilot.scene.export import read_scene
from sparsepilot.scene.stage import ArtifactLayout, import_scene

POSITIONS = [(37.0, -52.0, 60.0), (-210.0, 140.0, 100.0), (160.0, 220.0, 140.0),
             (-90.0, -260.0, 180.0), (250.0, -120.0, 200.0)]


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
    scene.tx_array = rt.PlanarArray(num_rows=1, num_cols=1, pattern=radio.antenna_pattern,
                                    polarization=radio.polarization)
    scene.rx_array = scene.tx_array
    solver = rt.RadioMapSolver()

    def run(position, samples, seed=0):
        for name in list(scene.transmitters):
            scene.remove(name)
        scene.add(rt.Transmitter("tx", position=list(position), orientation=[0, np.pi / 2, 0],
                                 power_dbm=radio.tx_power_dbm))
        rm = solver(scene, center=[0, 0, radio.rx_height_m], orientation=[0, 0, 0],
                    size=[2000, 2000], cell_size=[radio.cell_size_m] * 2,
                    samples_per_tx=samples, max_depth=radio.max_depth, los=radio.los,
                    specular_reflection=radio.specular_reflection,
                    refraction=radio.refraction, seed=seed)
        return np.array(rm.path_gain)[0]
    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path,
                        default=Path(__file__).resolve().parents[2] / "shared")
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no 10M Sionna")
    args = parser.parse_args()
    params = load_params()
    radio = params.radio
    repeat = 2 if args.quick else 5
    registry = load_registry()
    tmp = Path(tempfile.mkdtemp())
    layout = ArtifactLayout(tmp)
    print("== time per map (median over 5 UAV positions x repeats; warm) ==")
    print(f"{'city':8} {'paper 100k':>11} {'Sionna 100k':>12} {'ratio':>6} "
          f"{'converged':>10} {'Sionna 10M':>11} {'Embree Mray/s':>14} {'share':>6}")
    scenes = {}
    for city in ("raleigh", "boston"):
        place = registry[city]
        xml = args.shared / "scenes" / place.scene.folder / place.scene.xml
        import_scene(place, params.scene, layout, xml)
        scene = read_scene(layout.scene(city))
        geometry = geometry_from_scene(scene)
        grid = grid_for(scene.half_size_m, radio)
        scenes[city] = (scene, geometry, grid)
        paper, converged = EmbreeSolver(radio, "paper"), EmbreeSolver(radio, "converged")
        txs = [uav_transmitter(p, radio) for p in POSITIONS]
        t_paper = statistics.median(_median_time(lambda tx=tx: paper(geometry, tx, grid), repeat)
                                    for tx in txs)
        t_conv = statistics.median(_median_time(lambda tx=tx: converged(geometry, tx, grid), 1)
                                   for tx in txs)
        sionna = _sionna_solver(layout.scene(city) / "scene.xml", radio)
        t_s100k = t_s10m = float("nan")
        if sionna is not None:
            t_s100k = statistics.median(_median_time(lambda p=p: sionna(p, 100_000), repeat)
                                        for p in POSITIONS)
            if not args.quick:
                t_s10m = statistics.median(_median_time(lambda p=p: sionna(p, 10_000_000), 1)
                                           for p in POSITIONS[:3])
        # Raw Embree throughput on this scene: the engine's ceiling.
        rng = np.random.default_rng(0)
        d = rng.normal(size=(500_000, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        o = np.broadcast_to(np.array(POSITIONS[2]), d.shape)
        t_raw = _median_time(lambda: geometry.intersect(o, d), 3)
        throughput = len(d) / t_raw
        _, stats = paper_path_gain(geometry, txs[2], grid, radio, seed=0)
        share = stats["segments"] / throughput / t_paper
        print(f"{city:8} {t_paper:10.3f}s {t_s100k:11.3f}s {t_paper / t_s100k:6.2f} "
              f"{t_conv:9.2f}s {t_s10m:10.2f}s {throughput / 1e6:14.1f} {share:6.0%}")

    scene, geometry, grid = scenes["raleigh"]
    tx = uav_transmitter(POSITIONS[1], radio)
    print("\n== paper fidelity, Raleigh: time per map against cells, samples, depth ==")
    print(f"{'cell [m]':>9} {'cells':>8} {'samples':>9} {'depth':>6} {'time [s]':>9}")
    for cell in (10.0, 5.0, 2.5):
        for samples in (100_000, 1_000_000):
            for depth in (0, 1, 2):
                if args.quick and (samples > 100_000 or cell != 5.0):
                    continue
                r = dataclasses.replace(radio, cell_size_m=cell, samples_per_tx=samples,
                                        max_depth=depth)
                g = grid_for(scene.half_size_m, r)
                t = _median_time(lambda r=r, g=g: paper_path_gain(geometry, tx, g, r, 0), 1)
                print(f"{cell:9.1f} {g.n * g.n:8d} {samples:9d} {depth:6d} {t:9.3f}")

    print("\n== the environment's query: 150 users, 5 UAVs at new positions, the BSs ==")
    rng = np.random.default_rng(1)
    users = rng.uniform(-900, 900, size=(150, 2))
    cells = grid.flat_index(users)
    for fidelity in ("paper", "converged"):
        solver = EmbreeSolver(radio, fidelity)
        provider = UAVMapProvider(solver, geometry, grid, uav_transmitter((0, 0, 100), radio),
                                  memory_maps=4096)
        bs_maps = [solver(geometry, b, grid) for b in bs_transmitters(scene, radio)]
        bs_rss = np.stack([m.rss_dbm.reshape(-1)[cells] for m in bs_maps])
        # A random walk of 5 UAVs over a 20 m x 20 m x 20 m lattice neighbourhood, warmed.
        steps = [rng.uniform([-100, -100, 80], [100, 100, 120], size=(5, 3)) for _ in range(200)]
        start = time.perf_counter()
        for positions in steps[:40]:
            provider.rss(positions, cells)
        warm_s = time.perf_counter() - start
        provider.hits = provider.misses = 0
        times = []
        for positions in steps:
            start = time.perf_counter()
            best = np.max(np.vstack([provider.rss(positions, cells), bs_rss]), axis=0)
            times.append(time.perf_counter() - start)
        miss = provider.misses
        print(f"{fidelity:9}: median {np.median(times) * 1e3:.2f} ms, p90 "
              f"{np.percentile(times, 90) * 1e3:.2f} ms over 200 queries (hits {provider.hits}, "
              f"misses {miss}; warming 40 queries took {warm_s:.1f} s); best RSS "
              f"{np.median(best):.1f} dBm median")

    print("\n== lattice error (10 m in x, y, z) against exact held-out positions ==")
    held_out = rng.uniform([-400, -400, 60], [400, 400, 200], size=(8 if args.quick else 16, 3))
    threshold = params.coverage.threshold_dbm
    for fidelity in ("paper", "converged"):
        solver = EmbreeSolver(radio, fidelity)
        provider = UAVMapProvider(solver, geometry, grid, uav_transmitter((0, 0, 100), radio))
        d_cov, d_rss, flips = [], [], []
        for position in held_out:
            exact = solver(geometry, uav_transmitter(position, radio), grid)
            snapped = provider.map_at(position)
            d_cov.append(snapped.coverage_share(threshold) - exact.coverage_share(threshold))
            a, b = exact.rss_dbm.reshape(-1)[cells], snapped.rss_dbm.reshape(-1)[cells]
            d_rss.append(np.abs(a - b))
            flips.append(np.mean((a >= threshold) != (b >= threshold)))
        d_rss = np.concatenate(d_rss)
        print(f"{fidelity:9}: coverage share |diff| mean {np.mean(np.abs(d_cov)) * 100:.2f} pp "
              f"(max {np.max(np.abs(d_cov)) * 100:.2f}); per-user |dRSS| median "
              f"{np.median(d_rss):.2f} dB, p90 {np.percentile(d_rss, 90):.2f} dB; coverage "
              f"decision flips {np.mean(flips) * 100:.2f} % of users")


if __name__ == "__main__":
    main()
