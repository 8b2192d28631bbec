"""The training stage: a method trained in a city with one seed, to
``artifacts/models/<method>/seed-<seed>/``."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..artifacts import MODEL_FILE, ArtifactLayout, atomic_directory, write_manifest
from ..config import Params
from ..env.sparsepilot_env import SparsePilotEnv
from ..scene.export import read_scene
from .sac import env_kwargs_for, train_sac

__all__ = ["train_method"]

# The sections a trained model depends on, recorded in its manifest.
_SECTIONS = ("sac", "episode", "probing", "belief", "reward", "radio", "coverage")


def train_method(method: str, city: str, params: Params, artifacts: Path, seed: int,
                 steps: int | None = None,
                 progress: Callable[[int], None] = lambda step: None) -> dict[str, Any]:
    """Train ``method`` in ``city`` with ``seed`` (SAC's and its environment's) and write
    the model, its curves and a manifest to ``<artifacts>/models/<method>/seed-<seed>/``
    (:meth:`~sparsepilot.artifacts.ArtifactLayout.model`)."""
    layout = ArtifactLayout(artifacts)
    scene = read_scene(layout.require_scene(city))
    env = SparsePilotEnv(scene, params, cache_dir=str(layout.radiomaps(city)),
                         uav_cache_dir=str(layout.uav_maps(city)), **env_kwargs_for(method))
    start = time.perf_counter()
    model, curves = train_sac(env, params.sac, seed, steps, progress)
    seconds = time.perf_counter() - start
    steps = steps or params.sac.total_steps
    with atomic_directory(layout.model(method, seed)) as tmp:
        model.save(tmp / MODEL_FILE)
        curves.episodes.to_csv(tmp / "episodes.csv", index=False)
        curves.updates.to_csv(tmp / "updates.csv", index=False)
        summary = {"steps": steps, "seconds": round(seconds, 1),
                   "steps_per_second": round(steps / seconds, 1),
                   "episodes": len(curves.episodes),
                   "final_mean_reward_last_20": float(
                       curves.episodes["episode_reward"].tail(20).mean())
                   if len(curves.episodes) else None,
                   "radio_maps_fetched": env.radio_maps_fetched}
        manifest = write_manifest(tmp, stage="train",
                                  inputs={"scene": scene.content_hash, "city": city,
                                          "region_half_size_m": scene.half_size_m,
                                          "method": method, "seed": seed},
                                  params={k: dataclasses.asdict(getattr(params, k))
                                          for k in _SECTIONS}, summary=summary)
    return manifest
