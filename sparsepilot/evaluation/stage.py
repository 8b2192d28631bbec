"""The evaluation stage: a study's episodes, tables and logs under ``artifacts/``.

Layout: ``artifacts/eval/<study>/`` holds ``episodes.parquet`` (one row per episode),
``summary.csv`` (per city, method and variant: the mean over training seeds, its 95 %
interval across seeds and the across-episode std), ``average.csv`` (the cross-city
average), ``paired.csv`` (paired differences to SparsePilot, or to the study's last method
where SparsePilot does not run, with 95 % CIs over seeds and episodes), ``tables.md`` /
``tables.tex``, ``metrics/<row>.json`` (the few headline figures ``dvc metrics`` compares,
one file per method or variant so that its table has one row per file and three columns:
coverage, reports and the reference method's paired coverage lead) and a manifest;
``artifacts/logs/<study>/`` one MCAP log per (city, method, variant, training seed).

Every learned method runs once per training seed of ``sac.seeds`` on the same episodes
(``train_seed`` column; a baseline's is ``-1``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import re
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import pandas as pd

from ..agents.actions import ActionMap
from ..agents.sac import method_params
from ..artifacts import (
    EPISODES_FILE,
    MANIFEST,
    ArtifactLayout,
    atomic_directory,
    atomic_write_bytes,
    json_bytes,
    read_manifest,
    sha256_bytes,
    sha256_file,
    write_manifest,
)
from ..config import Params, apply_overrides
from ..env import ENV_ID
from ..errors import ArtifactError
from ..executor import Executor, SerialExecutor
from ..methods import METHODS, check_methods
from ..propagation.lookup import bs_maps_for
from ..propagation.radiomap import RadioMap
from ..scene.export import SceneArtifact, read_scene
from .methods import policy_from_model
from .metrics import (
    METRICS,
    NO_SEED,
    cross_city_table,
    episode_metrics,
    paired_table,
    summary_table,
)
from .rollout import run_episode
from .studies import Study, Variant
from .tables import latex, markdown, mean_std_frame

if TYPE_CHECKING:
    from ..logs.writer import EpisodeLogWriter

__all__ = [
    "EvalResult",
    "StudyTables",
    "evaluate_study",
    "study_tables",
    "check_inputs",
    "training_half_size",
    "region_warnings",
]

# The sections an evaluation reads, recorded in its manifest.
_SECTIONS = (
    "episode",
    "probing",
    "belief",
    "reward",
    "radio",
    "coverage",
    "sac",
    "eval",
    "studies",
)


@dataclass(frozen=True)
class EvalResult:
    """A study's episodes and tables; ``warnings``: what the caller should tell the user
    (:func:`region_warnings`), one sentence each."""

    study: str
    directory: Path
    episodes: pd.DataFrame
    tables: StudyTables
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Shard:
    """One task of a study: a (city, method, variant, training seed)'s episodes."""

    study: str
    city: str
    method: str
    variant: Variant
    train_seed: int = NO_SEED

    @property
    def name(self) -> str:
        seed = "" if self.train_seed == NO_SEED else f" seed {self.train_seed}"
        return f"{self.study} {self.city} {self.method} {self.variant.name}{seed}"


@dataclass(frozen=True)
class _Inputs:
    """What every shard of a study reads, sent once per worker: values, not paths, except
    the UAV-map memo (content-addressed: a worker that cannot reach it computes the maps
    again into its own copy, which changes no result)."""

    params: Params
    episodes: int
    seed: int
    logs: bool
    scenes: dict[str, SceneArtifact]
    bs_maps: dict[tuple[str, str], tuple[RadioMap, ...] | None]  # (city, variant)
    models: dict[tuple[str, int], tuple[bytes, str]]  # (model, seed) -> model.zip, its path
    memo: dict[str, str]  # city -> UAV-map memo folder


