"""The training stage: a method trained in a city, one model per seed, to
``artifacts/models/<method>/seed-<seed>/``.

Each seed is one task of the executor (:mod:`sparsepilot.executor`): it gets the scene
and its BS maps by value, trains, and returns the model's bytes and curves to the driver,
which alone writes the model folders. A training checkpoints into
``artifacts/checkpoints/<method>/seed-<seed>/`` as it goes, so a retried or rerun task
resumes from its newest checkpoint (where its worker can reach that folder: the same
node, or a shared file system) instead of from zero.
"""

from __future__ import annotations

import dataclasses
import io
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import pandas as pd

from ..artifacts import MODEL_FILE, ArtifactLayout, atomic_directory, write_manifest
from ..config import Params
from ..env import ENV_ID
from ..env.sparsepilot_env import unwrap
from ..executor import Executor, SerialExecutor
from ..propagation.lookup import bs_maps_for
from ..propagation.radiomap import RadioMap
from ..scene.export import SceneArtifact, read_scene
from .actions import ActionMap, PolicyAction
from .sac import env_kwargs_for, method_params, train_sac

__all__ = [
    "train_method",
    "train_models",
    "train_runs",
    "train_seeds",
    "TrainedModel",
    "TrainingProgress",
    "MODEL_SECTIONS",
]

# The sections a trained model depends on, recorded in its manifest.
MODEL_SECTIONS = (
    "sac",
    "episode",
    "probing",
    "belief",
    "reward",
    "radio",
    "coverage",
    "perfect_information",  # the fixed deployment a warm start clones and a residual flies
)


@dataclass(frozen=True)
class _Job:
    method: str
    seed: int
    steps: int
    checkpoint_dir: str

    @property
    def name(self) -> str:
        return f"train {self.method} seed {self.seed}"


@dataclass(frozen=True)
class _Inputs:
    params: Params
    scene: SceneArtifact
    bs_maps: tuple[RadioMap, ...] | None
    memo: str  # the UAV-map memo folder (content-addressed)


@dataclass(frozen=True)
class _Trained:
    model: bytes  # model.zip
    episodes: pd.DataFrame
    updates: pd.DataFrame
    seconds: float  # this call's, from resumed_from_step on
    radio_maps_fetched: int
    resumed_from_step: int


def _train(
    job: _Job, inputs: _Inputs, progress: Callable[[int], None] = lambda step: None
) -> _Trained:
    params = method_params(inputs.params, job.method)
    env = gym.make(
        ENV_ID,
        scene=inputs.scene,
        params=params,
        uav_cache_dir=inputs.memo,
        bs_maps=inputs.bs_maps,
        **env_kwargs_for(job.method),
    )
    action_map = ActionMap.from_params(params.sac)
    if not action_map.identity:
        env = PolicyAction(env, action_map)
    core = unwrap(env)
    start = time.perf_counter()
    model, curves = train_sac(
        env,
        params.sac,
        job.seed,
        job.steps,
        progress,
        checkpoint_dir=Path(job.checkpoint_dir),
    )
    buffer = io.BytesIO()
    model.save(buffer)
    return _Trained(
        buffer.getvalue(),
        curves.episodes,
        curves.updates,
        time.perf_counter() - start,
        core.radio_maps_fetched,
        curves.resumed_from_step,
    )


def _write(
    layout: ArtifactLayout,
    job: _Job,
    city: str,
    scene: SceneArtifact,
    params: Params,
    trained: _Trained,
    executor: dict[str, Any],
) -> dict[str, Any]:
    with atomic_directory(layout.model(job.method, job.seed)) as tmp:
        (tmp / MODEL_FILE).write_bytes(trained.model)
        trained.episodes.to_csv(tmp / "episodes.csv", index=False)
        trained.updates.to_csv(tmp / "updates.csv", index=False)
        trained_here = job.steps - trained.resumed_from_step
        summary = {
            "steps": job.steps,
            "seconds": round(trained.seconds, 1),
            "resumed_from_step": trained.resumed_from_step,
            "steps_per_second": (
                round(trained_here / trained.seconds, 1) if trained_here else None
            ),
            "episodes": len(trained.episodes),
            "final_mean_reward_last_20": float(trained.episodes["episode_reward"].tail(20).mean())
            if len(trained.episodes)
            else None,
            "radio_maps_fetched": trained.radio_maps_fetched,
            "executor": executor,
        }
        manifest = write_manifest(
            tmp,
            stage="train",
            inputs={
                "scene": scene.content_hash,
                "city": city,
                "region_half_size_m": scene.half_size_m,
                "method": job.method,
                "seed": job.seed,
            },
            params={
                k: dataclasses.asdict(getattr(method_params(params, job.method), k))
                for k in MODEL_SECTIONS
            },
            summary=summary,
        )
    shutil.rmtree(job.checkpoint_dir, ignore_errors=True)  # the model supersedes it
    return manifest


def _prepare(
    runs: Sequence[tuple[str, int]],
    city: str,
    params: Params,
    artifacts: Path,
    steps: int | None,
) -> tuple[ArtifactLayout, SceneArtifact, list[_Job], _Inputs]:
    layout = ArtifactLayout(artifacts)
    scene = read_scene(layout.require_scene(city))
    steps = steps or params.sac.total_steps
    jobs = [
        _Job(method, int(s), steps, str(layout.checkpoint(method, s).resolve()))
        for method, s in runs
    ]
    inputs = _Inputs(
        params,
        scene,
        bs_maps_for(layout, city, scene, params.radio),
        str(layout.uav_maps(city).resolve()),
    )
    return layout, scene, jobs, inputs


