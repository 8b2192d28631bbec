"""The paper's theory measured on rollouts: Lemma 1, Lemma 2 and Theorem 1.

For every training seed of ``sac.seeds`` and the same paired evaluation episodes of one
city (``sac.train_city`` by default), it records, with the hidden state at every decision
(:func:`~sparsepilot.evaluation.theory.record_episode`):

- SparsePilot (UCB probing), SparsePilot w/ eps-greedy (the UCB-trained model probing
  epsilon-greedily) and SparsePilot w/o UCB (its own random-probing model), each with the
  estimated belief: Lemma 1's per-cell errors against n_m and Lemma 2's probing regret;
- the SparsePilot model run again with the ideal belief B substituted in its observation
  (the environment untouched), at the probed cells (Theorem 1's reading) and at every
  occupied cell: the coverage and return gaps of Theorem 1.

Each (method, belief, training seed) is one task of the executor. The study writes
``lemma1``, ``lemma2``, ``theorem1`` and ``episodes`` (``.parquet``), ``table.md`` and a
manifest to ``eval/theory/``; a model not trained is left out, with a warning.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import gymnasium as gym
import pandas as pd

from ..agents.actions import ActionMap
from ..agents.sac import method_params
from ..artifacts import (
    ArtifactLayout,
    atomic_directory,
    run_first,
    sha256_bytes,
    train_command,
    write_manifest,
)
from ..config import Params
from ..env import ENV_ID
from ..errors import ArtifactError, ConfigError
from ..evaluation.methods import policy_from_model
from ..evaluation.tables import markdown
from ..evaluation.theory import (
    Constants,
    TheoryEpisode,
    episodes_frame,
    lemma1_rows,
    lemma2_rows,
    record_episode,
    theorem1_rows,
)
from ..executor import Executor
from ..methods import METHODS
from ..propagation.lookup import bs_maps_for
from ..propagation.radiomap import RadioMap
from ..scene.export import SceneArtifact, read_scene
from .result import StudyRequest, StudyResult, Table, params_read
from .theory_tables import lemma1_tables, lemma2_tables, theorem1_tables

__all__ = ["run", "RUNS", "SECTIONS"]

#: (method, belief shown to its policy), in the order of the tables and the tasks.
RUNS = (
    ("sparsepilot", "estimated"),
    ("sparsepilot-epsilon", "estimated"),
    ("sparsepilot-random", "estimated"),
    ("sparsepilot", "ideal-probed"),
    ("sparsepilot", "ideal-occupied"),
)
#: The sections the study reads, recorded in its manifest.
SECTIONS = ("episode", "probing", "belief", "reward", "radio", "coverage", "sac", "eval", "theory")


@dataclass(frozen=True)
class _Run:
    """One task: a method's model of one training seed, shown one belief."""

    method: str
    belief: str
    train_seed: int

    @property
    def name(self) -> str:
        return f"theory {self.method} {self.belief} seed {self.train_seed}"


@dataclass(frozen=True)
class _Inputs:
    """What every task reads, sent once per worker: values, except the UAV-map memo."""

    params: Params
    constants: Constants
    scene: SceneArtifact
    bs_maps: tuple[RadioMap, ...] | None
    memo: str
    models: dict[tuple[str, int], tuple[bytes, str]]  # (model, seed) -> model.zip, its path
    episodes: int
    seed: int


def _record(task: _Run, inputs: _Inputs) -> list[TheoryEpisode]:
    """A task's episodes, from its inputs alone."""
    method = METHODS[task.method]
    env = gym.make(
        ENV_ID,
        scene=inputs.scene,
        params=inputs.params,
        probing=method.probing,
        observation="belief",
        uav_cache_dir=inputs.memo,
        bs_maps=inputs.bs_maps,
    )
    model, source = inputs.models[(method.trained_model, task.train_seed)]
    policy = policy_from_model(
        method,
        model,
        task.train_seed,
        source,
        ActionMap.from_params(method_params(inputs.params, task.method).sac),
        env,
    )
    return [
        record_episode(
            env,
            policy,
            inputs.seed + e,
            inputs.constants,
            task.belief,
            method=task.method,
            train_seed=task.train_seed,
        )
        for e in range(inputs.episodes)
    ]