@dataclass(frozen=True)
class _ShardResult:
    rows: list[dict[str, Any]]
    log: bytes | None  # the shard's MCAP log


def params_hash(params: Params) -> str:
    """What the episodes depend on: every section but how they were run."""
    data = {k: v for k, v in params.to_dict().items() if k != "executor"}
    return sha256_bytes(json_bytes(data))[:16]


def _file_name(task: _Shard) -> str:
    seed = "" if task.train_seed == NO_SEED else f"__seed-{task.train_seed}"
    return re.sub(
        r"[^A-Za-z0-9._=,-]", "-", f"{task.city}__{task.method}__{task.variant.name}{seed}"
    )


def check_inputs(artifacts: Path, cities, methods, seeds) -> dict[str, Any]:
    """The scene hashes an evaluation reads, once every scene, radio-map stage and model it
    needs is there; a missing one names the stage that makes it (nothing is trained, built
    or downloaded here). The models' hashes come from the bytes its tasks are sent."""
    layout = ArtifactLayout(artifacts)
    inputs: dict[str, Any] = {"scenes": {}}
    for city in cities:
        scene_dir = layout.require_scene(city)
        layout.require_radiomaps(city)
        inputs["scenes"][city] = read_manifest(scene_dir)["files"]
    for method in methods:
        if method.learned:
            for seed in seeds:
                layout.require_model(method.model, seed, needed_by=f"method {method.name!r}")
    return inputs


