"""How the initial deployment was chosen: static coverage per city for candidate starts.

The start must leave the network degraded, static coverage about
20-35 % (the paper's static deployment covers about 25 %). For each candidate
(depot radius [m], spread [m], altitude range [m]) this resets the environment for the
evaluation seeds of every city given and prints the mean, min and max of the initial
coverage, i.e. what the Static baseline scores.

    python benchmarks/calibrate_start.py [--cities raleigh atlanta boston] [--episodes 20]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.scene.export import read_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--cities", nargs="+", default=["raleigh", "atlanta", "boston"])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--radius", nargs="+", type=float, default=[800.0, 900.0])
    parser.add_argument("--spread", nargs="+", type=float, default=[100.0])
    parser.add_argument(
        "--z", nargs="+", type=float, default=[50.0, 70.0], help="pairs: low high low high ..."
    )
    args = parser.parse_args()
    base = load_params()
    layout = ArtifactLayout(args.artifacts)
    heights = list(zip(args.z[::2], args.z[1::2], strict=True))
    print(
        f"{'radius':>7} {'spread':>7} {'z':>9} "
        + " ".join(f"{c:>22}" for c in args.cities)
        + f" {'all':>8}"
    )
    for radius, spread, z in itertools.product(args.radius, args.spread, heights):
        params = base.replace(
            "episode", initial_depot_radius_m=radius, initial_spread_m=spread, initial_z_m=list(z)
        )
        cells, everything = [], []
        for city in args.cities:
            env = SparsePilotEnv(
                read_scene(layout.require_scene(city)),
                params,
                cache_dir=str(layout.radiomaps(city)),
                uav_cache_dir=str(layout.uav_maps(city)),
            )
            seeds = range(base.eval.seed, base.eval.seed + args.episodes)
            coverage = np.array([env.reset(seed=s)[1]["coverage"] for s in seeds]) * 100
            everything.append(coverage.mean())
            cells.append(f"{coverage.mean():5.1f} ({coverage.min():4.1f}-{coverage.max():4.1f})")
        print(
            f"{radius:7.0f} {spread:7.0f} {z[0]:4.0f}-{z[1]:<4.0f} "
            + " ".join(f"{c:>22}" for c in cells)
            + f" {np.mean(everything):8.1f}"
        )


if __name__ == "__main__":
    main()
