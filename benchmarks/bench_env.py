"""Environment speed and SAC training throughput.

- ``env.step`` median, probing, belief and RSS lookup included, on Raleigh with the radio
  caches ``artifacts/radiomaps/raleigh`` and ``artifacts/uav-maps/raleigh`` (build the UAV
  lattice first for the warm figure: ``sparsepilot radiomap build --city raleigh
  --uav-lattice``); target < 10 ms.
- SAC steps per second on the same environment, and the time 20,000 steps take at that
  rate (target < 20 min); ``--train-steps 20000`` runs them all.

    python benchmarks/bench_env.py [--artifacts artifacts] [--train-steps 2000]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sparsepilot.agents.sac import train_sac
from sparsepilot.artifacts import ArtifactLayout
from sparsepilot.config import load_params
from sparsepilot.env.sparsepilot_env import SparsePilotEnv
from sparsepilot.scene.export import read_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--artifacts", type=Path, default=Path("artifacts"))
    parser.add_argument("--train-steps", type=int, default=2000, help="0: only env.step")
    args = parser.parse_args()
    params = load_params()
    layout = ArtifactLayout(args.artifacts)
    scene = read_scene(layout.require_scene("raleigh"))
    env = SparsePilotEnv(
        scene,
        params,
        cache_dir=str(layout.radiomaps("raleigh")),
        uav_cache_dir=str(layout.uav_maps("raleigh")),
    )
    rng = np.random.default_rng(0)
    times, episode = [], 0
    while len(times) < 300:
        env.reset(seed=episode)
        episode += 1
        for _ in range(params.episode.horizon):
            action = rng.uniform(-1, 1, env.action_space.shape)
            start = time.perf_counter()
            env.step(action)
            times.append(time.perf_counter() - start)
    print(
        f"env.step: median {np.median(times) * 1e3:.2f} ms, p90 "
        f"{np.percentile(times, 90) * 1e3:.2f} ms over {len(times)} steps (UAV maps read "
        f"or computed: {env.radio_maps_fetched}; target 10 ms)"
    )
    if args.train_steps <= 0:
        return
    start = time.perf_counter()
    train_sac(env, params.sac, steps=args.train_steps, seed=0)
    seconds = time.perf_counter() - start
    rate = args.train_steps / seconds
    print(
        f"SAC: {args.train_steps} steps in {seconds:.0f} s, {rate:.1f} steps/s; 20,000 steps "
        f"at this rate: {20_000 / rate / 60:.1f} min (target 20 min)"
    )


if __name__ == "__main__":
    main()