def _scene_half_size(scene_dir: Path) -> float | None:
    """The region half-size [m] a scene artifact records, or None if it cannot be read."""
    try:
        return float(
            json.loads((scene_dir / "features.json").read_text(encoding="utf-8"))[
                "region_half_size_m"
            ]
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None


def training_half_size(manifest: dict[str, Any], artifacts: Path) -> tuple[float | None, str]:
    """The region half-size [m] a model was trained on, and where that was found.

    A training manifest (:func:`sparsepilot.agents.train.train_method`) records it
    (``inputs.region_half_size_m``); one written before it did names the city and the
    content hash of its scene (``inputs.city``, ``inputs.scene``), and the scene artifact
    of that city, if its hash still matches, gives the region. ``(None, why)`` where
    neither is there.
    """
    from ..scene.export import read_scene

    inputs = manifest.get("inputs", {})
    if inputs.get("region_half_size_m") is not None:
        return float(inputs["region_half_size_m"]), "its training manifest"
    city = inputs.get("city")
    if not city:
        return None, "its training manifest names neither the region nor the city"
    scene_dir = ArtifactLayout(artifacts).scene(str(city))
    try:
        if (scene_dir / MANIFEST).is_file() and read_scene(scene_dir).content_hash == inputs.get(
            "scene"
        ):
            return _scene_half_size(scene_dir), f"its training scene {city!r}"
    except ArtifactError:
        pass
    return None, (
        f"its training scene {city!r} is not in {scene_dir} as it was trained "
        f"(missing or rebuilt since)"
    )


def region_warnings(
    artifacts: Path, cities: list[str], methods, seeds: list[int], params: Params
) -> list[str]:
    """One warning per (trained model, city) whose region size differs from the region
    the model was trained on, or cannot be compared with it.

    A policy's observation gives positions divided by the region's half-size, while its
    moves (``episode.max_dxy_m``, ``max_dz_m``) and the episode layout are in metres: in a
    region of another size a normalised position means other metres, and a move covers
    another share of the region, than in training.
    """
    layout = ArtifactLayout(artifacts)
    warnings: list[str] = []
    models = dict.fromkeys(m.model for m in methods if m.learned)
    for model in models:
        trained: dict[float | None, list[int]] = {}
        why: dict[float | None, str] = {}
        for seed in seeds:
            path = layout.model(model, seed) / MANIFEST
            try:
                manifest = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                manifest = {}
            half, source = training_half_size(manifest, artifacts)
            trained.setdefault(half, []).append(seed)
            why.setdefault(half, source)
        for city in cities:
            half = _scene_half_size(layout.scene(city))
            if half is None:
                continue
            for trained_half, model_seeds in trained.items():
                which = (
                    f"the {model!r} model (training seed"
                    f"{'s' if len(model_seeds) > 1 else ''} "
                    f"{', '.join(map(str, model_seeds))})"
                )
                if trained_half is None:
                    warnings.append(
                        f"cannot compare the region of {city!r} (half-size {half:g} m) with "
                        f"the one {which} was trained on: {why[None]}."
                    )
                elif abs(trained_half - half) > 1e-6:
                    e = params.episode
                    warnings.append(
                        f"{city!r} is a {2 * half:g} m region (half-size {half:g} m), but "
                        f"{which} was trained on a {2 * trained_half:g} m one (half-size "
                        f"{trained_half:g} m, from {why[trained_half]}): its observation "
                        f"divides positions by the half-size, so a normalised position here "
                        f"stands for {half / trained_half:.2f} times the distance it did in "
                        f"training, while its moves stay in metres (up to {e.max_dxy_m:g} m "
                        f"across and {e.max_dz_m:g} m up a step)."
                    )
    return warnings


def _run_shard(task: _Shard, inputs: _Inputs) -> _ShardResult:
    """A shard's episodes (and its log), from its inputs alone."""
    method = METHODS[task.method]
    p = method_params(apply_overrides(inputs.params, list(task.variant.overrides)), task.method)
    scene = inputs.scenes[task.city]
    env = gym.make(
        ENV_ID,
        scene=scene,
        params=p,
        probing=method.probing,
        observation=method.observation,
        imperfections=task.variant.imperfections,
        uav_cache_dir=inputs.memo[task.city],
        bs_maps=inputs.bs_maps[(task.city, task.variant.name)],
    )
    model: bytes | None = None
    source = ""
    if method.learned:
        model, source = inputs.models.get((method.trained_model, task.train_seed), (None, ""))
    policy = policy_from_model(
        method, model, task.train_seed, source, ActionMap.from_params(p.sac), env
    )
    with tempfile.TemporaryDirectory(prefix="sparsepilot-log-") as scratch:
        path = Path(scratch) / "episodes.mcap"
        rows = []
        with _log_writer(task, inputs, p, scene, path) as writer:
            for e in range(inputs.episodes):
                record = run_episode(env, method, policy, inputs.seed + e)
                metrics = episode_metrics(
                    record,
                    p.coverage.threshold_dbm,
                    p.reward.percentile,
                    floor_dbm=p.radio.rss_clip_dbm[0],
                    load_users=p.reward.load_users,
                )
                if writer is not None:
                    writer.write_episode(record, metrics)
                rows.append(
                    {
                        "study": task.study,
                        "city": task.city,
                        "method": task.method,
                        "variant": task.variant.name,
                        **task.variant.values,
                        "train_seed": task.train_seed,
                        "seed": inputs.seed + e,
                        **metrics,
                    }
                )
        return _ShardResult(rows, path.read_bytes() if inputs.logs else None)


def _log_writer(
    task: _Shard, inputs: _Inputs, p: Params, scene: SceneArtifact, path: Path
) -> contextlib.AbstractContextManager[EpisodeLogWriter | None]:
    """The shard's MCAP log writer at ``path``, or (no logs asked for) a writer of None."""
    if not inputs.logs:
        return contextlib.nullcontext()
    from .. import __version__
    from ..logs.writer import EpisodeLogWriter

    run = {
        "study": task.study,
        "city": task.city,
        "method": task.method,
        "variant": task.variant.name,
        "train_seed": task.train_seed,
        "params_hash": params_hash(p),
        "code_version": __version__,
        "threshold_dbm": p.coverage.threshold_dbm,
        "percentile": float(p.reward.percentile),
        "rss_floor_dbm": p.radio.rss_clip_dbm[0],
        "load_users": p.reward.load_users,
        "half_size_m": scene.half_size_m,
        "grid_size": p.probing.grid_size,
    }
    return EpisodeLogWriter(path, scene=scene, run=run)


def _inputs(
    layout: ArtifactLayout,
    tasks: list[_Shard],
    params: Params,
    episodes: int,
    seed: int,
    logs: bool,
) -> _Inputs:
    scenes = {city: read_scene(layout.scene(city)) for city in dict.fromkeys(t.city for t in tasks)}
    variants = {(t.city, t.variant.name): t.variant for t in tasks}
    bs_maps = {
        key: bs_maps_for(
            layout, key[0], scenes[key[0]], apply_overrides(params, list(v.overrides)).radio
        )
        for key, v in variants.items()
    }
    models: dict[tuple[str, int], tuple[bytes, str]] = {}
    for t in tasks:
        method = METHODS[t.method]
        if method.learned and (method.trained_model, t.train_seed) not in models:
            path = layout.require_model(
                method.trained_model, t.train_seed, needed_by=f"method {method.name!r}"
            )
            models[(method.trained_model, t.train_seed)] = (path.read_bytes(), str(path))
    memo = {city: str(layout.uav_maps(city).resolve()) for city in scenes}
    return _Inputs(params, episodes, seed, logs, scenes, bs_maps, models, memo)


def _display(frame: pd.DataFrame, index: list[str], metrics) -> pd.DataFrame:
    frame = frame.copy()
    frame["method"] = [METHODS[m].label for m in frame["method"]]
    return mean_std_frame(frame, index, metrics)


def _per_city(
    summary: pd.DataFrame, average: pd.DataFrame | None, keys: list[str], metric: str
) -> pd.DataFrame:
    """Rows ``keys`` + method, one "mean ± std" column per city (and the average)."""
    cells = _display(summary, keys + ["method", "city"], [metric])
    value = cells.columns[-1]
    table = cells.pivot_table(
        index=keys + ["method"], columns="city", values=value, aggfunc="first", sort=False
    )
    table = table[list(dict.fromkeys(summary["city"]))]
    if average is not None:
        avg = _display(average, keys + ["method"], [metric]).set_index(keys + ["method"])
        table["average"] = avg.iloc[:, -1]
    table.columns.name = None
    return table.reset_index()


@dataclass(frozen=True)
class StudyTables:
    """A study's tables: the data (``summary``, ``average``, ``paired``) and the captioned
    display tables with "mean ± std" cells."""

    study: str
    data: dict[str, pd.DataFrame]
    shown: tuple[tuple[str, pd.DataFrame], ...]

    @property
    def markdown(self) -> str:
        return "\n".join(markdown(frame, caption) for caption, frame in self.shown)

    @property
    def latex(self) -> str:
        return "\n".join(
            latex(frame, caption, f"tab:{self.study}-{i}")
            for i, (caption, frame) in enumerate(self.shown)
        )


def study_tables(study: Study, episodes: pd.DataFrame) -> StudyTables:
    """The study's tables from its episodes."""
    keys = study.variant_columns
    multi_city = episodes["city"].nunique() > 1
    summary = summary_table(episodes, keys + ["city", "method"])
    tables = {"summary": summary}
    main = summary
    if multi_city:
        tables["average"] = main = cross_city_table(episodes, keys)
    if episodes["method"].nunique() > 1:
        # Paired to SparsePilot where it runs, else to the study's last (strongest) method.
        present = list(dict.fromkeys(episodes["method"]))
        reference = "sparsepilot" if "sparsepilot" in present else present[-1]
        tables["paired"] = paired_table(episodes, reference, keys=tuple(keys + ["city"]))
    seeds = episodes.loc[episodes["train_seed"] != NO_SEED, "train_seed"].nunique()
    per = episodes.groupby(keys + ["city", "method", "train_seed"]).size().max()
    ci = (
        f"; [95 % interval across the {seeds} training seeds]"
        if seeds > 1
        else "; one training seed, no interval"
        if seeds == 1
        else ""
    )
    shown = [
        (
            f"{study.title}: {'cross-city average' if multi_city else 'per city'}, "
            f"mean ± std ({'across cities' if multi_city else 'across episodes'}; "
            f"{per} episodes each{ci})",
            _display(main, keys + ([] if multi_city else ["city"]) + ["method"], study.metrics),
        )
    ]
    if multi_city:
        for metric in ("coverage", "mean_rss_dbm"):
            if metric in study.metrics:
                label, unit, _ = METRICS[metric]
                shown.append(
                    (
                        f"{study.title}: {label} [{unit}] per city, mean ± std across episodes{ci}",
                        _per_city(summary, main, keys, metric),
                    )
                )
    return StudyTables(study.name, tables, tuple(shown))


#: The headline figures of ``metrics/``: the study metric, and its key there.
_HEADLINES = {"coverage": "coverage", "measurements": "reports"}


def _metrics_json(study: Study, tables: dict[str, pd.DataFrame]) -> dict[str, dict[str, float]]:
    """The headline figures a run is compared by (``metrics/``, for ``dvc metrics``).

    ``coverage`` [%] and, where the study shows measurements, ``reports`` [reports per
    episode]: the mean over training seeds (of the mean over cities, where several run),
    per row. ``lead`` (where the study runs several methods): the reference method's
    coverage minus each other method's [pp], the mean of their paired differences over
    episodes and training seeds (``paired.csv``, all cities), which is what the verdicts
    test; the reference is SparsePilot where it runs, else the study's last method.

    A row is named by its method where the study has one variant, by its variant where it
    runs one method, and otherwise the figures are the reference's per variant and the
    leads ``<variant>/<method>``. Values are rounded to 0.01; every table in full is in the
    study's folder.
    """
    frame = tables.get("average", tables["summary"])
    keys = study.variant_columns
    names = {tuple(v.values[k] for k in keys): v.name for v in study.variants}

    def variant(row: dict[str, Any]) -> str:
        return names[tuple(row[k] for k in keys)]

    rows = frame.to_dict("records")
    one_method = frame["method"].nunique() == 1
    one_variant = len({variant(r) for r in rows}) == 1
    paired = tables.get("paired")
    reference = None if paired is None else str(paired["reference"].iloc[0])
    out: dict[str, dict[str, float]] = {}
    for metric, key in _HEADLINES.items():
        if metric in study.metrics:
            out[key] = {
                row["method"] if one_variant else variant(row): round(
                    float(row[f"{metric}_mean"]), 2
                )
                for row in rows
                if one_method or one_variant or row["method"] == reference
            }
    if paired is not None:  # and so a reference
        lead = paired[(paired["city"] == "all") & (paired["metric"] == "coverage")]
        out["lead"] = {
            row["method"] if one_variant else f"{variant(row)}/{row['method']}": round(
                -float(row["mean_diff"]), 2
            )
            for row in lead.to_dict("records")
        }
    return out


def _metrics_by_row(metrics: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """``metrics`` (figure -> row -> value) as row -> figure -> value, one file per row.

    ``dvc metrics show`` prints one row per file and one column per key: with the rows as
    files, every study's table has the same few columns.
    """
    out: dict[str, dict[str, float]] = {}
    for figure, rows in metrics.items():
        for row, value in rows.items():
            out.setdefault(row.replace("/", "_"), {})[figure] = value
    return out


def evaluate_study(
    study: Study,
    params: Params,
    artifacts: Path,
    *,
    cities: list[str] | None = None,
    methods: list[str] | None = None,
    episodes: int | None = None,
    seed: int | None = None,
    executor: Executor | None = None,
    logs: bool = True,
    progress: Callable[[int, int], None] = lambda d, t: None,
) -> EvalResult:
    """Run (or, for a derived study, read) ``study``'s episodes; write its tables and logs.

    Parameters
    ----------
    cities, methods
        Subsets (default: the study's; a study over every city uses ``eval.cities``).
    episodes, seed
        Episodes per (city, method, variant) and the first seed (``eval.*`` by default);
        episode ``e`` uses ``seed + e`` for every method, so the differences are paired.
    executor
        Runs one task per (city, method, variant, training seed) (default: serial); every
        executor gives the same tables.
    progress
        Called with (episodes done, episodes in all), as tasks finish.
    """
    cities = list(cities or study.cities or params.eval.cities)
    chosen = check_methods(methods or study.methods)
    executor = executor or SerialExecutor()
    episodes = episodes or params.eval.episodes
    seed = params.eval.seed if seed is None else seed
    layout = ArtifactLayout(artifacts)
    out_dir = layout.eval(study.name)
    start = time.perf_counter()
    if study.derived_from is not None:
        source = layout.require_eval(study.derived_from, needed_by=f"the {study.name} study")
        frame = pd.read_parquet(source)
        frame = frame[
            frame["method"].isin([m.name for m in chosen]) & frame["city"].isin(cities)
        ].assign(study=study.name)
        if frame.empty:
            raise ArtifactError(
                f"{source} has no episodes of {', '.join(m.name for m in chosen)}"
                f" in {', '.join(cities)}."
            )
        inputs: dict[str, Any] = {"episodes": sha256_file(source)}
        warnings: tuple[str, ...] = ()
    else:
        seeds = list(params.sac.seeds)
        inputs = check_inputs(artifacts, cities, chosen, seeds)
        warnings = tuple(region_warnings(artifacts, cities, chosen, seeds, params))
        tasks = [
            _Shard(study.name, c, m.name, v, k)
            for v in study.variants
            for c in cities
            for m in chosen
            for k in (seeds if m.learned else [NO_SEED])
        ]
        shared = _inputs(layout, tasks, params, episodes, seed, logs)
        inputs["models"] = {}
        for (model, train_seed), (data, _) in shared.models.items():
            inputs["models"].setdefault(model, {})[f"seed-{train_seed}"] = sha256_bytes(data)
        results = executor.map(
            _run_shard,
            tasks,
            names=[t.name for t in tasks],
            shared=shared,
            progress=lambda done: progress(done * episodes, len(tasks) * episodes),
        )
        # Only the driver writes: the logs, then the tables.
        if logs:
            with atomic_directory(layout.logs(study.name)) as log_dir:
                for task, result in zip(tasks, results):
                    atomic_write_bytes(log_dir / f"{_file_name(task)}.mcap", result.log)
        frame = pd.DataFrame([row for result in results for row in result.rows])
    tables = study_tables(study, frame)
    with atomic_directory(out_dir) as tmp:
        frame.to_parquet(tmp / EPISODES_FILE, index=False)
        for name, table in tables.data.items():
            table.to_csv(tmp / f"{name}.csv", index=False)
        (tmp / "tables.md").write_text(tables.markdown, encoding="utf-8")
        (tmp / "tables.tex").write_text(tables.latex, encoding="utf-8")
        (tmp / "metrics").mkdir()
        for row, figures in _metrics_by_row(_metrics_json(study, tables.data)).items():
            (tmp / "metrics" / f"{row}.json").write_bytes(json_bytes(figures))
        write_manifest(
            tmp,
            stage="eval",
            inputs={"study": study.name, **inputs},
            params={k: dataclasses.asdict(getattr(params, k)) for k in _SECTIONS},
            summary={
                "episodes": len(frame),
                "cities": cities,
                "methods": [m.name for m in chosen],
                "train_seeds": list(params.sac.seeds),
                "executor": executor.describe(),
                "seconds": round(time.perf_counter() - start, 1),
            },
        )
    return EvalResult(study.name, out_dir, frame, tables, warnings)