def train_models(
    method: str,
    city: str,
    params: Params,
    artifacts: Path,
    seeds: Sequence[int],
    steps: int | None = None,
    executor: Executor | None = None,
    progress: Callable[[int], None] = lambda done: None,
) -> list[dict[str, Any]]:
    """Train ``method`` in ``city`` once per seed (SAC's and its environment's), one task
    each on ``executor`` (default: serial); write each model, its curves and a manifest
    to ``<artifacts>/models/<method>/seed-<seed>/`` and return the manifests in seed
    order. ``progress`` is called with the number of seeds done."""
    return train_runs(
        [(method, s) for s in seeds], city, params, artifacts, steps, executor, progress
    )


def train_runs(
    runs: Sequence[tuple[str, int]],
    city: str,
    params: Params,
    artifacts: Path,
    steps: int | None = None,
    executor: Executor | None = None,
    progress: Callable[[int], None] = lambda done: None,
) -> list[dict[str, Any]]:
    """Train each ``(method, seed)`` of ``runs`` in ``city``, all of them as tasks of one
    map on ``executor`` (default: serial), so that the workers stay busy across methods;
    otherwise as :func:`train_models`. Returns the manifests in the order of ``runs``."""
    executor = executor or SerialExecutor()
    layout, scene, jobs, inputs = _prepare(runs, city, params, artifacts, steps)
    trained = executor.map(
        _train, jobs, names=[j.name for j in jobs], shared=inputs, progress=progress
    )
    return [
        _write(layout, job, city, scene, params, t, executor.describe())
        for job, t in zip(jobs, trained)
    ]


def train_method(
    method: str,
    city: str,
    params: Params,
    artifacts: Path,
    seed: int,
    steps: int | None = None,
    progress: Callable[[int], None] = lambda step: None,
) -> dict[str, Any]:
    """Train one seed here, reporting ``progress`` per SAC step (what a single training
    from the command line shows); otherwise as :func:`train_models`."""
    layout, scene, jobs, inputs = _prepare([(method, seed)], city, params, artifacts, steps)
    return _write(
        layout,
        jobs[0],
        city,
        scene,
        params,
        _train(jobs[0], inputs, progress),
        SerialExecutor().describe(),
    )


@dataclass(frozen=True)
class TrainedModel:
    """What one training made: its model and the numbers of its manifest's summary.

    Attributes
    ----------
    method, seed
        What was trained, with which seed.
    steps, seconds, steps_per_second
        Environment steps, the wall time [s] of this run (a resumed one: from its
        checkpoint on) and its rate (None if nothing was left to train).
    episodes
        Training episodes.
    mean_return_last_20
        The mean return of the last 20 episodes (None without an episode).
    model
        The model file.
    """

    method: str
    seed: int
    steps: int
    seconds: float
    steps_per_second: float | None
    episodes: int
    mean_return_last_20: float | None
    model: Path

    @classmethod
    def from_manifest(cls, layout: ArtifactLayout, manifest: dict[str, Any]) -> TrainedModel:
        method, seed = manifest["inputs"]["method"], int(manifest["inputs"]["seed"])
        summary = manifest["summary"]
        return cls(
            method,
            seed,
            int(summary["steps"]),
            float(summary["seconds"]),
            summary["steps_per_second"],
            int(summary["episodes"]),
            summary["final_mean_reward_last_20"],
            layout.model(method, seed) / MODEL_FILE,
        )


@dataclass(frozen=True)
class TrainingProgress:
    """Where a :func:`train_seeds` run stands: ``done`` of ``total`` ``unit`` of the part
    ``label`` names (a seed's steps when the seeds train one by one here, else the seeds
    done on the executor)."""

    label: str
    unit: str
    done: int
    total: int


def train_seeds(
    method: str,
    city: str,
    params: Params,
    artifacts: Path,
    seeds: Sequence[int],
    steps: int | None = None,
    executor: Executor | None = None,
    progress: Callable[[TrainingProgress], None] = lambda _: None,
) -> list[TrainedModel]:
    """Train ``method`` in ``city`` once per seed, as :func:`train_models`, the way that
    reports progress best: one seed after the other in this process, step by step, where
    the executor would run one task at a time here anyway (serial, or local processes for
    a single seed); else every seed as a task of ``executor``, seed by seed."""
    executor = executor or SerialExecutor()
    layout = ArtifactLayout(artifacts)
    total_steps = steps or params.sac.total_steps
    here = executor.kind == "serial" or (executor.kind == "processes" and len(seeds) == 1)
    if here:
        manifests = []
        for seed in seeds:
            label = f"training {method}, seed {seed}"
            progress(TrainingProgress(label, "steps", 0, total_steps))

            def step_progress(step: int, label: str = label) -> None:
                progress(TrainingProgress(label, "steps", step, total_steps))

            manifests.append(
                train_method(method, city, params, artifacts, seed, steps, progress=step_progress)
            )
    else:
        label = f"training {method}, {len(seeds)} seeds on {executor.kind}"
        progress(TrainingProgress(label, "seeds", 0, len(seeds)))
        manifests = train_models(
            method,
            city,
            params,
            artifacts,
            seeds,
            steps,
            executor,
            progress=lambda done: progress(TrainingProgress(label, "seeds", done, len(seeds))),
        )
    return [TrainedModel.from_manifest(layout, manifest) for manifest in manifests]