def _models(
    layout: ArtifactLayout, seeds: tuple[int, ...]
) -> tuple[dict[tuple[str, int], tuple[bytes, str]], list[_Run], list[str]]:
    """The models the runs need that are trained, the runs they allow, and one warning per
    model that is not."""
    models: dict[tuple[str, int], tuple[bytes, str] | None] = {}
    runs: list[_Run] = []
    skipped: list[str] = []
    for train_seed in seeds:
        for name, belief in RUNS:
            key = (METHODS[name].trained_model, train_seed)
            if key not in models:
                try:
                    path = layout.require_model(*key, needed_by=f"method {name!r}")
                    models[key] = (path.read_bytes(), str(path))
                except ArtifactError as exc:
                    models[key] = None
                    skipped.append(f"{key[0]} seed {train_seed}: {exc}")
            if models[key] is not None:
                runs.append(_Run(name, belief, train_seed))
    return {k: v for k, v in models.items() if v is not None}, runs, skipped


def _markdown(table: Table) -> str:
    """A table in Markdown, its cells' and headers' ``|`` escaped."""
    caption, frame = table
    shown = frame.map(lambda v: str(v).replace("|", "\\|"))
    shown.columns = [str(c).replace("|", "\\|") for c in frame.columns]
    return markdown(shown, caption)


def run(
    params: Params, layout: ArtifactLayout, executor: Executor, request: StudyRequest
) -> StudyResult:
    """Record the study's rollouts in one city (``request.cities``, default
    ``sac.train_city``), ``request.episodes`` paired episodes per run from
    ``request.seed`` (default ``eval.*``), with ``theory.delta``; write ``eval/theory/``.

    Raises
    ------
    ConfigError
        If the request names more than one city.
    ArtifactError
        If the scene, its BS maps, or every model the study runs, is missing.
    """
    if request.cities is not None and len(request.cities) != 1:
        raise ConfigError(
            f"the theory study runs in one city, not {len(request.cities)} "
            f"({', '.join(request.cities)}); name one."
        )
    city = request.cities[0] if request.cities else params.sac.train_city
    episodes = request.episodes or params.eval.episodes
    seed = params.eval.seed if request.seed is None else request.seed
    c = Constants.from_params(params, params.theory.delta)
    scene = read_scene(layout.require_scene(city))
    layout.require_radiomaps(city)
    models, runs, skipped = _models(layout, params.sac.seeds)
    if not runs:
        raise run_first(
            f"the theory study finds no trained model of its methods in {layout.root / 'models'}",
            train_command("sparsepilot"),
        )
    inputs = _Inputs(
        params,
        c,
        scene,
        bs_maps_for(layout, city, scene, params.radio),
        str(layout.uav_maps(city).resolve()),
        models,
        episodes,
        seed,
    )
    start = time.perf_counter()
    recorded = [
        e
        for result in executor.map(
            _record,
            runs,
            names=[r.name for r in runs],
            shared=inputs,
            progress=lambda done: request.progress(done * episodes, len(runs) * episodes),
        )
        for e in result
    ]
    estimated = [e for e in recorded if e.belief == "estimated"]
    frames = {
        "lemma1": pd.concat([lemma1_rows(e, c) for e in estimated], ignore_index=True),
        "lemma2": pd.concat([lemma2_rows(e, c) for e in estimated], ignore_index=True),
        "theorem1": theorem1_rows(recorded, c),
        "episodes": episodes_frame(recorded),
    }
    tables = (
        *lemma1_tables(frames["lemma1"], c),
        *lemma2_tables(frames["lemma2"], c),
        *theorem1_tables(frames["theorem1"], c),
    )
    seeds = sorted({e.train_seed for e in recorded})
    lines = [
        f"{city}, {episodes} paired episodes per run (seeds from {seed}), training seeds {seeds}.",
        "",
        *(f"(skipped: {s})" for s in skipped),
        *([""] if skipped else []),
        *(_markdown(t) for t in tables),
    ]
    out = layout.eval("theory")
    hashes: dict[str, dict[str, str]] = {}
    for (model, train_seed), (data, _) in models.items():
        hashes.setdefault(model, {})[f"seed-{train_seed}"] = sha256_bytes(data)
    with atomic_directory(out) as tmp:
        for name, frame in frames.items():
            frame.to_parquet(tmp / f"{name}.parquet", index=False)
        (tmp / "table.md").write_text("\n".join(lines), encoding="utf-8")
        write_manifest(
            tmp,
            stage="theory",
            inputs={"city": city, "scene": scene.content_hash, "models": hashes},
            params=params_read(params, SECTIONS),
            summary={
                "cities": [city],
                "episodes": len(recorded),
                "episodes_per_run": episodes,
                "first_seed": seed,
                "train_seeds": seeds,
                "skipped": skipped,
                "executor": executor.describe(),
                "seconds": round(time.perf_counter() - start, 1),
            },
        )
    return StudyResult("theory", out, tables, tuple(f"skipped {s}" for s in skipped))
